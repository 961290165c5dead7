"""The multidimensional multidirectional LSTM layer (Sec. 3.3.2, Figs. 7, 9, 10).

A grid of R x C averaged-forget cells (see mdlstm_cell.py). Each of up to four directional
sublayers, with its own weights, sweeps the grid from one corner: "tl" from the top-left corner
towards the bottom-right, "tr" from the top-right, "bl" from the bottom-left, "br" from the
bottom-right. A cell reads the input at its position and the states of its two neighbours that
come before it in its sublayer's sweep; optionally (temporal=True) also its own state from the
previous input step. The sublayers' hidden outputs are summed into the layer's output.

This file is the readable reference: forward visits the cells one at a time, row by row from
each sublayer's corner, and backward visits them in the reverse order. fast/mdlstm.py's
FastMDLSTM2D computes the same sweep one anti-diagonal at a time for all sublayers at once (what
training uses); tests/test_fast_mdlstm.py holds the two together.
"""

import numpy as np

from hrl_from_scratch.core.module import Module
from hrl_from_scratch.core.validate import check_array, check_int
from hrl_from_scratch.rnn.lstm import LSTMState
from hrl_from_scratch.rnn.mdlstm_cell import MDLSTMCell

# the corner each sublayer starts from, as (flip rows, flip columns) of the top-left sweep
DIRECTIONS = {"tl": (False, False), "tr": (False, True), "bl": (True, False), "br": (True, True)}


def flip(a, direction, row_axis, col_axis):
    """Reflect a grid so that `direction`'s sweep starts at (0, 0); flip is its own inverse."""
    rows, cols = DIRECTIONS[direction]
    axes = tuple(ax for ax, on in ((row_axis, rows), (col_axis, cols)) if on)
    return np.flip(a, axis=axes) if axes else a


def anti_diagonals(R, C):
    """For k = 0 .. R + C - 2, the (rows, cols) index arrays of cells with r + c = k."""
    out = []
    for k in range(R + C - 1):
        rs = np.arange(max(0, k - C + 1), min(R, k + 1))
        out.append((rs, k - rs))
    return out


def predecessor_counts(R, C, temporal):
    """N(r, c): how many predecessors a cell has in a top-left sweep (at least 1, see the cell)."""
    r, c = np.meshgrid(np.arange(R), np.arange(C), indexing="ij")
    return np.maximum((r > 0).astype(int) + (c > 0) + int(temporal), 1)


def sweep_order(R, C, direction):
    """The cells (r, c) of an R x C grid in `direction`'s sweep order: row by row from its
    corner, so that every cell comes after its up and left predecessors."""
    flip_r, flip_c = DIRECTIONS[direction]
    rows = range(R - 1, -1, -1) if flip_r else range(R)
    cols = range(C - 1, -1, -1) if flip_c else range(C)
    return [(r, c) for r in rows for c in cols]


def predecessors(r, c, R, C, direction):
    """{"up": (r', c') or None, "left": ...}: the neighbours cell (r, c) reads in `direction`'s
    sweep ("up" is the one a row nearer the corner, "left" a column nearer); None off the grid."""
    flip_r, flip_c = DIRECTIONS[direction]
    up, left = (r + 1 if flip_r else r - 1, c), (r, c + 1 if flip_c else c - 1)
    return {dim: pos if 0 <= pos[0] < R and 0 <= pos[1] < C else None
            for dim, pos in (("up", up), ("left", left))}


class MDLSTM2D(Module):
    """forward(x (B, R, C, D), state_prev=None) -> ((y (B, R, C, H), state), cache).

    y is the sum over sublayers of their hidden outputs. state is an LSTMState of two
    (n_dir, B, R, C, H) arrays in original grid coordinates, one slice per sublayer; with
    temporal=True it is the input for the next step (zeros if state_prev is None).
    """

    def __init__(self, input_size, hidden_size, grid, rng, directions=tuple(DIRECTIONS),
                 temporal=False, forget_bias=1.0):
        if not (isinstance(grid, tuple) and len(grid) == 2):
            raise ValueError(f"grid: expected a (rows, cols) tuple, got {grid!r}")
        self.grid = (check_int("grid rows", grid[0], low=1), check_int("grid cols", grid[1], low=1))
        bad = [d for d in directions if d not in DIRECTIONS]
        if bad or not directions or len(set(directions)) != len(directions):
            raise ValueError(f"directions: expected distinct names from {list(DIRECTIONS)}, "
                             f"got {directions!r}")
        self.directions, self.temporal = tuple(directions), bool(temporal)
        dims = ("up", "left", "time") if temporal else ("up", "left")
        self.cell = MDLSTMCell(input_size, hidden_size, rng, dims, len(directions), forget_bias)
        self.input_size, self.hidden_size = self.cell.input_size, self.cell.hidden_size

    @property
    def params(self):
        return self.cell.params

    @params.setter
    def params(self, value):
        self.cell.params = value

    def _check(self, x, state_prev):
        """x (B, R, C, D) and state_prev, before any work starts."""
        R, C = self.grid
        check_array("x", x, shape=(None, R, C, self.input_size))
        if state_prev is not None and not self.temporal:
            raise ValueError("state_prev: expected None for a layer built with temporal=False, "
                             "got a state")
        if state_prev is not None:
            want = (len(self.directions), x.shape[0], R, C, self.hidden_size)
            check_array("state_prev.h", state_prev.h, shape=want)
            check_array("state_prev.m", state_prev.m, shape=want)

    def _check_dout(self, dout, B):
        """The upstream gradient (dy, dstate), either may be None, checked like any dout."""
        dy, dstate = dout
        nd, (R, C), H = len(self.directions), self.grid, self.hidden_size
        if dy is not None:
            check_array("dy", dy, shape=(B, R, C, H))
        if dstate is not None:
            check_array("dstate.h", dstate.h, shape=(nd, B, R, C, H))
            check_array("dstate.m", dstate.m, shape=(nd, B, R, C, H))
        return dy, dstate

    def forward(self, x, state_prev=None):
        """Sec. 3.3.2 (Figs. 9, 10): for each sublayer d and each cell (r, c) in d's sweep order,
            (h, m)[d, r, c] = cell_d(x[r, c], {up: (h, m)[d, up(r, c)], left: (h, m)[d, left(r, c)],
                                               time: state_prev[d, r, c]}, 1 / N(r, c)),
            y = sum_d h[d],
        a predecessor off the grid (or a missing state_prev) being zero and not counted in N.
        x and state_prev are copied in, cast to the parameters' dtype: the cache holds no array of
        the caller's."""
        self._check(x, state_prev)
        nd, (R, C), H, B = len(self.directions), self.grid, self.hidden_size, x.shape[0]
        dt = self.params["W"].dtype
        x = np.array(x, dt)
        prev = (None if state_prev is None else
                LSTMState(np.array(state_prev.h, dt), np.array(state_prev.m, dt)))
        zero = LSTMState(np.zeros((1, B, H), dt), np.zeros((1, B, H), dt))
        states, caches = {}, {}
        for d, name in enumerate(self.directions):
            cell = self.cell.direction(d)           # views of sublayer d's weights
            for r, c in sweep_order(R, C, name):
                around = predecessors(r, c, R, C, name)
                preds = {dim: zero if pos is None else states[(d,) + pos]
                         for dim, pos in around.items()}
                n = sum(pos is not None for pos in around.values())
                if self.temporal:
                    n += 1
                    preds["time"] = zero if prev is None else LSTMState(
                        prev.h[d:d + 1, :, r, c], prev.m[d:d + 1, :, r, c])
                inv_n = np.full((B, 1), 1.0 / max(n, 1), dt)
                states[d, r, c], caches[d, r, c] = cell.step_forward(x[None, :, r, c], preds,
                                                                     inv_n)
        h, m = np.empty((nd, B, R, C, H), dt), np.empty((nd, B, R, C, H), dt)
        for (d, r, c), st in states.items():
            h[d, :, r, c], m[d, :, r, c] = st.h[0], st.m[0]
        return (h.sum(axis=0), LSTMState(h, m)), (caches, B, prev is not None, dt)

    def backward(self, dout, cache):
        """Sec. 3.3.2, backpropagation through the sweeps: each sublayer's cells in the reverse of
        its sweep order, so that a cell's total gradient
            dh[d, r, c] = dy[r, c] + dstate.h[d, r, c] + sum over its successors of dh_k,
            dm[d, r, c] = dstate.m[d, r, c] + sum over its successors of dm_k
        is complete when it is visited; MDLSTMCell.step_backward then gives its dx, its
        parameters' gradients and the (dh_k, dm_k) it passes to each predecessor k (one off the
        grid takes none).

        ((dy, dstate), cache) -> ((dx, dstate_prev), grads); dy or dstate may be None (zero);
        dstate_prev is the gradient of state_prev (None when none was given)."""
        caches, B, given, dt = cache
        dy, dstate = self._check_dout(dout, B)
        nd, (R, C), H, D = len(self.directions), self.grid, self.hidden_size, self.input_size
        dh, dm = np.zeros((nd, B, R, C, H), dt), np.zeros((nd, B, R, C, H), dt)
        if dy is not None:
            dh += dy
        if dstate is not None:
            dh += dstate.h
            dm += dstate.m
        dx = np.zeros((B, R, C, D), dt)
        dprev = LSTMState(np.zeros_like(dh), np.zeros_like(dm)) if given else None
        grads = self.cell.zero_grads()
        for d, name in enumerate(self.directions):
            cell = self.cell.direction(d)
            for r, c in reversed(sweep_order(R, C, name)):
                dstate_rc = LSTMState(dh[d:d + 1, :, r, c], dm[d:d + 1, :, r, c])
                dx_rc, dpreds, g = cell.step_backward(dstate_rc, caches[d, r, c])
                dx[:, r, c] += dx_rc[0]
                for k in grads:
                    grads[k][d] += g[k][0]
                for dim, pos in predecessors(r, c, R, C, name).items():
                    if pos is not None:
                        dh[d, :, pos[0], pos[1]] += dpreds[dim].h[0]
                        dm[d, :, pos[0], pos[1]] += dpreds[dim].m[0]
                if given:
                    dprev.h[d, :, r, c] = dpreds["time"].h[0]
                    dprev.m[d, :, r, c] = dpreds["time"].m[0]
        return (dx, dprev), grads


class MDLSTMSequence(Module):
    """The grid made recurrent in time (the modulo counter of Sec. 3.3.2): at every input step
    the R x C grid is swept by all its sublayers, each cell also reading its own state from the
    previous step ("time" predecessor). The step's output is the summed grid, flattened.

    forward(x, state0=None) -> ((ys (T, B, R*C*H), final grid state), cache), x of shape
    (T, B, D) (the same input vector fed to every cell) or (T, B, R, C, D) (one per cell).
    backward((dys, dfinal), cache) -> ((dx, dstate0), grads).
    """

    _layer_class = MDLSTM2D     # the sweep of one input step (fast/mdlstm.py swaps in its twin)

    def __init__(self, input_size, hidden_size, grid, rng, directions=tuple(DIRECTIONS),
                 forget_bias=1.0):
        self.layer = self._layer_class(input_size, hidden_size, grid, rng, directions, True,
                                       forget_bias)
        self.input_size, self.hidden_size, self.grid = input_size, hidden_size, self.layer.grid
        self.output_size = self.grid[0] * self.grid[1] * hidden_size

    @property
    def params(self):
        return self.layer.params

    @params.setter
    def params(self, value):
        self.layer.params = value

    def _grid_input(self, x):
        """(x as an array, shared): shared when x is (T, B, D), the same vector at every cell."""
        R, C = self.grid
        if isinstance(x, np.ndarray) and x.ndim == 3:
            return check_array("x", x, shape=(None, None, self.input_size)), True
        return check_array("x", x, shape=(None, None, R, C, self.input_size)), False

    def _sweep(self, x_t, state, shared):
        """One input step: the layer's sweep of x_t (B, R, C, D), or of x_t (B, D) given to every
        cell when shared."""
        if shared:
            x_t = np.broadcast_to(x_t[:, None, None], (x_t.shape[0],) + self.grid + x_t.shape[1:])
        return self.layer.forward(x_t, state)

    def _sweep_backward(self, dout, cache, shared):
        """Backward of _sweep: a shared input's gradient is the sum over the cells."""
        (dx, dstate), grads = self.layer.backward(dout, cache)
        return (dx.sum(axis=(1, 2)) if shared else dx, dstate), grads

    def _start(self, x, state0):
        """The checked inputs of forward: (xs copied in, in the parameters' dtype, shared)."""
        xs, shared = self._grid_input(x)
        xs = np.array(xs, self.params["W"].dtype)  # copied in: the cache holds the layer's own
        if state0 is not None:
            want = (len(self.layer.directions), xs.shape[1]) + self.grid + (self.hidden_size,)
            if not isinstance(state0, LSTMState):
                raise ValueError(f"state0: expected an LSTMState of two {want} arrays, "
                                 f"got {type(state0).__name__}")
            check_array("state0.h", state0.h, shape=want)
            check_array("state0.m", state0.m, shape=want)
        return xs, shared

    def forward(self, x, state0=None, return_states=False):
        """return_states=True also returns the per-step grid states (for Fig. 14) in the cache."""
        xs, shared = self._start(x, state0)
        T, B = xs.shape[:2]
        ys = np.empty((T, B, self.output_size), np.result_type(xs, self.params["W"]))
        state, caches, states = state0, [], []
        for t in range(T):
            (y, state), c = self._sweep(xs[t], state, shared)
            ys[t] = y.reshape(B, -1)
            caches.append(c)
            if return_states:
                states.append(state)
        return (ys, state), (caches, xs.shape[1:], state0 is not None, states, shared)

    def backward(self, dout, cache):
        dys, dstate = dout
        caches, x_tail, given, _, shared = cache
        (R, C), H, B = self.grid, self.hidden_size, x_tail[0]
        T = len(caches)
        grads = self.layer.zero_grads()
        if dys is not None:
            check_array("dys", dys, shape=(T, B, self.output_size))
        dx = np.empty((T,) + x_tail, self.params["W"].dtype)
        for t in reversed(range(T)):
            dy = None if dys is None else dys[t].reshape(B, R, C, H)
            (dx[t], dstate), g = self._sweep_backward((dy, dstate), caches[t], shared)
            for k in grads:
                grads[k] += g[k]
        return (dx, dstate if given else None), grads
