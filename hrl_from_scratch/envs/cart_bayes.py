"""Reference predictors of the cart's next observation, for judging a learned predictor.

The quantity predicted is p(obs_t bit = 1 | everything before step t), where "everything" is
the past observations and actions (the level-1 label and the reward are functions of them on the
expert's traces). A bit is scored correct when (p > 1/2) matches it; a tie p = 1/2 scores 1/2,
the expected score of either choice.

    copy_previous    baseline: obs_t = obs_{t-1} (zeros at t = 0)
    WindowTable      the Bayes predictor given only the last n frames (obs, action): a lookup
                     table counted over a large sample of expert traces; as n grows it
                     approaches the filter below; with n = 0 it is the per-bit majority
                     baseline (each bit's most frequent value)
    belief_filter    the exact Bayes predictor given the whole past: a filter over the hidden
                     state (track length, cart cell, packet cell, carried, level-2 policy) that
                     runs the environment's own rules (CartDelivery, expert_action) on every
                     hypothesis; the prior is uniform over `lengths` and over the two level-3
                     policies, and the packet is uniform over the cells other than the cart's.

What is unpredictable: obs_0 (which edge the episode starts at), the packet-here bit at the step
the cart reaches the packet (the packet was placed at random), and an edge bit at the step the
cart reaches the far edge while the track length is not yet known.
"""

from collections import defaultdict

import numpy as np

from hrl_from_scratch.core.validate import check_int
from hrl_from_scratch.envs.cart_delivery import CartDelivery, expert_action, start_cell

N_BITS = 3
N_CODES = 1 + 4 * 2 ** N_BITS   # frame codes: 0 (no frame) and 1 + action + 4 obs


def frame_codes(trace):
    """One integer per step for (obs_t, action_t): 1 + action + 4 * (obs as a 3-bit number);
    0 is reserved for the empty frames before the episode."""
    bits = trace.obs.astype(int) @ (1 << np.arange(N_BITS))
    return 1 + trace.action.astype(int) + 4 * bits


def window_frames(trace, n):
    """(T, n) array: the n frame codes before every step, newest first (0 = no frame)."""
    n = check_int("n", n, low=0)
    codes = np.concatenate([np.zeros(n, dtype=int), frame_codes(trace)])
    steps, back = np.arange(len(trace.action))[:, None], np.arange(1, n + 1)[None, :]
    return codes[steps + n - back]


def window_keys(trace, n):
    """The n frames before every step, newest first, as tuples of frame codes (0 = no frame)."""
    return [tuple(row) for row in window_frames(trace, n).tolist()]


class WindowTable:
    """p(obs_t bits | the last n frames), counted over sample traces (the Bayes predictor that
    sees the window and nothing else, for the sample's distribution of track lengths)."""

    def __init__(self, traces, n):
        self.n = check_int("n", n, low=0)
        frames = np.concatenate([window_frames(tr, self.n) for tr in traces])       # (N, n)
        obs = np.concatenate([tr.obs for tr in traces])
        seen = np.concatenate([np.ones((len(obs), 1)), obs], axis=1)   # [1, obs bits] per step
        which = np.zeros(len(frames), dtype=int)       # window number, frame by frame
        for column in frames.T:   # (number so far, next frame) renumbered: no overflow for any n
            which = np.unique(which * N_CODES + column, return_inverse=True)[1]
        first = np.unique(which, return_index=True)[1]
        counts = np.zeros((len(first), N_BITS + 1))
        np.add.at(counts, which, seen)                  # [steps, bit counts] per window
        self.counts = {tuple(k): c for k, c in zip(frames[first].tolist(), counts)}
        total = counts.sum(axis=0)
        self.marginal = total[1:] / total[0]
        self.unseen = 0

    def predict(self, trace):
        """(T, 3) p(bit = 1); a window never met in the sample gets the bits' marginal (counted
        in self.unseen)."""
        out = []
        for key in window_keys(trace, self.n):
            c = self.counts.get(key)
            if c is None:
                self.unseen += 1
                out.append(self.marginal)
            else:
                out.append(c[1:] / c[0])
        return np.array(out)


def copy_previous(trace):
    """(T, 3): predict obs_t = obs_{t-1}, zeros before the episode."""
    return np.concatenate([np.zeros((1, N_BITS)), trace.obs[:-1]])


def _env(L, pos, packet, carrying):
    env = CartDelivery(L)
    env.pos, env.packet, env.carrying = pos, packet, carrying
    return env


def _prior(lengths):
    belief = defaultdict(float)
    for L in lengths:
        for label3 in (0, 1):
            start = start_cell(L, label3)
            cells = [c for c in range(L) if c != start]
            for packet in cells:
                # state: (length, cart cell, packet cell, carried, level-2 policy = label3 at t=0)
                belief[(L, start, packet, False, label3)] += 1.0 / (len(lengths) * 2 * len(cells))
    return belief


def _advance(belief, obs, action, rng):
    """Condition on obs_t and action_t, then apply the step: returns the belief before t + 1."""
    new = defaultdict(float)
    for (L, pos, packet, carrying, label2), w in belief.items():
        env = _env(L, pos, packet, carrying)
        if not np.array_equal(env.observe(), obs) or expert_action(env, label2)[0] != action:
            continue
        env.rng = rng
        _, reward = env.step(action)
        if reward > 0:   # a new packet at a random cell other than the cart's; the policy flips
            cells = [c for c in range(L) if c != env.pos]
            for c in cells:
                new[(L, env.pos, c, False, 1 - label2)] += w / len(cells)
        else:
            new[(L, env.pos, env.packet, env.carrying, label2)] += w
    total = sum(new.values())
    if total == 0:
        raise ValueError("trace: expected a trace of the expert on one of `lengths`, got a step "
                         "no hypothesis explains")
    return {s: w / total for s, w in new.items()}


def belief_filter(trace, lengths):
    """(T, 3) exact p(obs_t bit = 1 | obs_<t, action_<t) under the prior described above."""
    lengths = [check_int("lengths", L, low=3) for L in lengths]
    if trace.length not in lengths:
        raise ValueError(f"lengths: expected the trace's length {trace.length} among {lengths}")
    belief, out = _prior(lengths), []
    rng = np.random.default_rng(0)   # env.step needs one; its packet draw is replaced above
    for obs, action in zip(trace.obs, trace.action):
        p = np.zeros(N_BITS)
        for (L, pos, packet, carrying, _), w in belief.items():
            p += w * _env(L, pos, packet, carrying).observe()
        out.append(p)
        belief = _advance(belief, obs, action, rng)
    return np.array(out)


def bits_correct(p, obs):
    """Per-bit score of predictions p against obs (same shape): 1 if (p > 1/2) == obs, 1/2 on a
    tie p == 1/2, else 0."""
    p, obs = np.asarray(p, dtype=float), np.asarray(obs) > 0.5
    return np.where(np.abs(p - 0.5) < 1e-9, 0.5, ((p > 0.5) == obs).astype(float))


def predictable(p, tol=1e-12):
    """Bits whose exact Bayes probability is 0 or 1: known for certain from the past."""
    p = np.asarray(p, dtype=float)
    return (p < tol) | (p > 1 - tol)
