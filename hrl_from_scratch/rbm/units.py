"""Visible unit groups: what the energy, the conditional p(v|h) and a sample look like per kind.

A visible layer is a Layout: an ordered list of Groups, each of one kind.
    bernoulli  v_i in {0, 1};     energy term  -a_i v_i;             p(v_i = 1 | h) = sigm(x_i)
    gaussian   v_i real;          energy term  1/2 (v_i - a_i)^2;    p(v_i | h) = N(x_i, 1)
    softmax    one-hot over the group (one action, one policy ID active);
                                  energy term  -a . v;               p(v = e_k | h) = softmax(x)_k
where x = a + W h is the total input a visible unit receives (a_hat + W h in a CRBM).
Gaussian units have unit variance: standardise the data first (Hinton's guide, Taylor's code).
"""

from dataclasses import dataclass

import numpy as np

from hrl_from_scratch.core.functional import log_softmax, sigmoid, softmax
from hrl_from_scratch.core.validate import check_choice, check_int

KINDS = ("bernoulli", "gaussian", "softmax")


@dataclass(frozen=True)
class Group:
    """A named block of visible units of one kind (softmax: exactly one unit of the block on)."""

    name: str
    kind: str
    size: int

    def __post_init__(self):
        check_choice("kind", self.kind, KINDS)
        check_int("size", self.size, low=1)


class Layout:
    """An ordered list of Groups and the slice of the visible vector each one occupies."""

    def __init__(self, groups):
        if not groups or not all(isinstance(g, Group) for g in groups):
            raise ValueError(f"groups: expected a non-empty list of Group, got {groups!r}")
        names = [g.name for g in groups]
        if len(set(names)) != len(names):
            raise ValueError(f"groups: expected distinct names, got {names}")
        self.groups = list(groups)
        self.slices, start = {}, 0
        for g in groups:
            self.slices[g.name] = slice(start, start + g.size)
            start += g.size
        self.size = start
        self.gaussian = np.zeros(self.size, dtype=bool)
        for g in groups:
            self.gaussian[self.slices[g.name]] = g.kind == "gaussian"

    def group(self, name):
        check_choice("group", name, [g.name for g in self.groups])
        return next(g for g in self.groups if g.name == name)

    def __repr__(self):
        return "Layout(" + ", ".join(f"{g.name}:{g.kind}[{g.size}]" for g in self.groups) + ")"

    def energy_term(self, v, a):
        """Sum over units of the bias part of the energy: 1/2 (v - a)^2 (Gaussian), -a v (others).

        v, a broadcast to (B, D); returns (B,).
        """
        g = self.gaussian
        quad = 0.5 * np.sum((v[..., g] - a[..., g]) ** 2, axis=-1) if g.any() else 0.0
        lin = -np.sum(v[..., ~g] * a[..., ~g], axis=-1) if (~g).any() else 0.0
        return quad + lin

    def energy_term_grad(self, v, a):
        """d energy_term / d a and d energy_term / d v, each of the shape of v."""
        g = self.gaussian
        da = np.where(g, a - v, -v)
        dv = np.where(g, v - a, -a)
        return da, dv

    def log_sum_visible(self, x, a):
        """log sum_v exp(-(visible term of E) + v.(x - a)): the visible units summed out given h.

        x = a + W h is the total input. Bernoulli units give softplus(x_i); a softmax group
        gives logsumexp(x_group); a unit-variance Gaussian unit gives the integral
        1/2 log(2 pi) + 1/2 x_i^2 - 1/2 a_i^2. Returns (B,).
        """
        total = np.zeros(x.shape[:-1])
        for grp in self.groups:
            s = self.slices[grp.name]
            xs = x[..., s]
            if grp.kind == "bernoulli":
                total = total + np.sum(np.logaddexp(0.0, xs), axis=-1)
            elif grp.kind == "gaussian":
                a_s = np.broadcast_to(a, x.shape)[..., s]
                total = total + np.sum(0.5 * np.log(2 * np.pi) + 0.5 * xs ** 2 - 0.5 * a_s ** 2,
                                       axis=-1)
            else:
                m = xs.max(axis=-1, keepdims=True)
                total = total + (m[..., 0] + np.log(np.sum(np.exp(xs - m), axis=-1)))
        return total

    def mean(self, x):
        """E[v | h] from the total input x = a + W h, group by group."""
        out = np.empty_like(x)
        for grp in self.groups:
            s = self.slices[grp.name]
            if grp.kind == "bernoulli":
                out[..., s] = sigmoid(x[..., s])
            elif grp.kind == "gaussian":
                out[..., s] = x[..., s]
            else:
                out[..., s] = softmax(x[..., s])
        return out

    def sample(self, x, rng):
        """One draw of v ~ p(v | h) from the total input x, group by group."""
        out = np.empty_like(x)
        for grp in self.groups:
            s = self.slices[grp.name]
            xs = x[..., s]
            if grp.kind == "bernoulli":
                out[..., s] = (rng.random(xs.shape) < sigmoid(xs)).astype(x.dtype)
            elif grp.kind == "gaussian":
                out[..., s] = xs + rng.standard_normal(xs.shape)
            else:
                out[..., s] = one_hot_sample(softmax(xs), rng)
        return out

    def log_prob(self, v, x):
        """log p(v | h) for discrete groups (Gaussian groups raise: density, not needed here)."""
        if self.gaussian.any():
            raise ValueError("layout: log_prob is defined for discrete groups only")
        total = np.zeros(v.shape[:-1])
        for grp in self.groups:
            s = self.slices[grp.name]
            if grp.kind == "bernoulli":
                total += np.sum(v[..., s] * x[..., s] - np.logaddexp(0.0, x[..., s]), axis=-1)
            else:
                total += np.sum(v[..., s] * log_softmax(x[..., s]), axis=-1)
        return total


def one_hot_sample(p, rng):
    """Rows of one-hot vectors, row r drawn from the categorical distribution p[r]."""
    flat = p.reshape(-1, p.shape[-1])
    u = rng.random((flat.shape[0], 1))
    k = np.minimum((np.cumsum(flat, axis=1) < u).sum(axis=1), flat.shape[1] - 1)
    out = np.zeros_like(flat)
    out[np.arange(flat.shape[0]), k] = 1.0
    return out.reshape(p.shape)
