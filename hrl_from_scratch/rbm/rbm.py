"""The restricted Boltzmann machine: energy, free energy (Eq. 5), conditionals and Gibbs sampling.

Binary hidden units h (H,), visible units v (D,) of the kinds in units.py (Bernoulli or
unit-variance Gaussian, optionally softmax groups). Parameters, with the paper's symbols:
    W (D, H) visible-hidden weights, a (D,) visible biases, b (H,) hidden biases.
Energy (Bernoulli v):   E(v, h) = -a.v - b.h - v W h
Energy (Gaussian v):    E(v, h) = 1/2 ||v - a||^2 - b.h - v W h
Rows are batch entries: the dissertation's W h for one column vector is `h @ W.T` here.

As a Module, forward(v) returns the free energy F(v) of every row, and backward its gradient
with respect to v and to W, a, b; CD and the exact likelihood gradient are built from these.
"""

from typing import NamedTuple

import numpy as np

from hrl_from_scratch.core.functional import sigmoid, softplus
from hrl_from_scratch.core.module import Module
from hrl_from_scratch.core.validate import (
    check_array,
    check_choice,
    check_float,
    check_grad,
    check_input,
    check_int,
    check_rng,
)
from hrl_from_scratch.rbm.units import Group, Layout


class FreeEnergyCache(NamedTuple):
    v: np.ndarray
    p_h: np.ndarray


class RBM(Module):
    """RBM with binary hidden units; visible="bernoulli" or "gaussian", or an explicit layout."""

    def __init__(self, n_visible, n_hidden, rng, visible="bernoulli", layout=None, scale=0.01):
        super().__init__()
        D = check_int("n_visible", n_visible, low=1)
        H = check_int("n_hidden", n_hidden, low=1)
        check_rng("rng", rng)
        check_float("scale", scale, low=0.0)
        if layout is None:
            layout = Layout([Group("v", check_choice("visible", visible, ("bernoulli", "gaussian")),
                                   D)])
        if layout.size != D:
            raise ValueError(f"layout: expected {D} visible units, got a layout of {layout.size}")
        self.layout = layout
        # Hinton's practical guide: small random weights N(0, 0.01^2), zero biases
        self.params = {"W": rng.normal(0.0, scale, size=(D, H)),
                       "a": np.zeros(D), "b": np.zeros(H)}

    @property
    def n_visible(self):
        return self.params["W"].shape[0]

    @property
    def n_hidden(self):
        return self.params["W"].shape[1]

    def _v(self, v):
        return check_array("v", v, shape=(None, self.n_visible))

    def _h(self, h):
        return check_array("h", h, shape=(None, self.n_hidden))

    def init_visible_bias(self, data):
        """Hinton's guide: a_i = log(p_i / (1 - p_i)) for Bernoulli units, the mean for Gaussian."""
        data = self._v(data)
        p = np.clip(data.mean(axis=0), 1e-3, 1 - 1e-3)
        self.params["a"] = np.where(self.layout.gaussian, data.mean(axis=0), np.log(p / (1 - p)))
        return self

    def hidden_input(self, v):
        """b + v W: the input of every hidden unit, (B, H)."""
        return self.params["b"] + self._v(v) @ self.params["W"]

    def visible_input(self, h):
        """a + W h: the input of every visible unit, (B, D)."""
        return self.params["a"] + self._h(h) @ self.params["W"].T

    def p_h_given_v(self, v):
        """p(h_j = 1 | v) = sigm(b_j + (v W)_j); the hidden units are independent given v."""
        return sigmoid(self.hidden_input(v))

    def p_v_given_h(self, h):
        """E[v | h]: sigm(a + W h) for Bernoulli units, a + W h (unit variance) for Gaussian."""
        return self.layout.mean(self.visible_input(h))

    def sample_h(self, v, rng):
        p = self.p_h_given_v(v)
        return (check_rng("rng", rng).random(p.shape) < p).astype(p.dtype), p

    def sample_v(self, h, rng):
        return self.layout.sample(self.visible_input(h), check_rng("rng", rng))

    def gibbs_step(self, v, rng):
        """One alternating step v -> h ~ p(h|v) -> v' ~ p(v|h); returns (v', h)."""
        h, _ = self.sample_h(v, rng)
        return self.sample_v(h, rng), h

    def sample(self, n_samples, n_steps, rng, v0=None):
        """n_samples visible vectors after n_steps of Gibbs sampling from v0 (default: random)."""
        check_int("n_samples", n_samples, low=1)
        check_int("n_steps", n_steps, low=1)
        v = self.sample_v(np.zeros((n_samples, self.n_hidden)), rng) if v0 is None else self._v(v0)
        for _ in range(n_steps):
            v, _ = self.gibbs_step(v, rng)
        return v

    def energy(self, v, h):
        """E(v, h) = (visible term) - b.h - v W h for every row, (B,)."""
        v, h = self._v(v), self._h(h)
        return (self.layout.energy_term(v, self.params["a"]) - h @ self.params["b"]
                - np.sum((v @ self.params["W"]) * h, axis=1))

    def free_energy(self, v):
        """Eq. (5): F(v) = -log sum_h exp(-E(v, h))
                       = (visible term) - sum_j softplus(b_j + (v W)_j).

        The sum over 2^H hidden states factorises because the hidden units are independent given v;
        softplus is logaddexp(0, x), which never overflows.
        """
        v = self._v(v)
        return self.layout.energy_term(v, self.params["a"]) - np.sum(
            softplus(self.params["b"] + v @ self.params["W"]), axis=1)

    def forward(self, v):
        """Free energy of every row: (F (B,), cache). v is copied in (cast to the parameters'
        dtype), so that the cache holds no array of the caller's."""
        v = check_input("v", v, (None, self.n_visible), self.params["W"].dtype)
        F = self.free_energy(v)
        return F, FreeEnergyCache(v, self.p_h_given_v(v))

    def backward(self, dF, cache):
        """dF (B,) -> ((dv,), grads): dF/dW = -v^T p(h|v), dF/db = -p(h|v), dF/da from the
        layout."""
        v, p_h = cache
        dF = check_grad("dF", dF, (v.shape[0],), self.params["W"].dtype)
        da, dv_bias = self.layout.energy_term_grad(v, self.params["a"])
        weighted = dF[:, None] * p_h
        grads = {"W": -v.T @ weighted, "a": dF @ da, "b": -weighted.sum(axis=0)}
        dv = dF[:, None] * dv_bias - weighted @ self.params["W"].T
        return (dv,), grads
