from collections import deque
from fractions import Fraction

import numpy as np
import pytest

from hrl_from_scratch.agents.baselines import (
    RandomPolicy,
    ScriptedPolicy,
    evaluate,
    oracle_steps,
    rollout,
    scripted_steps,
)
from hrl_from_scratch.agents.tabular import OracleMDP
from hrl_from_scratch.envs import (
    TABLE2_LAYOUT,
    TABLE4_LAYOUT,
    Layout,
    Taxi1D,
    VectorTaxi,
    all_layouts,
)


def shortest_path(mdp, s0):
    """Breadth-first search over the oracle MDP's tables: fewest steps to a delivery."""
    seen, queue = {s0}, deque([(s0, 0)])
    while queue:
        s, d = queue.popleft()
        if mdp.delivered[s].any():
            return d + 1
        for s2 in mdp.next_state[s]:
            if s2 not in seen:
                seen.add(int(s2))
                queue.append((int(s2), d + 1))
    return None


def test_oracle_steps_is_the_shortest_path_with_full_knowledge():
    assert oracle_steps(TABLE2_LAYOUT) == 14 and oracle_steps(TABLE4_LAYOUT) is None
    for length in (4, 7):
        mdp = OracleMDP(length)
        layouts = all_layouts(length, "random") + [Layout(length, b, c, p) for b in range(length)
                                                   for c in range(length) for p in range(length)
                                                   if p != b]
        for lay in layouts:
            assert oracle_steps(lay) == shortest_path(mdp, mdp.initial_state(lay)), lay


@pytest.mark.parametrize("start", ["on_base", "random"])
def test_scripted_policy_delivers_every_layout_of_every_length_within_max_steps(start):
    for length in range(4, 21):
        layouts = all_layouts(length, start)
        env = VectorTaxi([length] * len(layouts), seed=0)
        out = rollout(ScriptedPolicy(), env, options={"layouts": layouts})
        assert out["delivered"].all(), (length, start)
        assert (out["steps"] < 4 * length).all()
        assert (out["steps"] >= [oracle_steps(lay) for lay in layouts]).all()


def test_scripted_mean_is_exactly_length_plus_two_under_the_default_start():
    for length in range(4, 21):
        layouts = all_layouts(length)
        steps = scripted_steps(layouts)
        assert Fraction(int(steps.sum()), len(layouts)) == length + 2, length


def test_scripted_policy_replays_table3_and_the_patrol_of_table5():
    env = Taxi1D(10)
    policy = ScriptedPolicy()
    obs, _ = env.reset(options={"layout": TABLE2_LAYOUT})
    policy.reset(1)
    actions, done = [], False
    while not done:
        actions.append(policy.act(obs))
        obs, _, terminated, truncated, _ = env.step(actions[-1])
        done = terminated or truncated
    assert actions == [1] * 6 + [2] + [0] * 6 + [3] and terminated

    obs, info = env.reset(options={"layout": TABLE4_LAYOUT})
    policy.reset(1)
    positions, actions = [], []
    for _ in range(18):
        positions.append(info["pos"])
        actions.append(policy.act(obs))
        obs, _, _, _, info = env.step(actions[-1])
    assert positions == list(range(1, 10)) + list(range(8, -1, -1))
    assert actions == [1] * 8 + [0] * 9 + [1]             # Table 5: turns at both edges
    assert 3 not in actions                                  # never drops without a packet


def test_scripted_policy_with_auto_reset_tracks_delivers_every_episode():
    env = VectorTaxi([6, 10, 15, 9], start="random", auto_reset=True, seed=1)
    policy = ScriptedPolicy()
    obs, info = env.reset()
    policy.reset(4)
    deliveries = 0
    for _ in range(300):
        obs, _, terminated, truncated, info = env.step(policy.act(obs, info))
        assert not truncated.any()
        deliveries += terminated.sum()
        policy.reset_tracks(info["reset"])
    assert deliveries > 4 * 300 / (2 * 15 + 6)


def test_scripted_policy_must_be_reset_for_the_batch():
    policy = ScriptedPolicy()
    with pytest.raises(RuntimeError, match="reset"):
        policy.act(np.zeros((3, 4)))
    policy.reset(2)
    with pytest.raises(RuntimeError, match="reset"):
        policy.act(np.zeros((3, 4)))


def test_evaluate_scripted_on_single_and_vector_envs():
    single = evaluate(ScriptedPolicy(), Taxi1D(10), episodes=300, seed=4)
    vector = evaluate(ScriptedPolicy(), VectorTaxi(10, 16), episodes=300, seed=4)
    for r in (single, vector):
        assert r["success_rate"] == 1.0 and r["mean_ratio_to_scripted"] == 1.0
        assert len(r["steps"]) == 300 and r["no_packet_episodes"] == 0
        assert np.array_equal(r["steps"], r["scripted_steps"])
        assert np.array_equal(r["oracle_steps"], [oracle_steps(lay) for lay in r["layouts"]])
        assert abs(r["mean_steps"] - 12) < 0.6 and r["mean_ratio_to_oracle"] > 1.4
    # the same episodes for the same seed; and a single env gives the episodes Taxi1D draws
    again = evaluate(ScriptedPolicy(), Taxi1D(10), episodes=300, seed=4)
    assert again["layouts"] == single["layouts"]
    env = Taxi1D(10)
    assert env.reset(seed=4)[1]["layout"] == single["layouts"][0]


def test_evaluate_random_policy_and_no_packet_episodes():
    r = evaluate(RandomPolicy(seed=0), VectorTaxi(6, 50, p_no_packet=0.3), episodes=400, seed=0)
    assert 0 < r["success_rate"] < 0.9 and r["mean_ratio_to_scripted"] > 1.0
    assert 60 < r["no_packet_episodes"] < 180 and len(r["oracle_steps"]) == 400 - r[
        "no_packet_episodes"]
    failed = ~r["delivered"][r["has_packet"]]
    assert (r["steps"][r["has_packet"]][failed] == 24).all()
    assert RandomPolicy(3).rng.integers(100) == RandomPolicy(3).rng.integers(100)


def test_evaluate_rejects_auto_reset_and_bad_arguments():
    with pytest.raises(ValueError, match="auto_reset"):
        evaluate(ScriptedPolicy(), VectorTaxi(6, 2, auto_reset=True), episodes=4)
    with pytest.raises(ValueError, match="episodes"):
        evaluate(ScriptedPolicy(), Taxi1D(6), episodes=0)
    with pytest.raises(ValueError, match="layout"):
        oracle_steps(Layout(10, 1, 1, 12))
