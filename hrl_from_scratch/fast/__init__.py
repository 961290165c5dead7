"""The optimised twins of the reference networks in rnn/: subclasses with exactly the same API
and parameters that compute the same equations faster (each file says what it optimises and why
the result equals the reference's up to rounding). Training builds them by default
(agents/networks.py); `hrl-from-scratch train --reference` trains through the references.
tests/test_fast.py and tests/test_fast_mdlstm.py hold every twin to its reference within 1e-12.

fast/ imports rnn/, never the reverse: a student reads rnn/, and nothing there depends on this.
"""

from hrl_from_scratch.fast.lstm import FastLSTM
from hrl_from_scratch.fast.m3lstm import FastM3LSTM
from hrl_from_scratch.fast.mdlstm import FastMDLSTM2D, FastMDLSTMSequence

__all__ = ["FastLSTM", "FastM3LSTM", "FastMDLSTM2D", "FastMDLSTMSequence"]
