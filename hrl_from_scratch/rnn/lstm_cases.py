"""Gradcheck cases: RNN cell, LSTM cell (with and without peepholes), sequence layers over T >= 5
with initial-state gradients, the stacked and the bidirectional LSTM."""

import numpy as np

from hrl_from_scratch.core.gradcheck import (
    TOL_BPTT,
    TOL_STEP,
    check_module,
    randomize_params,
    register_case,
)
from hrl_from_scratch.rnn.lstm import LSTM, LSTMCell, LSTMState
from hrl_from_scratch.rnn.rnn_cell import RNN, RNNCell, RNNState
from hrl_from_scratch.rnn.stacked import BidirectionalLSTM, StackedLSTM

B, D, H, T = 3, 4, 5, 6
# Central differences with eps = 1e-5 rather than 1e-6: with |L| ~ 10 the rounding noise of one
# difference is ~1e-16 |L| / eps, which at 1e-6 reaches 3e-7 relative on the smallest gradient
# entries (~3e-4) of a saturated gate; the O(eps^2) truncation error stays ~1e-10 at 1e-5.
EPS = 1e-5


def _state(rng, cls, n=2):
    return cls(*[rng.normal(size=(B, H)) for _ in range(n)])


@register_case("rnn_cell")
def rnn_cell_case():
    rng = np.random.default_rng(10)
    cell = randomize_params(RNNCell(D, H, rng), rng)
    return check_module("rnn_cell", cell, (rng.normal(size=(B, D)), _state(rng, RNNState, 1)),
                        TOL_STEP, rng, eps=EPS)


@register_case("lstm_cell")
def lstm_cell_case():
    rng = np.random.default_rng(11)
    cell = randomize_params(LSTMCell(D, H, rng), rng)
    return check_module("lstm_cell", cell, (rng.normal(size=(B, D)), _state(rng, LSTMState)),
                        TOL_STEP, rng, eps=EPS)


@register_case("lstm_cell_peepholes")
def lstm_cell_peephole_case():
    rng = np.random.default_rng(12)
    cell = randomize_params(LSTMCell(D, H, rng, peepholes=True), rng)
    return check_module("lstm_cell_peepholes", cell,
                        (rng.normal(size=(B, D)), _state(rng, LSTMState)), TOL_STEP, rng, eps=EPS)


@register_case("rnn_sequence")
def rnn_sequence_case():
    rng = np.random.default_rng(13)
    layer = randomize_params(RNN(D, H, rng), rng)
    return check_module("rnn_sequence", layer,
                        (rng.normal(size=(T, B, D)), _state(rng, RNNState, 1)), TOL_BPTT, rng,
                        eps=EPS)


@register_case("lstm_sequence")
def lstm_sequence_case():
    rng = np.random.default_rng(14)
    layer = randomize_params(LSTM(D, H, rng), rng)
    return check_module("lstm_sequence", layer,
                        (rng.normal(size=(T, B, D)), _state(rng, LSTMState)), TOL_BPTT, rng,
                        eps=EPS)


@register_case("lstm_sequence_peepholes")
def lstm_sequence_peephole_case():
    rng = np.random.default_rng(15)
    layer = randomize_params(LSTM(D, H, rng, peepholes=True), rng)
    return check_module("lstm_sequence_peepholes", layer,
                        (rng.normal(size=(T, B, D)), _state(rng, LSTMState)), TOL_BPTT, rng,
                        eps=EPS)


@register_case("stacked_lstm")
def stacked_lstm_case():
    rng = np.random.default_rng(16)
    layer = randomize_params(StackedLSTM(D, (H, 3), rng, peepholes=True), rng)
    states0 = (_state(rng, LSTMState), LSTMState(rng.normal(size=(B, 3)), rng.normal(size=(B, 3))))
    return check_module("stacked_lstm", layer, (rng.normal(size=(T, B, D)), states0),
                        TOL_BPTT, rng, eps=EPS)


@register_case("bidirectional_lstm")
def bidirectional_lstm_case():
    rng = np.random.default_rng(17)
    layer = randomize_params(BidirectionalLSTM(D, H, rng), rng)
    states0 = (_state(rng, LSTMState), _state(rng, LSTMState))
    return check_module("bidirectional_lstm", layer, (rng.normal(size=(T, B, D)), states0),
                        TOL_BPTT, rng, eps=EPS)
