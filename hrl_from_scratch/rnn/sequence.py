"""The sequence layer shared by every 1-D recurrent cell: a loop over time forward, a reversed
loop backward (backpropagation through time, BPTT).

A cell provides
    zero_state(B)                            -> state (a NamedTuple of (B, H) arrays)
    step_forward(x_t, state)                 -> (state_new, cache)
    step_backward(dstate_new, cache)         -> (dx_t, dstate_prev, grads)
and `state.h` is the step's output. The layer's cache is the list of step caches, so BPTT below
is the whole algorithm: walk the caches backwards, add the output gradient dh_t to the state
gradient carried from step t + 1, and sum the parameter gradients over steps.
"""

import numpy as np

from hrl_from_scratch.core.module import Module
from hrl_from_scratch.core.validate import check_array, check_int


class SequenceLayer(Module):
    """Runs `self.cell` over x of shape (T, B, D); shares the cell's params dict."""

    def __init__(self, cell):
        self.cell = cell
        self.input_size, self.hidden_size = cell.input_size, cell.hidden_size

    @property
    def params(self):
        """The cell's params dict itself (one set of weights, shared by every time step)."""
        return self.cell.params

    @params.setter
    def params(self, value):
        self.cell.params = value

    def _check_state(self, state, B, what="state0"):
        fields = type(self.cell.zero_state(1))._fields
        if not (isinstance(state, tuple) and len(state) == len(fields)):
            raise ValueError(f"{what}: expected a {fields} tuple of (B, H) arrays, got {state!r}")
        for name, a in zip(fields, state):
            check_array(f"{what}.{name}", a, shape=(B, self.hidden_size))

    def forward(self, x, state0=None, truncate=None):
        """x (T, B, D) -> ((hs (T, B, H), final_state), cache).

        state0: the initial state (zeros if None). truncate: if an int k, backward cuts the state
        gradient every k steps (truncated BPTT over chunks [0, k), [k, 2k), ...); the forward pass
        is unchanged.
        """
        state, given = self._start(x, state0, truncate)
        T, B, _ = x.shape
        hs = np.empty((T, B, self.hidden_size), dtype=x.dtype)
        caches = []
        for t in range(T):
            state, c = self.cell.step_forward(x[t], state)
            hs[t] = state.h
            caches.append(c)
        return (hs, state), (caches, given, truncate, x.shape, x.dtype)

    def _start(self, x, state0, truncate):
        """Check forward's arguments; return (initial state, whether state0 was given)."""
        check_array("x", x, shape=(None, None, self.input_size))
        if truncate is not None:
            check_int("truncate", truncate, low=1)
        given = state0 is not None
        state = self.cell.zero_state(x.shape[1], x.dtype) if state0 is None else state0
        if given:
            self._check_state(state, x.shape[1])
            state = type(self.cell.zero_state(1))(*state)
        return state, given

    def _start_backward(self, dout, T, B, dtype):
        """Check backward's (dhs, dfinal); return (dhs, the state gradient at t = T, zero state)."""
        dhs, dfinal = dout
        if dhs is not None:
            check_array("dhs", dhs, shape=(T, B, self.hidden_size))
        if dfinal is not None:
            self._check_state(dfinal, B, "dfinal")
        zero = self.cell.zero_state(B, dtype)   # float32 stays float32 (no silent upcast)
        return dhs, (zero if dfinal is None else type(zero)(*dfinal)), zero

    def backward(self, dout, cache):
        """((dhs, dfinal), cache) -> ((dx, dstate0), grads); dhs or dfinal may be None (zeros)."""
        caches, given, truncate, (T, B, D), dtype = cache
        dhs, dstate, zero = self._start_backward(dout, T, B, dtype)
        grads = self.cell.zero_grads()
        dx = np.empty((T, B, D), dtype=dtype)
        for t in reversed(range(T)):
            if dhs is not None:
                dstate = dstate._replace(h=dstate.h + dhs[t])
            dx[t], dstate, g = self.cell.step_backward(dstate, caches[t])
            for k in grads:
                grads[k] += g[k]
            if truncate is not None and t % truncate == 0:
                dstate = zero
        return (dx, dstate if given else None), grads
