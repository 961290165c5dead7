"""The forward pass of FastM3LSTM (fast/m3lstm.py): the M3LSTM's Eqs. (6)-(10) over a sequence
with the products that are not on the recurrence taken out of the time loop and the products
that are on it merged into one per layer and step. Shapes: batch rows, `h @ U` for the text's
`U h`; sequences time-major (T, B, .). fast/m3lstm.py says what this optimises and why it equals
the reference (rnn/m3lstm.py).

The gated inputs of layer l at step t are stacked side by side,
    r_t^l = [ h_{t-1}^l | z_{t-1}^l h_{t-1}^{l+1} | z_t^{l-1} h_t^{l-1} ]        (B, K_l)
(no top-down block on the top layer, no bottom-up block on layer 1), and so are its weights,
    V^l = [ U^l ; U_td^l ; W^l ]                                                (K_l, n_l),
so that Eq. (10) is one product per layer and step: s_t^l = r_t^l V^l + b^l. Layer 1's bottom-up
term is z^0 h^0 W^1 = x_t W^1 (z^0 = 1), which does not depend on the recurrence:
    A = X W^1 + b^1        all T steps as one (T B, D) x (D, n_1) product before the loop.
One np.tanh per step gives f, i, o and g: sigm(a) = (1 + tanh(a / 2)) / 2, with the f, i, o
columns of V, A and b halved once (exact: a power of two; the peepholes are halved too).
A caller that chooses each input from the last output (a rollout) steps the same loop with
SequenceRecorder (FastM3LSTM.recorder), whose cache the backward (fast/m3lstm_backward.py) takes
as it is.
"""

import copy
from typing import NamedTuple

import numpy as np

from hrl_from_scratch.rnn.lstm import GATES, gate_slice
from hrl_from_scratch.rnn.slope import indicator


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

    R (T+1, B, K): r_t in R[t], blocks rec | td | bu (R[t+1, :, rec] is h_t, so R[1:, :, rec] is
    the output);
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
        self.sl = {k: gate_slice(k, H) for k in GATES + ("z",)}
        self.fi, self.fio, self.fiog = (gate_slice("f", H, through=k) for k in ("i", "o", "g"))
        self.rec = slice(0, H)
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


def _halve_fio(a, H):
    """A copy of a (..., n) with the f, i, o columns halved."""
    a = np.array(a)
    a[..., gate_slice("f", H, through="o")] *= 0.5
    return a


def _layer_forward(ly, t, a_in, z_below, z_given, slope, gating):
    """Eqs. (10), (9), (7), (8) for one layer at step t; writes Y[t], M[t+1], TM[t], IG[t],
    Z[t+1], ZU[t], ZC[t] and h_t into R[t+1, :, rec]. a_in: A[t] (layer 1) or the halved bias.
    With zF + zU = 1 - zC the cell of Eq. (7) is m = (1 - zC) i g + (zU f + zC) m_prev."""
    tmp, sl = ly.tmp, ly.sl
    y = np.matmul(ly.R[t], ly.V_half, out=ly.Y[t])          # s / 2 in the f, i, o columns
    y += a_in
    f, i, o, g = y[:, sl["f"]], y[:, sl["i"]], y[:, sl["o"]], y[:, sl["g"]]
    m_prev, m, tanh_m, ig = ly.M[t], ly.M[t + 1], ly.TM[t], ly.IG[t]
    h_prev, h, z_prev, z = ly.R[t, :, ly.rec], ly.R[t + 1, :, ly.rec], ly.Z[t], ly.Z[t + 1]
    if ly.peepholes:
        f += ly.p_half["p_f"] * m_prev
        i += ly.p_half["p_i"] * m_prev
        sig = y[:, ly.fi]
        np.tanh(sig, out=sig)
        np.tanh(g, out=g)
    else:
        sig = y[:, ly.fio]
        np.tanh(y[:, ly.fiog], out=y[:, ly.fiog])
    sig += 1.0
    sig *= 0.5                                               # f, i (and o): (1 + tanh(a/2)) / 2
    if not ly.has_z:
        z[...] = 0.0
    else:
        z[...] = indicator(y[:, sl["z"]], slope, gating)[1] if z_given is None else z_given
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
        h, z = rec.step(x_t)            # tuples over layers of (B, H_l) and (B, 1), copies
        cache = rec.cache()             # for sequence_backward (FastM3LSTM.backward)

    step does not check x_t (FastM3LSTM.recorder checks B, state0 and slope once, as the
    reference's recorder does); it copies x_t into the recorder's own array.
    """

    def __init__(self, net, T_max, B, state0, slope, dt=np.float64):
        self.net, self.slope, self.T_max, self.B, self.t = net, slope, T_max, B, 0
        self.layers = [_Layer(net, k, T_max, B, dt) for k in range(net.L)]
        self.x = np.empty((T_max, B, net.input_size), dt)
        for k, ly in enumerate(self.layers):
            ly.R[0, :, ly.rec], ly.M[0], ly.Z[0] = state0.h[k], state0.m[k], state0.z[k]
            if ly.Ha:
                np.multiply(state0.z[k], state0.h[k + 1], out=ly.R[0, :, ly.td])
        self.one = np.ones((B, 1), dt)
        p1 = self.layers[0].p
        self.W1, self.b1, self.fio1 = p1["W"], p1["b"], self.layers[0].fio

    def step(self, x_t, z_given_t=None):
        """Layer 1's bottom-up input a = x_t W^1 + b^1 (f, i, o columns halved), then one step."""
        if self.t >= self.T_max:
            raise ValueError(f"step: expected at most T_max = {self.T_max} steps, got one more")
        a = self.x[self.t]
        a[...] = x_t
        a = a @ self.W1
        a += self.b1
        a[:, self.fio1] *= 0.5
        self.advance(a, z_given_t)
        t = self.t
        return (tuple(ly.R[t, :, ly.rec].copy() for ly in self.layers),
                tuple(ly.Z[t].copy() for ly in self.layers))

    def advance(self, a_1, z_given_t=None):
        """Step t of every layer, bottom to top, from layer 1's (halved) input a_1 (B, n_1);
        z_given_t: None or a tuple over layers of (B, 1). Writes h_t, z_t into the arrays."""
        t, layers = self.t, self.layers
        if t >= self.T_max:
            raise ValueError(f"step: expected at most T_max = {self.T_max} steps, got one more")
        z_below = self.one                                       # z_t^0 = 1
        for k, ly in enumerate(layers):
            zg = z_given_t[k] if (z_given_t is not None and ly.has_z) else None
            z = _layer_forward(ly, t, a_1 if k == 0 else ly.b_half, z_below, zg, self.slope,
                               self.net.gating)
            h = ly.R[t + 1, :, ly.rec]
            if k + 1 < len(layers):                              # z_t^l h_t^l, up
                above = layers[k + 1]
                np.multiply(z, h, out=above.R[t, :, above.bu])
            if k > 0:                                            # z_t^{l-1} h_t^l, down, at t+1
                below = layers[k - 1]
                np.multiply(below.Z[t + 1], h, out=below.R[t + 1, :, below.td])
            z_below = z
        self.t += 1

    def outputs(self):
        """(h tuple (T, B, H_l), z tuple (T, B, 1), final (h, m, z) tuples) of the steps taken."""
        T, layers = self.t, self.layers
        h_seq = tuple(ly.R[1:T + 1, :, ly.rec].copy() for ly in layers)   # copies, never views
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
    A[:, rec.fio1] *= 0.5
    A = A.reshape(T, B, -1)
    for t in range(T):
        rec.advance(A[t], None if z_given is None else tuple(zg[t] for zg in z_given))
    return (*rec.outputs(), rec.cache(z_given is not None, views=True))
