"""The plain tanh RNN cell, the contrast to the LSTM: its gradient through time is a product of
Jacobians diag(1 - h^2) U^T that shrinks (or grows) geometrically with the delay.

    h_t = tanh(x_t W + h_{t-1} U + b)

Rows are batch entries: the text's `U h` for one column vector is `h @ U` here.
"""

from typing import NamedTuple

import numpy as np

from hrl_from_scratch.core import init
from hrl_from_scratch.core.module import Module
from hrl_from_scratch.core.validate import check_input, check_int, check_rng
from hrl_from_scratch.rnn.sequence import SequenceLayer, check_state, copy_state


class RNNState(NamedTuple):
    h: np.ndarray  # (B, H)


class RNNCell(Module):
    """One tanh RNN step; params W (D, H), U (H, H), b (H,)."""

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

    def forward(self, x, state):
        """Module form of one step: (x (B, D), state) -> (state_new, cache). x and state are
        copied in (and cast to the parameters' dtype), state_new is copied out, so that neither
        the caller's arrays nor the returned ones are arrays of the cache."""
        dt = self.params["W"].dtype
        x = check_input("x", x, (None, self.input_size), dt)
        state = check_state("state", state, RNNState, (x.shape[0], self.hidden_size), dt)
        new, cache = self.step_forward(x, state)
        return copy_state(new), cache

    def backward(self, dstate, cache):
        """(dstate_new, cache) -> ((dx, dstate_prev), grads); dstate checked like any dout."""
        dstate = check_state("dstate", dstate, RNNState, cache[0].shape[:1] + (self.hidden_size,),
                             self.params["W"].dtype, grad=True)
        dx, dstate_prev, grads = self.step_backward(dstate, cache)
        return (dx, dstate_prev), grads


class RNN(SequenceLayer):
    """A tanh RNN over a (T, B, D) sequence: forward(x, state0=None) -> ((hs, final), cache)."""

    def __init__(self, input_size, hidden_size, rng, dtype=np.float64):
        super().__init__(RNNCell(input_size, hidden_size, rng, dtype))
