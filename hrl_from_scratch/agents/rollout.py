"""Algorithm 1 lines 4-12: one episode on each of B tracks, stepped in lockstep (the B agents).

Every episode starts from the zero state (all B start together, so no track is ever reset in the
middle of a batch); a track that has finished stays frozen in the VectorTaxi and its later steps
are masked out of every loss. The base is stepped once more after the last track finishes, so
that row T of the features gives the value after each track's final step (the bootstrap of an
episode cut by max steps).

The network's input at step t is x_t = [s_t (4 bits), one-hot a_{t-1}, r_{t-1}] (the last two
with the config's prev_action_input / prev_reward_input), zeros for a_{-1} and r_{-1}.
"""

from dataclasses import dataclass

import numpy as np

from hrl_from_scratch.agents.action_choice import noisy_argmax_q
from hrl_from_scratch.envs.vector import VectorTaxi


@dataclass
class Rollout:
    """Arrays are time-major; T env steps, T + 1 network steps."""

    x: np.ndarray           # (T + 1, B, D) network inputs
    feats: np.ndarray       # (T + 1, B, F) base features
    z: np.ndarray | None    # (T + 1, B, L) indicators
    caches: list            # T + 1 base step caches
    actions: np.ndarray     # (T, B) int
    rewards: np.ndarray     # (T, B) environment reward r
    obs_next: np.ndarray    # (T, B, 4) observation after action t
    term: np.ndarray        # (T, B) delivery at step t
    end: np.ndarray         # (T, B) last step of the episode (delivery or max steps)
    mask: np.ndarray        # (T, B) track still running at step t
    oracle: dict            # (T, B) pos, carrying, packet, base when action t was chosen
    layouts: list
    steps: np.ndarray       # (B,) episode lengths
    delivered: np.ndarray   # (B,) bool
    followed: np.ndarray    # (B,) bool: the track replayed a stored trajectory (line 8)

    @property
    def T(self):
        return self.actions.shape[0]


def make_input(config, obs, prev_a, prev_r):
    parts = [obs]
    if config.prev_action_input:
        onehot = np.zeros((obs.shape[0], 4))
        valid = prev_a >= 0
        onehot[np.flatnonzero(valid), prev_a[valid]] = 1.0
        parts.append(onehot)
    if config.prev_reward_input:
        parts.append(prev_r[:, None])
    return np.concatenate(parts, axis=1)


def choose(pi, eps, rng, greedy):
    """Line 7-8: the actor's action, sampled from pi mixed with eps of uniform noise (argmax
    when greedy). Draws the same random numbers whatever the values, so streams stay aligned."""
    u, explore, rand = rng.random(len(pi)), rng.random(len(pi)), rng.integers(4, size=len(pi))
    if greedy:
        return np.argmax(pi, axis=1)
    sampled = np.minimum((np.cumsum(pi, axis=1) < u[:, None]).sum(axis=1), 3)
    return np.where(explore < eps, rand, sampled)


def collect(agent, config, layouts, rng, eps=0.0, greedy=False, follow=None, record_q=False):
    """Run one episode per layout in lockstep. follow: optional list (B) of action arrays or None
    (a stored good trajectory for the same initial state, line 8). Returns a Rollout, plus
    (Q, pi) per network step when record_q."""
    B = len(layouts)
    env = VectorTaxi([lay.length for lay in layouts], max_steps=None,
                     delivery_reward=config.delivery_reward, step_penalty=config.step_penalty)
    env.max_steps = config.max_steps_factor * env.lengths
    obs, info = env.reset(seed=0, options={"layouts": layouts})
    state = agent.base.zero_state(B)
    prev_a, prev_r = np.full(B, -1), np.zeros(B)
    follow = [None] * B if follow is None else follow
    followed = np.array([f is not None for f in follow])
    net = {k: [] for k in ("x", "feats", "z", "caches", "Q", "pi")}
    env_rec = {k: [] for k in ("actions", "rewards", "obs_next", "term", "end", "mask")}
    oracle = {k: [] for k in ("pos", "carrying", "packet", "base")}
    while True:
        x = make_input(config, obs, prev_a, prev_r)
        f, z, state, c = agent.base.step(x, state)
        Q, _, pi, _ = agent.heads(f)
        for k, v in zip(net, (x, f, z, c, Q, pi)):
            net[k].append(v)
        if info["done"].all():
            break
        if config.action_choice == "noisy_argmax_q":
            a = noisy_argmax_q(Q, eps, rng, greedy)         # lines 7-8 literally
        else:
            a = choose(pi, eps, rng, greedy)
        t = len(env_rec["actions"])
        for i in np.flatnonzero(followed):
            if t < len(follow[i]):
                a[i] = follow[i][t]
        for k in oracle:
            oracle[k].append(info[k])
        mask = ~info["done"]
        obs, r, term, trunc, info = env.step(a)
        for k, v in zip(env_rec, (a, r, obs, term, term | trunc, mask)):
            env_rec[k].append(v)
        prev_a, prev_r = a, r
    e = {k: np.stack(v) for k, v in env_rec.items()}
    ro = Rollout(np.stack(net["x"]), np.stack(net["feats"]),
                 None if net["z"][0] is None else np.stack(net["z"]), net["caches"],
                 e["actions"], e["rewards"], e["obs_next"], e["term"].astype(float),
                 e["end"].astype(float), e["mask"], {k: np.stack(v) for k, v in oracle.items()},
                 list(layouts), info["elapsed"].copy(), e["term"].any(axis=0), followed)
    if record_q:
        return ro, np.stack(net["Q"]), np.stack(net["pi"])
    return ro
