import numpy as np
import pytest

from hrl_from_scratch.envs.cart_delivery import DROP, LEFT, PICK, RIGHT, CartDelivery, expert_trace


@pytest.mark.parametrize("length,top", [(4, 0), (7, 1), (12, 0)])
def test_expert_completes_alternating_deliveries(length, top):
    tr = expert_trace(length, top, np.random.default_rng(length))
    assert len(tr.action) == 4 * (length + 1)
    assert tr.reward.sum() == 4 and np.all(tr.action[tr.reward > 0] == DROP)
    assert np.all(tr.label3 == top)
    assert tr.label2[0] == top                        # first delivery goes the top label's way
    switches = np.flatnonzero(np.diff(tr.label2))
    np.testing.assert_array_equal(switches, np.flatnonzero(tr.reward)[:-1])
    np.testing.assert_array_equal(tr.label1, tr.action * 0 + np.choose(tr.action, [1, 0, 2, 3]))


def test_observation_hides_the_carried_packet():
    env = CartDelivery(4)
    rng = np.random.default_rng(0)
    env.reset(0, rng)
    env.packet = 1
    assert env.step(RIGHT)[0].tolist() == [0, 1, 0]
    assert env.step(PICK)[0].tolist() == [0, 0, 0]    # carried: no longer "here"
    env.step(LEFT)
    obs, reward = env.step(DROP)
    assert reward == 1.0 and env.deliveries == ["left"] and env.packet != 0


def test_bad_inputs():
    with pytest.raises(ValueError, match="length"):
        CartDelivery(2)
    with pytest.raises(ValueError, match="label3"):
        expert_trace(5, 2, np.random.default_rng(0))
    with pytest.raises(ValueError, match="action"):
        env = CartDelivery(5)
        env.reset(0, np.random.default_rng(0))
        env.step(4)
