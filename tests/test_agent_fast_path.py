"""The agent's update through the fast twins that training builds (fast/m3lstm.FastM3LSTM,
recorded during the rollout) against the same networks built as the readable references
(reference=True: rnn/m3lstm.M3LSTM stepped through rnn/m3lstm_step.py), with the same parameters,
on real rollouts: features, indicators and every gradient of the agent and of the predictor
within 1e-12."""

import dataclasses

import numpy as np
import pytest

from hrl_from_scratch.agents.actor_critic import gradients, predictor_inputs, predictor_step
from hrl_from_scratch.agents.config import Config
from hrl_from_scratch.agents.losses import predictor_loss
from hrl_from_scratch.agents.networks import ActorCritic, Predictor, flat_grads
from hrl_from_scratch.agents.rollout import collect
from hrl_from_scratch.agents.trainer import build_networks
from hrl_from_scratch.envs.taxi_rules import sample_layout
from hrl_from_scratch.fast.m3lstm import FastM3LSTM
from hrl_from_scratch.rnn.m3lstm import M3LSTM

CONFIGS = {
    "soft compositional": Config.preset("default", num_agents=5),
    "discrete compositional": Config.preset("default", num_agents=5, gating="discrete"),
    "soft dueling": Config.preset("default", num_agents=5, critic="dueling"),
    "discrete dueling": Config.preset("default", num_agents=5, critic="dueling",
                                      gating="discrete", hidden_sizes=(3, 4, 2)),
}


def assert_close(a, b, what):
    """Within 1e-12 of the reference, relative to the reference's scale (at least 1)."""
    err = np.max(np.abs(a - b)) / max(1.0, np.max(np.abs(b)))
    assert err <= 1e-12, f"{what}: {err:.2e}"


def reference_run(base, x):
    """The base's recorder stepped over the rollout's inputs: features, z and its cache."""
    run = base.start(x.shape[1], x.shape[0])
    feats, zs = zip(*(base.advance(run, x_t) for x_t in x))
    return np.stack(feats), np.stack(zs), base.finish(run)


def as_reference(net, config, cls):
    """The network `net` (an ActorCritic or a Predictor) rebuilt as the readable references,
    holding copies of its parameters."""
    ref = cls(config, np.random.default_rng(0), reference=True)
    for name, part in net.parts.items():
        assert set(ref.parts[name].params) == set(part.params)
        for k, v in part.params.items():
            ref.parts[name].params[k][...] = v
    return ref


def real_rollout(config, seed):
    agent, predictor = build_networks(config, seed)
    rng = np.random.default_rng(seed)
    for part in list(agent.parts.values()) + list(predictor.parts.values()):
        for v in part.params.values():           # biases too: away from the initial zeros
            v += rng.normal(0.0, 0.3, size=v.shape)
    layouts = [sample_layout(rng, int(L), "on_base", 0.2) for L in rng.integers(6, 12, 5)]
    ro = collect(agent, config, layouts, rng, eps=0.3)
    return agent, predictor, ro


@pytest.mark.parametrize("name", list(CONFIGS))
@pytest.mark.parametrize("seed", [0, 1])
def test_agent_gradients_equal_the_reference(name, seed):
    config = CONFIGS[name]
    agent, _, ro = real_rollout(config, seed)
    assert not ro.mask.all() and ro.T > 4, "the rollout should have tracks of several lengths"
    assert type(agent.base.net) is FastM3LSTM
    ref_agent = as_reference(agent, config, ActorCritic)
    assert type(ref_agent.base.net) is M3LSTM
    feats, z, caches = reference_run(ref_agent.base, ro.x)
    assert_close(ro.feats, feats, "features")
    assert_close(ro.z, z, "indicators")
    r_prime = ro.rewards + 0.05 * np.random.default_rng(seed).normal(size=ro.rewards.shape)
    losses, grads, _ = gradients(agent, ro, config, r_prime)
    ref = dataclasses.replace(ro, feats=feats, z=z, caches=caches)
    losses_ref, grads_ref, _ = gradients(ref_agent, ref, config, r_prime)
    assert set(grads) == set(grads_ref)
    for k in grads_ref:
        assert_close(grads[k], grads_ref[k], k)
    for k in losses_ref:
        assert_close(np.array(losses[k]), np.array(losses_ref[k]), k)


@pytest.mark.parametrize("name", ["soft compositional", "discrete dueling"])
def test_predictor_gradients_equal_the_reference(name):
    config = CONFIGS[name]
    _, predictor, ro = real_rollout(config, 2)
    ref_predictor = as_reference(predictor, config, Predictor)
    loss, grads, err = predictor_step(predictor, ro)
    # the reference: the predictor's base stepped, its output layer, the reference's backward
    x = predictor_inputs(ro)
    T, B, _ = x.shape
    feats, _, caches = reference_run(ref_predictor.base, x)
    y, o_cache = ref_predictor.out.forward(feats.reshape(T * B, -1))
    y = y.reshape(T, B, 5)
    p_obs = 1.0 / (1.0 + np.exp(-y[..., :4]))
    n = max(1, int(ro.mask.sum()))
    loss_ref, dy, err_ref = predictor_loss(p_obs, y[..., 4], ro.obs_next, ro.rewards, ro.mask, n)
    (dfeats,), g_out = ref_predictor.out.backward(dy.reshape(T * B, 5), o_cache)
    g_base = ref_predictor.base.backward(dfeats.reshape(T, B, -1), caches)
    grads_ref = flat_grads({"base": g_base, "out": g_out})
    assert_close(np.array(loss), np.array(loss_ref), "loss")
    assert_close(err, err_ref, "error")
    for k in grads_ref:
        assert_close(grads[k], grads_ref[k], k)


@pytest.mark.parametrize("cls", ["M3LSTM", "FastM3LSTM"])
@pytest.mark.parametrize("kwargs, name", [
    (dict(batch=0, T_max=3), "batch"), (dict(batch=2, T_max=0), "T_max"),
    (dict(batch=2, T_max=3, slope=-1.0), "slope"),
    (dict(batch=2, T_max=3, state0="zeros"), "state0"),
])
def test_recorder_checks_its_arguments_once(kwargs, name, cls):
    net = {"M3LSTM": M3LSTM, "FastM3LSTM": FastM3LSTM}[cls](3, (4, 2), np.random.default_rng(0))
    with pytest.raises(ValueError, match=name):
        net.recorder(**kwargs)


@pytest.mark.parametrize("cls", [M3LSTM, FastM3LSTM])
def test_recorder_refuses_a_step_past_T_max(cls):
    net = cls(3, (4,), np.random.default_rng(0))
    rec = net.recorder(2, 2)
    x = np.zeros((2, 3))
    rec.step(x), rec.step(x)
    with pytest.raises(ValueError, match="T_max"):
        rec.step(x)
    assert rec.cache()["T"] == 2


def test_training_builds_the_twins_and_reference_builds_the_references():
    from hrl_from_scratch.agents.trainer import Trainer

    config = Config.preset("default", num_agents=2, target_every=2)
    fast, ref = Trainer(config), Trainer(config, reference=True)
    for tr, cls in ((fast, FastM3LSTM), (ref, M3LSTM)):
        for net in (tr.agent, tr.predictor, tr.target):
            assert type(net.base.net) is cls
    assert all(np.array_equal(fast.params[k], ref.params[k]) for k in fast.params)


def test_the_flat_baseline_refuses_m3lstm_arguments():
    from hrl_from_scratch.agents.networks import LSTMBase

    with pytest.raises(TypeError, match="gating"):
        LSTMBase(9, (4,), np.random.default_rng(0), gating="soft")
