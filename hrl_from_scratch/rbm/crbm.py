"""The conditional RBM of Fig. 1/2 (Taylor, Hinton & Roweis 2006).

The visible frame v_t (D,) and binary hidden units h_t (H,) form an RBM whose biases depend on
the history u_t, the n previous visible frames stacked into one vector (n D,):
    a_hat = a + u A        (A: past visible -> visible, autoregressive, (n D, D))
    b_hat = b + u B        (B: past visible -> hidden, (n D, H))
    E(v, h | u) = (visible term with a_hat) - b_hat.h - v W h
where the visible term is 1/2 ||v - a_hat||^2 for Gaussian units and -a_hat.v for Bernoulli and
softmax units (units.py). Gaussian visibles are standardised and have unit variance.

Units presented to the hidden layer (Sec. 3.2: "the hidden layer is presented with the policy
ID, and reward signals R"): `hidden_side` names groups of the layout (a label, the reward) that
sit beside the hidden units instead of in the visible layer. They are clamped in training like
the visible units, receive the history like them (their rows of A and a), but, being in the
hidden layer, connect to the visible units y, not to h: with x the visible groups and y the
hidden-side groups,
    E(x, y, h | u) = -a_hat.[x, y] - b_hat.h - x W_x h - x V y
so W's rows for y are held at zero (the mask w_mask) and V (n_x, n_y) is the new weight. h is
still summed out exactly; x and y are no longer independent given h, so Gibbs sampling and
log Z over h are refused for such a CRBM: it is trained and read by enumeration
(crbm_exact.py, clamped.exact_clamped).

History layout, chosen once: NEWEST FIRST, u_t = [v_{t-1}, v_{t-2}, ..., v_{t-n}] (as in
Taylor's Theano code; his Matlab code is oldest first). Frames before the start of a sequence
are zero vectors when padding is asked for. Rows are batch entries: W h is `h @ W.T` here.
"""

from typing import NamedTuple

import numpy as np

from hrl_from_scratch.core.functional import sigmoid, softmax, softplus
from hrl_from_scratch.core.module import Module
from hrl_from_scratch.core.validate import (
    check_array,
    check_float,
    check_grad,
    check_int,
    check_rng,
)
from hrl_from_scratch.rbm.exact import MAX_ENUMERATED, binary_states
from hrl_from_scratch.rbm.units import Layout


def history_windows(seq, n, pad=True):
    """Split a sequence (T, B, D) into frames v and histories u (newest first).

    pad=True: v is the whole sequence (T, B, D) and frames before t = 0 are zeros.
    pad=False: v is seq[n:] (T - n, B, D), every history made of real frames; needs T > n.
    Returns (v, u) with u of shape (len(v), B, n D).
    """
    seq = check_array("seq", seq, ndim=3)
    T, B, D = seq.shape
    n = check_int("n", n, low=1)
    if not pad and n >= T:
        raise ValueError(f"n: expected a history shorter than the sequence (n < T = {T}), got {n}")
    padded = np.concatenate([np.zeros((n, B, D)), seq], axis=0)
    u = np.concatenate([padded[n - k: n - k + T] for k in range(1, n + 1)], axis=2)
    return (seq, u) if pad else (seq[n:], u[n:])


class CRBMCache(NamedTuple):
    v: np.ndarray
    u: np.ndarray
    p_h: np.ndarray


class CRBM(Module):
    """Conditional RBM with params W (D, H), A (n D, D), B (n D, H), a (D,), b (H,)."""

    def __init__(self, layout, n_hidden, order, rng, scale=0.01, hidden_bias=0.0,
                 hidden_side=()):
        super().__init__()
        if not isinstance(layout, Layout):
            raise ValueError(f"layout: expected a Layout, got {type(layout).__name__}")
        H = check_int("n_hidden", n_hidden, low=1)
        self.order = check_int("order", order, low=1)
        check_rng("rng", rng)
        check_float("scale", scale, low=0.0)
        D = layout.size
        self.layout = layout
        self.params = {"W": rng.normal(0.0, scale, (D, H)),
                       "A": rng.normal(0.0, scale, (self.order * D, D)),
                       "B": rng.normal(0.0, scale, (self.order * D, H)),
                       "a": np.zeros(D), "b": np.full(H, float(hidden_bias))}
        self.hidden_side = tuple(hidden_side)
        side = np.zeros(D, dtype=bool)
        for name in self.hidden_side:
            side[layout.slices[layout.group(name).name]] = True
        if self.hidden_side and (side.all() or layout.gaussian[side].any()):
            raise ValueError(f"hidden_side: expected discrete groups leaving a visible group, "
                             f"got {hidden_side!r} of {layout}")
        self.y_units, self.x_units = np.flatnonzero(side), np.flatnonzero(~side)
        self.w_mask = (~side).astype(np.float64)[:, None]        # (D, 1): 0 on y's rows
        if self.hidden_side:
            self.params["W"] *= self.w_mask
            self.params["V"] = rng.normal(0.0, scale, (len(self.x_units), len(self.y_units)))

    def weights(self):
        """W as the energy uses it: its rows for hidden-side units masked to zero."""
        return self.params["W"] * self.w_mask if self.hidden_side else self.params["W"]

    def lateral(self, v):
        """x V y of every row, the hidden-side units' coupling to the visible ones (0 if none)."""
        if not self.hidden_side:
            return 0.0
        return np.sum((v[..., self.x_units] @ self.params["V"]) * v[..., self.y_units], axis=-1)

    def _refuse_gibbs(self, what):
        if self.hidden_side:
            raise ValueError(f"{what}: this CRBM has hidden-side units {self.hidden_side}, which "
                             f"couple to the visible units; use exact enumeration instead")

    @property
    def n_visible(self):
        return self.params["W"].shape[0]

    @property
    def n_hidden(self):
        return self.params["W"].shape[1]

    def _vu(self, v, u):
        v = check_array("v", v, shape=(None, self.n_visible))
        u = check_array("u", u, shape=(v.shape[0], self.order * self.n_visible))
        return v, u

    def dynamic_biases(self, u):
        """a_hat = a + u A and b_hat = b + u B: the history's effect on every unit's bias."""
        u = check_array("u", u, shape=(None, self.order * self.n_visible))
        return self.params["a"] + u @ self.params["A"], self.params["b"] + u @ self.params["B"]

    def energy(self, v, h, u):
        """E(v, h | u) = (visible term with a_hat) - b_hat.h - v W h, (B,)."""
        v, u = self._vu(v, u)
        h = check_array("h", h, shape=(v.shape[0], self.n_hidden))
        a_hat, b_hat = self.dynamic_biases(u)
        return (self.layout.energy_term(v, a_hat) - np.sum(b_hat * h, axis=1)
                - np.sum((v @ self.weights()) * h, axis=1) - self.lateral(v))

    def free_energy(self, v, u, hidden_field=None):
        """Eq. (5) for the CRBM:
        F(v | u) = (visible term with a_hat) - sum_j softplus(b_hat_j + (v W)_j) [- x V y].

        hidden_field: optional extra input (B, H) to the hidden units (top-down from a layer
        above).
        """
        v, u = self._vu(v, u)
        a_hat, b_hat = self.dynamic_biases(u)
        x = b_hat + v @ self.weights() + (0.0 if hidden_field is None else hidden_field)
        return self.layout.energy_term(v, a_hat) - np.sum(softplus(x), axis=1) - self.lateral(v)

    def p_h(self, v, u, hidden_field=None):
        """p(h_j = 1 | v, u) = sigm(b_hat_j + (v W)_j)."""
        v, u = self._vu(v, u)
        _, b_hat = self.dynamic_biases(u)
        return sigmoid(b_hat + v @ self.weights()
                       + (0.0 if hidden_field is None else hidden_field))

    def visible_input(self, h, u):
        """a_hat + W h, the total input of every visible unit."""
        self._refuse_gibbs("visible_input")
        a_hat, _ = self.dynamic_biases(u)
        h = check_array("h", h, shape=(a_hat.shape[0], self.n_hidden))
        return a_hat + h @ self.params["W"].T

    def p_v_mean(self, h, u):
        """E[v | h, u], group by group (N(a_hat + W h, 1) for Gaussian units)."""
        return self.layout.mean(self.visible_input(h, u))

    def reconstruct(self, h, u, rng):
        """A draw of the discrete visible groups, and the noise-free mean for Gaussian units."""
        x = self.visible_input(h, u)
        return np.where(self.layout.gaussian, x, self.layout.sample(x, check_rng("rng", rng)))

    def forward(self, v, u):
        """Free energy F(v | u) of every row: (F (B,), cache). v and u are copied in (cast to
        the parameters' dtype), so that the cache holds no array of the caller's."""
        v, u = self._vu(v, u)
        v, u = (np.array(a, self.params["W"].dtype) for a in (v, u))
        return self.free_energy(v, u), CRBMCache(v, u, self.p_h(v, u))

    def backward(self, dF, cache):
        """dF (B,) -> ((dv, du), grads for W, A, B, a, b)."""
        v, u, p_h = cache
        dF = check_grad("dF", dF, (v.shape[0],), self.params["W"].dtype)
        a_hat, _ = self.dynamic_biases(u)
        da_hat, dv_bias = self.layout.energy_term_grad(v, a_hat)
        da_hat = dF[:, None] * da_hat
        db_hat = -dF[:, None] * p_h
        W = self.weights()
        grads = {"W": v.T @ db_hat, "A": u.T @ da_hat, "B": u.T @ db_hat,
                 "a": da_hat.sum(axis=0), "b": db_hat.sum(axis=0)}
        dv = dF[:, None] * dv_bias + db_hat @ W.T
        if self.hidden_side:          # d(-x V y): -y V^T on x, -x V on y
            xs, ys, V = v[:, self.x_units], v[:, self.y_units], self.params["V"]
            grads["W"] = grads["W"] * self.w_mask
            grads["V"] = -xs.T @ (dF[:, None] * ys)
            dv[:, self.x_units] -= dF[:, None] * (ys @ V.T)
            dv[:, self.y_units] -= dF[:, None] * (xs @ V)
        du = da_hat @ self.params["A"].T + db_hat @ self.params["B"].T
        return (dv, du), grads

    def log_z(self, u):
        """Exact log Z(u) for every history row, by enumerating the 2^H hidden states:
        log Z(u) = logsumexp_h [ b_hat.h + log sum_v exp(v.(W h) - visible term) ];
        for Gaussian units (D/2) log 2 pi + logsumexp_h [ b_hat.h + a_hat.W h + 1/2 ||W h||^2 ]."""
        check_int("n_hidden", self.n_hidden, high=MAX_ENUMERATED)
        self._refuse_gibbs("log_z")
        a_hat, b_hat = self.dynamic_biases(u)
        hs = binary_states(self.n_hidden)                              # (S, H)
        x = a_hat[:, None, :] + (hs @ self.params["W"].T)[None]        # (B, S, D)
        terms = b_hat @ hs.T + self.layout.log_sum_visible(x, a_hat[:, None, :])
        m = terms.max(axis=1, keepdims=True)
        return (m + np.log(np.exp(terms - m).sum(axis=1, keepdims=True)))[:, 0]

    def log_likelihood(self, v, u):
        """Eq. (4), conditional form: log P(v | u) = -F(v | u) - log sum_v' exp(-F(v' | u)), with
        log Z(u) the log of that denominator, for every row (a density for Gaussian units)."""
        return -self.free_energy(v, u) - self.log_z(u)

    def hidden_posterior_over_states(self, v, u):
        """p(h | v, u) of every hidden state (enumerated): a product of independent Bernoullis."""
        hs = binary_states(self.n_hidden)
        p = self.p_h(v, u)
        return np.exp(hs @ np.log(p.T) + (1 - hs) @ np.log1p(-p.T)).T

    def softmax_group(self, name, x):
        """softmax over the units of group `name` of a total input x."""
        return softmax(x[:, self.layout.slices[name]])
