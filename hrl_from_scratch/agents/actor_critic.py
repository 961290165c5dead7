"""Algorithm 1 lines 10-18 for one batch of B episodes: predictor, intrinsic reward, reverse
targets, the three errors, and their gradients through the heads and BPTT over each episode.

    predictor_step(predictor, ro) -> (loss, grads, error per step)        lines 10, 17
    gradients(agent, ro, config, r_prime, target) -> (losses, grads, diagnostics)   lines 13-18
    losses_and_grads(agent, ro, config, r_prime, y, adv)   the same with the targets given
grads are keyed 'part/name' like networks.flat_params; the trainer clips and applies them.
"""

import numpy as np

from hrl_from_scratch.agents.losses import (
    argmax_advantage_loss,
    critic_loss,
    policy_gradient_loss,
    predictor_loss,
)
from hrl_from_scratch.agents.networks import flat_grads
from hrl_from_scratch.agents.targets import lambda_returns, max_q_targets, telescoping_targets


def predictor_inputs(ro):
    """[s_t, one-hot a_t] for t < T: the predictor's 8 inputs (Fig. 23)."""
    T, B = ro.actions.shape
    onehot = np.zeros((T, B, 4))
    onehot[np.arange(T)[:, None], np.arange(B)[None, :], ro.actions] = 1.0
    return np.concatenate([ro.x[:T, :, :4], onehot], axis=-1)


def predictor_step(predictor, ro):
    """Lines 10 and 17: s'', r = S(s, a); error(s, t) = s(t) - S(t). Returns (loss, grads, err)."""
    p_obs, r_hat, cache = predictor.forward(predictor_inputs(ro))
    n = max(1, int(ro.mask.sum()))
    loss, dy, err = predictor_loss(p_obs, r_hat, ro.obs_next, ro.rewards, ro.mask, n)
    g_base, g_out = predictor.backward(dy, cache)
    return loss, flat_grads({"base": g_base, "out": g_out}), err


def run_heads(agent, feats):
    T1, B, F = feats.shape
    Q, logits, pi, caches = agent.heads(feats.reshape(T1 * B, F))
    return Q.reshape(T1, B, 4), logits.reshape(T1, B, 4), pi.reshape(T1, B, 4), caches


def target_values(config, Q, pi):
    """The (T + 1, B) values the targets bootstrap from: V = sum_a pi Q (lambda_return) or
    max_a Q (max_q, line 14)."""
    if config.critic_target == "max_q":
        return Q.max(axis=-1)
    return np.sum(pi * Q, axis=-1)


def gradients(agent, ro, config, r_prime, target=None):
    """Lines 13-18 for the agent. r_prime (T, B) is line 11's r' = r + c * error.
    target: (target network, its features over the same inputs) for the double network of
    Sec. 3.3.3, or None to bootstrap from the online network."""
    T = ro.actions.shape[0]
    Q, logits, pi, caches = run_heads(agent, ro.feats)
    if target is None:
        Q_t, pi_t = Q, pi
    else:
        Q_t, _, pi_t, _ = run_heads(target[0], target[1])
    V = target_values(config, Q_t, pi_t)
    # lines 13-14: targets in reverse
    if config.critic_target == "max_q":
        y = max_q_targets(r_prime, V[1:], ro.term, ro.mask, config.gamma)
        adv = np.where(ro.mask, y - np.sum(pi_t[:T] * Q_t[:T], axis=-1), 0.0)
    else:
        adv, y = lambda_returns(r_prime, V, ro.term, ro.end, ro.mask, config.gamma,
                                config.gae_lambda)
    return losses_and_grads(agent, ro, config, r_prime, y, adv, (Q, logits, caches))


def losses_and_grads(agent, ro, config, r_prime, y, adv, heads=None):
    """Lines 15-18 with the targets y and advantages adv (T, B) held fixed: the critic's, the
    actor's (and Eq. 13's segment) losses, and their gradients through the heads and one BPTT
    pass over the episode through the shared base. Returns (losses, grads, diagnostics)."""
    T, B = ro.actions.shape
    n = max(1, int(ro.mask.sum()))
    if heads is None:
        Q, logits, _, caches = run_heads(agent, ro.feats)
    else:
        Q, logits, caches = heads
    rows = T * B
    a, m = ro.actions.reshape(rows), ro.mask.reshape(rows)
    Qr, Lr = Q[:T].reshape(rows, 4), logits[:T].reshape(rows, 4)
    # line 15: critic error
    l_c, dQ = critic_loss(Qr, a, y.reshape(rows), m, n, config.value_coef)
    # line 16: actor error
    if config.actor_loss == "policy_gradient":
        l_a, dL, entropy = policy_gradient_loss(Lr, a, adv.reshape(rows), m, n,
                                                config.entropy_coef)
    else:
        l_a, dL = argmax_advantage_loss(Lr, Qr, m, n)
        entropy = float("nan")
    dQ_all = np.zeros((T + 1, B, 4))
    dQ_all[:T] = dQ.reshape(T, B, 4)
    dL_all = np.zeros_like(dQ_all)
    dL_all[:T] = dL.reshape(T, B, 4)
    dV_l, l_seg = None, 0.0
    if config.critic == "compositional":
        dV_l, l_seg = segment_value_grads(agent, ro, config, r_prime, y, n)
    dfeats, g_c, g_a = agent.heads_backward(dQ_all.reshape(-1, 4), dL_all.reshape(-1, 4),
                                            caches, dV_l)
    dz, l_z = None, 0.0
    if config.z_penalty > 0 and ro.z is not None:
        # Departure: an L1 cost z_penalty * mean z on every indicator (sparse boundaries)
        m_all = np.concatenate([ro.mask, np.zeros((1, B), bool)])[..., None]
        l_z = config.z_penalty * float(np.sum(np.where(m_all, ro.z, 0.0))) / n
        dz = np.where(m_all, config.z_penalty / n, 0.0) * np.ones_like(ro.z)
    # line 18: one BPTT pass over the episode through the shared base
    g_base = agent.base.backward(dfeats.reshape(ro.feats.shape), ro.caches, dz)
    grads = flat_grads({"base": g_base, "critic": g_c, "actor": g_a})
    Q_a = Q[:T][np.arange(T)[:, None], np.arange(B)[None, :], ro.actions]
    q_err = float(np.sum(np.abs(np.where(ro.mask, Q_a - y, 0.0))) / n)
    losses = {"critic": l_c, "actor": l_a, "segments": l_seg, "z": l_z}
    return losses, grads, {"entropy": entropy, "q_error_targets": q_err, "Q": Q}


def segment_value_grads(agent, ro, config, r_prime, y, n):
    """Eq. (13): each layer's value V_l regressed on its telescoping part y^l of the return y
    that Q is regressed on (targets.telescoping_targets, so sum_l y^l = y). Segments as Eq. (7):
    z^l_t > 0.5 closes the layer's segment at t. Returns (dV_l rows, loss).
    Departure: Eq. (13) needs where an option ends, and the text's soft ("gradual", Sec. 3.4.5)
    z gives no end; a segment closes where z > 0.5, the hard sigmoid's midpoint and the value
    at which gating "discrete" switches. The threshold only decides these targets: the network
    itself blends copy, update and flush with the soft z (rnn/m3lstm_step.cell_update).
    Departure: a network without indicators (the flat LSTM) has one layer and one segment per
    episode, so its V_1 is regressed on the whole return y; this keeps the flat baseline on the
    default preset's critic, minus the indicators."""
    T1, B, F = ro.feats.shape
    T = T1 - 1
    V_l = agent.critic.layer_values(ro.feats.reshape(T1 * B, F)).reshape(T1, B, -1)
    L = V_l.shape[-1]
    fired = np.zeros((T, B, L), bool) if ro.z is None else ro.z[:T] > 0.5
    parts = telescoping_targets(r_prime, fired, y, ro.end, ro.mask, config.gamma)
    err = np.where(ro.mask[..., None], V_l[:T] - parts, 0.0)
    dV = np.zeros_like(V_l)
    dV[:T] = config.value_coef * err / n
    loss = config.value_coef * 0.5 * float(np.sum(err ** 2)) / n
    return dV.reshape(T1 * B, -1), loss
