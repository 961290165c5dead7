import numpy as np
import pytest

from hrl_from_scratch.envs.cart_delivery import expert_traces
from hrl_from_scratch.rbm import cart_eval
from hrl_from_scratch.rbm.cd import CDConfig
from hrl_from_scratch.rbm.stack import CRBMStack, StackConfig, one_hot


@pytest.fixture(scope="module")
def small_stack():
    rng = np.random.default_rng(0)
    stack = CRBMStack(rng, StackConfig(cd=CDConfig(k=1, lr=0.05, epochs=100, batch_size=100)))
    stack.fit(expert_traces(range(4, 8), 12, rng), rng, progress=False)
    return stack


def test_pinned_top_label_executes_the_policy(small_stack):
    rng = np.random.default_rng(1)
    for top in (0, 1):
        res = cart_eval.closed_loop(small_stack, 5, top, 10, rng)
        assert res.success.mean() >= 0.8


def test_labels_inferred_and_reward_predicted_on_held_out_traces(small_stack):
    traces = expert_traces([6], 4, np.random.default_rng(2))
    rep = cart_eval.replay(small_stack, traces)
    acc2, acc3 = cart_eval.label_accuracy(rep, traces)
    bits, auc = cart_eval.prediction_scores(rep, traces)
    assert acc2 >= 0.9 and acc3 >= 0.9 and auc >= 0.9 and bits >= 0.75


def test_label_outside_its_group_is_refused():
    with pytest.raises(ValueError, match="label"):
        one_hot([0, 2], 2)


def test_roc_auc():
    assert cart_eval.roc_auc(np.array([0.9, 0.1, 0.8]), np.array([True, False, False])) == 1.0
    assert cart_eval.roc_auc(np.array([0.5, 0.5]), np.array([True, False])) == 0.5


def test_obs_scores_beside_baselines_and_ceilings(small_stack):
    traces = expert_traces([6], 2, np.random.default_rng(3))
    rep = cart_eval.replay(small_stack, traces)
    sample = expert_traces([5, 6, 7], 30, np.random.default_rng(4))
    s = cart_eval.obs_scores(rep, traces, sample, [5, 6, 7], 3)
    assert s.crbm == pytest.approx(cart_eval.prediction_scores(rep, traces)[0])
    assert s.window == pytest.approx(1 - 9 / (3 * 4 * 7))   # 9 unpredictable bits per trace
    assert s.majority < s.window < s.full_past < 1
    assert 0 < s.window_predictable < s.past_predictable < 1


def test_level1_labels_beside_the_hidden_layer():
    """StackConfig(level1_labels="hidden"): level 1's label and reward couple to the obs and
    action units through V, never to h1; CD cannot train it; other values are refused."""
    stack = CRBMStack(np.random.default_rng(0), StackConfig(level1_labels="hidden"))
    c1 = stack.levels[0]
    assert c1.hidden_side == ("label", "reward") and c1.params["V"].shape == (7, 5)
    assert np.all(c1.params["W"][7:] == 0) and not stack.levels[1].hidden_side
    with pytest.raises(ValueError, match="level1_exact"):
        CRBMStack(np.random.default_rng(0), StackConfig(level1_labels="hidden",
                                                        level1_exact=None))
    with pytest.raises(ValueError, match="level1_labels"):
        CRBMStack(np.random.default_rng(0), StackConfig(level1_labels="middle"))
