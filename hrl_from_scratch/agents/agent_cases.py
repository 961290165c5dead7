"""Gradient-check cases of the taxi agent's pieces (CONTRIBUTING.md): the actor-critic heads with
their losses, the compositional critic of Eq. (13), the predictor, and the whole network's loss
through BPTT over a short masked episode batch, for the M3LSTM base and the flat LSTM base.

The targets y and advantages adv are held fixed (they are stop-gradient constants in the
update), every parameter is randomised, and some tracks end early so the mask is exercised.
"""

import numpy as np

from hrl_from_scratch.agents.actor_critic import losses_and_grads, predictor_inputs
from hrl_from_scratch.agents.config import Config
from hrl_from_scratch.agents.losses import predictor_loss
from hrl_from_scratch.agents.networks import ActorCritic, Predictor, flat_params
from hrl_from_scratch.agents.rollout import Rollout
from hrl_from_scratch.core.gradcheck import TOL_BPTT, check_function, register_case

T, B, EPS = 5, 3, 1e-4


def _random(parts, rng, scale=0.5):
    for part in parts.values():
        for v in part.params.values():
            v[...] = rng.normal(0.0, scale, size=v.shape)


def fake_rollout(agent, config, rng):
    """A masked batch of T steps on B tracks with random inputs and actions (track 1 ends at
    step 2, track 2 at step 3), run through the base so the step caches are real."""
    D = config.input_size
    x = rng.normal(size=(T + 1, B, D))
    x[..., :4] = rng.integers(0, 2, size=(T + 1, B, 4))
    ends = np.array([T - 1, 2, 3])
    mask = np.arange(T)[:, None] <= ends[None, :]
    end = (np.arange(T)[:, None] == ends[None, :]).astype(float)
    state, feats, zs, caches = agent.base.zero_state(B), [], [], []

    def run():
        nonlocal state
        state = agent.base.zero_state(B)
        feats.clear(), zs.clear(), caches.clear()
        for t in range(T + 1):
            f, z, state, c = agent.base.step(x[t], state)
            feats.append(f), zs.append(z), caches.append(c)
        return Rollout(x, np.stack(feats), None if zs[0] is None else np.stack(zs), list(caches),
                       actions, rewards, obs_next, end.copy(), end, mask, {}, [], ends + 1,
                       end.any(axis=0), np.zeros(B, bool))

    actions = rng.integers(0, 4, size=(T, B))
    rewards = rng.normal(size=(T, B))
    obs_next = rng.integers(0, 2, size=(T, B, 4)).astype(float)
    return run


def network_case(name, config, seed=0):
    rng = np.random.default_rng(seed)
    agent = ActorCritic(config, rng)
    _random(agent.parts, rng)
    run = fake_rollout(agent, config, rng)
    y, adv = rng.normal(size=(T, B)), rng.normal(size=(T, B))
    r_prime = rng.normal(size=(T, B))
    params = flat_params(agent.parts)

    def loss():
        losses, _, _ = losses_and_grads(agent, run(), config, r_prime, y, adv)
        return sum(losses.values())

    _, grads, _ = losses_and_grads(agent, run(), config, r_prime, y, adv)
    return check_function(name, loss, params, grads, TOL_BPTT, eps=EPS)


def predictor_case(name, config, seed=1):
    rng = np.random.default_rng(seed)
    agent, predictor = ActorCritic(config, rng), Predictor(config, rng)
    _random(predictor.parts, rng)
    ro = fake_rollout(agent, config, rng)()
    params = flat_params(predictor.parts)
    n = int(ro.mask.sum())

    def loss():
        p_obs, r_hat, _ = predictor.forward(predictor_inputs(ro))
        return predictor_loss(p_obs, r_hat, ro.obs_next, ro.rewards, ro.mask, n)[0]

    p_obs, r_hat, cache = predictor.forward(predictor_inputs(ro))
    _, dy, _ = predictor_loss(p_obs, r_hat, ro.obs_next, ro.rewards, ro.mask, n)
    g_base, g_out = predictor.backward(dy, cache)
    grads = {**{f"base/{k}": v for k, v in g_base.items()},
             **{f"out/{k}": v for k, v in g_out.items()}}
    return check_function(name, loss, params, grads, TOL_BPTT, eps=EPS)


SMALL = dict(hidden_sizes=(3, 3), critic="dueling", peepholes=False, z_bias=0.0, z_penalty=0.0,
             entropy_coef=0.1)
FLAT = dict(arch="lstm", hidden_sizes=(4,))


def small(**changes):
    return Config(**{**SMALL, **changes})


CASES = {
    "agent_m3lstm_dueling_pg": small(actor_loss="policy_gradient"),
    "agent_m3lstm_dueling_argmax": small(actor_loss="argmax_advantage"),
    "agent_m3lstm_compositional": small(critic="compositional", actor_loss="policy_gradient"),
    "agent_m3lstm_compositional_3layers": small(hidden_sizes=(2, 3, 1), critic="compositional",
                                                actor_loss="policy_gradient"),
    "agent_m3lstm_z_penalty": small(z_penalty=0.3, actor_loss="policy_gradient"),
    "agent_lstm_pg": small(**FLAT, actor_loss="policy_gradient"),
    "agent_lstm_compositional": small(**FLAT, critic="compositional",
                                      actor_loss="policy_gradient"),
}

for _name, _config in CASES.items():
    register_case(_name)(lambda n=_name, c=_config: network_case(n, c))

register_case("agent_predictor_m3lstm")(
    lambda: predictor_case("agent_predictor_m3lstm", small()))
register_case("agent_predictor_lstm")(
    lambda: predictor_case("agent_predictor_lstm", small(**FLAT)))
