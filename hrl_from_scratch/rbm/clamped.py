"""Clamped inference in a CRBM: pin any subset of visible units (observed features, a policy
label, the history u) and infer the rest.

    clamped_gibbs    alternating Gibbs sampling of h and the free visible units, clamped units
                     held fixed; the chain's equilibrium is p(free | clamped, u). The estimate of
                     the free units' marginals averages E[v | h] over the post-burn-in steps, and
                     the last step is mean-field (hidden probabilities, not samples).
    mean_field       the deterministic version: alternate mu = p(h | v) and v_free = E[v | mu].
    group_posterior  Eq. (3) exactly: one free softmax group (the action, a policy ID) given all
                     other visible units, from the free energies of its alternatives.
    exact_clamped    exact p(free | clamped, u) by enumerating the free configurations (the
                     readable reference); ClampedEnumeration computes the same with the parts
                     that do not change between up-down passes made once (CRBMStack.infer).
"""

from typing import NamedTuple

import numpy as np

from hrl_from_scratch.core.functional import softplus_and_sigmoid
from hrl_from_scratch.core.validate import check_array, check_int, check_rng
from hrl_from_scratch.rbm.exact import poe_conditional


class ClampedResult(NamedTuple):
    v: np.ndarray        # the final state; free units at their mean-field values
    marginals: np.ndarray  # the average of E[v | h] over the post-burn-in steps (free units)


def _mask(crbm, clamp):
    clamp = np.asarray(clamp, dtype=bool)
    if clamp.shape != (crbm.n_visible,):
        raise ValueError(f"clamp: expected a boolean mask of shape ({crbm.n_visible},), got "
                         f"{clamp.shape}")
    return clamp


def clamped_gibbs(crbm, v, u, clamp, n_steps, rng, burn_in=0, hidden_field=None):
    """Gibbs-sample the unclamped units of v (B, D) with u and the clamped units fixed."""
    v, u = crbm._vu(v, u)
    clamp = _mask(crbm, clamp)
    n_steps = check_int("n_steps", n_steps, low=1)
    burn_in = check_int("burn_in", burn_in, low=0, high=n_steps - 1)
    check_rng("rng", rng)
    v = v.copy()
    total = np.zeros_like(v)
    for step in range(n_steps):
        p = crbm.p_h(v, u, hidden_field)
        h = (rng.random(p.shape) < p).astype(np.float64)
        if step >= burn_in:
            total += crbm.p_v_mean(h, u)
        v = np.where(clamp, v, crbm.reconstruct(h, u, rng))
    v = np.where(clamp, v, crbm.p_v_mean(crbm.p_h(v, u, hidden_field), u))  # mean-field last step
    return ClampedResult(v, np.where(clamp, v, total / (n_steps - burn_in)))


def mean_field(crbm, v, u, clamp, n_iter=10, hidden_field=None):
    """Deterministic clamped inference: iterate mu = p(h | v, u), v_free = E[v | mu, u].

    Returns (v, mu)."""
    v, u = crbm._vu(v, u)
    clamp = _mask(crbm, clamp)
    n_iter = check_int("n_iter", n_iter, low=1)
    v = v.copy()
    for _ in range(n_iter):
        mu = crbm.p_h(v, u, hidden_field)
        v = np.where(clamp, v, crbm.p_v_mean(mu, u))
    return v, crbm.p_h(v, u, hidden_field)


def group_posterior(crbm, v, u, group, hidden_field=None):
    """p(group = k | all other visible units, u) (Eq. 3), exact: softmax_k of -F(v with e_k | u)."""
    v, u = crbm._vu(v, u)
    return poe_conditional(lambda vk: crbm.free_energy(vk, u, hidden_field), v, crbm.layout, group)


def free_configurations(layout, clamp):
    """Every joint value of the unclamped discrete units: (S, D) rows, clamped entries zero.

    A group must be wholly clamped or wholly free; Bernoulli units contribute 2 values each,
    softmax groups one per unit. Gaussian units cannot be enumerated."""
    rows = np.zeros((1, layout.size))
    for grp in layout.groups:
        s = layout.slices[grp.name]
        if clamp[s].all():
            continue
        if clamp[s].any() or grp.kind == "gaussian":
            raise ValueError(f"clamp: group {grp.name!r} must be wholly clamped or wholly free "
                             f"and discrete to enumerate")
        values = (np.eye(grp.size) if grp.kind == "softmax"
                  else ((np.arange(2 ** grp.size)[:, None] >> np.arange(grp.size)) & 1))
        new = np.repeat(rows, len(values), axis=0)
        new[:, s] = np.tile(values, (len(rows), 1))
        rows = new
    if len(rows) > 2 ** 16:
        raise ValueError(f"clamp: {len(rows)} free configurations are too many to enumerate")
    return rows


def exact_clamped(crbm, v, u, clamp, hidden_field=None):
    """Exact p(free units | clamped units, u) by enumerating the free configurations.

    Returns (marginals (B, D) with clamped entries copied from v, mu (B, H) = E[p(h | v, u)]
    under that posterior, posterior (B, S) over the configurations)."""
    v, u = crbm._vu(v, u)
    clamp = _mask(crbm, clamp)
    configs = free_configurations(crbm.layout, clamp)            # (S, D)
    B, S = v.shape[0], configs.shape[0]
    full = np.where(clamp, v[:, None, :], configs[None])          # (B, S, D)
    flat = full.reshape(B * S, -1)
    rep_u = np.repeat(u, S, axis=0)
    field = None if hidden_field is None else np.repeat(hidden_field, S, axis=0)
    neg_F = -crbm.free_energy(flat, rep_u, field).reshape(B, S)
    post = np.exp(neg_F - neg_F.max(axis=1, keepdims=True))
    post /= post.sum(axis=1, keepdims=True)
    marg = np.einsum("bs,bsd->bd", post, full)
    mu = np.einsum("bs,bsh->bh", post, crbm.p_h(flat, rep_u, field).reshape(B, S, -1))
    return marg, mu, post


class ClampedEnumeration:
    """exact_clamped split in two, for inference that re-solves one level under a changing
    top-down field: what the clamped units and the history fix is made once (here), and each
    call with a hidden field costs one pass over the (B, S, H) hidden inputs.

    With full the (B, S, D) rows (clamped entries from v, free ones from the S configurations),
        x = b_hat + full W (+ field),  F(full | u) = (visible term, a_hat) - sum_j softplus(x_j)
    and the posterior over configurations is softmax_s(-F); the visible term, the lateral x V y
    and b_hat + full W do not depend on the field.
    """

    def __init__(self, crbm, v, u, clamp):
        v, u = crbm._vu(v, u)
        clamp = _mask(crbm, clamp)
        configs = free_configurations(crbm.layout, clamp)            # (S, D)
        B, S = v.shape[0], configs.shape[0]
        self.full = np.where(clamp, v[:, None, :], configs[None])    # (B, S, D)
        flat = self.full.reshape(B * S, -1)
        a_hat, b_hat = crbm.dynamic_biases(u)
        self.x = b_hat[:, None, :] + (flat @ crbm.weights()).reshape(B, S, -1)    # (B, S, H)
        self.visible = crbm.layout.energy_term(self.full, a_hat[:, None, :])      # (B, S)
        self.lateral = crbm.lateral(self.full)
        self.n_hidden = crbm.n_hidden

    def __call__(self, hidden_field=None):
        """(marginals (B, D) with clamped entries copied from v, mu (B, H) = E[p(h | v, u)]
        under the posterior, posterior (B, S) over the configurations)."""
        B = self.x.shape[0]
        if hidden_field is None:
            x = self.x
        else:
            hidden_field = check_array("hidden_field", hidden_field, shape=(B, self.n_hidden))
            x = self.x + hidden_field[:, None, :]
        softplus, p_h = softplus_and_sigmoid(x)
        neg_F = -((self.visible - np.sum(softplus, axis=2)) - self.lateral)
        post = np.exp(neg_F - neg_F.max(axis=1, keepdims=True))
        post /= post.sum(axis=1, keepdims=True)
        marg = np.einsum("bs,bsd->bd", post, self.full)
        mu = np.einsum("bs,bsh->bh", post, p_h)
        return marg, mu, post
