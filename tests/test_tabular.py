import numpy as np
import pytest

from hrl_from_scratch.agents.baselines import oracle_steps, rollout
from hrl_from_scratch.agents.tabular import (
    GreedyPolicy,
    ObservationEncoder,
    OracleEncoder,
    OracleMDP,
    q_learning,
    value_iteration,
)
from hrl_from_scratch.core.equations import EQUATIONS, resolve
from hrl_from_scratch.envs import NO_PACKET, Taxi1D, VectorTaxi, all_layouts, observation_code


def greedy_steps(Q, encoder, layouts):
    env = VectorTaxi([lay.length for lay in layouts], seed=0)
    out = rollout(GreedyPolicy(Q, encoder), env, options={"layouts": layouts})
    return out["steps"], out["delivered"]


def test_state_index_round_trips_and_tables_follow_the_env():
    mdp = OracleMDP(6)
    S = mdp.num_states
    assert S == 6 * 8 * 6
    assert np.array_equal(mdp.index(mdp.pos, mdp.carrying, mdp.packet, mdp.base), np.arange(S))
    env = Taxi1D(6)
    rng = np.random.default_rng(0)
    for lay in all_layouts(6, "random"):
        obs, info = env.reset(options={"layout": lay})
        s = mdp.initial_state(lay)
        for _ in range(12):
            assert np.array_equal(mdp.obs[s], obs)
            a = int(rng.integers(4))
            obs, r, terminated, truncated, info = env.step(a)
            assert mdp.reward[s, a] == r and mdp.delivered[s, a] == terminated
            s = int(mdp.next_state[s, a])
            if terminated:
                break
            assert s == mdp.index(info["pos"], info["carrying"], info["packet"], info["base"])


@pytest.mark.parametrize("length", [6, 10])
def test_value_iteration_gives_the_closed_form_start_values(length):
    gamma, penalty, reward = 0.95, -0.05, 1.0
    mdp = OracleMDP(length)
    Q, V = value_iteration(mdp, gamma)
    for lay in all_layouts(length, "random"):
        n = oracle_steps(lay)
        closed = sum(penalty * gamma**t for t in range(n)) + reward * gamma ** (n - 1)
        assert V[mdp.initial_state(lay)] == pytest.approx(closed, abs=1e-10)
    no_packet = (~mdp.carrying) & (mdp.packet == NO_PACKET)
    assert np.allclose(V[no_packet], penalty / (1 - gamma))
    bellman = mdp.reward + gamma * np.where(mdp.delivered, 0.0, V[mdp.next_state])
    assert np.abs(Q - bellman).max() < 1e-10 and np.abs(Q.max(1) - V).max() < 1e-10


def test_greedy_on_q_star_walks_the_oracle_paths():
    for length in (4, 9, 12):
        Q, _ = value_iteration(OracleMDP(length))
        layouts = all_layouts(length, "random")
        steps, delivered = greedy_steps(Q, OracleEncoder(length), layouts)
        assert delivered.all() and steps.tolist() == [oracle_steps(lay) for lay in layouts]


def test_equation_11_points_at_value_iteration():
    eq = next(e for e in EQUATIONS if e.number == 11)
    assert resolve(eq.target) is value_iteration
    assert "Departure:" in value_iteration.__doc__ and "Departure:" in q_learning.__doc__


def test_q_learning_on_the_oracle_state_reaches_the_oracle_lengths():
    length = 6
    env = VectorTaxi(length, 32, auto_reset=True, seed=3)
    encoder = OracleEncoder(length)
    Q = q_learning(env, encoder, 3000, np.random.default_rng(0), progress=False)
    layouts = all_layouts(length)
    steps, delivered = greedy_steps(Q, encoder, layouts)
    assert delivered.all() and steps.tolist() == [oracle_steps(lay) for lay in layouts]


def test_q_learning_on_the_raw_bits_cannot_deliver():
    length = 6
    env = VectorTaxi(length, 32, auto_reset=True, seed=3)
    Q = q_learning(env, ObservationEncoder(), 3000, np.random.default_rng(0), progress=False)
    _, delivered = greedy_steps(Q, ObservationEncoder(), all_layouts(length))
    assert not delivered.any()


def test_no_memoryless_policy_of_the_four_bits_ever_delivers():
    # Delivery needs "drop" on the base's bits 0010, which is also what the cart sees at the
    # start, where "drop" does nothing: a memoryless policy either never leaves or never drops.
    # The argument holds for every length; the enumeration checks it on one.
    length = 5
    codes = np.array([0, 1, 2, 3, 4, 8, 10])           # every code the default start can show
    n = len(codes)
    tables = np.stack(np.unravel_index(np.arange(4**n), (4,) * n), axis=1)  # (4^n, n) actions
    column = np.full(16, -1)
    column[codes] = np.arange(n)
    layouts = all_layouts(length)
    P, K = len(tables), len(layouts)
    env = VectorTaxi([length] * (P * K), seed=0)
    obs, info = env.reset(options={"layouts": layouts * P})
    policy_of_track = np.repeat(np.arange(P), K)
    delivered = np.zeros(P * K, dtype=bool)
    while not env.done.all():
        c = column[observation_code(obs)]
        assert (c >= 0).all()
        obs, _, terminated, _, _ = env.step(tables[policy_of_track, c])
        delivered |= terminated
    assert not delivered.any()


def test_bad_arguments_raise():
    with pytest.raises(ValueError, match="gamma"):
        value_iteration(OracleMDP(6), gamma=1.0)
    with pytest.raises(ValueError, match="auto_reset"):
        q_learning(VectorTaxi(6, 2), ObservationEncoder(), 10, np.random.default_rng(0))
    with pytest.raises(ValueError, match="rng"):
        q_learning(VectorTaxi(6, 2, auto_reset=True), ObservationEncoder(), 10, 0)
    env = VectorTaxi([6, 7], auto_reset=True, seed=0)
    with pytest.raises(ValueError, match="length"):
        q_learning(env, OracleEncoder(6), 10, np.random.default_rng(0), progress=False)
