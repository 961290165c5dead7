"""The multidimensional multidirectional LSTM layer (Sec. 3.3.2, Figs. 7, 9, 10).

A grid of R x C averaged-forget cells (see mdlstm_cell.py). Each of up to four directional
sublayers, with its own weights, sweeps the grid from one corner: "tl" from the top-left corner
towards the bottom-right, "tr" from the top-right, "bl" from the bottom-left, "br" from the
bottom-right. A cell reads the input at its position and the states of its two neighbours that
come before it in its sublayer's sweep; optionally (temporal=True) also its own state from the
previous input step. The sublayers' hidden outputs are summed into the layer's output.

Vectorisation: a sublayer's cells on one anti-diagonal of its sweep are independent, so a sweep
is R + C - 1 steps. Each sublayer's grid is flipped so that its sweep starts at (0, 0); then the
k-th anti-diagonal holds the same positions for all four sublayers, and the cell runs them all
in one batched call. sweep_reference() below is the plain double loop over rows and columns, in
original coordinates, one sublayer at a time; the tests check that both agree exactly.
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
        self._inv_n = 1.0 / predecessor_counts(*self.grid, self.temporal)

    @property
    def params(self):
        return self.cell.params

    @params.setter
    def params(self, value):
        self.cell.params = value

    def _flip_all(self, a, row_axis):
        """Stack of per-sublayer flips: a (n_dir, ...) with grid axes row_axis, row_axis + 1."""
        return np.stack([flip(a[d], name, row_axis - 1, row_axis)
                         for d, name in enumerate(self.directions)])

    def _check(self, x, state_prev):
        R, C = self.grid
        check_array("x", x, shape=(None, R, C, self.input_size))
        if state_prev is not None and not self.temporal:
            raise ValueError("state_prev: expected None for a layer built with temporal=False, "
                             "got a state")
        if state_prev is not None:
            want = (len(self.directions), x.shape[0], R, C, self.hidden_size)
            check_array("state_prev.h", state_prev.h, shape=want)
            check_array("state_prev.m", state_prev.m, shape=want)

    def forward(self, x, state_prev=None):
        self._check(x, state_prev)
        nd, (R, C), H, B = len(self.directions), self.grid, self.hidden_size, x.shape[0]
        dt = np.result_type(x, self.params["W"])   # float32 stays float32 (no silent upcast)
        xf = self._flip_all(np.broadcast_to(x, (nd,) + x.shape), 2)
        if self.temporal:
            if state_prev is None:
                state_prev = LSTMState(*(np.zeros((nd, B, R, C, H), dt) for _ in range(2)))
            prev = LSTMState(*(self._flip_all(a, 2) for a in state_prev))
        # padded grids: cell (r, c) lives at (r + 1, c + 1); row 0 and column 0 stay zero
        Hp, Mp = np.zeros((nd, B, R + 1, C + 1, H), dt), np.zeros((nd, B, R + 1, C + 1, H), dt)
        caches = []
        for rs, cs in anti_diagonals(R, C):
            n = len(rs)

            def take(A, r, c):
                return A[:, :, r, c].reshape(nd, B * n, -1)

            preds = {"up": LSTMState(take(Hp, rs, cs + 1), take(Mp, rs, cs + 1)),
                     "left": LSTMState(take(Hp, rs + 1, cs), take(Mp, rs + 1, cs))}
            if self.temporal:
                preds["time"] = LSTMState(take(prev.h, rs, cs), take(prev.m, rs, cs))
            inv_n = np.tile(self._inv_n[rs, cs], B)[:, None].astype(dt)
            state, c = self.cell.step_forward(take(xf, rs, cs), preds, inv_n)
            Hp[:, :, rs + 1, cs + 1] = state.h.reshape(nd, B, n, H)
            Mp[:, :, rs + 1, cs + 1] = state.m.reshape(nd, B, n, H)
            caches.append(c)
        state = LSTMState(self._flip_all(Hp[:, :, 1:, 1:], 2), self._flip_all(Mp[:, :, 1:, 1:], 2))
        return (state.h.sum(axis=0), state), (caches, B, state_prev is not None, dt)

    def backward(self, dout, cache):
        """((dy, dstate), cache) -> ((dx, dstate_prev), grads); dstate may be None."""
        dy, dstate = dout
        caches, B, given, dt = cache
        nd, (R, C), H, D = len(self.directions), self.grid, self.hidden_size, self.input_size
        if dy is not None:
            check_array("dy", dy, shape=(B, R, C, H))
        if dstate is not None:
            check_array("dstate.h", dstate.h, shape=(nd, B, R, C, H))
            check_array("dstate.m", dstate.m, shape=(nd, B, R, C, H))
        dHp, dMp = np.zeros((nd, B, R + 1, C + 1, H), dt), np.zeros((nd, B, R + 1, C + 1, H), dt)
        if dy is not None:
            dHp[:, :, 1:, 1:] += self._flip_all(np.broadcast_to(dy, (nd,) + dy.shape), 2)
        if dstate is not None:
            dHp[:, :, 1:, 1:] += self._flip_all(dstate.h, 2)
            dMp[:, :, 1:, 1:] += self._flip_all(dstate.m, 2)
        dxf = np.zeros((nd, B, R, C, D), dt)
        dprev = LSTMState(np.zeros((nd, B, R, C, H), dt), np.zeros((nd, B, R, C, H), dt))
        grads = self.cell.zero_grads()
        for (rs, cs), c in reversed(list(zip(anti_diagonals(R, C), caches))):
            n = len(rs)

            def take(A):
                return A[:, :, rs + 1, cs + 1].reshape(nd, B * n, H)

            def put(A, r, c, v):
                A[:, :, r, c] += v.reshape(nd, B, n, -1)

            dx, dpreds, g = self.cell.step_backward(LSTMState(take(dHp), take(dMp)), c)
            for k in grads:
                grads[k] += g[k]
            put(dxf, rs, cs, dx)
            put(dHp, rs, cs + 1, dpreds["up"].h)
            put(dMp, rs, cs + 1, dpreds["up"].m)
            put(dHp, rs + 1, cs, dpreds["left"].h)
            put(dMp, rs + 1, cs, dpreds["left"].m)
            if self.temporal:
                put(dprev.h, rs, cs, dpreds["time"].h)
                put(dprev.m, rs, cs, dpreds["time"].m)
        dx = self._flip_all(dxf, 2).sum(axis=0)
        dprev = LSTMState(self._flip_all(dprev.h, 2), self._flip_all(dprev.m, 2))
        return (dx, dprev if given else None), grads


def sweep_reference(layer, x, state_prev=None):
    """The same forward pass as MDLSTM2D.forward, as a readable loop: for each sublayer, visit the
    cells row by row from its corner, each reading its already-computed neighbours (zeros off the
    grid). Returns (y, state) like the layer. Slow; for the tests and for reading."""
    layer._check(x, state_prev)
    (R, C), H, B = layer.grid, layer.hidden_size, x.shape[0]
    nd = len(layer.directions)
    h, m = np.zeros((nd, B, R, C, H)), np.zeros((nd, B, R, C, H))
    zero = np.zeros((1, B, H))
    for d, name in enumerate(layer.directions):
        cell = layer.cell.direction(d)
        flip_r, flip_c = DIRECTIONS[name]
        dr, dc = (1 if flip_r else -1), (1 if flip_c else -1)   # offset to each predecessor
        rows = range(R - 1, -1, -1) if flip_r else range(R)
        cols = range(C - 1, -1, -1) if flip_c else range(C)
        for r in rows:
            for c in cols:
                preds, n = {}, 0
                for dim, (pr, pc) in (("up", (r + dr, c)), ("left", (r, c + dc))):
                    inside = 0 <= pr < R and 0 <= pc < C
                    n += inside
                    preds[dim] = (LSTMState(h[d:d + 1, :, pr, pc], m[d:d + 1, :, pr, pc])
                                  if inside else LSTMState(zero, zero))
                if layer.temporal:
                    n += 1
                    preds["time"] = (LSTMState(zero, zero) if state_prev is None else
                                     LSTMState(state_prev.h[d:d + 1, :, r, c],
                                               state_prev.m[d:d + 1, :, r, c]))
                inv_n = np.full((B, 1), 1.0 / max(n, 1))
                st, _ = cell.step_forward(x[None, :, r, c], preds, inv_n)
                h[d, :, r, c], m[d, :, r, c] = st.h[0], st.m[0]
    return h.sum(axis=0), LSTMState(h, m)


class MDLSTMSequence(Module):
    """The grid made recurrent in time (the modulo counter of Sec. 3.3.2): at every input step
    the R x C grid is swept by all its sublayers, each cell also reading its own state from the
    previous step ("time" predecessor). The step's output is the summed grid, flattened.

    forward(x, state0=None) -> ((ys (T, B, R*C*H), final grid state), cache), x of shape
    (T, B, D) (the same input vector fed to every cell) or (T, B, R, C, D) (one per cell).
    backward((dys, dfinal), cache) -> ((dx, dstate0), grads).
    """

    def __init__(self, input_size, hidden_size, grid, rng, directions=tuple(DIRECTIONS),
                 forget_bias=1.0):
        self.layer = MDLSTM2D(input_size, hidden_size, grid, rng, directions, True, forget_bias)
        self.input_size, self.hidden_size, self.grid = input_size, hidden_size, self.layer.grid
        self.output_size = self.grid[0] * self.grid[1] * hidden_size

    @property
    def params(self):
        return self.layer.params

    @params.setter
    def params(self, value):
        self.layer.params = value

    def _grid_input(self, x):
        R, C = self.grid
        if isinstance(x, np.ndarray) and x.ndim == 3:
            check_array("x", x, shape=(None, None, self.input_size))
            return np.broadcast_to(x[:, :, None, None, :], x.shape[:2] + (R, C, x.shape[2]))
        return check_array("x", x, shape=(None, None, R, C, self.input_size))

    def forward(self, x, state0=None, return_states=False):
        """return_states=True also returns the per-step grid states (for Fig. 14) in the cache."""
        xg = self._grid_input(x)
        T, B = xg.shape[:2]
        ys = np.empty((T, B, self.output_size), np.result_type(xg, self.params["W"]))
        state, caches, states = state0, [], []
        for t in range(T):
            (y, state), c = self.layer.forward(xg[t], state)
            ys[t] = y.reshape(B, -1)
            caches.append(c)
            if return_states:
                states.append(state)
        return (ys, state), (caches, x.ndim, state0 is not None, states)

    def backward(self, dout, cache):
        dys, dstate = dout
        caches, ndim, given, _ = cache
        (R, C), H = self.grid, self.hidden_size
        T, B = len(caches), caches[0][1]
        if dys is not None:
            check_array("dys", dys, shape=(T, B, self.output_size))
        grads = self.layer.zero_grads()
        dxg = np.empty((T, B, R, C, self.input_size), caches[0][3])
        for t in reversed(range(T)):
            dy = None if dys is None else dys[t].reshape(B, R, C, H)
            (dxg[t], dstate), g = self.layer.backward((dy, dstate), caches[t])
            for k in grads:
                grads[k] += g[k]
        dx = dxg.sum(axis=(2, 3)) if ndim == 3 else dxg
        return (dx, dstate if given else None), grads
