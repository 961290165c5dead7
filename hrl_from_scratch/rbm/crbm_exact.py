"""Exact conditional log-likelihood of a CRBM with discrete visible units, and its exact gradient,
by enumerating the visible configurations (level 1 of the cart stack has 2^3 * 4 * 4 * 2 = 256).

    Eq. (4) given the history:  log p(v | u) = -F(v | u) - log sum_v' exp(-F(v' | u))
    its gradient (Eq. 2 with the chain run to equilibrium, k -> infinity):
        d mean log p(v | u) / d theta = <stats>_data - <stats>_{p(v' | u)}
with the statistics of crbm_cd.crbm_statistics (v h^T, u^T v, u^T h, v, h). For discrete units
the visible term is -a_hat.v, so -F(v' | u) = a_hat.v' + sum_j softplus(b_hat_j + (v' W)_j)
(+ x' V y' when some units sit beside the hidden layer, crbm.py; V's statistic is x y^T).
"""

import numpy as np

from hrl_from_scratch.core.functional import softmax, softplus_and_sigmoid
from hrl_from_scratch.rbm.clamped import free_configurations
from hrl_from_scratch.rbm.crbm_cd import crbm_statistics

BLOCK_ROWS = 16   # history rows per pass of the model term (exact_conditional_gradient)


def _configurations(crbm):
    if crbm.layout.gaussian.any():
        raise ValueError("crbm: expected discrete visible units only, got Gaussian units")
    return free_configurations(crbm.layout, np.zeros(crbm.n_visible, dtype=bool))   # (S, D)


def _negative_free_energies(crbm, u, configs):
    """-F(v' | u) for every history row and configuration, and p(h = 1 | v', u):
    (B, S) and (B, S, H).

    The hidden input x = b_hat + v' W is a row term plus a configuration term, so
    t = exp(x) = exp(b_hat) exp(v' W) costs B H + S H exponentials instead of B S H (the exp is
    the costly pass); with e = exp(-|x|) = min(t, 1 / t) (functional.softplus_and_sigmoid),
        sum_j softplus(x_j) = sum_j max(x_j, 0) + log prod_j (1 + e_j),   sigm(x) = t / (1 + t),
    where 1 + e lies in (1, 2], so the product cannot overflow below 1,000 hidden units. Inputs
    that could overflow t (|b_hat| + |v' W| up to 300 is safe) take the direct path.
    """
    a_hat, b_hat = crbm.dynamic_biases(u)
    cW = configs @ crbm.weights()
    x = b_hat[:, None, :] + cW[None]
    lateral = np.atleast_1d(crbm.lateral(configs))[None]         # x' V y' (0 if none)
    if np.abs(b_hat).max() + np.abs(cW).max() < 300 and crbm.n_hidden < 1000:
        # two (B, S, H) arrays in all, each pass written into one of them (see BLOCK_ROWS)
        t = np.exp(b_hat)[:, None, :] * np.exp(cW)[None]
        softplus_sum = np.maximum(x, 0.0, out=x).sum(axis=2)
        one_plus_e = np.add(np.minimum(t, np.reciprocal(t, out=x), out=x), 1.0, out=x)
        softplus_sum += np.log(np.prod(one_plus_e, axis=2))
        p_h = np.divide(t, np.add(t, 1.0, out=x), out=t)
    else:
        softplus, p_h = softplus_and_sigmoid(x)
        softplus_sum = softplus.sum(axis=2)
    return a_hat @ configs.T + softplus_sum + lateral, p_h


def conditional_log_likelihood(crbm, v, u):
    """log p(v | u) of every row, exactly (B,)."""
    v, u = crbm._vu(v, u)
    neg_F, _ = _negative_free_energies(crbm, u, _configurations(crbm))
    m = neg_F.max(axis=1)
    log_z = m + np.log(np.exp(neg_F - m[:, None]).sum(axis=1))
    return -crbm.free_energy(v, u) - log_z


def exact_conditional_gradient(crbm, v, u):
    """The exact gradient of the mean of log p(v | u) over the rows (the ascent direction that
    CD-k estimates); a dict keyed like crbm.params.

    The model term depends on the history alone, so it is computed once per distinct history
    row and counted as often as that row occurs (the cart's histories repeat: a minibatch of 100
    holds about 30 distinct ones). It is taken BLOCK_ROWS histories at a time, so that its
    (rows, S, H) temporaries stay near 1 MB: a whole minibatch at once (100 x 256 x 32 doubles,
    6.5 MB per temporary, allocated afresh on every call) spends as long in page faults as in
    arithmetic."""
    v, u = crbm._vu(v, u)
    configs = _configurations(crbm)
    positive = crbm_statistics(crbm, v, u, crbm.p_h(v, u))
    u_distinct, row_of, counts = np.unique(u, axis=0, return_inverse=True, return_counts=True)
    Ev, Eh, vh, p_sum = [], [], 0.0, 0.0
    for a in range(0, len(u_distinct), BLOCK_ROWS):
        n_a = counts[a:a + BLOCK_ROWS].astype(u.dtype)   # how often each history occurs
        neg_F, p_h = _negative_free_energies(crbm, u_distinct[a:a + BLOCK_ROWS], configs)
        p = softmax(neg_F)                               # p(v' | u), (rows, S)
        p_h *= p[:, :, None]                             # p(v' | u) p(h = 1 | v', u)
        Ev.append(p @ configs)                           # E[v' | u], per history
        Eh.append(p_h.sum(axis=1))                       # E[h | u], per history
        vh = vh + configs.T @ np.tensordot(n_a, p_h, axes=1)   # sum over rows of E[v' h^T | u]
        p_sum = p_sum + n_a @ p
    n = v.shape[0]
    Ev, Eh = np.concatenate(Ev)[row_of.ravel()], np.concatenate(Eh)[row_of.ravel()]
    negative = {"W": vh / n * crbm.w_mask, "A": u.T @ Ev / n,
                "B": u.T @ Eh / n, "a": Ev.mean(axis=0), "b": Eh.mean(axis=0)}
    if crbm.hidden_side:
        xs, ys = configs[:, crbm.x_units], configs[:, crbm.y_units]
        negative["V"] = xs.T @ (p_sum[:, None] / n * ys)
    return {name: positive[name] - negative[name] for name in positive}
