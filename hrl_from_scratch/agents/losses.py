"""Algorithm 1 lines 15-17: the critic's, the actor's and the predictor's errors as losses, each
with its gradient with respect to the head outputs. Every loss is a mean over the N valid steps
(mask True) of all B episodes: the 8 agents' errors averaged into one gradient (line 18).

Arrays are flattened to rows: Q, logits, pi (N_rows, 4); a (N_rows,) int; weights (N_rows,).
"""

import numpy as np

from hrl_from_scratch.core.functional import log_softmax


def critic_loss(Q, a, y, mask, n, coef):
    """Line 15: error(q, t) = q*(t) - Q(s, a, t); loss = coef * 0.5 sum mask error^2 / n.
    Returns (loss, dQ)."""
    rows = np.arange(len(a))
    err = np.where(mask, Q[rows, a] - y, 0.0)
    dQ = np.zeros_like(Q)
    dQ[rows, a] = coef * err / n
    return float(coef * 0.5 * np.sum(err ** 2) / n), dQ


def policy_gradient_loss(logits, a, adv, mask, n, entropy_coef):
    """Departure for line 16: the advantage actor-critic loss
    -sum mask (adv log pi(a) + beta H(pi)) / n, H = -sum_a pi log pi, in place of the literal
    "error(a, t) = a(t) - argmax A(t)", which did not learn in calibration.
    Gradient: d/dlogits = -w (onehot(a) - pi) + beta m pi (log pi + H) / n, w = m adv / n.
    Returns (loss, dlogits, mean entropy)."""
    logp = log_softmax(logits)
    pi = np.exp(logp)
    rows = np.arange(len(a))
    m = mask.astype(float)
    H = -np.sum(pi * logp, axis=1)
    w = m * adv / n
    loss = -np.sum(w * logp[rows, a]) - entropy_coef * np.sum(m * H) / n
    onehot = np.zeros_like(pi)
    onehot[rows, a] = 1.0
    dlogits = -w[:, None] * (onehot - pi)
    dlogits += entropy_coef * (m / n)[:, None] * pi * (logp + H[:, None])
    return float(loss), dlogits, float(np.sum(m * H) / n)


def argmax_advantage_loss(logits, Q, mask, n):
    """Line 16 literally: error(a, t) = a(t) - argmax A(t), as the cross-entropy of the actor's
    softmax against the critic's greedy action (argmax_a A = argmax_a Q, Eq. 12).
    Returns (loss, dlogits)."""
    logp = log_softmax(logits)
    rows = np.arange(len(logits))
    target = np.argmax(Q, axis=1)
    m = mask.astype(float)
    onehot = np.zeros_like(logp)
    onehot[rows, target] = 1.0
    loss = -np.sum(m * logp[rows, target]) / n
    return float(loss), -(m / n)[:, None] * (onehot - np.exp(logp))


def predictor_loss(p_obs, r_hat, obs_next, r, mask, n):
    """Line 17: error(s, t) = s(t) - S(t): cross-entropy of the 4 sigmoid bits against the next
    observation plus 0.5 (r_hat - r)^2, mean over valid steps. Returns (loss, dy (.., 5), err)
    where dy is the gradient w.r.t. the pre-sigmoid logits and r_hat, and err (..) the squared
    error sum_bits (s' - S)^2 per step, the novelty of line 11."""
    m = mask.astype(float)
    q = np.clip(p_obs, 1e-12, 1 - 1e-12)
    bce = -np.sum(obs_next * np.log(q) + (1 - obs_next) * np.log(1 - q), axis=-1)
    loss = np.sum(m * (bce + 0.5 * (r_hat - r) ** 2)) / n
    dy = np.concatenate([(m / n)[..., None] * (p_obs - obs_next),
                         ((m / n) * (r_hat - r))[..., None]], axis=-1)
    err = np.sum((obs_next - p_obs) ** 2, axis=-1)
    return float(loss), dy, np.where(mask, err, 0.0)
