"""The agent's update on the fast sequence path (rnn/m3lstm_sequence.py, recorded during the
rollout) against the readable reference (the base stepped through rnn/m3lstm_step.py and
M3LSTM.backward_reference), on real rollouts: features, indicators and every gradient of the
agent and of the predictor within 1e-12."""

import dataclasses

import numpy as np
import pytest

from hrl_from_scratch.agents.actor_critic import gradients, predictor_inputs, predictor_step
from hrl_from_scratch.agents.config import Config
from hrl_from_scratch.agents.losses import predictor_loss
from hrl_from_scratch.agents.networks import flat_grads
from hrl_from_scratch.agents.rollout import collect
from hrl_from_scratch.agents.trainer import build_networks
from hrl_from_scratch.envs.taxi_rules import sample_layout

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
    """The base stepped through the readable reference: features, z and the step caches."""
    state, feats, zs, caches = base.zero_state(x.shape[1]), [], [], []
    for x_t in x:
        f, z, state, c = base.step(x_t, state)
        feats.append(f), zs.append(z), caches.append(c)
    return np.stack(feats), np.stack(zs), caches


def real_rollout(config, seed):
    agent, predictor = build_networks(config, seed)
    rng = np.random.default_rng(seed)
    for part in list(agent.parts.values()) + list(predictor.parts.values()):
        for v in part.params.values():           # biases too: away from the initial zeros
            v += rng.normal(0.0, 0.3, size=v.shape)
    layouts = [sample_layout(rng, int(L), "default", 0.2) for L in rng.integers(6, 12, 5)]
    ro = collect(agent, config, layouts, rng, eps=0.3)
    return agent, predictor, ro


@pytest.mark.parametrize("name", list(CONFIGS))
@pytest.mark.parametrize("seed", [0, 1])
def test_agent_gradients_equal_the_reference(name, seed):
    config = CONFIGS[name]
    agent, _, ro = real_rollout(config, seed)
    assert not ro.mask.all() and ro.T > 4, "the rollout should have tracks of several lengths"
    feats, z, caches = reference_run(agent.base, ro.x)
    assert_close(ro.feats, feats, "features")
    assert_close(ro.z, z, "indicators")
    r_prime = ro.rewards + 0.05 * np.random.default_rng(seed).normal(size=ro.rewards.shape)
    losses, grads, _ = gradients(agent, ro, config, r_prime)
    ref = dataclasses.replace(ro, feats=feats, z=z, caches=caches)
    losses_ref, grads_ref, _ = gradients(agent, ref, config, r_prime)
    assert set(grads) == set(grads_ref)
    for k in grads_ref:
        assert_close(grads[k], grads_ref[k], k)
    for k in losses_ref:
        assert_close(np.array(losses[k]), np.array(losses_ref[k]), k)


@pytest.mark.parametrize("name", ["soft compositional", "discrete dueling"])
def test_predictor_gradients_equal_the_reference(name):
    config = CONFIGS[name]
    _, predictor, ro = real_rollout(config, 2)
    loss, grads, err = predictor_step(predictor, ro)
    # the reference: the predictor's base stepped, its output layer, backward_reference
    x = predictor_inputs(ro)
    T, B, _ = x.shape
    feats, _, caches = reference_run(predictor.base, x)
    y, o_cache = predictor.out.forward(feats.reshape(T * B, -1))
    y = y.reshape(T, B, 5)
    p_obs = 1.0 / (1.0 + np.exp(-y[..., :4]))
    n = max(1, int(ro.mask.sum()))
    loss_ref, dy, err_ref = predictor_loss(p_obs, y[..., 4], ro.obs_next, ro.rewards, ro.mask, n)
    (dfeats,), g_out = predictor.out.backward(dy.reshape(T * B, 5), o_cache)
    g_base = predictor.base.backward(dfeats.reshape(T, B, -1), caches)
    grads_ref = flat_grads({"base": g_base, "out": g_out})
    assert_close(np.array(loss), np.array(loss_ref), "loss")
    assert_close(err, err_ref, "error")
    for k in grads_ref:
        assert_close(grads[k], grads_ref[k], k)


@pytest.mark.parametrize("kwargs, name", [
    (dict(batch=0, T_max=3), "batch"), (dict(batch=2, T_max=0), "T_max"),
    (dict(batch=2, T_max=3, slope=-1.0), "slope"),
    (dict(batch=2, T_max=3, state0="zeros"), "state0"),
])
def test_recorder_checks_its_arguments_once(kwargs, name):
    from hrl_from_scratch.rnn.m3lstm import M3LSTM

    net = M3LSTM(3, (4, 2), np.random.default_rng(0))
    with pytest.raises(ValueError, match=name):
        net.recorder(**kwargs)


def test_recorder_refuses_a_step_past_T_max():
    from hrl_from_scratch.rnn.m3lstm import M3LSTM

    net = M3LSTM(3, (4,), np.random.default_rng(0))
    rec = net.recorder(2, 2)
    x = np.zeros((2, 3))
    rec.step(x), rec.step(x)
    with pytest.raises(ValueError, match="T_max"):
        rec.step(x)
    assert rec.cache()["T"] == 2
