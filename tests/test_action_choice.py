"""Algorithm 1 lines 7-8: the noisy argmax of Q, and its place in the rollout."""

import numpy as np
import pytest

from hrl_from_scratch.agents.action_choice import noisy_argmax_q
from hrl_from_scratch.agents.config import Config
from hrl_from_scratch.agents.networks import ActorCritic
from hrl_from_scratch.agents.rollout import collect
from hrl_from_scratch.envs.taxi_rules import sample_layout


def test_greedy_and_zero_noise_are_argmax_q():
    Q = np.array([[0.1, 0.5, 0.2, 0.0], [1.0, -1.0, 0.0, 0.9]])
    rng = np.random.default_rng(0)
    assert noisy_argmax_q(Q, 0.0, rng).tolist() == [1, 0]
    assert noisy_argmax_q(Q, 5.0, rng, greedy=True).tolist() == [1, 0]


def test_gumbel_noise_samples_softmax_of_q_over_tau():
    """argmax (Q + tau g), g ~ Gumbel(0, 1), draws a with probability softmax(Q / tau)."""
    tau, n = 0.5, 40_000
    Q = np.tile([0.0, 0.5, 1.0, -0.5], (n, 1))
    a = noisy_argmax_q(Q, tau, np.random.default_rng(1))
    p = np.exp(Q[0] / tau) / np.exp(Q[0] / tau).sum()
    np.testing.assert_allclose(np.bincount(a, minlength=4) / n, p, atol=0.01)


def test_same_draws_whatever_greedy():
    Q = np.zeros((3, 4))
    r1, r2 = np.random.default_rng(2), np.random.default_rng(2)
    noisy_argmax_q(Q, 0.3, r1), noisy_argmax_q(Q, 0.3, r2, greedy=True)
    assert r1.random() == r2.random()


def test_bad_input():
    with pytest.raises(ValueError, match="tau"):
        noisy_argmax_q(np.zeros((2, 4)), -1.0, np.random.default_rng(0))
    with pytest.raises(ValueError, match="Q"):
        noisy_argmax_q(np.zeros(4), 0.1, np.random.default_rng(0))
    with pytest.raises(ValueError, match="action_choice"):
        Config(action_choice="softmax")


def test_rollout_acts_greedily_on_q_with_noisy_argmax_q():
    c = Config.preset("dissertation")
    assert c.peepholes and c.action_choice == "noisy_argmax_q" and c.replay_max_size > 0
    rng = np.random.default_rng(3)
    agent = ActorCritic(c, rng)
    layouts = [sample_layout(rng, 6) for _ in range(4)]
    ro, Q, pi = collect(agent, c, layouts, rng, greedy=True, record_q=True)
    T = ro.T
    chosen = np.argmax(Q[:T], axis=-1)
    np.testing.assert_array_equal(ro.actions[ro.mask], chosen[ro.mask])
