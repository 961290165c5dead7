"""The oracle MDP of the taxi (full state, no hidden parts), solved by value iteration for Q* and
V* (Eq. 11), and tabular Q-learning (Eq. 11's update rule) on the oracle state or on the raw
4-bit observation.

Oracle state s = (pos, carrying, packet, base) on a track of length L, flattened as
    s = (base * (L + 2) + k) * L + pos,   k = packet cell (0 .. L-1), L carried, L+1 absent.
The transition tables are computed by the env's own rule book (envs/taxi_rules.transition), so
they cannot drift from what Taxi1D and VectorTaxi do. Delivery is terminal.
"""

import numpy as np
from tqdm.auto import tqdm

from hrl_from_scratch.core.validate import check_float, check_int, check_rng
from hrl_from_scratch.envs.taxi_rules import (
    MIN_LENGTH,
    NO_PACKET,
    observation_code,
    observe,
    transition,
)
from hrl_from_scratch.envs.vector import VectorTaxi


class OracleMDP:
    """Tables of the oracle MDP of one track length, over all S = L * (L + 2) * L states:
    next_state (S, 4), delivered (S, 4), reward (S, 4) = step_penalty + delivery_reward *
    delivered, obs (S, 4) and code (S,) the observation bits of each state."""

    def __init__(self, length, delivery_reward=1.0, step_penalty=-0.05):
        L = self.length = check_int("length", length, low=MIN_LENGTH)
        self.delivery_reward = check_float("delivery_reward", delivery_reward)
        self.step_penalty = check_float("step_penalty", step_penalty)
        base, k, pos = (a.ravel() for a in np.meshgrid(np.arange(L), np.arange(L + 2),
                                                       np.arange(L), indexing="ij"))
        self.pos, self.base = pos, base
        self.carrying = k == L
        self.packet = np.where(k < L, k, NO_PACKET)
        self.num_states = len(pos)
        actions = np.arange(4)[None, :]
        pos_, carrying_, packet_, base_ = (x[:, None] for x in (pos, self.carrying,
                                                                self.packet, base))
        p2, c2, k2, delivered = transition(pos_, carrying_, packet_, base_, L, actions)
        self.next_state = self.index(p2, c2, k2, base_)
        self.delivered = delivered
        self.reward = self.step_penalty + self.delivery_reward * delivered
        self.obs = observe(pos, self.packet, base, L)
        self.code = observation_code(self.obs)

    def index(self, pos, carrying, packet, base):
        """Flat state index of oracle states given as (broadcastable) arrays."""
        L = self.length
        k = np.where(carrying, L, np.where(np.asarray(packet) == NO_PACKET, L + 1, packet))
        return (np.asarray(base) * (L + 2) + k) * L + np.asarray(pos)

    def initial_state(self, layout):
        """State index at the start of an episode with this layout."""
        packet = NO_PACKET if layout.packet is None else layout.packet
        return int(self.index(layout.cart, False, packet, layout.base))


def value_iteration(mdp, gamma=0.95, tol=1e-12, max_iter=100_000):
    """Eq. (11): V(s) = max_a (R(s, a) + gamma sum_s' P(s' | s, a) V(s')),
    Q(s, a) = R(s, a) + gamma sum_s' P(s' | s, a) V(s'), solved on the oracle MDP.

    The taxi is deterministic, so sum_s' P(s'|s,a) V(s') is V(next_state[s, a]); a delivery
    ends the episode, so its successor contributes nothing. Iterates the Bellman optimality
    backup until the largest change is below tol. Returns (Q (S, 4), V (S,)).
    Departure: the text writes R(s); the taxi's reward depends on the action (the delivering
    drop), so R(s, a) is used, the reward of taking a in s.
    """
    gamma = check_float("gamma", gamma, low=0.0, high=1.0)
    if gamma >= 1.0:
        raise ValueError(f"gamma: expected a value below 1 (episodes without packet never end), "
                         f"got {gamma}")
    V = np.zeros(mdp.num_states)
    for _ in range(check_int("max_iter", max_iter, low=1)):
        Q = mdp.reward + gamma * np.where(mdp.delivered, 0.0, V[mdp.next_state])
        # max over the four actions as three pairwise maxima: Q.max(axis=1) reduces a length-4
        # axis at about 40 times the cost
        V_new = np.maximum(np.maximum(Q[:, 0], Q[:, 1]), np.maximum(Q[:, 2], Q[:, 3]))
        if np.max(np.abs(V_new - V)) < tol:
            return Q, V_new
        V = V_new
    raise RuntimeError(f"value_iteration: no convergence to tol={tol} in {max_iter} sweeps")


class ObservationEncoder:
    """The raw 4 bits as a table row: Table 2's code, 16 states. Memoryless, hence aliased."""

    num_states = 16

    def __call__(self, obs, state):
        return observation_code(obs)


class OracleEncoder:
    """The oracle state (pos, carrying, packet, base) read from info, as OracleMDP indexes it."""

    def __init__(self, length):
        self.mdp = OracleMDP(length)
        self.num_states = self.mdp.num_states

    def __call__(self, obs, state):
        if np.any(state["length"] != self.mdp.length):
            raise ValueError(f"info['length']: expected {self.mdp.length} on every track, "
                             f"got {np.unique(state['length']).tolist()}")
        return self.mdp.index(state["pos"], state["carrying"], state["packet"], state["base"])


class GreedyPolicy:
    """act = argmax_a Q[encoder(obs, info), a] (ties to the lowest action)."""

    def __init__(self, Q, encoder):
        self.Q, self.encoder = Q, encoder

    def reset(self, num_envs=1):
        pass

    def act(self, obs, info):
        return np.argmax(self.Q[self.encoder(np.atleast_2d(obs), info)], axis=1)


def q_learning(env, encoder, steps, rng, alpha=0.2, gamma=0.95, epsilon=(1.0, 0.05),
               progress=True):
    """Eq. (11), the update rule: Q(s, a) <- Q(s, a) + alpha (r + gamma max_a' Q(s', a') - Q(s, a)),
    epsilon-greedy on a VectorTaxi with auto_reset=True, `steps` lockstep steps of B tracks.

    encoder(obs, info) -> (B,) table rows: OracleEncoder (full state) or ObservationEncoder
    (the 4 bits). A delivery is terminal (no bootstrap); a time-limit truncation bootstraps
    from the state reached. epsilon decays linearly from epsilon[0] to epsilon[1].
    Departure: the printed update, Q + alpha (R(s) + gamma max_a' (Q(s, a') - Q(s, a))), has a
    misplaced bracket (it subtracts Q(s, a) inside the max and scales it by gamma, and bootstraps
    from s instead of s'); this is the standard rule it stands for.
    Departure: the B tracks' updates of one step are applied together, each (s, a) moved by
    alpha times the mean of its TD errors in that step (the batch axis stays vectorised).
    Returns Q (num_states, 4).
    """
    if not isinstance(env, VectorTaxi) or not env.auto_reset:
        raise ValueError(f"env: expected a VectorTaxi with auto_reset=True, got {env!r}")
    steps = check_int("steps", steps, low=1)
    rng = check_rng("rng", rng)
    alpha = check_float("alpha", alpha, low=0.0, high=1.0, low_open=True)
    gamma = check_float("gamma", gamma, low=0.0, high=1.0)
    eps0, eps1 = (check_float(f"epsilon[{i}]", e, low=0.0, high=1.0) for i, e in enumerate(epsilon))
    Q = np.zeros((encoder.num_states, 4))
    obs, info = env.reset(seed=int(rng.integers(2**31)))
    B = env.num_envs
    for t in tqdm(range(steps), disable=not progress, desc="q-learning"):
        eps = eps0 + (eps1 - eps0) * t / max(1, steps - 1)
        s = encoder(obs, info)
        explore = rng.random(B) < eps
        a = np.where(explore, rng.integers(4, size=B), np.argmax(Q[s], axis=1))
        obs, r, terminated, truncated, info2 = env.step(a)
        s_next = encoder(info2["final_obs"], {**info2, **info2["final"]})
        target = r + gamma * np.where(terminated, 0.0, Q[s_next].max(axis=1))
        td_sum = np.zeros_like(Q)
        count = np.zeros_like(Q)
        np.add.at(td_sum, (s, a), target - Q[s, a])
        np.add.at(count, (s, a), 1.0)
        Q += alpha * td_sum / np.maximum(count, 1.0)
        if not np.all(np.isfinite(Q)):
            raise FloatingPointError(f"q_learning: the Q update at step {t} gave NaN or inf")
        info = info2
    return Q
