"""FastMDLSTM2D and FastMDLSTMSequence: the MDLSTM layer of rnn/mdlstm.py (the loop over the
cells of each sublayer's sweep) with the same API, computed one anti-diagonal at a time for all
sublayers in one batched call.

What it optimises. The reference makes R C n_dir calls of MDLSTMCell.step_forward, each on a
(1, B, D) slice. But a sublayer's cells on one anti-diagonal of its sweep are independent (each
reads only cells of the diagonal before), so a sweep is R + C - 1 steps. Each sublayer's grid is
reflected so that its sweep starts at (0, 0); then the k-th anti-diagonal holds the same
positions for all four sublayers, and the cell runs them all in one batched call
(MDLSTMCell.recurrent_step_forward on (n_dir, n B, G) stacks). Inside the sweep the grid is
stored *skewed*: cell (r, c) of the reflected grid sits at [k, r] with k = r + c, so
anti-diagonal k is the contiguous block [k, r0:r1], its up-neighbours are [k - 1, r0 - 1:r1 - 1]
and its left-neighbours [k - 1, r0:r1] (one row of zero padding in front of each axis makes
off-grid neighbours zero). Every read and write of the sweep is then a slice; the only gathers
are the conversions between grid and skewed layout, once per call. Two more savings: with the
same input vector at every cell (MDLSTMSequence's (T, B, D) input), x W + b is one (B, D) product
per sublayer instead of one per cell, and its gradients one product over the summed cells; and a
missing previous state (the first step of a sequence) is skipped instead of multiplied as zeros.

Why it stays equal to the reference. Each cell computes the reference's equations on the same
numbers: the diagonal order is another order that visits every cell after its predecessors, the
batched matmuls are the same sums per row, the padding zeros are the reference's off-grid zeros,
and the skipped products are exact zeros. What differs is rounding: the per-cell gradients of
W, b and of a shared input are summed in another order. tests/test_fast_mdlstm.py holds outputs,
final state and every gradient to the reference within 1e-12 at odd shapes (grids 1 x 1, 1 x C,
R x 1, batch and width 1, one sublayer and four, with and without time).
"""

import numpy as np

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


def _block(A, k, r0, r1):
    """Rows r0:r1 of skewed diagonal k, as (n_dir, n * B, F) (a view: cells major, batch minor)."""
    a = A[:, k, r0:r1]
    return a.reshape(a.shape[0], -1, a.shape[-1])


class FastMDLSTM2D(MDLSTM2D):
    """MDLSTM2D's forward and backward as above; parameters, arguments and results as MDLSTM2D's."""

    def __init__(self, input_size, hidden_size, grid, rng, directions=tuple(DIRECTIONS),
                 temporal=False, forget_bias=1.0):
        super().__init__(input_size, hidden_size, grid, rng, directions, temporal, forget_bias)
        R, C = self.grid
        inv_n = 1.0 / predecessor_counts(R, C, self.temporal)
        self._diagonals = [(rs[0], rs[-1] + 1, inv_n[rs, cs]) for rs, cs in anti_diagonals(R, C)]
        self._skew = skew_index(R, C, self.directions)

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
        """x (B, R, C, D) -> ((y, state), cache); arguments and results as MDLSTM2D.forward."""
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
        """((dy, dstate), cache) -> ((dx, dstate_prev), grads); arguments as MDLSTM2D.backward."""
        caches, B, given, dt, x_shared = cache
        dy, dstate = self._check_dout(dout, B)
        nd, (R, C), H, D = len(self.directions), self.grid, self.hidden_size, self.input_size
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


class FastMDLSTMSequence(MDLSTMSequence):
    """MDLSTMSequence over FastMDLSTM2D, a shared (T, B, D) input given to the layer as one (B, D)
    vector per step (its x W + b once per sublayer); API as MDLSTMSequence's."""

    _layer_class = FastMDLSTM2D

    def _sweep(self, x_t, state, shared):
        return self.layer._forward(x_t, state, shared)

    def _sweep_backward(self, dout, cache, shared):
        return self.layer.backward(dout, cache)
