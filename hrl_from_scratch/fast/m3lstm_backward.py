"""The backward pass (BPTT) of FastM3LSTM (fast/m3lstm.py) over the cache of
fast/m3lstm_forward.py. fast/m3lstm.py says what this optimises and why it equals the reference.

The factors of rnn/m3lstm_step.layer_step_backward that do not depend on the upstream gradients
are computed for many steps at once (_factors: the whole sequence at small sizes, blocks of a few
steps at large ones, so that they stay in the processor's cache), so that a backward step of
layer l is
    dm = dm_{t+1} + dh C;  ds = [dm K_f | dm K_i | dh K_o | dm K_g | dz D_z]
    dz_{t-1}^l, dz_t^{l-1} += row sums of [dm | dh] P (the selectors' part)
    dr = ds V^T = [dh_{t-1} part | e_td | e_bu]                                 one product
    dh_{t-1}^l = dh zC + dr_rec;  dh_{t-1}^{l+1} += z_{t-1}^l e_td;  dh_t^{l-1} += z_t^{l-1} e_bu
    dz_{t-1}^l += sum h_{t-1}^{l+1} e_td;  dz_t^{l-1} += sum h_t^{l-1} e_bu
(the last two are sum ds (h U_td) and sum ds (h W) of the step functions, with the ungated
products moved to the other side). The weight gradients are one product each after the loop, from
the stored r_t^l and ds_t^l of all T B rows: dV^l = R^T dS (split into dU, dU_td, dW), db = sum dS,
dW^1 = X^T dS^1 and dx = dS^1 W^1^T.
"""

import numpy as np

from hrl_from_scratch.rnn.slope import straight_through_backward

# backward computes its step-independent factors for blocks of steps of about this many entries
# per (B, H) array (the whole sequence at 5 units; a few steps at 128, so that they stay in cache)
FACTOR_BLOCK = 32768


def _rowdot(a, b):
    """sum(a * b, axis=1, keepdims=True) for (B, n) arrays, as B dot products (np.matmul of
    (B, 1, n) by (B, n, 1)): one pass and no (B, n) temporary, where np.sum(a * b) makes two."""
    return np.matmul(a[:, None, :], b[:, :, None])[:, 0]


def _factors(ly, ts, z_below, slope, z_free, with_below):
    """The backward factors of one layer for the steps ts (a slice), a dict of (len, B, .) arrays
    from m3lstm_step's lines: da_o = dh K_o, dm = dm_next + dh C, da_f, da_i, ds_g = dm (K_f, K_i,
    K_g), dm_prev = dm K_m, ds_z = dz D_z (only with an indicator), and P (len, B, 1 or 2, 2H)
    with [dz_prev, dz_below] (selector part) = P [dm | dh]."""
    H, sl, p = ly.H, ly.sl, ly.p
    f, i, o, g = (ly.Y[ts, :, sl[c]] for c in ("f", "i", "o", "g"))
    m_prev, tanh_m, ig = ly.M[:-1][ts], ly.TM[ts], ly.IG[ts]
    h_prev, zF, zU, zC = ly.R[:-1][ts, :, ly.rec], ly.Z[:-1][ts], ly.ZU[ts], ly.ZC[ts]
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
    H, sl = ly.H, ly.sl
    dm, dh = G[:, :H], G[:, H:]                             # G = [dm | dh]
    dh[...] = dH
    np.multiply(dh, fac["C"][j], out=dm)
    dm += dM
    ds = dS[t]
    np.multiply(dm, fac["f"][j], out=ds[:, sl["f"]])
    np.multiply(dm, fac["i"][j], out=ds[:, sl["i"]])
    np.multiply(dh, fac["o"][j], out=ds[:, sl["o"]])
    np.multiply(dm, fac["g"][j], out=ds[:, sl["g"]])
    if ly.has_z:
        np.multiply(dZ, fac["Dz"][j], out=ds[:, sl["z"]])
    np.matmul(fac["P"][j], G[:, :, None], out=zz)          # selector parts of dz_prev, dz_below
    np.multiply(dm, fac["Km"][j], out=dM)                   # dm_{t-1}
    np.matmul(ds, ly.V.T, out=dR)
    np.multiply(dh, ly.ZC[t], out=dH)
    dH += dR[:, ly.rec]                                   # dh_{t-1} = dh zC + ds U^T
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
        grads[f"U{l}"], grads[f"b{l}"] = dV[ly.rec], dS2.sum(axis=0)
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
