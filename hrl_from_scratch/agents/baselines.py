"""The yardsticks every taxi agent is held against: the oracle's shortest path, the scripted
search-and-deliver policy (the best an agent seeing only the 4 bits can do under the default
start, see belief_search.py), a uniformly random policy, and `evaluate`, which scores a policy
against the oracle and the scripted policy on the same episodes.

A policy is any object with
    reset(num_envs)          start B fresh episodes (clears any memory)
    act(obs, info) -> (B,)   int actions for obs (B, 4); info is the env's dict of (B,) arrays
Policies with memory also have reset_tracks(mask) for tracks that start a new episode while the
others go on (VectorTaxi with auto_reset=True). Policies that only look at obs ignore info.
"""

import numpy as np

from hrl_from_scratch.core.validate import check_array, check_int
from hrl_from_scratch.envs.taxi import Taxi1D
from hrl_from_scratch.envs.taxi_rules import DROP, LEFT, PICK, RIGHT, check_layout
from hrl_from_scratch.envs.vector import VectorTaxi


def oracle_steps(layout):
    """The fewest steps with full knowledge: |cart - packet| + 1 + |packet - base| + 1 (walk to
    the packet, pick, walk to the base, drop). None for a layout without packet."""
    length, base, cart, packet = check_layout("layout", tuple(layout))
    if packet is None:
        return None
    return abs(cart - packet) + 1 + abs(packet - base) + 1


# the scripted policy's modes: searching for the packet or carrying it, and which way it heads
SEARCH_RIGHT, SEARCH_LEFT, CARRY_LEFT, CARRY_RIGHT = 0, 1, 2, 3


class ScriptedPolicy:
    """Search and deliver with three bits of memory (mode: 2 bits, base_seen: 1 bit).

    Search: go right until the packet or the right edge; at the right edge turn and go left
    (the packet must lie behind); at the left edge turn again (only without a packet: the
    patrol of Table 5). Pick where the packet is seen. Deliver: head for the base and drop
    there. Which way is the base? Found while searching right: left (under the default start
    the cart began on it; under start="random", if it was not passed it lies behind the start,
    or ahead, and the cart bounces off the left edge to find it). Found while searching left:
    right if the base was passed on the way back, else left.

    Works on one track (obs (4,) -> int) or a batch (obs (B, 4) -> (B,) ints) after
    reset(num_envs). Under the default start its mean over all layouts is exactly length + 2
    steps (tests/test_baselines.py).
    """

    def __init__(self):
        self.mode = None
        self.base_seen = None

    def reset(self, num_envs=1):
        B = check_int("num_envs", num_envs, low=1)
        self.mode = np.full(B, SEARCH_RIGHT, dtype=np.int64)
        self.base_seen = np.zeros(B, dtype=bool)

    def reset_tracks(self, mask):
        """Forget the memory of the tracks in `mask` (B,) bool, which start new episodes."""
        mask = check_array("mask", np.asarray(mask), shape=self.mode.shape, dtype_kind=None)
        self.mode[mask] = SEARCH_RIGHT
        self.base_seen[mask] = False

    def act(self, obs, info=None):
        single = np.ndim(obs) == 1
        obs = np.atleast_2d(obs)
        if self.mode is None or len(self.mode) != len(obs):
            raise RuntimeError(f"act: call reset({len(obs)}) before acting on {len(obs)} tracks")
        left_edge, packet, base, right_edge = (obs > 0.5).T
        m = self.mode
        self.base_seen |= base
        searching = m <= SEARCH_LEFT
        pick = searching & packet
        deliver = ~searching & base
        # turn at an edge (searching: the packet is not this way; carrying: the base is not)
        m = np.where((m == SEARCH_RIGHT) & right_edge, SEARCH_LEFT, m)
        m = np.where((m == SEARCH_LEFT) & left_edge, SEARCH_RIGHT, m)
        m = np.where((m == CARRY_LEFT) & left_edge, CARRY_RIGHT, m)
        m = np.where((m == CARRY_RIGHT) & right_edge, CARRY_LEFT, m)
        action = np.where((m == SEARCH_RIGHT) | (m == CARRY_RIGHT), RIGHT, LEFT)
        action = np.where(pick, PICK, np.where(deliver, DROP, action))
        after_left_search = np.where(self.base_seen, CARRY_RIGHT, CARRY_LEFT)
        carry_mode = np.where(self.mode == SEARCH_RIGHT, CARRY_LEFT, after_left_search)
        self.mode = np.where(pick, carry_mode, m)
        return int(action[0]) if single else action


class RandomPolicy:
    """Uniformly random actions from its own generator (seeded once, at construction)."""

    def __init__(self, seed=0):
        self.rng = np.random.default_rng(check_int("seed", seed, low=0))
        self.num_envs = None

    def reset(self, num_envs=1):
        self.num_envs = check_int("num_envs", num_envs, low=1)

    def act(self, obs, info=None):
        return self.rng.integers(4, size=np.atleast_2d(obs).shape[0])


def rollout(policy, env, seed=None, options=None):
    """Run one episode on every track of `env` (a VectorTaxi without auto_reset) in lockstep
    until all are done. Returns dict(layouts, steps (B,), delivered (B,), returns (B,))."""
    if not isinstance(env, VectorTaxi) or env.auto_reset:
        raise ValueError(f"env: expected a VectorTaxi with auto_reset=False, got {env!r}")
    obs, info = env.reset(seed=seed, options=options)
    layouts = env.layouts
    policy.reset(env.num_envs)
    delivered = np.zeros(env.num_envs, dtype=bool)
    returns = np.zeros(env.num_envs)
    while not info["done"].all():
        obs, reward, terminated, truncated, info = env.step(policy.act(obs, info))
        delivered |= terminated
        returns += reward
    return dict(layouts=layouts, steps=info["elapsed"], delivered=delivered, returns=returns)


def scripted_steps(layouts, max_steps=None):
    """Steps the scripted policy takes on each layout (its episode length; max_steps when it
    fails to deliver). All layouts run together as one VectorTaxi batch."""
    layouts = [check_layout(f"layouts[{i}]", tuple(lay)) for i, lay in enumerate(layouts)]
    env = VectorTaxi([lay.length for lay in layouts], max_steps=max_steps, seed=0)
    return rollout(ScriptedPolicy(), env, options={"layouts": layouts})["steps"]


def _batched(info):
    return {k: np.array([v]) for k, v in info.items() if k != "layout"}


def _single_env_episodes(policy, env, episodes, seed):
    layouts, steps, delivered = [], [], []
    for e in range(episodes):
        obs, info = env.reset(seed=seed if e == 0 else None)
        layouts.append(info["layout"])
        policy.reset(1)
        terminated = truncated = False
        while not (terminated or truncated):
            action = policy.act(obs[None], _batched(info))[0]
            obs, _, terminated, truncated, info = env.step(int(action))
        steps.append(info["elapsed"])
        delivered.append(terminated)
    return layouts, np.array(steps), np.array(delivered)


def _vector_episodes(policy, env, episodes, seed):
    layouts, steps, delivered = [], [], []
    first = True
    while len(layouts) < episodes:
        out = rollout(policy, env, seed=seed if first else None)
        first = False
        layouts += out["layouts"]
        steps.append(out["steps"])
        delivered.append(out["delivered"])
    n = episodes
    return layouts[:n], np.concatenate(steps)[:n], np.concatenate(delivered)[:n]


def evaluate(policy, env, episodes=1000, seed=0):
    """Score `policy` on `episodes` episodes drawn from `env` (a Taxi1D, or a VectorTaxi with
    auto_reset=False run in batches of B) after seeding it with `seed`.

    Returns a dict with
      success_rate            share of episodes with a packet that end in a delivery
      mean_steps              mean episode length (a failure counts its full length, max_steps)
      mean_ratio_to_oracle    mean over episodes of steps / oracle_steps(layout)
      mean_ratio_to_scripted  mean over episodes of steps / the scripted policy's steps
    all over the same episodes (those with a packet; episodes without one cannot succeed and
    have no oracle, they are only counted in no_packet_episodes), plus the per-episode arrays
    steps, oracle_steps, scripted_steps, delivered, has_packet and the list of layouts.
    """
    episodes = check_int("episodes", episodes, low=1)
    seed = check_int("seed", seed, low=0)
    if isinstance(env, Taxi1D):
        layouts, steps, delivered = _single_env_episodes(policy, env, episodes, seed)
        max_steps = env.max_steps
    elif isinstance(env, VectorTaxi) and not env.auto_reset:
        layouts, steps, delivered = _vector_episodes(policy, env, episodes, seed)
        max_steps = env.fixed_max_steps
    else:
        raise ValueError(f"env: expected a Taxi1D or a VectorTaxi with auto_reset=False, "
                         f"got {env!r}")
    has_packet = np.array([lay.packet is not None for lay in layouts])
    with_packet = [lay for lay in layouts if lay.packet is not None]
    oracle = np.array([oracle_steps(lay) for lay in with_packet], dtype=np.int64)
    scripted = scripted_steps(with_packet, max_steps) if with_packet else np.zeros(0, np.int64)
    s = steps[has_packet]
    return dict(
        success_rate=float(delivered[has_packet].mean()) if with_packet else float("nan"),
        mean_steps=float(s.mean()) if with_packet else float("nan"),
        mean_ratio_to_oracle=float((s / oracle).mean()) if with_packet else float("nan"),
        mean_ratio_to_scripted=float((s / scripted).mean()) if with_packet else float("nan"),
        episodes=episodes, no_packet_episodes=int((~has_packet).sum()),
        steps=steps, oracle_steps=oracle, scripted_steps=scripted, delivered=delivered,
        has_packet=has_packet, layouts=layouts)
