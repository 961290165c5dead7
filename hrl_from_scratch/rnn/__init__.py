"""Recurrent networks by hand, the readable references: the tanh RNN, the LSTM (Sec. 3.3.1),
stacked and bidirectional layers, the multidimensional multidirectional LSTM (Sec. 3.3.2), the
gated multiscale M3LSTM (Sec. 3.4.1.1) and a small supervised trainer. Their optimised twins
live in hrl_from_scratch.fast."""

from hrl_from_scratch.rnn.lstm import GATES, LSTM, LSTMCell, LSTMState, gate_slice
from hrl_from_scratch.rnn.m3lstm import M3LSTM, M3Output, M3State
from hrl_from_scratch.rnn.mdlstm import MDLSTM2D, MDLSTMSequence
from hrl_from_scratch.rnn.mdlstm_cell import MDLSTMCell
from hrl_from_scratch.rnn.rnn_cell import RNN, RNNCell, RNNState
from hrl_from_scratch.rnn.stacked import BidirectionalLSTM, StackedLSTM

__all__ = [
    "GATES", "LSTM", "LSTMCell", "LSTMState", "gate_slice", "RNN", "RNNCell", "RNNState",
    "StackedLSTM", "BidirectionalLSTM", "MDLSTMCell", "MDLSTM2D", "MDLSTMSequence",
    "M3LSTM", "M3Output", "M3State",
]
