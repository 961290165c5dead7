"""Rollout traps of recurrent RL: zero state at every episode start, no leak between the tracks
of a batch, finished tracks masked out of every loss and gradient."""

import numpy as np
import pytest

from hrl_from_scratch.agents.actor_critic import losses_and_grads
from hrl_from_scratch.agents.config import Config
from hrl_from_scratch.agents.networks import ActorCritic
from hrl_from_scratch.agents.rollout import collect, make_input
from hrl_from_scratch.envs.taxi_rules import Layout, sample_layout

CFG = Config.preset("default", hidden_sizes=(4, 4), num_agents=3)
LAYOUTS = [Layout(6, 1, 1, 3), Layout(6, 2, 2, 5), Layout(6, 1, 1, 0)]
# right, right, pick, left, left, drop: delivers on track 0 at step 6
PLAN = [np.array([1, 1, 2, 0, 0, 3]), np.array([1, 1, 1, 2, 0, 0, 0, 3]),
        np.array([0, 2, 1, 3])]


def agent(seed=0):
    return ActorCritic(CFG, np.random.default_rng(seed))


def test_followed_plans_end_when_delivered():
    ro = collect(agent(), CFG, LAYOUTS, np.random.default_rng(0), follow=PLAN)
    assert ro.delivered.tolist() == [True, True, True]
    assert ro.steps.tolist() == [6, 8, 4]
    assert ro.T == 8 and ro.feats.shape[0] == 9
    # mask: running at step t exactly while t < steps
    assert (ro.mask == (np.arange(8)[:, None] < ro.steps[None, :])).all()
    assert (ro.end.sum(axis=0) == 1).all() and (ro.term.sum(axis=0) == 1).all()
    assert ro.rewards[5, 0] == pytest.approx(1.0 - 0.05) and ro.rewards[6:, 0].sum() == 0


@pytest.mark.parametrize("i", [0, 1, 2])
def test_each_track_equals_its_own_single_rollout(i):
    """Zero state at the episode start and no leak between tracks: track i of the batch gives the
    features of a batch of one with the same layout and actions, at every running step."""
    net = agent()
    ro = collect(net, CFG, LAYOUTS, np.random.default_rng(0), follow=PLAN)
    one = collect(net, CFG, [LAYOUTS[i]], np.random.default_rng(5), follow=[PLAN[i]])
    T = int(ro.steps[i])
    np.testing.assert_allclose(ro.feats[:T + 1, i], one.feats[:T + 1, 0], rtol=0, atol=1e-13)
    np.testing.assert_array_equal(ro.x[:T + 1, i], one.x[:T + 1, 0])


def test_first_input_has_no_previous_action_or_reward():
    x = make_input(CFG, np.zeros((2, 4)), np.array([-1, 2]), np.array([0.0, -0.05]))
    assert x.shape == (2, 9)
    assert x[0, 4:].tolist() == [0, 0, 0, 0, 0]
    assert x[1, 4:8].tolist() == [0, 0, 1, 0] and x[1, 8] == -0.05


def test_steps_after_the_end_carry_no_gradient():
    """The batch gradient (times its step count n) equals the sum over tracks of each track's
    gradient alone (times its own n): nothing after a track's end leaks into the update."""
    net = agent(1)
    ro = collect(net, CFG, LAYOUTS, np.random.default_rng(0), follow=PLAN)
    rng = np.random.default_rng(3)
    y, adv, rp = (rng.normal(size=ro.rewards.shape) for _ in range(3))
    _, g_all, _ = losses_and_grads(net, ro, CFG, rp, y, adv)
    n_all = ro.mask.sum()
    total = {k: np.zeros_like(v) for k, v in g_all.items()}
    for i in range(3):
        one = collect(net, CFG, [LAYOUTS[i]], np.random.default_rng(1), follow=[PLAN[i]])
        T = one.T
        _, g, _ = losses_and_grads(net, one, CFG, rp[:T, [i]], y[:T, [i]], adv[:T, [i]])
        for k in total:
            total[k] += g[k] * one.mask.sum()
    for k in total:
        np.testing.assert_allclose(g_all[k] * n_all, total[k], rtol=1e-9, atol=1e-12)


def test_wasted_marks_the_idle_actions_of_running_tracks_only():
    from hrl_from_scratch.agents.trainer import wasted
    from hrl_from_scratch.envs.taxi_rules import no_effect

    config = Config(hidden_sizes=(3, 2))
    agent = ActorCritic(config, np.random.default_rng(0))
    rng = np.random.default_rng(1)
    layouts = [sample_layout(rng, L, "random", 0.3) for L in (5, 6, 9, 12)]
    ro = collect(agent, config, layouts, rng, eps=1.0)
    idle = wasted(ro.oracle, ro.actions, ro.mask, ro.layouts)
    lengths = np.array([lay.length for lay in layouts])
    o = ro.oracle
    expect = no_effect(o["pos"], o["carrying"], o["packet"], lengths, ro.actions)
    assert idle.any() and not idle[~ro.mask].any()
    np.testing.assert_array_equal(idle[ro.mask], expect[ro.mask])
