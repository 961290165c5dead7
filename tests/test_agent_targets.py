"""Algorithm 1 lines 13-14 (reverse targets), Eq. (13)'s segment returns, replay and schedule."""

import numpy as np
import pytest

from hrl_from_scratch.agents.curriculum import Schedule
from hrl_from_scratch.agents.replay import TrajectoryStore, decayed
from hrl_from_scratch.agents.targets import lambda_returns, max_q_targets, segment_returns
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


def test_segment_returns_restart_at_boundaries():
    r = np.array([[1.0], [2.0], [3.0], [4.0]])
    boundary = np.array([[0], [0], [1], [0], [0]], float)   # a new segment starts at step 2
    end = np.array([[0], [0], [0], [1]], float)
    G = segment_returns(r, boundary, end, np.ones_like(r, bool), 0.5)
    np.testing.assert_allclose(G[:, 0], [1 + 0.5 * 2, 2.0, 3 + 0.5 * 4, 4.0])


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


def test_schedule_phases():
    s = Schedule.parse("6:100,6-15")
    rng = np.random.default_rng(0)
    assert set(s.lengths(0, 50, rng)) == {6} and s.phase(99).max_length == 6
    L = s.lengths(100, 2000, rng)
    assert L.min() == 6 and L.max() == 15
    assert Schedule.parse(s.to_text()).phases == s.phases
    with pytest.raises(ValueError, match="min_length"):
        Schedule([(None, 3, 6)])
