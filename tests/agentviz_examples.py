"""Synthetic Traces shared by test_trace.py, test_metrics.py and test_viz_agent.py.

table3_trace / table5_trace copy the first 14 / all 18 columns of the dissertation's Tables 3
and 5 (position, observation, action, both indicators, has-packet); Q, V, the predictor and the
rewards are not in the tables, so they are seeded random numbers.
"""

import numpy as np

from hrl_from_scratch.agents.trace import Trace

TABLE3 = {
    "layout": (10, 1, 1, 7),  # length, base, cart, packet (Table 2)
    "positions": "1 2 3 4 5 6 7 7 6 5 4 3 2 1",
    "observations": "0000 0000 0000 0000 0000 0000 0100 0000 0000 0000 0000 0000 0000 0010",
    "actions": "1 1 1 1 1 1 2 0 0 0 0 0 0 3",
    "z1": "0.36 0.47 0.50 0.50 0.50 0.50 0.50 0.86 0.50 0.52 0.49 0.48 0.49 0.49",
    "z2": "0.51 0.51 0.51 0.51 0.51 0.51 0.51 0.47 0.55 0.54 0.52 0.51 0.51 0.50",
    "has_packet": "0 0 0 0 0 0 0 1 1 1 1 1 1 1",
}

TABLE5 = {
    "layout": (10, 7, 1, None),  # no packet (Table 4)
    "positions": "1 2 3 4 5 6 7 8 9 8 7 6 5 4 3 2 1 0",
    "observations": "0000 0000 0000 0000 0000 0000 0010 0000 0001 0000 0010 0000 0000 0000 "
                    "0000 0000 0000 1000",
    "actions": "1 1 1 1 1 1 1 1 0 0 0 0 0 0 0 0 0 1",
    "z1": "0.50 0.50 0.51 0.51 0.51 0.51 0.51 0.50 0.51 0.47 0.48 0.50 0.51 0.50 0.50 0.50 "
          "0.50 0.50",
    "z2": "0.51 0.51 0.51 0.51 0.50 0.50 0.50 0.51 0.51 0.57 0.55 0.53 0.55 0.55 0.56 0.56 "
          "0.57 0.57",
    "has_packet": "0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0",
}


def from_table(table, terminated, seed=0):
    ints = {k: np.array(table[k].split(), dtype=int) for k in ("positions", "actions")}
    T = ints["actions"].size
    rng = np.random.default_rng(seed)
    rewards = np.full(T, -0.05)
    if terminated:
        rewards[-1] = 1.0
    return Trace(
        layout=table["layout"],
        observations=np.array([[int(b) for b in o] for o in table["observations"].split()]),
        has_packet=np.array(table["has_packet"].split(), dtype=int).astype(bool),
        z=np.stack([np.array(table[k].split(), dtype=float) for k in ("z1", "z2")], axis=1),
        Q=rng.normal(size=(T, 4)), V=rng.normal(size=T),
        p_next_obs=rng.uniform(size=(T, 4)), p_reward=rng.normal(size=T),
        rewards=rewards, terminated=terminated, truncated=not terminated, **ints)


def table3_trace():
    return from_table(TABLE3, terminated=True)


def table5_trace():
    return from_table(TABLE5, terminated=False)


def delivery_trace(k, z, length=12):
    """Cart and base at 0, packet at k >= 1: right x k, pick, left x k, drop (T = 2k + 2, pickup k).

    z: (T,) or (T, L) indicator values.
    """
    actions = np.array([1] * k + [2] + [0] * k + [3])
    positions = np.array(list(range(k + 1)) + list(range(k, -1, -1)))
    T = actions.size
    obs = np.zeros((T, 4), dtype=int)
    obs[positions == 0, 0] = 1
    obs[positions == 0, 2] = 1
    obs[k, 1] = 1
    has = np.arange(T) > k
    z = np.asarray(z, dtype=float).reshape(T, -1)
    return Trace(layout=(length, 0, 0, k), positions=positions, observations=obs,
                 actions=actions, has_packet=has, z=z, Q=np.zeros((T, 4)), V=np.zeros(T),
                 p_next_obs=np.full((T, 4), 0.5), p_reward=np.zeros(T),
                 rewards=np.full(T, -0.05), terminated=True, truncated=False)


def spike(T, at, base=0.5, height=0.9):
    z = np.full(T, base)
    z[at] = height
    return z
