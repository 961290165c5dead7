"""The plain tanh RNN cell, the contrast to the LSTM: its gradient through time is a product of
Jacobians diag(1 - h^2) U^T that shrinks (or grows) geometrically with the delay.

    h_t = tanh(x_t W + h_{t-1} U + b)

Rows are batch entries: the text's `U h` for one column vector is `h @ U` here.
"""

from typing import NamedTuple

import numpy as np

from hrl_from_scratch.core import init
from hrl_from_scratch.core.validate import check_int, check_rng
from hrl_from_scratch.rnn.sequence import SequenceLayer, StepCell


class RNNState(NamedTuple):
    h: np.ndarray  # (B, H)


class RNNCell(StepCell):
    """One tanh RNN step; params W (D, H), U (H, H), b (H,)."""

    state_type = RNNState

    def __init__(self, input_size, hidden_size, rng, dtype=np.float64):
        super().__init__()
        self.input_size = check_int("input_size", input_size, low=1)
        self.hidden_size = H = check_int("hidden_size", hidden_size, low=1)
        check_rng("rng", rng)
        self.params = {
            "W": init.xavier_uniform(rng, self.input_size, H).astype(dtype),
            "U": init.orthogonal(rng, (H, H)).astype(dtype),
            "b": np.zeros(H, dtype=dtype),
        }

    def zero_state(self, B, dtype=np.float64):
        return RNNState(np.zeros((B, self.hidden_size), dtype=dtype))

    def step_forward(self, x, state):
        """h = tanh(x W + h_prev U + b)."""
        p = self.params
        h = np.tanh(x @ p["W"] + state.h @ p["U"] + p["b"])
        return RNNState(h), (x, state.h, h)

    def step_backward(self, dstate, cache):
        """ds = dh (1 - h^2); dW = x^T ds; dU = h_prev^T ds; dx = ds W^T; dh_prev = ds U^T."""
        x, h_prev, h = cache
        p = self.params
        ds = dstate.h * (1.0 - h * h)
        grads = {"W": x.T @ ds, "U": h_prev.T @ ds, "b": ds.sum(axis=0)}
        return ds @ p["W"].T, RNNState(ds @ p["U"].T), grads


class RNN(SequenceLayer):
    """A tanh RNN over a (T, B, D) sequence: forward(x, state0=None) -> ((hs, final), cache)."""

    def __init__(self, input_size, hidden_size, rng, dtype=np.float64):
        super().__init__(RNNCell(input_size, hidden_size, rng, dtype))
