"""The sequence layer shared by every 1-D recurrent cell: a loop over time forward, a reversed
loop backward (backpropagation through time, BPTT).

A cell provides
    zero_state(B)                            -> state (a NamedTuple of (B, H) arrays)
    step_forward(x_t, state)                 -> (state_new, cache)
    step_backward(dstate_new, cache)         -> (dx_t, dstate_prev, grads)
and `state.h` is the step's output (CONTRIBUTING.md, "Recurrent cells and sequence layers"). The
layer's cache is the list of step caches, so BPTT below is the whole algorithm: walk the caches
backwards, add the output gradient dh_t to the state gradient carried from step t + 1, and sum
the parameter gradients over steps. The layer's forward and backward are the public boundary:
x and state0 are checked and copied in (cast to the parameters' dtype), the final state is
copied out, and dhs, dfinal are checked before any work.
"""

import numpy as np

from hrl_from_scratch.core.module import Module
from hrl_from_scratch.core.validate import check_grad, check_input, check_int


def check_state(name, state, cls, shape, dtype, grad=False):
    """A state (or, grad=True, a state gradient) of NamedTuple type `cls`, every field of the
    given shape: checked, and returned as a `cls` of the module's own arrays in `dtype`
    (core/validate.check_input, or check_grad for a gradient)."""
    if not (isinstance(state, tuple) and len(state) == len(cls._fields)):
        raise ValueError(f"{name}: expected a {cls.__name__}{cls._fields} of {shape} arrays, "
                         f"got {type(state).__name__}")
    check = check_grad if grad else check_input
    return cls(*(check(f"{name}.{k}", a, shape, dtype) for k, a in zip(cls._fields, state)))


def copy_state(state):
    """A state whose arrays are new copies: what a public forward returns, so that a caller who
    edits it in place (the usual reset of finished episodes) does not edit the cache."""
    return type(state)(*(a.copy() for a in state))


class StepCell(Module):
    """The public one-step form of a cell whose state is the NamedTuple `state_type`: forward
    and backward check and copy at the boundary, then call step_forward / step_backward."""

    state_type = None

    def _state(self, name, state, B, grad=False):
        return check_state(name, state, self.state_type, (B, self.hidden_size),
                           self.params["W"].dtype, grad=grad)

    def forward(self, x, state):
        """(x (B, D), state) -> (state_new, cache). x and state are copied in (and cast to the
        parameters' dtype), state_new is copied out, so that neither the caller's arrays nor
        the returned ones are arrays of the cache."""
        x = check_input("x", x, (None, self.input_size), self.params["W"].dtype)
        new, cache = self.step_forward(x, self._state("state", state, x.shape[0]))
        return copy_state(new), cache

    def backward(self, dstate, cache):
        """(dstate_new, cache) -> ((dx, dstate_prev), grads); dstate checked like any dout."""
        dstate = self._state("dstate", dstate, cache[0].shape[0], grad=True)
        dx, dstate_prev, grads = self.step_backward(dstate, cache)
        return (dx, dstate_prev), grads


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

    def _dtype(self):
        return self.params["W"].dtype

    def forward(self, x, state0=None, truncate=None):
        """x (T, B, D) -> ((hs (T, B, H), final_state), cache).

        state0: the initial state (zeros if None). truncate: if an int k, backward cuts the state
        gradient every k steps (truncated BPTT over chunks [0, k), [k, 2k), ...); the forward pass
        is unchanged.
        """
        x, state, given = self._start(x, state0, truncate)
        T, B, _ = x.shape
        hs = np.empty((T, B, self.hidden_size), dtype=x.dtype)
        caches = []
        for t in range(T):
            state, c = self.cell.step_forward(x[t], state)
            hs[t] = state.h
            caches.append(c)
        return (hs, copy_state(state)), (caches, given, truncate, x.shape)

    def _start(self, x, state0, truncate):
        """Check forward's arguments; return (x and the initial state as the layer's own arrays
        in its parameters' dtype, whether state0 was given)."""
        x = check_input("x", x, (None, None, self.input_size), self._dtype())
        if truncate is not None:
            check_int("truncate", truncate, low=1)
        B = x.shape[1]
        if state0 is None:
            return x, self.cell.zero_state(B, x.dtype), False
        cls = type(self.cell.zero_state(1))
        return x, check_state("state0", state0, cls, (B, self.hidden_size), x.dtype), True

    def _start_backward(self, dout, T, B):
        """Check backward's (dhs, dfinal); return (dhs, the state gradient at t = T, zero state)."""
        if not (isinstance(dout, tuple) and len(dout) == 2):
            raise ValueError(f"dout: expected a (dhs, dfinal) pair, got {type(dout).__name__}")
        dhs, dfinal = dout
        dt = self._dtype()
        if dhs is not None:
            dhs = check_grad("dhs", dhs, (T, B, self.hidden_size), dt)
        zero = self.cell.zero_state(B, dt)
        if dfinal is not None:
            dfinal = check_state("dfinal", dfinal, type(zero), (B, self.hidden_size), dt, True)
        return dhs, (zero if dfinal is None else dfinal), zero

    def backward(self, dout, cache):
        """((dhs, dfinal), cache) -> ((dx, dstate0), grads); dhs or dfinal may be None (zeros)."""
        caches, given, truncate, (T, B, D) = cache
        dhs, dstate, zero = self._start_backward(dout, T, B)
        grads = self.cell.zero_grads()
        dx = np.empty((T, B, D), dtype=zero.h.dtype)
        for t in reversed(range(T)):
            if dhs is not None:
                dstate = dstate._replace(h=dstate.h + dhs[t])
            dx[t], dstate, g = self.cell.step_backward(dstate, caches[t])
            for k in grads:
                grads[k] += g[k]
            if truncate is not None and t % truncate == 0:
                dstate = zero
        return (dx, dstate if given else None), grads
