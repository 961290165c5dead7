"""Exact quantities of RBMs small enough to enumerate (up to 20 units on the enumerated side).

    log Z by enumerating v:   log Z = logsumexp_v -F(v)  (the denominator of Eq. 4; Bernoulli v)
    log Z by enumerating h:   log Z = logsumexp_h [ b.h + log sum_v exp(v.(W h) - visible term) ]
    log-likelihood (Eq. 4):   log P(v) = -F(v) - log Z
    its gradient:             d log P / d theta = -dF(v)/d theta + E_model[dF/d theta]
with the model expectation taken over p(h) (enumerated) and E[v | h], exact for every unit kind.
The product-of-experts form (Eq. 1) is the same free energy read factor by factor.
"""

import numpy as np

from hrl_from_scratch.core.functional import softmax
from hrl_from_scratch.core.validate import check_array, check_choice, check_int

MAX_ENUMERATED = 20


def binary_states(n):
    """All 2^n binary vectors of length n, (2^n, n), in counting order."""
    n = check_int("n", n, low=1, high=MAX_ENUMERATED)
    codes = np.arange(2 ** n)[:, None]
    return ((codes >> np.arange(n - 1, -1, -1)) & 1).astype(np.float64)


def _logsumexp(x):
    m = np.max(x)
    return float(m + np.log(np.sum(np.exp(x - m))))


def hidden_log_marginal(rbm, h):
    """-F(h) = b.h + log sum_v exp(-E(v, h)) for every row of h: the unnormalised log p(h)."""
    a, b, W = rbm.params["a"], rbm.params["b"], rbm.params["W"]
    return h @ b + rbm.layout.log_sum_visible(a + h @ W.T, a)


def log_z_by_hidden(rbm):
    """log Z = logsumexp over all 2^H hidden states of -F(h)."""
    return _logsumexp(hidden_log_marginal(rbm, binary_states(rbm.n_hidden)))


def log_z_by_visible(rbm):
    """log Z = logsumexp over all 2^D visible states of -F(v): the log of Eq. (4)'s denominator,
    with F the free energy of Eq. (5); Bernoulli visibles only."""
    if rbm.layout.gaussian.any() or any(g.kind != "bernoulli" for g in rbm.layout.groups):
        raise ValueError("rbm: enumerating v needs Bernoulli visible units; use log_z_by_hidden")
    return _logsumexp(-rbm.free_energy(binary_states(rbm.n_visible)))


def log_partition(rbm):
    """Exact log Z, enumerating the hidden side if H <= 20, else the (Bernoulli) visible side."""
    if rbm.n_hidden <= MAX_ENUMERATED:
        return log_z_by_hidden(rbm)
    if rbm.n_visible <= MAX_ENUMERATED:
        return log_z_by_visible(rbm)
    raise ValueError(f"rbm: expected at most {MAX_ENUMERATED} units on one side to enumerate, got "
                     f"D={rbm.n_visible}, H={rbm.n_hidden}; use ais.ais_log_z")


def log_likelihood(rbm, v, log_z=None):
    """Eq. (4): log P(v) = -F(v) - log sum_v' exp(-F(v')), the mean over the rows of v."""
    v = check_array("v", v, shape=(None, rbm.n_visible))
    log_z = log_partition(rbm) if log_z is None else log_z
    return float(np.mean(-rbm.free_energy(v)) - log_z)


def model_expectations(rbm):
    """E_model[v h^T], E_model[-dE/da], E_model[h] by enumerating h: p(h) and E[v | h] are exact."""
    hs = binary_states(check_int("n_hidden", rbm.n_hidden, high=MAX_ENUMERATED))
    p = softmax(hidden_log_marginal(rbm, hs))
    a = rbm.params["a"]
    ev = rbm.layout.mean(a + hs @ rbm.params["W"].T)   # E[v | h], (2^H, D)
    da, _ = rbm.layout.energy_term_grad(ev, a)          # linear in v, so E[da(v)] = da(E[v])
    return {"W": (ev * p[:, None]).T @ hs, "a": -p @ da, "b": p @ hs}


def log_likelihood_grad(rbm, v):
    """Exact gradient of the mean log-likelihood: data statistics minus model statistics."""
    v = check_array("v", v, shape=(None, rbm.n_visible))
    _, cache = rbm.forward(v)
    _, dF = rbm.backward(np.full(v.shape[0], -1.0 / v.shape[0]), cache)  # d mean(-F) / d theta
    model = model_expectations(rbm)
    return {k: dF[k] - model[k] for k in ("W", "a", "b")}


def log_experts(rbm, v):
    """The experts of the product: column 0 the bias expert -(visible term), column j the hidden
    expert j, log(1 + exp(b_j + (v W)_j)). Their row sums equal -F(v). Returns (B, H + 1)."""
    v = check_array("v", v, shape=(None, rbm.n_visible))
    bias_expert = -rbm.layout.energy_term(v, rbm.params["a"])
    return np.concatenate([bias_expert[:, None], np.logaddexp(0.0, rbm.hidden_input(v))], axis=1)


def poe_probability(rbm, v_all):
    """Eq. (1): P(d) = prod_k p_k(d) / sum_d' prod_k p_k(d'), over the rows of v_all as the d'.

    With v_all every visible state this is P(v) of Eq. (4): each hidden unit is one expert.
    """
    log_prod = log_experts(rbm, v_all).sum(axis=1)
    return softmax(log_prod)


def poe_conditional(free_energy, v, layout, group):
    """Eq. (3): P(s, a) = prod_k p_k(s, a) / sum_a' prod_k p_k(s, a'): the softmax group `group`
    (the action, a policy ID) given every other visible unit of v, normalised over the group's
    alternatives only. prod_k p_k(s, a') = exp(-F(s, a')), so this is softmax_k(-F(v with e_k))."""
    check_choice("group", group, [g.name for g in layout.groups])
    grp = layout.group(group)
    if grp.kind != "softmax":
        raise ValueError(f"group: expected a softmax group, got {group!r} of kind {grp.kind}")
    s = layout.slices[group]
    neg_F = []
    for k in range(grp.size):
        vk = v.copy()
        vk[:, s] = 0.0
        vk[:, s.start + k] = 1.0
        neg_F.append(-free_energy(vk))
    return softmax(np.stack(neg_F, axis=1))
