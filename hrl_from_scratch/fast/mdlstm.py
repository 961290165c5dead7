"""FastMDLSTM2D and FastMDLSTMSequence: the MDLSTM layer of rnn/mdlstm.py (the loop over the
cells of each sublayer's sweep) with the same API, computed one anti-diagonal at a time for all
sublayers in one batched call, with the cell's step written out for that layout.

What it optimises. The reference makes R C n_dir calls of MDLSTMCell.step_forward, each on a
(1, B, D) slice. But a sublayer's cells on one anti-diagonal of its sweep are independent (each
reads only cells of the diagonal before), so a sweep is R + C - 1 steps. Each sublayer's grid is
reflected so that its sweep starts at (0, 0); then the k-th anti-diagonal holds the same
positions for all four sublayers, and one step computes them all. Inside the sweep the grid is
stored *skewed* and feature-major, (n_dir, F, K, R, B): cell (r, c) of the reflected grid sits
at [:, :, k, r] with k = r + c, so anti-diagonal k is the block [:, :, k, r0:r1], its
up-neighbours are [:, :, k - 1, r0 - 1:r1 - 1] and its left-neighbours [:, :, k - 1, r0:r1] (one
row of zero padding in front of each axis makes off-grid neighbours zero). Every read and write
of the sweep is then a slice whose n B entries per feature are contiguous, and a gate of the
(n_dir, G, n B) pre-activation is a contiguous block of rows (NumPy is several times slower on
short strided runs, such as the H = 4 columns of one gate in a row-major (n B, G) array). Read
the products transposed: U^T h computes the rows of h U, one column per cell and batch entry.

The step itself (the cell's equations, MDLSTMCell.recurrent_step_forward / _backward) is written
out for these blocks: one sigmoid pass over all the sigmoid gates and one tanh over g, each
into a contiguous array of its own, the backward forms sigm' = sigm (1 - sigm) for
all the sigmoid gates at once, d h_up, d h_left (and d h_time) come from one product with
[U_up; U_left; U_time], and the gradients of the U_k from one product of the stacked
[h_up; h_left; h_time] with ds. A missing previous state (the first step of a sequence without
state0) is skipped instead of multiplied as zeros.

FastMDLSTMSequence (what the modulo counter trains) keeps the whole sequence in these buffers,
one padded skewed grid per step: the time predecessor of step t is step t - 1's grid, read and
written in place, so the only conversions between grid and skewed layout are those of the
inputs and outputs, once per sequence; with the same input vector at every cell (the (T, B, D)
input) x W + b is one product per step and sublayer, and dW, db, dx come from ds summed over
the cells, one product over all steps each.

Why it stays equal to the reference. Each cell computes the reference's equations on the same
numbers: the diagonal order is another order that visits every cell after its predecessors, the
batched matmuls are the same sums per row, the padding zeros are the reference's off-grid zeros,
and the skipped products are exact zeros. The forward adds in the reference's order,
s = ((x W + b) + h_up U_up) + h_left U_left (+ h_time U_time) and m = i g + (1/N) ((f_up m_up +
f_left m_left) + f_time m_time), so it rounds as the reference does wherever the products and
the tanh (core/functional.tanh_into picks its formula by array size) do. What differs is
rounding in backward: the per-cell gradients are summed in another order, and sigm' and 1 - g^2
are formed in another order of products. tests/test_fast_mdlstm.py holds outputs, final state
and every gradient to the reference within 1e-12 at odd shapes (grids 1 x 1, 1 x C, R x 1,
batch and width 1, one sublayer and four, with and without time).
"""

import numpy as np

from hrl_from_scratch.core.functional import sigmoid_into, tanh_into
from hrl_from_scratch.core.validate import check_array
from hrl_from_scratch.rnn.lstm import LSTMState
from hrl_from_scratch.rnn.mdlstm import (
    DIRECTIONS,
    MDLSTM2D,
    MDLSTMSequence,
    anti_diagonals,
    predecessor_counts,
)
from hrl_from_scratch.rnn.mdlstm_cell import _T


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


def _cols(A):
    """A skewed block (n_dir, F, n, B) as the (n_dir, F, n B) columns of a matmul (a view: the n
    rows of a diagonal block are adjacent)."""
    return A.reshape(A.shape[0], A.shape[1], -1)


class FastMDLSTM2D(MDLSTM2D):
    """MDLSTM2D's forward and backward as above; parameters, arguments and results as MDLSTM2D's."""

    def __init__(self, input_size, hidden_size, grid, rng, directions=tuple(DIRECTIONS),
                 temporal=False, forget_bias=1.0):
        super().__init__(input_size, hidden_size, grid, rng, directions, temporal, forget_bias)
        R, C = self.grid
        inv_n = 1.0 / predecessor_counts(R, C, self.temporal)
        self._diagonals = [(rs[0], rs[-1] + 1, inv_n[rs, cs]) for rs, cs in anti_diagonals(R, C)]
        self._skew = skew_index(R, C, self.directions)
        self._gate = {name: self.cell.gate_slice(name) for name in self.cell.gates}

    # ----------------------------------------------------------------- layout
    def _to_skew(self, g, pad):
        """(..., n_dir, B, R, C, F) grid -> skewed (..., n_dir, F, K + pad, R + pad, B)."""
        *lead, nd, B, R, C, F = g.shape
        d, k, j = self._skew
        S = np.zeros((*lead, nd, F, R + C - 1 + pad, R + pad, B), g.dtype)
        cells = np.moveaxis(g, (-5, -3, -2), (0, 1, 2)).reshape((nd * R * C, *lead, B, F))
        S[..., d, :, k + pad, j + pad, :] = np.moveaxis(cells, -1, -2)
        return S

    def _from_skew(self, S, pad):
        """Inverse of _to_skew: skewed (..., n_dir, F, K + pad, R + pad, B) -> grid."""
        R, C = self.grid
        d, k, j = self._skew
        cells = S[..., d, :, k + pad, j + pad, :]               # (n_dir R C, ..., F, B)
        g = cells.reshape((len(self.directions), R, C) + cells.shape[1:])
        return np.moveaxis(g, (0, 1, 2, -1), (-5, -3, -2, -4))

    def _inv_n_rows(self, B, dt):
        """Per diagonal, 1/N of its cells repeated over the batch: (n B,) rows of dtype dt."""
        return [np.repeat(inv_n, B).astype(dt) for _, _, inv_n in self._diagonals]

    def _padded(self, B, dt):
        """A zero padded skewed grid (n_dir, H, K + 1, R + 1, B): off-grid neighbours read 0."""
        (R, C), nd = self.grid, len(self.directions)
        return np.zeros((nd, self.hidden_size, R + C, R + 1, B), dt)

    # ----------------------------------------------------------------- one sweep
    def _sweep_forward(self, s_in, Hs, Ms, P, inv_n):
        """The cell's forward (MDLSTMCell.recurrent_step_forward) for every cell of a diagonal,
            s = s_in + sum_k h_k U_k; f_k, i, o = sigm(s_f_k), sigm(s_i), sigm(s_o); g = tanh(s_g);
            m = i g + inv_n sum_k f_k m_k; h = o tanh(m),
        the diagonals in order, written into the padded skewed grids Hs, Ms (n_dir, H,
        K + 1, R + 1, B) in place. s_in: x W + b, skewed (n_dir, G, K, R, B), or (n_dir, G, n_max,
        B) the same at every cell; P: the previous step's state, skewed (n_dir, H, K, R, B), or
        None. Returns the per-diagonal cache [(sigm of the gates f_k | i | o, g, tanh(m))], each
        (n_dir, rows, n B). Every array computed in place here is a contiguous one of its own:
        NumPy's in-place passes over strided views cost 2-3 times as much, exp about 3 times."""
        p, gate, shared = self.params, self._gate, s_in.ndim == 4
        n_sig, H, B = gate["g"].start, self.hidden_size, Hs.shape[-1]
        U_up, U_left = _T(p["U_up"]), _T(p["U_left"])              # (n_dir, G, H)
        U_time = None if P is None else _T(p["U_time"])
        steps = []
        with np.errstate(over="ignore"):   # exp overflows to inf in the saturated tails: exact
            for k, (r0, r1, _) in enumerate(self._diagonals):
                n = r1 - r0
                # rows r0 - 1 .. r1 - 1 of diagonal k - 1: [:n] the up-, [1:] the left-neighbours
                h_prev = _cols(Hs[:, :, k, r0:r1 + 1])
                s = U_up @ h_prev[:, :, :n * B]     # s = x W + b + sum_k h_k U_k, transposed
                s.reshape(s.shape[:2] + (n, B))[...] += s_in[:, :, :n] if shared else \
                    s_in[:, :, k, r0:r1]
                s += U_left @ h_prev[:, :, B:]
                if P is not None:
                    s += U_time @ _cols(P.h[:, :, k, r0:r1])
                sig = sigmoid_into(s[:, :n_sig], np.empty(s.shape[:1] + (n_sig,) + s.shape[2:],
                                                          s.dtype))
                g = tanh_into(s[:, n_sig:], np.empty_like(sig[:, :H]))
                m = sig[:, gate["f_up"]] * _cols(Ms[:, :, k, r0:r1])  # m = i g + inv_n sum f_k m_k
                m += sig[:, gate["f_left"]] * _cols(Ms[:, :, k, r0 + 1:r1 + 1])
                if P is not None:
                    m += sig[:, gate["f_time"]] * _cols(P.m[:, :, k, r0:r1])
                m *= inv_n[k]
                m += sig[:, gate["i"]] * g
                _cols(Ms[:, :, k + 1, r0 + 1:r1 + 1])[...] = m
                tanh_m = tanh_into(m, m)
                np.multiply(sig[:, gate["o"]], tanh_m, out=_cols(Hs[:, :, k + 1, r0 + 1:r1 + 1]))
                steps.append((sig, g, tanh_m))
        return steps

    def _sweep_backward(self, steps, Hs, Ms, P, dHs, dMs, dP, inv_n, acc, X=None, dX=None):
        """Backward of _sweep_forward: the cell's backward (MDLSTMCell.recurrent_step_backward)
        for every cell of a diagonal,
            dm = dm_in + dh o (1 - tanh^2 m); ds_o = dh tanh(m) o (1 - o); ds_i = dm g i (1 - i);
            ds_g = dm i (1 - g^2); ds_fk = dm inv_n m_k f_k (1 - f_k);
            dm_k = dm inv_n f_k, dh_k = ds U_k^T to the predecessors; dU_k = h_k^T ds,
        the diagonals in reverse. dHs, dMs (padded like Hs) hold the gradients arriving at each
        cell and receive those of its predecessors; dP (like P) receives the previous state's.
        acc accumulates acc["U"] (n_dir, 3H or 2H, G) += [h_up; h_left; h_time] ds and, with the
        skewed input X given, acc["W"] += X ds and acc["b"] += sum ds, dX = W ds; without X,
        acc["ds"] (n_dir, G, n_max, B) += ds, the n-th cell of each diagonal into row n."""
        p, gate, H = self.params, self._gate, self.hidden_size
        B, G = Hs.shape[-1], p["b"].shape[1]
        V = np.concatenate([p[f"U_{k}"] for k in self.cell.dims if k != "time" or P is not None],
                           axis=1)                                 # [U_up; U_left; U_time]
        nU = V.shape[1]
        for k in reversed(range(len(self._diagonals))):
            r0, r1, _ = self._diagonals[k]
            n = r1 - r0
            sig, g, tanh_m = steps[k]
            dh, i, o = _cols(dHs[:, :, k + 1, r0 + 1:r1 + 1]), sig[:, gate["i"]], sig[:, gate["o"]]
            dm = 1.0 - tanh_m * tanh_m
            dm *= dh
            dm *= o
            dm += _cols(dMs[:, :, k + 1, r0 + 1:r1 + 1])
            dm_n = dm * inv_n[k]
            h_prev = _cols(Hs[:, :, k, r0:r1 + 1])
            h_k = [h_prev[:, :, :n * B], h_prev[:, :, B:]]         # h_up, h_left
            m_k = [_cols(Ms[:, :, k, r0:r1]), _cols(Ms[:, :, k, r0 + 1:r1 + 1])]
            if P is not None:
                h_k.append(_cols(P.h[:, :, k, r0:r1]))
                m_k.append(_cols(P.m[:, :, k, r0:r1]))
            d_sig = 1.0 - sig
            d_sig *= sig                                           # sigm' of every sigmoid gate
            ds = np.empty(sig.shape[:1] + (G,) + sig.shape[2:], sig.dtype)
            for name, m_pred in zip(self.cell.dims, m_k):
                f = gate[f"f_{name}"]
                np.multiply(d_sig[:, f], dm_n * m_pred, out=ds[:, f])
            if P is None and self.temporal:         # a zero m_time passes no gradient to f_time
                ds[:, gate["f_time"]] = 0.0
            np.multiply(d_sig[:, gate["i"]], dm * g, out=ds[:, gate["i"]])
            np.multiply(d_sig[:, gate["o"]], dh * tanh_m, out=ds[:, gate["o"]])
            d_g = 1.0 - g * g
            d_g *= i
            np.multiply(d_g, dm, out=ds[:, gate["g"]])
            dh_k = V @ ds                                          # [dh_up; dh_left; dh_time]
            acc["U"][:, :nU] += np.concatenate(h_k, axis=1) @ _T(ds)
            _cols(dHs[:, :, k, r0:r1])[...] += dh_k[:, :H]
            _cols(dHs[:, :, k, r0 + 1:r1 + 1])[...] += dh_k[:, H:2 * H]
            _cols(dMs[:, :, k, r0:r1])[...] += dm_n * sig[:, gate["f_up"]]
            _cols(dMs[:, :, k, r0 + 1:r1 + 1])[...] += dm_n * sig[:, gate["f_left"]]
            if P is not None:
                _cols(dP.h[:, :, k, r0:r1])[...] += dh_k[:, 2 * H:]
                _cols(dP.m[:, :, k, r0:r1])[...] += dm_n * sig[:, gate["f_time"]]
            if X is None:       # summed over the cells by the caller: acc["ds"] (.., n_max, B)
                acc["ds"][:, :, :n] += ds.reshape(ds.shape[:2] + (n, B))
            else:
                acc["W"] += _cols(X[:, :, k, r0:r1]) @ _T(ds)
                acc["b"] += ds.sum(axis=2)
                _cols(dX[:, :, k, r0:r1])[...] = p["W"] @ ds

    def _accumulators(self, shared, B):
        """Zeroed sums for _sweep_backward: "U" (n_dir, len(dims) H, G), and "ds" (n_dir, G,
        n_max, B) for a shared input or "W", "b" for one input per cell."""
        p = self.params
        nd, G = p["b"].shape
        acc = {"U": np.zeros((nd, len(self.cell.dims) * self.hidden_size, G), p["b"].dtype)}
        if shared:
            acc["ds"] = np.zeros((nd, G, min(self.grid), B), p["b"].dtype)
        else:
            acc["W"], acc["b"] = np.zeros_like(p["W"]), np.zeros_like(p["b"])
        return acc

    def _grads(self, acc):
        """The parameters' gradients from the accumulators (dW, db of a shared input are set by
        the caller)."""
        H, grads = self.hidden_size, {}
        for n, k in enumerate(self.cell.dims):
            grads[f"U_{k}"] = acc["U"][:, n * H:(n + 1) * H]
        if "W" in acc:
            grads["W"], grads["b"] = acc["W"], acc["b"]
        return grads

    # ----------------------------------------------------------------- the 2-D layer
    def forward(self, x, state_prev=None):
        """x (B, R, C, D) -> ((y, state), cache); arguments and results as MDLSTM2D.forward."""
        self._check(x, state_prev)
        nd, B, p = len(self.directions), x.shape[0], self.params
        dt = p["W"].dtype                # inputs are cast once, here, to the parameters' dtype
        X = self._to_skew(np.broadcast_to(x.astype(dt, copy=False), (nd,) + x.shape), 0)
        s_in = (_T(p["W"]) @ _cols(X) + p["b"][:, :, None]).reshape((nd, -1) + X.shape[2:])
        P = None if state_prev is None else LSTMState(
            *(self._to_skew(a.astype(dt, copy=False), 0) for a in state_prev))
        # skewed grids padded by one: diagonal k, row r lives at [:, :, k + 1, r + 1]
        Hs, Ms = self._padded(B, dt), self._padded(B, dt)
        steps = self._sweep_forward(s_in, Hs, Ms, P, self._inv_n_rows(B, dt))
        state = LSTMState(self._from_skew(Hs, 1), self._from_skew(Ms, 1))
        return (state.h.sum(axis=0), state), (steps, X, P, Hs, Ms, B, dt)

    def backward(self, dout, cache):
        """((dy, dstate), cache) -> ((dx, dstate_prev), grads); arguments as MDLSTM2D.backward."""
        steps, X, P, Hs, Ms, B, dt = cache
        dy, dstate = self._check_dout(dout, B)
        nd, (R, C), H = len(self.directions), self.grid, self.hidden_size
        dh_grid = np.zeros((nd, B, R, C, H), dt)
        if dy is not None:
            dh_grid += dy
        if dstate is not None:
            dh_grid += dstate.h
        dHs = self._to_skew(dh_grid, 1)
        dMs = (self._to_skew(dstate.m.astype(dt, copy=False), 1) if dstate is not None else
               np.zeros_like(dHs))
        dP = None if P is None else LSTMState(np.zeros_like(P.h), np.zeros_like(P.m))
        acc, dX = self._accumulators(False, B), np.zeros_like(X)
        self._sweep_backward(steps, Hs, Ms, P, dHs, dMs, dP, self._inv_n_rows(B, dt), acc, X, dX)
        grads = self._grads(acc)            # (zero for U_time without a previous state)
        dprev = None if P is None else LSTMState(self._from_skew(dP.h, 0),
                                                 self._from_skew(dP.m, 0))
        return (self._from_skew(dX, 0).sum(axis=0), dprev), grads


class FastMDLSTMSequence(MDLSTMSequence):
    """MDLSTMSequence with the whole sequence in FastMDLSTM2D's skewed layout (see above); API,
    arguments and results as MDLSTMSequence's."""

    _layer_class = FastMDLSTM2D

    def forward(self, x, state0=None, return_states=False):
        """return_states=True also returns the per-step grid states (for Fig. 14) in the cache."""
        xs, shared = self._start(x, state0)
        L, p = self.layer, self.params
        T, B = xs.shape[:2]
        nd, (R, C), dt = len(L.directions), self.grid, p["W"].dtype
        if shared:         # x W + b per step and sublayer, repeated for the longest diagonal
            s_in = _T(xs[:, None] @ p["W"] + p["b"][:, None, :])[:, :, :, None]
            s_in, X = np.repeat(s_in, min(R, C), axis=3), None        # (T, nd, G, n_max, B)
        else:
            X = L._to_skew(np.broadcast_to(xs[:, None], (T, nd) + xs.shape[1:]), 0)
            s_in = (_T(p["W"]) @ X.reshape(T, nd, self.input_size, -1) + p["b"][:, :, None])
            s_in = s_in.reshape((T, nd, -1) + X.shape[3:])           # (T, nd, G, K, R, B)
        # grids[t + 1]: step t's (h, m), padded skewed grids; grids[0] the initial state
        grids = [LSTMState(L._padded(B, dt), L._padded(B, dt))]
        if state0 is not None:
            for a, a0 in zip(grids[0], state0):
                a[:, :, 1:, 1:] = L._to_skew(a0.astype(dt, copy=False), 0)
        inv_n, steps, states = L._inv_n_rows(B, dt), [], []
        ys = np.empty((T, B, self.output_size), dt)
        for t in range(T):
            grids.append(LSTMState(L._padded(B, dt), L._padded(B, dt)))
            P = self._interior(grids[t]) if t > 0 or state0 is not None else None
            steps.append(L._sweep_forward(s_in[t], grids[t + 1].h, grids[t + 1].m, P, inv_n))
            h = L._from_skew(grids[t + 1].h, 1)                     # (nd, B, R, C, H)
            ys[t] = h.sum(axis=0).reshape(B, -1)
            if return_states or t == T - 1:
                states.append(LSTMState(h, L._from_skew(grids[t + 1].m, 1)))
        final = LSTMState(states[-1].h.copy(), states[-1].m.copy())
        inner = (steps, X, grids, B, dt)
        return (ys, final), (inner, xs if shared else None, state0 is not None,
                             states if return_states else [], shared)

    @staticmethod
    def _interior(grid):
        """A padded skewed LSTMState without its padding, (n_dir, H, K, R, B) views."""
        return LSTMState(grid.h[:, :, 1:, 1:], grid.m[:, :, 1:, 1:])

    def backward(self, dout, cache):
        dys, dfinal = dout
        (steps, X, grids, B, dt), xs, given, _, shared = cache
        L, p = self.layer, self.params
        T, nd, (R, C), H = len(steps), len(L.directions), self.grid, self.hidden_size
        if dys is not None:
            check_array("dys", dys, shape=(T, B, self.output_size))
        _, dfinal = L._check_dout((None, dfinal), B)
        d, k, j = L._skew
        # the gradient arriving at step t's grid: dfinal for the last, then the time terms
        if dfinal is None:
            cur = LSTMState(L._padded(B, dt), L._padded(B, dt))
        else:
            cur = LSTMState(*(L._to_skew(a.astype(dt, copy=False), 1) for a in dfinal))
        acc, dX = L._accumulators(shared, B), None if shared else np.zeros_like(X)
        ds_sum = np.empty((T, nd, p["b"].shape[1], B), dt) if shared else None
        inv_n = L._inv_n_rows(B, dt)
        for t in reversed(range(T)):
            if dys is not None:   # the summed output's gradient reaches every sublayer's h
                dy = dys[t].reshape(B, R * C, H).transpose(1, 2, 0).astype(dt, copy=False)
                cur.h[d, :, k + 1, j + 1] += np.tile(dy, (nd, 1, 1))
            P = self._interior(grids[t]) if t > 0 or given else None
            prev = None if P is None else LSTMState(L._padded(B, dt), L._padded(B, dt))
            if shared:
                acc["ds"][...] = 0.0
            L._sweep_backward(steps[t], grids[t + 1].h, grids[t + 1].m, P, cur.h, cur.m,
                              None if prev is None else self._interior(prev), inv_n, acc,
                              None if shared else X[t], None if shared else dX[t])
            if shared:
                ds_sum[t] = acc["ds"].sum(axis=2)
            cur = prev
        grads = L._grads(acc)
        if shared:   # dW = sum_t x_t^T ds_t, db = sum ds, dx_t = sum_d ds_t W^T (over the cells)
            ds_rows = np.moveaxis(ds_sum, 3, 1).reshape(T * B, nd, -1)   # (T B, nd, G)
            grads["W"] = _T(xs.reshape(T * B, -1)) @ np.moveaxis(ds_rows, 1, 0)
            grads["b"] = ds_rows.sum(axis=0)
            dx = np.einsum("tdgb,dig->tbi", ds_sum, p["W"])
        else:
            dx = L._from_skew(dX, 0).sum(axis=1)                    # (T, B, R, C, D)
        dstate0 = None
        if given:
            dstate0 = LSTMState(*(L._from_skew(a, 0) for a in self._interior(cur)))
        return (dx, dstate0), {name: grads[name] for name in p}
