"""FastLSTM: the LSTM of rnn/lstm.py (the loop of LSTMCell steps) with the same API, computed with
every product that does not lie on the recurrence taken out of the time loop.

What it optimises. The reference makes three matrix products per step forward (x_t W, h_{t-1} U,
and their sum with b) and five backward; here
    A = X W + b                          all T input projections as one (T B, D) x (D, 4H) product
                                         (Y in the code, overwritten step by step by the gates)
    for t: a_t = A_t + h_{t-1} U;  f, i, o, g = sigm, sigm, sigm, tanh(a_t) (+ peepholes)
           m_t = f m_{t-1} + i g;  h_t = o tanh(m_t)
and backward (BPTT) computes the factors of LSTMCell.step_backward that do not depend on the
upstream gradient for all steps at once before the loop,
    K_f = m_{t-1} f (1 - f),  K_i = g i (1 - i),  K_o = tanh(m_t) o (1 - o),  K_g = i (1 - g^2),
    C_t = o (1 - tanh^2 m_t),
so that one step of the loop is
    dh = dh_t^out + da_{t+1} U^T;   dm = dm_{t+1} f_{t+1} + dh C_t [+ da_o p_o]
    da_o = dh K_o;   da_f, da_i, da_g = dm K_f, dm K_i, dm K_g
and the weight gradients are one product each over all T B rows after the loop:
    dW = X^T dA,  dU = H_prev^T dA,  db = sum dA,  dX = dA W^T.
Without peepholes the four gates come from one tanh per step: sigm(a) = (1 + tanh(a / 2)) / 2,
with the f, i, o columns of A and U halved once before the loop. The gates are stored
gate-major, Y[t, k] (B, H) for the k-th gate of GATES, so that every array a step touches is
contiguous (NumPy's per-call cost on a strided view dominates at a few units); dA keeps the
(T, B, 4H) layout of the products.

Why it stays equal to the reference. Every line above is the reference's equation rearranged:
the products are the same sums split differently over rows, the factors are the same products
of the same numbers, and halving is exact (a power of two). What differs is rounding: sums run
in another order and sigm, tanh come from exp (core/functional.sigmoid_into, tanh_into).
tests/test_fast.py holds forward, final state and every gradient to the reference within 1e-12
at odd shapes (batch, length and width 1 included), with and without peepholes and truncation.
"""

import numpy as np

from hrl_from_scratch.core.functional import sigmoid_into, tanh_into
from hrl_from_scratch.rnn.lstm import GATES, LSTM, LSTMState, gate_slice
from hrl_from_scratch.rnn.sequence import copy_state

# the gate axis of the gate-major arrays: gate k at index k (a layout of 1-wide gates)
F, I, O, G = (GATES.index(k) for k in GATES)
FI, FIO = gate_slice("f", 1, GATES, through="i"), gate_slice("f", 1, GATES, through="o")


class FastLSTM(LSTM):
    """LSTM's forward and backward as above; parameters, arguments and results as LSTM's."""

    def forward(self, x, state0=None, truncate=None):
        """x (T, B, D) -> ((hs (T, B, H), final LSTMState), cache); arguments as LSTM.forward."""
        x, state, given = self._start(x, state0, truncate)
        hs, seq_cache = sequence_forward(self.params, x, state.h, state.m, self.peepholes)
        ms = seq_cache[2]
        out = (hs[1:].copy(), copy_state(LSTMState(hs[-1], ms[-1])))
        return out, (seq_cache, given, truncate)

    def backward(self, dout, cache):
        """((dhs, dfinal), cache) -> ((dx, dstate0), grads); dhs or dfinal may be None (zeros)."""
        seq_cache, given, truncate = cache
        T, B, _ = seq_cache[0].shape
        dhs, dfinal, _ = self._start_backward(dout, T, B)
        dx, dstate0, grads = sequence_backward(self.params, dhs, dfinal.h, dfinal.m, seq_cache,
                                               truncate, given)
        return (dx, LSTMState(*dstate0) if given else None), grads


def _gate_major(a, H):
    """(..., 4H) -> a (4, ..., H) view, gate first (np.moveaxis, written out)."""
    a = a.reshape(a.shape[:-1] + (len(GATES), H))
    return a.transpose((a.ndim - 2,) + tuple(range(a.ndim - 2)) + (a.ndim - 1,))


def sequence_forward(p, x, h0, m0, peepholes):
    """x (T, B, D), initial h0, m0 (B, H) -> (hs (T+1, B, H) with hs[0] = h0, cache).

    The cache holds x, hs, the gates Y (T, 4, B, H), the cells ms (T+1, B, H) with ms[0] = m0 and
    tanh(m_t) (T, B, H).
    """
    T, B, D = x.shape
    H = p["U"].shape[0]
    dt = np.result_type(x, p["W"], h0, m0)
    Y = np.empty((T, len(GATES), B, H), dt)
    xW = x.reshape(T * B, D) @ p["W"]
    xW += p["b"]
    Y[...] = xW.reshape(T, B, len(GATES), H).transpose(0, 2, 1, 3)
    # a copy, always: the f, i, o blocks of U4 are halved in place below, and for H = 1 the
    # gate-major view is already contiguous, so np.ascontiguousarray would hand back p["U"]
    U4 = _gate_major(p["U"], H).copy()                                # (4, H, H)
    hU = np.empty((len(GATES), B, H), dt)
    hs, ms = np.empty((T + 1, B, H), dt), np.empty((T + 1, B, H), dt)
    tanh_m = np.empty((T, B, H), dt)
    hs[0], ms[0] = h0, m0
    if peepholes:
        p_fi = np.stack([p["p_f"], p["p_i"]])[:, None, :]
    else:
        # sigm(a) = (1 + tanh(a / 2)) / 2: with the f, i, o pre-activations halved (exactly, a
        # power of two), one tanh per step gives all four gates, and f, i, o = (1 + y) / 2
        Y[:, FIO] *= 0.5
        U4[FIO] *= 0.5
    half, one = np.full((), 0.5, dt), np.ones((), dt)   # 0-d: cheaper operands than 0.5, 1.0
    sig = Y[:, FI] if peepholes else Y[:, FIO]
    steps = zip(Y, sig, ms[1:], tanh_m, hs[1:])
    h_prev, m_prev = hs[0], ms[0]
    with np.errstate(over="ignore"):  # exp overflows to inf in the saturated tails, on purpose
        for y, y_sig, m, tanh_mt, h in steps:
            f, i, o, g = y                                              # (B, H) views
            y += np.matmul(h_prev, U4, out=hU)                          # + h_{t-1} U, per gate
            if peepholes:
                y_sig += p_fi * m_prev
                sigmoid_into(y_sig, y_sig)                              # f, i
                tanh_into(g, g)
            else:
                tanh_into(y, y)                                         # g; tanh(a / 2) for f, i, o
                y_sig += one
                y_sig *= half                                           # f, i, o
            np.multiply(f, m_prev, out=m)
            m += i * g                                                  # m_t = f m_{t-1} + i g
            if peepholes:
                o += p["p_o"] * m
                sigmoid_into(o, o)
            tanh_into(m, tanh_mt)
            np.multiply(o, tanh_mt, out=h)                              # h_t = o tanh(m_t)
            h_prev, m_prev = h, m
    return hs, (x, hs, ms, Y, tanh_m)


def _local_factors(Y, ms, tanh_m):
    """K (T, 4, B, H) holding K_f, K_i, K_o, K_g, and C (T, B, H); see the module docstring."""
    K = np.empty_like(Y)
    sig = Y[:, FIO]
    np.multiply(sig, 1.0 - sig, out=K[:, FIO])                        # sigm' = y (1 - y)
    K[:, F] *= ms[:-1]
    K[:, I] *= Y[:, G]
    K[:, O] *= tanh_m
    np.multiply(Y[:, I], 1.0 - Y[:, G] ** 2, out=K[:, G])
    C = Y[:, O] * (1.0 - tanh_m * tanh_m)
    return K, C


def sequence_backward(p, dhs, dh_final, dm_final, cache, truncate, need_dstate0):
    """BPTT over the cache of sequence_forward. dhs (T, B, H) or None; dh_final, dm_final (B, H).

    Returns (dx (T, B, D), (dh0, dm0), grads); truncate as in SequenceLayer.backward. (dh0, dm0)
    is only meaningful when need_dstate0.
    """
    x, hs, ms, Y, tanh_m = cache
    T, B, D = x.shape
    H = hs.shape[2]
    K, C = _local_factors(Y, ms, tanh_m)
    dA = np.empty((T, B, len(GATES) * H), Y.dtype)
    dAg = _gate_major(dA, H).swapaxes(0, 1)                           # (T, 4, B, H) view of dA
    U_T = p["U"].T
    dh_carry, dm = dh_final, dm_final
    dhs_r = [None] * T if dhs is None else dhs[::-1]
    steps = zip(range(T - 1, -1, -1), dhs_r, C[::-1], K[::-1], Y[::-1, F], dA[::-1], dAg[::-1])
    for t, dh_out, C_t, K_t, f, da, da_g in steps:
        dh = dh_carry if dh_out is None else dh_carry + dh_out
        dm = dm + dh * C_t
        if "p_o" in p:
            dm += dh * K_t[O] * p["p_o"]                               # da_o p_o
        np.multiply(K_t, dm, out=da_g)                 # da_f, da_i, da_g; the o slice is set next
        np.multiply(dh, K_t[O], out=da_g[O])           # da_o
        dm = dm * f                                    # dm_{t-1}
        if "p_f" in p:
            dm += da_g[F] * p["p_f"] + da_g[I] * p["p_i"]
        if truncate is not None and t % truncate == 0:
            dh_carry, dm = np.zeros_like(dh), np.zeros_like(dm)
        elif t > 0 or need_dstate0:
            dh_carry = np.dot(da, U_T)                 # np.dot: less call overhead than @
    dA2 = dA.reshape(T * B, len(GATES) * H)
    grads = {"W": x.reshape(T * B, D).T @ dA2, "U": hs[:-1].reshape(T * B, H).T @ dA2,
             "b": dA2.sum(axis=0)}
    if "p_f" in p:
        grads.update(p_f=(dAg[:, F] * ms[:-1]).sum(axis=(0, 1)),
                     p_i=(dAg[:, I] * ms[:-1]).sum(axis=(0, 1)),
                     p_o=(dAg[:, O] * ms[1:]).sum(axis=(0, 1)))
    dx = (dA2 @ p["W"].T).reshape(T, B, D)
    return dx, (dh_carry, dm), grads
