"""Algorithm 1 lines 8 and 12: a store of good trajectories, one per initial state s_0.

Line 12 records the action sequence of every episode that reached the goal; the store keeps the
shortest one per initial layout. Line 8 then lets a track "follow a good trajectory recorded for
the same initial state" instead of the actor, at a ratio that decays over training (line 19).
Line 2 gives the store a maximum size: once it holds max_size initial states, recording a new
one drops the state recorded first (first in, first out; a shorter trajectory for a state
already held replaces it in place). The store is plain arrays, in insertion order, so that a
checkpoint can hold it exactly.
"""

import numpy as np

from hrl_from_scratch.core.validate import check_float, check_int
from hrl_from_scratch.envs.taxi_rules import NO_PACKET


def _key(layout):
    return (layout.length, layout.base, layout.cart,
            NO_PACKET if layout.packet is None else layout.packet)


class TrajectoryStore:
    """{initial layout: shortest successful action sequence}, at most max_size entries
    (0: no limit)."""

    def __init__(self, max_size=0):
        self.max_size = check_int("max_size", max_size, low=0)
        self.best = {}

    def __len__(self):
        return len(self.best)

    def record(self, layouts, actions, steps, delivered):
        """Line 12: keep each delivered episode's actions if shorter than the stored ones.
        actions (T, B); steps (B,); delivered (B,) bool."""
        for i in np.flatnonzero(delivered):
            k, n = _key(layouts[i]), int(steps[i])
            if k not in self.best or n < len(self.best[k]):
                self.best[k] = np.array(actions[:n, i], dtype=np.int64)
            if self.max_size and len(self.best) > self.max_size:
                del self.best[next(iter(self.best))]       # the oldest initial state

    def get(self, layout):
        return self.best.get(_key(layout))

    def choose(self, layouts, ratio, rng):
        """Line 8: for each track, with probability `ratio`, the stored trajectory for its
        initial state (None when there is none or the draw says no). One draw per track."""
        ratio = check_float("ratio", ratio, low=0.0, high=1.0)
        draws = rng.random(len(layouts))
        return [self.get(lay) if d < ratio else None for lay, d in zip(layouts, draws)]

    def state_dict(self):
        keys = list(self.best)          # insertion order: the eviction order survives a reload
        n = max([len(v) for v in self.best.values()], default=0)
        acts = np.full((len(keys), n), -1, dtype=np.int64)
        for j, k in enumerate(keys):
            acts[j, :len(self.best[k])] = self.best[k]
        return {"keys": np.array(keys, dtype=np.int64).reshape(-1, 4), "actions": acts}

    def load_state_dict(self, d):
        self.best = {}
        for k, a in zip(d["keys"], d["actions"]):
            self.best[tuple(int(v) for v in k)] = a[a >= 0].astype(np.int64)


def decayed(start, episodes, decay_episodes, end=0.0):
    """Linear decay from start at episode 0 to end at decay_episodes (line 19)."""
    check_int("decay_episodes", decay_episodes, low=1)
    frac = min(1.0, episodes / decay_episodes)
    return float(start + (end - start) * frac)



