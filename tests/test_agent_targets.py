"""Algorithm 1 lines 13-14 (reverse targets), Eq. (13)'s segment returns, replay and schedule."""

import numpy as np
import pytest

from hrl_from_scratch.agents.curriculum import Schedule
from hrl_from_scratch.agents.replay import TrajectoryStore, decayed
from hrl_from_scratch.agents.targets import (
    eq13_worked_example,
    lambda_returns,
    max_q_targets,
    segment_returns,
    telescoping_targets,
)
from hrl_from_scratch.envs.taxi_rules import Layout


def test_max_q_targets_one_step_backup_and_goal():
    r = np.array([[-0.05], [-0.05], [0.95]])
    term = np.array([[0.0], [0.0], [1.0]])
    q_next = np.array([[0.5], [0.9], [123.0]])
    y = max_q_targets(r, q_next, term, np.ones_like(r, bool), 0.95)
    np.testing.assert_allclose(y[:, 0], [-0.05 + 0.95 * 0.5, -0.05 + 0.95 * 0.9, 0.95])


def test_lambda_one_is_the_discounted_return_and_lambda_zero_is_td():
    r = np.array([[-0.05, -0.05], [-0.05, 0.0], [0.95, 0.0]])
    term = np.array([[0, 0], [0, 0], [1, 0]], float)
    end = np.array([[0, 0], [0, 1], [1, 0]], float)     # track 1 cut at step 1 (max steps)
    mask = np.array([[1, 1], [1, 1], [1, 0]], bool)
    V = np.array([[0.1, 0.2], [0.3, 0.4], [0.5, 0.6], [9.0, 0.7]])
    A, y = lambda_returns(r, V, term, end, mask, 0.95, 1.0)
    g = 0.95
    np.testing.assert_allclose(y[:, 0], [-0.05 - 0.05 * g + 0.95 * g * g, -0.05 + 0.95 * g, 0.95])
    # track 1 ends by truncation at step 1: bootstrap from V[2] (the value after its last step)
    np.testing.assert_allclose(y[:2, 1], [-0.05 + g * (0.0 + g * 0.6), 0.0 + g * 0.6])
    assert y[2, 1] == 0 and A[2, 1] == 0
    A0, y0 = lambda_returns(r, V, term, end, mask, 0.95, 0.0)
    np.testing.assert_allclose(y0[0], r[0] + g * V[1])


def test_segment_returns_close_at_the_firing_step_as_eq7():
    """z_t = 1 closes the segment at t (FLUSH at t + 1): the next segment starts at t + 1."""
    r = np.array([[1.0], [2.0], [3.0], [4.0]])
    boundary = np.array([[0], [1], [0], [0]], float)   # fires at step 1: segments {0,1}, {2,3}
    end = np.array([[0], [0], [0], [1]], float)
    G = segment_returns(r, boundary, end, np.ones_like(r, bool), 0.5)
    np.testing.assert_allclose(G[:, 0], [1 + 0.5 * 2, 2.0, 3 + 0.5 * 4, 4.0])


def test_eq13_worked_example_by_hand():
    ex = eq13_worked_example()
    # gamma 0.5, four rewards of 1, layer 1 fires at step 1 (z = 0.9): segments {0, 1}, {2, 3}
    np.testing.assert_allclose(ex["y"], [1 + 0.5 + 0.25 + 0.125, 1 + 0.5 + 0.25, 1 + 0.5, 1])
    np.testing.assert_allclose(ex["parts"][:, 0], [1.5, 1.0, 1.5, 1.0])
    np.testing.assert_allclose(ex["parts"][:, 1], [0.25 + 0.125, 0.5 + 0.25, 0.0, 0.0])
    np.testing.assert_allclose(ex["parts"].sum(axis=1), ex["y"])


def test_telescoping_three_layers_nest_and_sum_to_the_return():
    """Layer 2 closes only where layer 1 closes too; the top layer takes the rest, including
    the bootstrap of an episode cut by max steps (carried by y)."""
    g = 0.5
    r = np.array([[1.0], [2.0], [4.0], [8.0], [16.0]])
    fired = np.zeros((5, 1, 3), bool)
    fired[[0, 2, 3], 0, 0] = True          # layer 1 closes at 0, 2, 3
    fired[[1, 2], 0, 1] = True             # layer 2 fires at 1 (ignored: layer 1 goes on), 2
    fired[:, 0, 2] = True                  # the top layer's own indicator never closes V_3
    end = np.array([[0], [0], [0], [0], [1]], float)
    mask = np.ones((5, 1), bool)
    y = np.array([[10.0], [11.0], [12.0], [13.0], [14.0]])   # any return, e.g. bootstrapped
    parts = telescoping_targets(r, fired, y, end, mask, g)[:, 0]
    # layer-1 segments {0}, {1, 2}, {3}, {4}; layer-2 segments {0, 1, 2}, {3, 4}
    np.testing.assert_allclose(parts[:, 0], [1, 2 + g * 4, 4, 8, 16])
    np.testing.assert_allclose(parts[:, 1], [g * 2 + g * g * 4, 0, 0, g * 16, 0])
    np.testing.assert_allclose(parts.sum(axis=1), y[:, 0])
    # with no firing the parts are (return, 0, ...): the reward is counted once, not per layer
    none = telescoping_targets(r, np.zeros_like(fired), y, end, mask, g)[:, 0]
    G = segment_returns(r, np.zeros_like(end), end, mask, g)[:, 0]
    np.testing.assert_allclose(none[:, 0], G)
    np.testing.assert_allclose(none[:, 1], 0.0)
    np.testing.assert_allclose(none[:, 2], y[:, 0] - G)


def test_telescoping_masks_finished_tracks():
    r = np.array([[1.0, 1.0], [1.0, 0.0]])
    end = np.array([[0, 1], [1, 0]], float)
    mask = np.array([[1, 1], [1, 0]], bool)
    fired = np.zeros((2, 2, 2), bool)
    y = np.array([[1.5, 1.0], [1.0, 0.0]])
    parts = telescoping_targets(r, fired, y, end, mask, 0.5)
    assert np.all(parts[1, 1] == 0)
    np.testing.assert_allclose(parts.sum(axis=-1), y)


def test_store_keeps_shortest_and_round_trips():
    s = TrajectoryStore()
    lay = [Layout(6, 1, 1, 3), Layout(6, 1, 1, 3)]
    acts = np.array([[1, 1], [1, 0], [2, 1], [0, 1], [0, 2], [3, 0], [0, 0], [0, 0], [0, 3]])
    s.record(lay, acts, np.array([6, 9]), np.array([True, True]))
    assert s.get(lay[0]).tolist() == [1, 1, 2, 0, 0, 3]
    t = TrajectoryStore()
    t.load_state_dict(s.state_dict())
    assert t.get(lay[0]).tolist() == [1, 1, 2, 0, 0, 3] and len(t) == 1
    picks = s.choose(lay, 1.0, np.random.default_rng(0))
    assert all(p is not None for p in picks)
    assert s.choose(lay, 0.0, np.random.default_rng(0)) == [None, None]
    assert decayed(0.5, 50, 100) == pytest.approx(0.25) and decayed(0.5, 500, 100) == 0.0


def test_store_max_size_drops_the_oldest_initial_state():
    s = TrajectoryStore(max_size=2)
    lays = [Layout(6, 1, 1, p) for p in (3, 4, 5)]
    acts = np.zeros((6, 1), int)
    for lay in lays:
        s.record([lay], acts, np.array([6]), np.array([True]))
    assert len(s) == 2 and s.get(lays[0]) is None and s.get(lays[2]) is not None
    t = TrajectoryStore(max_size=2)
    t.load_state_dict(s.state_dict())
    t.record([Layout(6, 1, 1, 2)], acts, np.array([6]), np.array([True]))
    assert t.get(lays[1]) is None and t.get(lays[2]) is not None   # order survived the reload
    with pytest.raises(ValueError, match="max_size"):
        TrajectoryStore(max_size=-1)


def test_schedule_phases():
    s = Schedule.parse("6:100,6-15")
    rng = np.random.default_rng(0)
    assert set(s.lengths(0, 50, rng)) == {6} and s.phase(99).max_length == 6
    L = s.lengths(100, 2000, rng)
    assert L.min() == 6 and L.max() == 15
    assert Schedule.parse(s.to_text()).phases == s.phases
    with pytest.raises(ValueError, match="min_length"):
        Schedule([(None, 3, 6)])


def test_z_penalty_starts_late(monkeypatch):
    import hrl_from_scratch.agents.trainer as trainer_module
    from hrl_from_scratch.agents.config import Config

    seen, real = [], trainer_module.gradients

    def spy(agent, ro, config, r_prime, target=None):
        seen.append(config.z_penalty)
        return real(agent, ro, config, r_prime, target)

    monkeypatch.setattr(trainer_module, "gradients", spy)
    small = dict(hidden_sizes=(3, 3), num_agents=4, z_penalty=0.5, z_penalty_start=8)
    tr = trainer_module.Trainer(Config(**small), Schedule.fixed(6), seed=0)
    for _ in range(3):
        tr.update()
    assert seen == [0.0, 0.0, 0.5]                 # episodes 0, 4: off; from episode 8: on
    with pytest.raises(ValueError, match="z_penalty_start"):
        Config(z_penalty_start=-1)
