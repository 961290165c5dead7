"""Annealed importance sampling of log Z (Salakhutdinov & Murray 2008), Bernoulli visibles.

The base model A has zero weights and visible biases a_A, so at beta = 0 the hidden units are
independent fair coins, log Z_0 = sum_i softplus(a_A,i) + H log 2, and v can be drawn exactly.
The intermediate distributions, for 0 = beta_0 < ... < beta_K = 1,
    log p*_beta(v) = (1 - beta) a_A.v + beta a.v + sum_j softplus(beta (b_j + (v W)_j)),
move from A (beta = 0) to the RBM (beta = 1). Each run draws v from A, then alternates a Gibbs
step that leaves p_beta_k invariant with the weight update
    log w += log p*_beta_k(v) - log p*_beta_(k-1)(v).
The mean of w estimates Z / Z_A: log Z ~ log Z_A + logmeanexp(log w).
"""

from typing import NamedTuple

import numpy as np

from hrl_from_scratch.core.functional import sigmoid, softplus
from hrl_from_scratch.core.validate import check_array, check_int, check_rng


class AISResult(NamedTuple):
    log_z: float          # the estimate
    log_z_std: float      # one standard error of the mean weight, on the log scale
    log_w: np.ndarray     # the log importance weight of every run


def _log_p_star(rbm, v, beta, a_A):
    a, b, W = rbm.params["a"], rbm.params["b"], rbm.params["W"]
    return (1 - beta) * (v @ a_A) + beta * (v @ a) + np.sum(softplus(beta * (b + v @ W)), axis=1)


def ais_log_z(rbm, rng, n_runs=100, n_betas=10000, a_A=None):
    """Estimate log Z of a Bernoulli-visible RBM with n_runs parallel annealing runs.

    a_A: the base model's visible biases (default: the RBM's own a, a base rate that already
    matches the visible marginals roughly). Returns AISResult.
    """
    if any(g.kind != "bernoulli" for g in rbm.layout.groups):
        raise ValueError("rbm: this AIS handles Bernoulli visible units only")
    check_rng("rng", rng)
    n_runs = check_int("n_runs", n_runs, low=1)
    n_betas = check_int("n_betas", n_betas, low=2)
    a_A = rbm.params["a"].copy() if a_A is None else check_array("a_A", a_A,
                                                                 shape=(rbm.n_visible,))
    a, b, W = rbm.params["a"], rbm.params["b"], rbm.params["W"]
    betas = np.linspace(0.0, 1.0, n_betas)
    v = (rng.random((n_runs, rbm.n_visible)) < sigmoid(a_A)).astype(np.float64)
    log_w = np.zeros(n_runs)
    for k in range(1, n_betas):
        log_w += _log_p_star(rbm, v, betas[k], a_A) - _log_p_star(rbm, v, betas[k - 1], a_A)
        if k < n_betas - 1:   # a Gibbs step that leaves p_beta_k invariant
            beta = betas[k]
            h = (rng.random((n_runs, rbm.n_hidden)) < sigmoid(beta * (b + v @ W))).astype(float)
            p_v = sigmoid((1 - beta) * a_A + beta * (a + h @ W.T))
            v = (rng.random(p_v.shape) < p_v).astype(np.float64)
    # at beta = 0 each hidden unit still contributes softplus(0) = log 2: Z_0 = Z_A 2^H
    log_z_A = float(np.sum(softplus(a_A)) + rbm.n_hidden * np.log(2.0))
    m = log_w.max()
    w = np.exp(log_w - m)
    log_mean = m + np.log(w.mean())
    sem = w.std() / np.sqrt(n_runs) / w.mean()  # relative standard error of the mean weight
    return AISResult(float(log_z_A + log_mean), float(np.log1p(sem)), log_w)
