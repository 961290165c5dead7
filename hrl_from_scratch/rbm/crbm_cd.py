"""CD-k training of a conditional RBM on sequences (Eq. 2 with the history held fixed).

Given the history u, the CRBM is an RBM with biases a_hat, b_hat, so CD-k runs the same Gibbs
chain v_0 -> h_0 -> v_1 -> ... -> v_k with u clamped, and the dynamic-bias weights get
    dA ~ u^T (<v>_0 - <v>_k)  (Gaussian: v - a_hat),   dB ~ u^T (<h>_0 - <h>_k).
Frames (v_t, u_t) from all sequences are shuffled into minibatches, as in Taylor's code.
"""

import numpy as np
from tqdm.auto import tqdm

from hrl_from_scratch.core.threads import limit_threads
from hrl_from_scratch.core.validate import check_array, check_int, check_rng
from hrl_from_scratch.rbm.cd import CDConfig, apply_update


def crbm_statistics(crbm, v, u, p_h):
    """Data-or-chain statistics of every parameter, averaged over rows."""
    a_hat, _ = crbm.dynamic_biases(u)
    da_hat, _ = crbm.layout.energy_term_grad(v, a_hat)
    n = v.shape[0]
    stats = {"W": v.T @ p_h / n * crbm.w_mask, "A": -u.T @ da_hat / n, "B": u.T @ p_h / n,
             "a": -da_hat.mean(axis=0), "b": p_h.mean(axis=0)}
    if crbm.hidden_side:    # the hidden-side units' coupling x V y (crbm.py)
        stats["V"] = v[:, crbm.x_units].T @ v[:, crbm.y_units] / n
    return stats


def crbm_cd_gradient(crbm, v0, u, k, rng):
    """Eq. (2) for the CRBM: <.>_0 - <.>_k with the history u clamped; returns the grads dict."""
    v0, u = crbm._vu(v0, u)
    k = check_int("k", k, low=1)
    check_rng("rng", rng)
    positive = crbm_statistics(crbm, v0, u, crbm.p_h(v0, u))
    v = v0
    for _ in range(k):
        p = crbm.p_h(v, u)
        h = (rng.random(p.shape) < p).astype(np.float64)
        v = crbm.reconstruct(h, u, rng)
    negative = crbm_statistics(crbm, v, u, crbm.p_h(v, u))
    return {name: positive[name] - negative[name] for name in positive}


@limit_threads
def train_crbm(crbm, v, u, rng, config, progress=True, gradient=None):
    """Minibatch CD-k on frames v (N, D) with histories u (N, n D); returns per-epoch records.

    gradient: optional replacement for the CD-k estimate, called as gradient(crbm, v, u) on each
    minibatch (crbm_exact.exact_conditional_gradient: the exact gradient, CD run to equilibrium)."""
    v = check_array("v", v, shape=(None, crbm.n_visible))
    u = check_array("u", u, shape=(v.shape[0], crbm.order * crbm.n_visible))
    check_rng("rng", rng)
    if not isinstance(config, CDConfig):
        raise ValueError(f"config: expected a CDConfig, got {type(config).__name__}")
    velocity = {name: np.zeros_like(p) for name, p in crbm.params.items()}
    n, history = v.shape[0], []
    for epoch in tqdm(range(config.epochs), desc="CRBM CD training", disable=not progress):
        mom = config.momentum[0] if epoch < config.momentum_switch else config.momentum[1]
        lr = config.lr * (min(1.0, 2.0 * (1.0 - epoch / config.epochs)) if config.anneal else 1.0)
        order = rng.permutation(n)
        for start in range(0, n, config.batch_size):
            idx = order[start:start + config.batch_size]
            grads = (crbm_cd_gradient(crbm, v[idx], u[idx], config.k, rng) if gradient is None
                     else gradient(crbm, v[idx], u[idx]))
            apply_update(crbm.params, velocity, grads, lr, mom, config.weight_decay,
                         where=f"epoch {epoch}, batch starting at row {start}")
        history.append({"epoch": epoch, "free_energy": float(crbm.free_energy(v, u).mean())})
    return history
