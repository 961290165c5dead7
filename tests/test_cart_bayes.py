import numpy as np
import pytest

from hrl_from_scratch.envs import cart_bayes as cb
from hrl_from_scratch.envs.cart_delivery import (
    DROP,
    LEFT,
    PICK,
    RIGHT,
    Trace,
    expert_trace,
    expert_traces,
)


def tiny_trace():
    """Length 3, right-then-left, two deliveries: packet at cell 2, then (after the delivery)
    at cell 0. Worked out by hand from the rules in cart_delivery.py."""
    obs = np.array([[1, 0, 0], [0, 0, 0], [0, 1, 1], [0, 0, 1],
                    [0, 0, 1], [0, 0, 0], [1, 1, 0], [1, 0, 0]], dtype=float)
    action = np.array([RIGHT, RIGHT, PICK, DROP, LEFT, LEFT, PICK, DROP])
    label2 = np.array([0, 0, 0, 0, 1, 1, 1, 1])
    reward = np.array([0, 0, 0, 1, 0, 0, 0, 1], dtype=float)
    label1 = np.choose(action, [1, 0, 2, 3])
    return Trace(obs, action, label1, label2, np.zeros(8, dtype=int), reward, 3)


def test_belief_filter_on_a_hand_worked_trace_with_the_length_known():
    expected = [[.5, 0, .5],      # which edge the episode starts at is a coin flip
                [0, .5, 0],       # packet at cell 1 or 2
                [0, 1, 1],        # not at 1, so at 2; and 2 is the right edge
                [0, 0, 1], [0, 0, 1],
                [0, .5, 0],       # the new packet: cell 0 or 1
                [1, 1, 0], [1, 0, 0]]
    np.testing.assert_allclose(cb.belief_filter(tiny_trace(), [3]), expected, atol=1e-12)


def test_belief_filter_with_the_length_unknown():
    p = cb.belief_filter(tiny_trace(), [3, 4])
    # step 1: packet at cell 1 with prob 1/2 * 1/2 (L = 3) + 1/2 * 1/3 (L = 4)
    np.testing.assert_allclose(p[1], [0, 5 / 12, 0], atol=1e-12)
    # step 2: hypotheses (L=3, packet 2) 1/4, (L=4, packet 2) 1/6, (L=4, packet 3) 1/6
    np.testing.assert_allclose(p[2], [0, 5 / 7, 3 / 7], atol=1e-12)
    np.testing.assert_allclose(p[5], [0, .5, 0], atol=1e-12)   # L = 3 is known by then


def test_belief_filter_is_never_certain_and_wrong():
    rng = np.random.default_rng(0)
    for length in (4, 6):
        tr = expert_trace(length, 1, rng)
        p = cb.belief_filter(tr, [4, 5, 6])
        assert np.all(np.abs(p - tr.obs) < 1 - 1e-12)


def test_window_table_counts_and_its_closed_form_ceiling():
    traces = [tiny_trace(), tiny_trace()]
    table = cb.WindowTable(traces, 0)          # no frames: each bit's frequency
    np.testing.assert_allclose(table.predict(tiny_trace())[0], [3 / 8, 2 / 8, 3 / 8])
    # with 3 frames of history the expert's traces have exactly 9 unpredictable bits each:
    # the start edge (2 tied bits = 1 expected error), and per delivery the step that finds the
    # packet and the step that reaches the far edge
    sample = expert_traces([5, 8], 100, np.random.default_rng(1))
    table = cb.WindowTable(sample, 3)
    for tr in expert_traces([5, 8], 3, np.random.default_rng(2)):
        wrong = (1 - cb.bits_correct(table.predict(tr), tr.obs)).sum()
        assert wrong == pytest.approx(9.0)
    assert table.unseen == 0


def test_scoring_helpers():
    obs = np.array([[1, 0, 0]])
    np.testing.assert_allclose(cb.bits_correct([[0.9, 0.5, 0.7]], obs), [[1, 0.5, 0]])
    np.testing.assert_array_equal(cb.predictable([[0.0, 0.5, 1.0]]), [[True, False, True]])
    tr = tiny_trace()
    np.testing.assert_array_equal(cb.copy_previous(tr)[1:], tr.obs[:-1])


def test_bad_inputs():
    with pytest.raises(ValueError, match="lengths"):
        cb.belief_filter(tiny_trace(), [4, 5])
    with pytest.raises(ValueError, match="n"):
        cb.WindowTable([tiny_trace()], -1)
