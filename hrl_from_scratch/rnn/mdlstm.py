"""The multidimensional multidirectional LSTM layer (Sec. 3.3.2, Figs. 7, 9, 10).

A grid of R x C averaged-forget cells (see mdlstm_cell.py). Each of up to four directional
sublayers, with its own weights, sweeps the grid from one corner: "tl" from the top-left corner
towards the bottom-right, "tr" from the top-right, "bl" from the bottom-left, "br" from the
bottom-right. A cell reads the input at its position and the states of its two neighbours that
come before it in its sublayer's sweep; optionally (temporal=True) also its own state from the
previous input step. The sublayers' hidden outputs are summed into the layer's output.

Vectorisation: a sublayer's cells on one anti-diagonal of its sweep are independent, so a sweep
is R + C - 1 steps. Each sublayer's grid is reflected so that its sweep starts at (0, 0); then
the k-th anti-diagonal holds the same positions for all four sublayers, and the cell runs them
all in one batched call. Inside the sweep the grid is stored *skewed*: cell (r, c) of the
reflected grid sits at [k, r] with k = r + c, so anti-diagonal k is the contiguous block
[k, r0:r1], its up-neighbours are [k - 1, r0 - 1:r1 - 1] and its left-neighbours
[k - 1, r0:r1] (one row of zero padding in front of each axis makes off-grid neighbours zero).
Every read and write of the sweep is then a slice; the only gathers are the conversions between
grid and skewed layout, once per call. sweep_reference() below is the plain double loop over
rows and columns, in original coordinates, one sublayer at a time; the tests check that both
agree exactly.
"""

import numpy as np

from hrl_from_scratch.core.module import Module
from hrl_from_scratch.core.validate import check_array, check_int
from hrl_from_scratch.rnn.lstm import LSTMState
from hrl_from_scratch.rnn.mdlstm_cell import _T, MDLSTMCell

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


def skew_index(R, C, directions):
    """Where each cell lives in the skewed layout: arrays (d, k, j) over sublayers d and, for
    each d in the same row-major order, every original cell (r, c); (r', c') is (r, c) reflected
    for sublayer d, k = r' + c' its anti-diagonal and j = r' its row."""
    r, c = (a.ravel() for a in np.meshgrid(np.arange(R), np.arange(C), indexing="ij"))
    d, k, j = [], [], []
    for n, name in enumerate(directions):
        flip_r, flip_c = DIRECTIONS[name]
        r2 = R - 1 - r if flip_r else r
        c2 = C - 1 - c if flip_c else c
        d.append(np.full(r.size, n))
        k.append(r2 + c2)
        j.append(r2)
    return np.concatenate(d), np.concatenate(k), np.concatenate(j)


def _block(A, k, r0, r1):
    """Rows r0:r1 of skewed diagonal k, as (n_dir, n * B, F) (a view: cells major, batch minor)."""
    a = A[:, k, r0:r1]
    return a.reshape(a.shape[0], -1, a.shape[-1])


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
        R, C = self.grid
        inv_n = 1.0 / predecessor_counts(R, C, self.temporal)
        self._diagonals = [(rs[0], rs[-1] + 1, inv_n[rs, cs]) for rs, cs in anti_diagonals(R, C)]
        self._skew = skew_index(R, C, self.directions)

    @property
    def params(self):
        return self.cell.params

    @params.setter
    def params(self, value):
        self.cell.params = value

    def _check(self, x, state_prev, shared=False):
        R, C = self.grid
        check_array("x", x, shape=(None, self.input_size) if shared else
                    (None, R, C, self.input_size))
        if state_prev is not None and not self.temporal:
            raise ValueError("state_prev: expected None for a layer built with temporal=False, "
                             "got a state")
        if state_prev is not None:
            want = (len(self.directions), x.shape[0], R, C, self.hidden_size)
            check_array("state_prev.h", state_prev.h, shape=want)
            check_array("state_prev.m", state_prev.m, shape=want)

    def _to_skew(self, g, pad):
        """(n_dir, B, R, C, F) grid -> skewed (n_dir, K + pad, R + pad, B, F), K = R + C - 1."""
        nd, B, R, C, F = g.shape
        d, k, j = self._skew
        S = np.zeros((nd, R + C - 1 + pad, R + pad, B, F), g.dtype)
        S[d, k + pad, j + pad] = g.transpose(0, 2, 3, 1, 4).reshape(nd * R * C, B, F)
        return S

    def _from_skew(self, S, pad):
        """Inverse of _to_skew: skewed -> (n_dir, B, R, C, F) grid."""
        (R, C), (nd, B, F) = self.grid, (S.shape[0],) + S.shape[3:]
        d, k, j = self._skew
        return S[d, k + pad, j + pad].reshape(nd, R, C, B, F).transpose(0, 3, 1, 2, 4)

    def forward(self, x, state_prev=None):
        return self._forward(x, state_prev)

    def _forward(self, x, state_prev=None, shared=False):
        """shared=True: x is (B, D), the same input at every cell (MDLSTMSequence's 3-D input);
        then x W + b is one (B, D) product per sublayer instead of one per cell, and backward's
        dW, db and dx come from the gradient summed over the cells, dx of shape (B, D)."""
        self._check(x, state_prev, shared)
        nd, (R, C), H, B = len(self.directions), self.grid, self.hidden_size, x.shape[0]
        p = self.params
        dt = p["W"].dtype                # x is cast once, here, to the parameters' dtype
        x = x.astype(dt, copy=False)
        if shared:
            xW = x @ p["W"] + p["b"][:, None, :]                               # (nd, B, G)
        else:
            X = self._to_skew(np.broadcast_to(x, (nd,) + x.shape), 0)
        if self.temporal and state_prev is not None:
            P = LSTMState(self._to_skew(state_prev.h, 0), self._to_skew(state_prev.m, 0))
        # skewed grids padded by one: diagonal k, row r lives at [k + 1, r + 1]
        Hs, Ms = np.zeros((nd, R + C, R + 1, B, H), dt), np.zeros((nd, R + C, R + 1, B, H), dt)
        caches = []
        for k, (r0, r1, inv_n) in enumerate(self._diagonals):
            n = r1 - r0
            preds = {"up": LSTMState(_block(Hs, k, r0, r1), _block(Ms, k, r0, r1)),
                     "left": LSTMState(_block(Hs, k, r0 + 1, r1 + 1),
                                       _block(Ms, k, r0 + 1, r1 + 1))}
            if self.temporal:      # None without a previous state: zero, its products skipped
                preds["time"] = (None if state_prev is None else
                                 LSTMState(_block(P.h, k, r0, r1), _block(P.m, k, r0, r1)))
            if shared:
                s_in = np.broadcast_to(xW[:, None], (nd, n) + xW.shape[1:]).reshape(nd, n * B, -1)
                x_k = None
            else:
                x_k = _block(X, k, r0, r1)
                s_in = x_k @ p["W"] + p["b"][:, None, :]
            state, c = self.cell.recurrent_step_forward(
                s_in, preds, np.repeat(inv_n, B)[:, None].astype(dt))
            Hs[:, k + 1, r0 + 1:r1 + 1] = state.h.reshape(nd, n, B, H)
            Ms[:, k + 1, r0 + 1:r1 + 1] = state.m.reshape(nd, n, B, H)
            caches.append((x_k, c))
        state = LSTMState(self._from_skew(Hs, 1), self._from_skew(Ms, 1))
        x_shared = x if shared else None
        return (state.h.sum(axis=0), state), (caches, B, state_prev is not None, dt, x_shared)

    def backward(self, dout, cache):
        """((dy, dstate), cache) -> ((dx, dstate_prev), grads); dstate may be None."""
        dy, dstate = dout
        caches, B, given, dt, x_shared = cache
        nd, (R, C), H, D = len(self.directions), self.grid, self.hidden_size, self.input_size
        if dy is not None:
            check_array("dy", dy, shape=(B, R, C, H))
        if dstate is not None:
            check_array("dstate.h", dstate.h, shape=(nd, B, R, C, H))
            check_array("dstate.m", dstate.m, shape=(nd, B, R, C, H))
        dh_grid = np.zeros((nd, B, R, C, H), dt)
        if dy is not None:
            dh_grid = dh_grid + dy
        if dstate is not None:
            dh_grid = dh_grid + dstate.h
        dHs = self._to_skew(dh_grid, 1)
        dMs = (self._to_skew(dstate.m.astype(dt), 1) if dstate is not None else
               np.zeros((nd, R + C, R + 1, B, H), dt))
        dX = None if x_shared is not None else np.zeros((nd, R + C - 1, R, B, D), dt)
        ds_sum = np.zeros((nd, B, self.params["b"].shape[1]), dt)   # d s_in summed over cells
        dP = (LSTMState(*(np.zeros((nd, R + C - 1, R, B, H), dt) for _ in range(2))) if given
              else None)   # the gradient of state_prev (only when one was given)
        grads = self.cell.zero_grads()
        for k in reversed(range(len(caches))):
            r0, r1, _ = self._diagonals[k]
            n = r1 - r0
            dstate_k = LSTMState(_block(dHs, k + 1, r0 + 1, r1 + 1),
                                 _block(dMs, k + 1, r0 + 1, r1 + 1))
            x_k, c = caches[k]
            ds, dpreds, g = self.cell.recurrent_step_backward(dstate_k, c)
            for name in g:
                grads[name] += g[name]
            if x_k is None:
                ds_sum += ds.reshape(nd, n, B, -1).sum(axis=1)
            else:
                grads["W"] += _T(x_k) @ ds
                grads["b"] += ds.sum(axis=1)
                dX[:, k, r0:r1] = (ds @ _T(self.params["W"])).reshape(nd, n, B, D)
            for A, a in ((dHs, dpreds["up"].h), (dMs, dpreds["up"].m)):
                A[:, k, r0:r1] += a.reshape(nd, n, B, H)
            for A, a in ((dHs, dpreds["left"].h), (dMs, dpreds["left"].m)):
                A[:, k, r0 + 1:r1 + 1] += a.reshape(nd, n, B, H)
            if given:
                dP.h[:, k, r0:r1] = dpreds["time"].h.reshape(nd, n, B, H)
                dP.m[:, k, r0:r1] = dpreds["time"].m.reshape(nd, n, B, H)
        if x_shared is not None:
            grads["W"] += _T(x_shared) @ ds_sum
            grads["b"] += ds_sum.sum(axis=1)
            dx = (ds_sum @ _T(self.params["W"])).sum(axis=0)                    # (B, D)
        else:
            dx = self._from_skew(dX, 0).sum(axis=0)
        dprev = LSTMState(self._from_skew(dP.h, 0), self._from_skew(dP.m, 0)) if given else None
        return (dx, dprev), grads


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
        """(x as an array, shared): shared when x is (T, B, D), the same vector at every cell."""
        R, C = self.grid
        if isinstance(x, np.ndarray) and x.ndim == 3:
            return check_array("x", x, shape=(None, None, self.input_size)), True
        return check_array("x", x, shape=(None, None, R, C, self.input_size)), False

    def forward(self, x, state0=None, return_states=False):
        """return_states=True also returns the per-step grid states (for Fig. 14) in the cache."""
        xs, shared = self._grid_input(x)
        xs = np.array(xs, self.params["W"].dtype)  # copied in: the cache holds the layer's own
        T, B = xs.shape[:2]
        if state0 is not None:
            want = (len(self.layer.directions), B) + self.grid + (self.hidden_size,)
            if not isinstance(state0, LSTMState):
                raise ValueError(f"state0: expected an LSTMState of two {want} arrays, "
                                 f"got {type(state0).__name__}")
            check_array("state0.h", state0.h, shape=want)
            check_array("state0.m", state0.m, shape=want)
        ys = np.empty((T, B, self.output_size), np.result_type(xs, self.params["W"]))
        state, caches, states = state0, [], []
        for t in range(T):
            (y, state), c = self.layer._forward(xs[t], state, shared)
            ys[t] = y.reshape(B, -1)
            caches.append(c)
            if return_states:
                states.append(state)
        return (ys, state), (caches, xs.shape[2:], state0 is not None, states)

    def backward(self, dout, cache):
        dys, dstate = dout
        caches, x_tail, given, _ = cache
        (R, C), H = self.grid, self.hidden_size
        T, B = len(caches), caches[0][1]
        grads = self.layer.zero_grads()
        if dys is not None:
            check_array("dys", dys, shape=(T, B, self.output_size))
        dx = np.empty((T, B) + x_tail, caches[0][3])
        for t in reversed(range(T)):
            dy = None if dys is None else dys[t].reshape(B, R, C, H)
            (dx[t], dstate), g = self.layer.backward((dy, dstate), caches[t])
            for k in grads:
                grads[k] += g[k]
        return (dx, dstate if given else None), grads
