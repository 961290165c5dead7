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
    caches: object          # the base's cache of the T + 1 steps (networks.py), for backward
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


def make_input(config, obs, prev_a, prev_r, out=None):
    """x_t = [s_t, one-hot a_{t-1}, r_{t-1}] (B, D), written into out (zeros) when given."""
    B = obs.shape[0]
    x = np.zeros((B, config.input_size)) if out is None else out
    x[:, :4] = obs
    if config.prev_action_input:
        valid = np.flatnonzero(prev_a >= 0)
        x[valid, 4 + prev_a[valid]] = 1.0
    if config.prev_reward_input:
        x[:, -1] = prev_r
    return x


def choose(pi, eps, rng, greedy):
    """Line 7-8: the actor's action, sampled from pi mixed with eps of uniform noise (argmax
    when greedy). Draws the same random numbers whatever the values, so streams stay aligned."""
    u, explore, rand = rng.random(len(pi)), rng.random(len(pi)), rng.integers(4, size=len(pi))
    if greedy:
        return np.argmax(pi, axis=1)
    sampled = np.minimum((np.cumsum(pi, axis=1) < u[:, None]).sum(axis=1), 3)
    return np.where(explore < eps, rand, sampled)


def episode_buffers(T_max, B, config, F, L):
    """Per-episode arrays for up to T_max network steps (T_max - 1 env steps), filled row by row
    and cut to the episode's length at the end."""
    D, T = config.input_size, T_max - 1
    net = {"x": np.zeros((T_max, B, D)), "feats": np.empty((T_max, B, F)),
           "z": np.empty((T_max, B, L)) if L else None,
           "pi": np.empty((T_max, B, 4))}
    env_rec = {"actions": np.empty((T, B), np.int64), "rewards": np.empty((T, B)),
               "obs_next": np.empty((T, B, 4)), "term": np.empty((T, B), bool),
               "end": np.empty((T, B), bool), "mask": np.empty((T, B), bool)}
    oracle = {k: np.empty((T, B), np.int64) for k in ("pos", "packet", "base")}
    oracle["carrying"] = np.empty((T, B), bool)
    return net, env_rec, oracle


def collect(agent, config, layouts, rng, eps=0.0, greedy=False, follow=None, record_q=False):
    """Run one episode per layout in lockstep. follow: optional list (B) of action arrays or None
    (a stored good trajectory for the same initial state, line 8). Returns a Rollout, plus
    (Q, pi) per network step when record_q. Each step runs the base and the actor only (the
    critic's Q is not needed to act; record_q computes it for all steps at the end)."""
    B = len(layouts)
    env = VectorTaxi([lay.length for lay in layouts], max_steps=None,
                     delivery_reward=config.delivery_reward, step_penalty=config.step_penalty)
    env.max_steps = config.max_steps_factor * env.lengths
    obs, info = env.reset(seed=0, options={"layouts": layouts})
    T_max = int(env.max_steps.max()) + 1           # every track has ended after max_steps
    run = agent.base.start(B, T_max)
    net, env_rec, oracle = episode_buffers(T_max, B, config, agent.base.n_features,
                                       agent.base.n_layers)
    prev_a, prev_r = np.full(B, -1), np.zeros(B)
    follow = [None] * B if follow is None else follow
    followed = np.array([f is not None for f in follow])
    replaying = np.flatnonzero(followed)
    t = 0
    while True:
        x = make_input(config, obs, prev_a, prev_r, out=net["x"][t])
        f, z = agent.base.advance(run, x)
        pi = agent.policy(f)
        net["feats"][t], net["pi"][t] = f, pi
        if z is not None:
            net["z"][t] = z
        if info["done"].all():
            break
        if config.action_choice == "noisy_argmax_q":       # lines 7-8 literally: needs Q
            a = noisy_argmax_q(agent.critic.forward(f)[0], eps, rng, greedy)
        else:
            a = choose(pi, eps, rng, greedy)
        for i in replaying:
            if t < len(follow[i]):
                a[i] = follow[i][t]
        for k in oracle:
            oracle[k][t] = info[k]
        env_rec["mask"][t] = ~info["done"]
        obs, r, term, trunc, info = env.step(a)
        env_rec["actions"][t], env_rec["rewards"][t], env_rec["obs_next"][t] = a, r, obs
        env_rec["term"][t], env_rec["end"][t] = term, term | trunc
        prev_a, prev_r = a, r
        t += 1
    T = t
    e = {k: v[:T] for k, v in env_rec.items()}
    n = {k: None if v is None else v[:T + 1] for k, v in net.items()}
    ro = Rollout(n["x"], n["feats"], n["z"], agent.base.finish(run),
                 e["actions"], e["rewards"], e["obs_next"], e["term"].astype(float),
                 e["end"].astype(float), e["mask"], {k: v[:T] for k, v in oracle.items()},
                 list(layouts), info["elapsed"].copy(), e["term"].any(axis=0), followed)
    if record_q:
        T1, F = T + 1, agent.base.n_features
        Q = agent.heads(n["feats"].reshape(T1 * B, F))[0].reshape(T1, B, 4)
        return ro, Q, n["pi"]
    return ro
