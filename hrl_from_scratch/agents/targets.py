"""Algorithm 1 lines 13-14: the critic's targets, computed in reverse over each episode.

Arrays are time-major: r, term, end, mask of shape (T, B); values of shape (T + 1, B), the last
row being the value after the final step (bootstrap for episodes cut by max steps). term marks
a delivery (no value after it), end marks the last step of an episode (delivery or max steps),
mask marks the steps at which a track was still running.
"""

import numpy as np


def max_q_targets(r, Q_max_next, term, mask, gamma):
    """Lines 13-14: q*(t) = r(t) + gamma * max_a q(s, a, t + 1), and q* = r(t) at the goal.

    Q_max_next (T, B) is max_a Q(s_{t+1}, a) from the (target) network. Steps where mask is
    False get 0. The loop runs in reverse as the pseudo code has it; with the one-step target
    of line 14 each step reads only the network's Q at t + 1, so the order does not matter.
    """
    y = np.zeros_like(r)
    for t in reversed(range(r.shape[0])):
        y[t] = r[t] + gamma * (1.0 - term[t]) * Q_max_next[t]
    return np.where(mask, y, 0.0)


def lambda_returns(r, V, term, end, mask, gamma, lam):
    """GAE (Schulman et al. 2016), in reverse: delta_t = r_t + gamma (1 - term_t) V_{t+1} - V_t,
    A_t = delta_t + gamma lam (1 - end_t) A_{t+1}; returns (A, y = A + V_t), zero off the mask.

    Departure: the critic's target of line 14 is the one-step max-Q backup; this lambda-return
    (lam 0.95) of the current policy propagates the single delivery reward back along the
    whole episode in one update, which is what made the calibration run learn.
    """
    T = r.shape[0]
    A = np.zeros((T + 1,) + r.shape[1:])
    for t in reversed(range(T)):
        delta = r[t] + gamma * (1.0 - term[t]) * V[t + 1] - V[t]
        A[t] = np.where(mask[t], delta + gamma * lam * (1.0 - end[t]) * A[t + 1], 0.0)
    A = A[:T]
    return A, np.where(mask, A + V[:T], 0.0)


def segment_returns(r, boundary, end, mask, gamma):
    """Eq. (13)'s inner sum for one layer: the discounted reward inside the layer's own segment,
    G_t = r_t + gamma (1 - end_t) (1 - boundary_{t+1}) G_{t+1}, where boundary (T + 1, B) marks
    the steps at which the layer's indicator fires (a new segment starts)."""
    T = r.shape[0]
    G = np.zeros((T + 1,) + r.shape[1:])
    for t in reversed(range(T)):
        G[t] = np.where(mask[t], r[t] + gamma * (1.0 - end[t]) * (1.0 - boundary[t + 1]) * G[t + 1],
                        0.0)
    return G[:T]
