"""The M3LSTM of rnn/m3lstm.py over a whole sequence: the same equations (6)-(10) as the step
functions of rnn/m3lstm_step.py, with every product that is not on the recurrence taken out of the
time loop and the products that are on it merged, one per layer and step each way.

Shapes: batch rows, `h @ U` for the text's `U h`; sequences time-major (T, B, .).

Forward. The gated inputs of layer l at step t are stacked side by side,
    r_t^l = [ h_{t-1}^l | z_{t-1}^l h_{t-1}^{l+1} | z_t^{l-1} h_t^{l-1} ]        (B, K_l)
(no top-down block on the top layer, no bottom-up block on layer 1), and so are its weights,
    V^l = [ U^l ; U_td^l ; W^l ]                                                (K_l, n_l),
so that Eq. (10) is one product per layer and step: s_t^l = r_t^l V^l + b^l. Layer 1's bottom-up
term is z^0 h^0 W^1 = x_t W^1 (z^0 = 1), which does not depend on the recurrence:
    A = X W^1 + b^1        all T steps as one (T B, D) x (D, n_1) product before the loop.
One tanh per step gives f, i, o and g: sigm(a) = (1 + tanh(a / 2)) / 2, with the f, i, o columns
of V, A and b halved once (exact: a power of two; the peepholes are halved too). np.tanh itself:
with NumPy 2.4 on this machine it takes 3.9 us on a (32, 8) array and 10.9 us on (32, 32), where
core/functional.tanh_into's exp form (five passes) takes 17.6 and 28.3 us.
Backward (BPTT). The factors of m3lstm_step.layer_step_backward that do not depend on the
upstream gradients are computed for many steps at once (see _factors: the whole sequence at small
sizes, blocks of a few steps at 128 units so that they stay in cache), so that a backward step of
layer l is
    dm = dm_{t+1} + dh C;  ds = [dm K_f | dm K_i | dh K_o | dm K_g | dz D_z]
    dz_{t-1}^l, dz_t^{l-1} += row sums of [dm | dh] P (the selectors' part)
    dr = ds V^T = [dh_{t-1} part | e_td | e_bu]                                 one product
    dh_{t-1}^l = dh zC + dr_rec;  dh_{t-1}^{l+1} += z_{t-1}^l e_td;  dh_t^{l-1} += z_t^{l-1} e_bu
    dz_{t-1}^l += sum h_{t-1}^{l+1} e_td;  dz_t^{l-1} += sum h_t^{l-1} e_bu
(the last two are sum ds (h U_td) and sum ds (h W) of the step functions, with the ungated
products moved to the other side). The weight gradients are one product each after the loop, from
the stored r_t^l and ds_t^l of all T B rows: dV^l = R^T dS (split into dU, dU_td, dW), db = sum dS,
dW^1 = X^T dS^1 and dx = dS^1 W^1^T (at 128 units one product over the T B rows takes about 0.7x
the time of T per-step products with inner dimension B = 32).
A caller that chooses each input from the last output (a rollout) steps the same forward with
SequenceRecorder (M3LSTM.recorder), whose cache this backward takes as it is.
The reference is M3LSTM.forward_reference / backward_reference, the loop over the step functions;
tests hold this file to it within 1e-12 (sums run in another order, sigm and tanh come from exp).
"""

import copy
from typing import NamedTuple

import numpy as np

from hrl_from_scratch.rnn.m3lstm_step import gate_slices
from hrl_from_scratch.rnn.slope import indicator, straight_through_backward

# backward computes its step-independent factors for blocks of steps of about this many entries
# per (B, H) array (the whole sequence at 5 units; a few steps at 128, so that they stay in cache)
FACTOR_BLOCK = 32768


class StepView(NamedTuple):
    """One layer at one step: the selectors (zF, zU, zC), s_z (None without an indicator), all
    (B, 1) views, and the slope; named like m3lstm_step.StepCache's fields (notebooks and the
    gradient-check cases read them from cache["steps"])."""

    zF: np.ndarray
    zU: np.ndarray
    zC: np.ndarray
    s_z: np.ndarray | None
    slope: float


class _Layer:
    """The arrays of one layer over the sequence (k = l - 1, 0-based).

    R (T+1, B, K): r_t in R[t] (R[t+1, :, :H] is h_t, so R[1:, :, :H] is the output);
    Y (T, B, n): f, i, o, g after their nonlinearities and s_z; M (T+1, B, H) the cells with
    M[0] = m_0; TM (T, B, H) tanh(m_t); IG (T, B, H) i g; Z (T+1, B, 1) the indicators with
    Z[0] = z_0; ZU, ZC (T, B, 1) the update and copy selectors (zF is Z[:-1]).
    """

    def __init__(self, net, k, T, B, dt):
        l, sizes = k + 1, net.hidden_sizes
        self.p = net.layer_params(l)
        self.H = H = sizes[k]
        self.Ha = sizes[k + 1] if l < net.L else 0
        self.Hb = sizes[k - 1] if k > 0 else 0
        self.has_z = net.has_z(l)
        self.sl = gate_slices(H)
        self.td, self.bu = slice(H, H + self.Ha), slice(H + self.Ha, H + self.Ha + self.Hb)
        blocks = [self.p["U"]] + ([self.p["U_td"]] if self.Ha else []) \
            + ([self.p["W"]] if self.Hb else [])
        self.V = np.concatenate(blocks, axis=0).astype(dt, copy=False)
        self.V_half = _halve_fio(self.V, H)
        self.b_half = _halve_fio(self.p["b"], H).astype(dt, copy=False)
        n, K = self.V.shape[1], self.V.shape[0]
        self.R, self.Y = np.empty((T + 1, B, K), dt), np.empty((T, B, n), dt)
        self.M, self.TM, self.IG = (np.empty((T + 1, B, H), dt), np.empty((T, B, H), dt),
                                    np.empty((T, B, H), dt))
        self.Z, self.ZU, self.ZC = (np.empty((T + 1, B, 1), dt), np.empty((T, B, 1), dt),
                                    np.empty((T, B, 1), dt))
        self.tmp = np.empty((B, H), dt)          # scratch for the forward step's products
        self.zFU = np.empty((B, 1), dt)
        self.peepholes = "p_f" in self.p
        if "p_f" in self.p:
            self.p_half = {k_: 0.5 * self.p[k_] for k_ in ("p_f", "p_i", "p_o")}

    def first(self, T):
        """A copy whose arrays are views of the first T steps (a recorder's T_max >= T)."""
        view = copy.copy(self)
        view.R, view.M, view.Z = self.R[:T + 1], self.M[:T + 1], self.Z[:T + 1]
        view.Y, view.TM, view.IG = self.Y[:T], self.TM[:T], self.IG[:T]
        view.ZU, view.ZC = self.ZU[:T], self.ZC[:T]
        return view


def _rowdot(a, b):
    """sum(a * b, axis=1, keepdims=True) for (B, n) arrays, as B dot products (np.matmul of
    (B, 1, n) by (B, n, 1)): a third of np.sum's time here, and no (B, n) temporary."""
    return np.matmul(a[:, None, :], b[:, :, None])[:, 0]


def _halve_fio(a, H):
    """A copy of a (..., n) with the f, i, o columns (the first 3H) halved."""
    a = np.array(a)
    a[..., :3 * H] *= 0.5
    return a


def _layer_forward(ly, t, a_in, z_below, z_given, slope, gating):
    """Eqs. (10), (9), (7), (8) for one layer at step t; writes Y[t], M[t+1], TM[t], IG[t],
    Z[t+1], ZU[t], ZC[t] and h_t into R[t+1, :, :H]. a_in: A[t] (layer 1) or the halved bias.
    With zF + zU = 1 - zC the cell of Eq. (7) is m = (1 - zC) i g + (zU f + zC) m_prev."""
    H, tmp = ly.H, ly.tmp
    y = np.matmul(ly.R[t], ly.V_half, out=ly.Y[t])          # s / 2 in the f, i, o columns
    y += a_in
    f, i, o, g = y[:, :H], y[:, H:2 * H], y[:, 2 * H:3 * H], y[:, 3 * H:4 * H]
    m_prev, m, tanh_m, ig = ly.M[t], ly.M[t + 1], ly.TM[t], ly.IG[t]
    h_prev, h, z_prev, z = ly.R[t, :, :H], ly.R[t + 1, :, :H], ly.Z[t], ly.Z[t + 1]
    if ly.peepholes:
        f += ly.p_half["p_f"] * m_prev
        i += ly.p_half["p_i"] * m_prev
        sig = y[:, :2 * H]
        np.tanh(sig, out=sig)
        np.tanh(g, out=g)
    else:
        sig = y[:, :3 * H]
        np.tanh(y[:, :4 * H], out=y[:, :4 * H])
    sig += 1.0
    sig *= 0.5                                               # f, i (and o): (1 + tanh(a/2)) / 2
    if not ly.has_z:
        z[...] = 0.0
    else:
        z[...] = indicator(y[:, 4 * H:], slope, gating)[1] if z_given is None else z_given
    zU, zC, zFU = ly.ZU[t], ly.ZC[t], ly.zFU
    np.subtract(1.0, z_prev, out=zFU)
    np.multiply(zFU, z_below, out=zU)                        # zU = (1 - z_prev) z_below
    np.subtract(zFU, zU, out=zC)                             # zC = (1 - z_prev)(1 - z_below)
    np.subtract(1.0, zC, out=zFU)                            # zF + zU
    np.multiply(i, g, out=ig)
    np.multiply(f, zU, out=m)
    m += zC
    m *= m_prev
    m += np.multiply(ig, zFU, out=tmp)           # m = (zU f + zC) m_prev + (zF + zU) i g
    if ly.peepholes:
        o += ly.p_half["p_o"] * m
        np.tanh(o, out=o)
        o += 1.0
        o *= 0.5
    np.tanh(m, out=tanh_m)
    np.multiply(o, tanh_m, out=h)
    h *= zFU
    h += np.multiply(zC, h_prev, out=tmp)        # h = (1 - zC) o tanh(m) + zC h_prev
    return z


class SequenceRecorder:
    """The forward above one step at a time, for a caller whose next input depends on the last
    output (a rollout: the action at step t is chosen from h_t). Arrays for up to T_max steps are
    made once; step t writes row t of them, exactly as sequence_forward's loop does, so that
    cache() is the cache sequence_forward would have returned for the steps taken and
    sequence_backward runs on it directly.

        rec = SequenceRecorder(net, T_max, B, state0, slope)
        h, z = rec.step(x_t)            # tuples over layers of (B, H_l) and (B, 1) views
        cache = rec.cache()             # for sequence_backward (net.backward)

    step does not check x_t: it is called from the library's own loops with arrays they made
    (M3LSTM.recorder checks B, state0 and slope once; M3LSTM.step is the checked single step).
    """

    def __init__(self, net, T_max, B, state0, slope, dt=np.float64):
        self.net, self.slope, self.T_max, self.B, self.t = net, slope, T_max, B, 0
        self.layers = [_Layer(net, k, T_max, B, dt) for k in range(net.L)]
        self.x = np.empty((T_max, B, net.input_size), dt)
        for k, ly in enumerate(self.layers):
            ly.R[0, :, :ly.H], ly.M[0], ly.Z[0] = state0.h[k], state0.m[k], state0.z[k]
            if ly.Ha:
                np.multiply(state0.z[k], state0.h[k + 1], out=ly.R[0, :, ly.td])
        self.one = np.ones((B, 1), dt)
        p1 = self.layers[0].p
        self.W1, self.b1, self.H1 = p1["W"], p1["b"], self.layers[0].H

    def step(self, x_t, z_given_t=None):
        """Layer 1's bottom-up input a = x_t W^1 + b^1 (f, i, o columns halved), then one step."""
        if self.t >= self.T_max:
            raise ValueError(f"step: expected at most T_max = {self.T_max} steps, got one more")
        a = self.x[self.t]
        a[...] = x_t
        a = a @ self.W1
        a += self.b1
        a[:, :3 * self.H1] *= 0.5
        return self.advance(a, z_given_t)

    def advance(self, a_1, z_given_t=None):
        """Step t of every layer, bottom to top, from layer 1's (halved) input a_1 (B, n_1);
        z_given_t: None or a tuple over layers of (B, 1). Returns the h and z tuples of step t."""
        t, layers = self.t, self.layers
        if t >= self.T_max:
            raise ValueError(f"step: expected at most T_max = {self.T_max} steps, got one more")
        z_below = self.one                                       # z_t^0 = 1
        for k, ly in enumerate(layers):
            zg = z_given_t[k] if (z_given_t is not None and ly.has_z) else None
            z = _layer_forward(ly, t, a_1 if k == 0 else ly.b_half, z_below, zg, self.slope,
                               self.net.gating)
            h = ly.R[t + 1, :, :ly.H]
            if k + 1 < len(layers):                              # z_t^l h_t^l, up
                above = layers[k + 1]
                np.multiply(z, h, out=above.R[t, :, above.bu])
            if k > 0:                                            # z_t^{l-1} h_t^l, down, at t+1
                below = layers[k - 1]
                np.multiply(below.Z[t + 1], h, out=below.R[t + 1, :, below.td])
            z_below = z
        self.t += 1
        return (tuple(ly.R[t + 1, :, :ly.H] for ly in layers),
                tuple(ly.Z[t + 1] for ly in layers))

    def outputs(self):
        """(h tuple (T, B, H_l), z tuple (T, B, 1), final (h, m, z) tuples) of the steps taken."""
        T, layers = self.t, self.layers
        h_seq = tuple(np.ascontiguousarray(ly.R[1:T + 1, :, :ly.H]) for ly in layers)
        z_seq = tuple(ly.Z[1:T + 1].copy() for ly in layers)
        final = (tuple(h[-1].copy() for h in h_seq), tuple(ly.M[T].copy() for ly in layers),
                 tuple(z[-1].copy() for z in z_seq))
        return h_seq, z_seq, final

    def cache(self, z_given=False, views=False):
        """sequence_forward's cache over the steps taken (views of the arrays, no copy);
        cache["steps"] (the per-step StepViews that notebooks read) only with views=True."""
        T = self.t
        if T == 0:
            raise ValueError("cache: expected at least one step, got none")
        layers = [ly.first(T) for ly in self.layers]
        cache = {"layers": layers, "x": self.x[:T], "slope": self.slope, "z_given": z_given,
                 "T": T, "B": self.B}
        if views:
            cache["steps"] = [tuple(StepView(ly.Z[t], ly.ZU[t], ly.ZC[t],
                                             ly.Y[t, :, ly.sl["z"]] if ly.has_z else None,
                                             self.slope) for ly in layers)
                              for t in range(T)]
        return cache


def sequence_forward(net, x, state0, slope, z_given):
    """Eqs. (6)-(10) over x (T, B, D) from state0 (an M3State); z_given None or a tuple over
    layers of (T, B, 1). Returns (h tuple (T, B, H_l), z tuple (T, B, 1), final (h, m, z) tuples,
    cache)."""
    T, B, D = x.shape
    rec = SequenceRecorder(net, T, B, state0, slope, np.result_type(x, net.params["W1"]))
    rec.x[...] = x
    A = x.reshape(T * B, D) @ rec.W1          # layer 1's bottom-up term for all steps at once
    A += rec.b1
    A[:, :3 * rec.H1] *= 0.5
    A = A.reshape(T, B, -1)
    for t in range(T):
        rec.advance(A[t], None if z_given is None else tuple(zg[t] for zg in z_given))
    return (*rec.outputs(), rec.cache(z_given is not None, views=True))


def _factors(ly, ts, z_below, slope, z_free, with_below):
    """The backward factors of one layer for the steps ts (a slice), a dict of (len, B, .) arrays
    from m3lstm_step's lines: da_o = dh K_o, dm = dm_next + dh C, da_f, da_i, ds_g = dm (K_f, K_i,
    K_g), dm_prev = dm K_m, ds_z = dz D_z (only with an indicator), and P (len, B, 1 or 2, 2H)
    with [dz_prev, dz_below] (selector part) = P [dm | dh]."""
    H, sl, p = ly.H, ly.sl, ly.p
    f, i, o, g = (ly.Y[ts, :, sl[c]] for c in ("f", "i", "o", "g"))
    m_prev, tanh_m, ig = ly.M[:-1][ts], ly.TM[ts], ly.IG[ts]
    h_prev, zF, zU, zC = ly.R[:-1][ts, :, :H], ly.Z[:-1][ts], ly.ZU[ts], ly.ZC[ts]
    zFU = zF + zU
    K = {"o": (1.0 - zC) * tanh_m * o * (1.0 - o),
         "f": zU * m_prev * f * (1.0 - f),
         "i": zFU * g * i * (1.0 - i),
         "g": zFU * i * (1.0 - g * g)}
    K["C"] = (1.0 - zC) * o * (1.0 - tanh_m * tanh_m)
    K["Km"] = zU * f + zC
    if "p_f" in p:
        K["C"] += K["o"] * p["p_o"]
        K["Km"] += K["f"] * p["p_f"] + K["i"] * p["p_i"]
    fm_ig = f * m_prev + ig
    q = h_prev - o * tanh_m
    rows = 2 if with_below else 1
    K["P"] = P = np.empty(zF.shape[:2] + (rows, 2 * H), ly.Y.dtype)
    # dz_prev = dzF - dzU z_below - dzC (1 - z_below); dz_below = (dzU - dzC)(1 - z_prev), with
    # dzF = sum dm ig, dzU = sum dm (f m_prev + ig), dzC = sum dm m_prev + sum dh q
    P[:, :, 0, :H] = ig - z_below * fm_ig - (1.0 - z_below) * m_prev
    P[:, :, 0, H:] = -(1.0 - z_below) * q
    if with_below:
        P[:, :, 1, :H] = (1.0 - zF) * (fm_ig - m_prev)
        P[:, :, 1, H:] = -(1.0 - zF) * q
    if ly.has_z:                  # ds_z = dz D_z: the straight-through rule with dz = 1
        K["Dz"] = np.zeros_like(zF)
        if z_free:
            K["Dz"][...] = straight_through_backward(np.ones_like(zF), ly.Y[ts, :, sl["z"]],
                                                     slope)
    return K


def _layer_backward(ly, t, fac, j, dH, dM, dZ, dS, dR, G, zz):
    """One backward step of one layer at step t, whose factors are fac[...][j]. dH, dM, dZ hold
    the total gradients on h_t, m_t, z_t (dout added); they are overwritten with those on h_{t-1},
    m_{t-1}, z_{t-1} (selector and recurrent parts). Returns (e_td, e_bu) for the neighbours."""
    H = ly.H
    dm, dh = G[:, :H], G[:, H:]
    dh[...] = dH
    np.multiply(dh, fac["C"][j], out=dm)
    dm += dM
    ds = dS[t]
    np.multiply(dm, fac["f"][j], out=ds[:, :H])
    np.multiply(dm, fac["i"][j], out=ds[:, H:2 * H])
    np.multiply(dh, fac["o"][j], out=ds[:, 2 * H:3 * H])
    np.multiply(dm, fac["g"][j], out=ds[:, 3 * H:4 * H])
    if ly.has_z:
        np.multiply(dZ, fac["Dz"][j], out=ds[:, 4 * H:])
    np.matmul(fac["P"][j], G[:, :, None], out=zz)          # selector parts of dz_prev, dz_below
    np.multiply(dm, fac["Km"][j], out=dM)                   # dm_{t-1}
    np.matmul(ds, ly.V.T, out=dR)
    np.multiply(dh, ly.ZC[t], out=dH)
    dH += dR[:, :H]                                       # dh_{t-1} = dh zC + ds U^T
    dZ[...] = zz[:, 0]
    return dR[:, ly.td], dR[:, ly.bu]


def sequence_backward(net, dh_out, dz_out, dfinal, cache):
    """BPTT over the cache of sequence_forward. dh_out, dz_out: lists over layers of (T, B, .)
    arrays or None; dfinal: lists (h, m, z) over layers of (B, .) arrays or None.
    Returns (dx (T, B, D), dstate0 (h, m, z) lists, dz_given list or None, grads)."""
    layers, x, T, B = cache["layers"], cache["x"], cache["T"], cache["B"]
    L, dt = len(layers), layers[0].Y.dtype
    ones = np.ones((T, B, 1), dt)
    block = max(1, FACTOR_BLOCK // (B * max(ly.H for ly in layers)))
    dH = [np.zeros((B, ly.H), dt) if d is None else np.array(d, dt)
          for ly, d in zip(layers, dfinal[0])]
    dM = [np.zeros((B, ly.H), dt) if d is None else np.array(d, dt)
          for ly, d in zip(layers, dfinal[1])]
    dZ = [np.zeros((B, 1), dt) if d is None else np.array(d, dt) for d in dfinal[2]]
    dS = [np.empty(ly.Y.shape, dt) for ly in layers]
    dR = [np.empty(ly.R.shape[1:], dt) for ly in layers]
    G = [np.empty((B, 2 * ly.H), dt) for ly in layers]
    zz = [np.empty((B, 2 if k else 1, 1), dt) for k in range(L)]
    dz_given = [np.zeros((T, B, 1), dt) for _ in layers] if cache["z_given"] else None
    for t in reversed(range(T)):
        j = t % block                     # the factors of steps [t - j, t - j + block) at once
        if t == T - 1 or j == block - 1:
            ts = slice(t - j, t + 1)
            facs = [_factors(ly, ts, layers[k - 1].Z[1:][ts] if k else ones[ts],
                             cache["slope"], not cache["z_given"], k > 0)
                    for k, ly in enumerate(layers)]
        for k in reversed(range(L)):
            ly = layers[k]
            if dh_out[k] is not None:
                dH[k] += dh_out[k][t]
            if dz_out[k] is not None:
                dZ[k] += dz_out[k][t]
            if dz_given is not None and ly.has_z:
                dz_given[k][t] = dZ[k]
            e_td, e_bu = _layer_backward(ly, t, facs[k], j, dH[k], dM[k], dZ[k], dS[k], dR[k],
                                         G[k], zz[k])
            if ly.Ha:                                    # into h_{t-1}^{l+1} and z_{t-1}^l
                dH[k + 1] += ly.Z[t] * e_td
                dZ[k] += _rowdot(layers[k + 1].R[t, :, :ly.Ha], e_td)
            if k > 0:                                    # into h_t^{l-1} and z_t^{l-1}
                below = layers[k - 1]
                dH[k - 1] += below.Z[t + 1] * e_bu
                dZ[k - 1] += zz[k][:, 1]
                dZ[k - 1] += _rowdot(below.R[t + 1, :, :ly.Hb], e_bu)
    grads = {}
    for k, ly in enumerate(layers):
        l, dS2 = k + 1, dS[k].reshape(T * B, -1)
        dV = ly.R[:T].reshape(T * B, -1).T @ dS2
        grads[f"U{l}"], grads[f"b{l}"] = dV[:ly.H], dS2.sum(axis=0)
        if ly.Ha:
            grads[f"U_td{l}"] = dV[ly.td]
        grads[f"W{l}"] = dV[ly.bu] if k else x.reshape(T * B, -1).T @ dS2
        if "p_f" in ly.p:
            sl = ly.sl
            grads[f"p_f{l}"] = np.sum(dS[k][:, :, sl["f"]] * ly.M[:-1], axis=(0, 1))
            grads[f"p_i{l}"] = np.sum(dS[k][:, :, sl["i"]] * ly.M[:-1], axis=(0, 1))
            grads[f"p_o{l}"] = np.sum(dS[k][:, :, sl["o"]] * ly.M[1:], axis=(0, 1))
    dx = (dS[0].reshape(T * B, -1) @ layers[0].p["W"].T).reshape(x.shape)
    return dx, (dH, dM, dZ), dz_given, grads
