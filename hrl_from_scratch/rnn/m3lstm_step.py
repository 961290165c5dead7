"""One layer, one step of the M3LSTM (Eqs. 6-10): forward and its hand-written backward.

Shapes: batch rows, so the dissertation's `U h` for one column vector is `h @ U` here, with
h (B, H) and U (H, n). The pre-activation s has n = 4H + 1 columns, sliced in the order of Eq. (9):
f | i | o | g | z by rnn.lstm.gate_slice (a top layer without an indicator has only 4H columns).

The three operations of Eq. (7) are written once, as a product form whose selectors are
    flush  zF = z_{t-1}^l,  update  zU = (1 - z_{t-1}^l) z_t^{l-1},
    copy   zC = (1 - z_{t-1}^l)(1 - z_t^{l-1}).
With binary z exactly one selector is 1 and the product form is Eq. (7) case by case; with soft
z in [0, 1] it blends the three, and it is a polynomial in z, hence differentiable. The gradient
reaches z through the selectors and through the gated top-down and bottom-up terms of Eq. (10).
"""

from typing import NamedTuple

import numpy as np

from hrl_from_scratch.core.functional import sigmoid_into, tanh_into
from hrl_from_scratch.rnn.lstm import gate_slice
from hrl_from_scratch.rnn.slope import indicator, straight_through_backward


class StepCache(NamedTuple):
    """Everything layer_step_backward needs; arrays are (B, .) and never written to."""

    h_prev: np.ndarray
    m_prev: np.ndarray
    z_prev: np.ndarray
    h_below: np.ndarray
    z_below: np.ndarray
    h_above_prev: np.ndarray | None
    td: np.ndarray | None
    bu: np.ndarray
    s_z: np.ndarray | None
    f: np.ndarray
    i: np.ndarray
    o: np.ndarray
    g: np.ndarray
    m: np.ndarray
    tanh_m: np.ndarray
    zF: np.ndarray
    zU: np.ndarray
    zC: np.ndarray
    slope: float
    z_free: bool  # True when z came from s_z (not given), so gradient flows into s_z


def _sigm(a):
    """sigm(a) into a new array (functional.sigmoid_into; inside np.errstate(over="ignore"))."""
    return sigmoid_into(a, np.empty(a.shape, a.dtype))


def _tanh(a):
    """tanh(a) into a new array (core/functional.tanh_into; inside np.errstate(over="ignore"))."""
    return tanh_into(a, np.empty(a.shape, a.dtype))


def pre_activation(p, h_prev, h_above_prev, z_prev, h_below, z_below):
    """Eq. (10): s_rec = U h_{t-1}^l; s_td = z_{t-1}^l U_td h_{t-1}^{l+1};
    s_bu = z_t^{l-1} W h_t^{l-1}.

    Returns s = s_rec + s_td + s_bu + b (the argument of Eq. 9) and the ungated products
    td = h_{t-1}^{l+1} U_td (None on the top layer, which has no layer above) and bu = h_t^{l-1} W,
    which backward needs for the gradient of the gating indicators.

    Departure: the text writes the recurrent weights as U_t^l; read as U^l, one matrix shared by
    every step (as the other weights of Eq. 10 and every LSTM), since a matrix per time step could
    not run on episodes longer than those trained on.
    """
    bu = h_below @ p["W"]
    s = h_prev @ p["U"] + z_below * bu + p["b"]
    td = None
    if h_above_prev is not None:
        td = h_above_prev @ p["U_td"]
        s = s + z_prev * td
    return s, td, bu


def gates(s, m_prev, p, H, slope, gating):
    """Eq. (9): (f, i, o, g, z) = (sigm, sigm, sigm, tanh, hard_sigm)(s_rec + s_td + s_bu + b).

    Returns f, i, the output gate's pre-activation a_o, g, s_z and z (s_z, z are None when the
    layer has no indicator). The output gate's sigmoid is applied in hidden_update, because its
    optional peephole reads the new cell m_t (peepholes p_f, p_i read m_{t-1}).
    z is hard_sigm(s_z; slope) itself for gating "soft", and that value thresholded at 0.5 for
    "discrete". Runs inside np.errstate(over="ignore") (layer_step_forward's), as does
    hidden_update: see core/functional.sigmoid_into.
    """
    a_f, a_i = s[:, gate_slice("f", H)], s[:, gate_slice("i", H)]
    if "p_f" in p:
        a_f = a_f + p["p_f"] * m_prev
        a_i = a_i + p["p_i"] * m_prev
    f, i, g = _sigm(a_f), _sigm(a_i), _tanh(s[:, gate_slice("g", H)])
    s_z = z = None
    if s.shape[1] > gate_slice("g", H).stop:            # the layer has an indicator column
        s_z = s[:, gate_slice("z", H)]
        z = indicator(s_z, slope, gating)[1]
    return f, i, s[:, gate_slice("o", H)], g, s_z, z


def selectors(z_prev, z_below):
    """The product-form weights of flush, update and copy: (zF, zU, zC), each (B, 1), sum 1."""
    zF = z_prev
    zU = (1.0 - z_prev) * z_below
    zC = (1.0 - z_prev) * (1.0 - z_below)
    return zF, zU, zC


def cell_update(f, i, g, m_prev, zF, zU, zC):
    """Eq. (7): m_t = f*m_{t-1} + i*g (update) | m_{t-1} (copy) | i*g (flush), as one product:
    m_t = zF (i g) + zU (f m_{t-1} + i g) + zC m_{t-1}.

    Departure: the text states only the binary cases; for the soft ("gradual") indicators of its
    taxi experiment the product form is the natural reading, and it blends the three cases.
    """
    ig = i * g
    return zF * ig + zU * (f * m_prev + ig) + zC * m_prev


def hidden_update(a_o, m, h_prev, zC, p):
    """Eq. (8): h_t = h_{t-1} (copy) | o * tanh(m_t) (else),
    as h_t = (1 - zC) o tanh(m_t) + zC h_{t-1}.

    o = sigm(a_o + p_o * m_t) (the peephole term only with peepholes). Returns h, o, tanh(m).
    """
    if "p_o" in p:
        a_o = a_o + p["p_o"] * m
    o, tanh_m = _sigm(a_o), _tanh(m)
    return (1.0 - zC) * o * tanh_m + zC * h_prev, o, tanh_m


def layer_step_forward(p, H, h_prev, m_prev, z_prev, h_below, z_below, h_above_prev,
                       slope, gating, z_given=None):
    """Eq. (6): h_t^l, m_t^l, z_t^l = F^l(m_{t-1}^l, h_{t-1}^l, h_t^{l-1}, h_{t-1}^{l+1},
    z_{t-1}^l, z_t^{l-1}).

    Composes Eqs. (10), (9), (7) and (8) for one layer. z_given (B, 1), when not None, replaces
    the computed indicator (z frozen: used by gradient checks of the discrete cell and by tests).
    A layer without an indicator (the top layer with top_indicator=False) returns z = 0.
    Returns (h, m, z, cache).
    """
    s, td, bu = pre_activation(p, h_prev, h_above_prev, z_prev, h_below, z_below)
    with np.errstate(over="ignore"):   # sigm and tanh from exp: overflow to inf is the exact limit
        f, i, a_o, g, s_z, z = gates(s, m_prev, p, H, slope, gating)
        if z is None:
            z = np.zeros_like(z_prev)
        z_free = s_z is not None and z_given is None
        if z_given is not None:
            z = z_given
        zF, zU, zC = selectors(z_prev, z_below)
        m = cell_update(f, i, g, m_prev, zF, zU, zC)
        h, o, tanh_m = hidden_update(a_o, m, h_prev, zC, p)
    cache = StepCache(h_prev, m_prev, z_prev, h_below, z_below, h_above_prev, td, bu, s_z,
                      f, i, o, g, m, tanh_m, zF, zU, zC, slope, z_free)
    return h, m, z, cache


def layer_step_backward(p, dh, dm_next, dz, cache):
    """Backward of layer_step_forward for the total gradients dh, dm (from step t+1), dz
    on its outputs.

    Returns dict with dh_prev, dm_prev, dz_prev, dh_below, dz_below, dh_above_prev (None on
    the top layer), and grads keyed like p. The indicator's gradient goes through
    straight_through_backward (exact in soft mode, the straight-through estimator in discrete
    mode); a given (frozen) z receives dz but passes nothing to s_z.
    Departure: the text names the straight-through estimator "as suggested by Hinton" (identity);
    this uses the HM-LSTM's variant, identity through the step and then the hard sigmoid's
    derivative a/2 inside |s_z| < 1/a, so annealing the slope a also sharpens the gradient.
    """
    c = cache
    ds_o_tanh = dh * (1.0 - c.zC)
    da_o = ds_o_tanh * c.tanh_m * c.o * (1.0 - c.o)
    dm = dm_next + ds_o_tanh * c.o * (1.0 - c.tanh_m ** 2)
    if "p_o" in p:
        dm = dm + da_o * p["p_o"]
    ig = c.i * c.g
    dzF = np.sum(dm * ig, axis=1, keepdims=True)
    dzU = np.sum(dm * (c.f * c.m_prev + ig), axis=1, keepdims=True)
    dzC = (np.sum(dm * c.m_prev, axis=1, keepdims=True)
           + np.sum(dh * (c.h_prev - c.o * c.tanh_m), axis=1, keepdims=True))
    dig = dm * (c.zF + c.zU)
    da_f = dm * c.zU * c.m_prev * c.f * (1.0 - c.f)
    da_i = dig * c.g * c.i * (1.0 - c.i)
    ds_g = dig * c.i * (1.0 - c.g ** 2)
    dm_prev = dm * (c.zU * c.f + c.zC)
    if "p_f" in p:
        dm_prev = dm_prev + da_f * p["p_f"] + da_i * p["p_i"]
    parts = [da_f, da_i, da_o, ds_g]
    if c.s_z is not None:
        ds_z = straight_through_backward(dz, c.s_z, c.slope) if c.z_free else np.zeros_like(dz)
        parts.append(ds_z)
    ds = np.concatenate(parts, axis=1)
    # selectors: zF = z_prev, zU = (1 - z_prev) z_below, zC = (1 - z_prev)(1 - z_below)
    dz_prev = dzF - dzU * c.z_below - dzC * (1.0 - c.z_below)
    dz_below = (dzU - dzC) * (1.0 - c.z_prev) + np.sum(ds * c.bu, axis=1, keepdims=True)
    ds_bu = c.z_below * ds
    grads = {"W": c.h_below.T @ ds_bu, "U": c.h_prev.T @ ds, "b": ds.sum(axis=0)}
    out = {"dh_prev": dh * c.zC + ds @ p["U"].T, "dm_prev": dm_prev,
           "dh_below": ds_bu @ p["W"].T, "dz_below": dz_below, "dh_above_prev": None}
    if c.h_above_prev is not None:
        ds_td = c.z_prev * ds
        dz_prev = dz_prev + np.sum(ds * c.td, axis=1, keepdims=True)
        grads["U_td"] = c.h_above_prev.T @ ds_td
        out["dh_above_prev"] = ds_td @ p["U_td"].T
    if "p_f" in p:
        grads["p_f"] = np.sum(da_f * c.m_prev, axis=0)
        grads["p_i"] = np.sum(da_i * c.m_prev, axis=0)
        grads["p_o"] = np.sum(da_o * c.m, axis=0)
    out["dz_prev"] = dz_prev
    return out, grads
