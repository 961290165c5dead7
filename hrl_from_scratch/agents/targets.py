"""Algorithm 1 lines 13-14 and Eq. (13): the critic's targets, computed in reverse per episode.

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
    """Eq. (7): z^l_t = 1 selects FLUSH at t + 1, so a segment closes at its firing step; the
    discounted reward from t to the end of the segment holding t is
    G_t = r_t + gamma (1 - end_t) (1 - boundary_t) G_{t+1}.

    boundary (T, B) marks the steps whose indicator fired: z^l_t = 1 selects FLUSH at t + 1
    (Eq. 7), so step t is the last step of its segment and the next segment starts at t + 1.
    """
    T = r.shape[0]
    G = np.zeros((T + 1,) + r.shape[1:])
    for t in reversed(range(T)):
        go_on = (1.0 - end[t]) * (1.0 - boundary[t])
        G[t] = np.where(mask[t], r[t] + gamma * go_on * G[t + 1], 0.0)
    return G[:T]


def closing_steps(fired):
    """Where each layer's segment closes, for the telescoping reading of Eq. (13).

    fired (T, B, L) bool: z^l_t > 0.5. A layer-l segment closes at t when its own indicator
    fires at a step that also closes the layer-(l-1) segment, k^l_t = k^{l-1}_t and fired^l_t
    (k^1 = fired^1), so every layer-l segment is a whole number of layer-(l-1) segments; the top
    layer's segment never closes before the episode ends (k^L = 0). Returns k (T, B, L) float.
    """
    k = np.zeros(fired.shape)
    below = np.ones(fired.shape[:2], bool)
    for layer in range(fired.shape[-1] - 1):
        below = below & fired[..., layer]
        k[..., layer] = below
    return k


def telescoping_targets(r, fired, y, end, mask, gamma):
    """Eq. (13): V^s = sum_l V_l^s, read so that every reward is counted exactly once:

        C^0_t = 0,  C^l_t = sum_{u=t}^{e_l(t)} gamma^(u-t) r'_u   (e_l(t): the step at which
                                                               the layer-l segment holding t closes)
        y^l_t = C^l_t - C^(l-1)_t   for l < L,      y^L_t = y_t - C^(L-1)_t

    V_1 predicts the discounted reward up to the end of the current layer-1 segment; V_l the
    reward after the end of the current layer-(l-1) segment up to the end of the current layer-l
    segment (the layer-(l-1) options that follow inside it); V_L the rest of the episode,
    measured by the same return y that Q(s, a) = sum_l V_l + A - mean A is regressed on. So
    sum_l y^l_t = y_t exactly and the two losses agree. C^l follows segment_returns with the
    closing flags of closing_steps.

    r, y, end: (T, B); fired (T, B, L) bool; mask (T, B). Returns y^l (T, B, L), 0 off the mask.

    Departure: the text's second line (V_l from the option values of the layer below plus the
    reward inside the segment) is ambiguous and its implementation did not define the parts as
    separate models; this is the telescoping reading, with a layer's segment closing only where
    the layer below closes too (the M3LSTM's upper layer only updates when the lower one fires).

    Departure: the top layer's indicator z^L plays no part in the targets (closing_steps never
    closes a layer-L segment before the episode ends): the text's sum for V_L has no layer above
    it to hand the rest of the episode to, so y^L is the rest of the return whatever z^L does.
    z^L still gates the network itself (Eqs. 7-10, the copy and flush of the top layer).

    Worked example (eq13_worked_example): gamma 0.5, r' = (1, 1, 1, 1), layer 1 fires at step 1,
    two layers. Returns y = (1.875, 1.75, 1.5, 1); layer-1 segments {0, 1} and {2, 3};
    y^1 = (1 + 0.5, 1, 1 + 0.5, 1) = (1.5, 1, 1.5, 1); y^2 = y - y^1 = (0.375, 0.75, 0, 0).
    """
    k = closing_steps(fired)
    L = fired.shape[-1]
    parts = np.zeros(fired.shape)
    below = np.zeros_like(r)
    for layer in range(L - 1):
        C = segment_returns(r, k[..., layer], end, mask, gamma)
        parts[..., layer] = C - below
        below = C
    parts[..., L - 1] = y - below
    return np.where(mask[..., None], parts, 0.0)


def eq13_worked_example():
    """The docstring's example of telescoping_targets, for the notebook: a dict of the inputs
    (gamma, r, z of each layer) and the results (the return y, the parts y^1, y^2)."""
    gamma = 0.5
    r = np.ones((4, 1))
    z = np.array([[0.1, 0.2], [0.9, 0.3], [0.2, 0.8], [0.3, 0.1]])[:, None, :]   # (T, B, L)
    end = np.array([[0.0], [0.0], [0.0], [1.0]])
    mask = np.ones((4, 1), bool)
    y = segment_returns(r, np.zeros_like(r), end, mask, gamma)   # the whole-episode return
    parts = telescoping_targets(r, z > 0.5, y, end, mask, gamma)
    return {"gamma": gamma, "r": r[:, 0], "z": z[:, 0, :], "y": y[:, 0],
            "parts": parts[:, 0, :]}
