"""The taxi actor-critic written again with torch tensors and autograd: the bench's PyTorch twin of
Trainer.update for the default recipe (the compositional critic with Eq. 13's telescoping
targets, lambda returns, the policy gradient, the indicators' L1 cost from z_penalty_start on).

Same networks (the M3LSTM of torch_twins.m3lstm_forward for the base and the predictor, the
compositional critic of Eq. 13, the actor), same weights (copied from a Trainer built with the
same seed), same rollout (the VectorTaxi in NumPy, layouts, exploration, replay and the action
draws from the trainer's generator, the base stepped in torch without a graph), same targets
(agents/targets.py on the detached values), same losses (agents/losses.py's, written in torch),
the same clipping by global norm and Adam (torch.optim.Adam). What differs is only how the
gradients are made: torch records the forward over the episode and differentiates it, where the
library runs its hand-written BPTT (fast/m3lstm.py).

    twin = TorchAgent(Config(), Schedule.fixed(10), seed=0)
    twin.update()                      # one update over config.num_agents episodes

torch is imported lazily; nothing in the library imports this module.
"""

import numpy as np

from benchmarks.torch_twins import m3lstm_forward, to_torch
from hrl_from_scratch.agents.actor_critic import predictor_inputs
from hrl_from_scratch.agents.replay import decayed
from hrl_from_scratch.agents.rollout import choose, make_input
from hrl_from_scratch.agents.targets import lambda_returns, telescoping_targets
from hrl_from_scratch.agents.trainer import Trainer, wasted
from hrl_from_scratch.envs.taxi_rules import sample_layout
from hrl_from_scratch.envs.vector import VectorTaxi


def _torch():
    import torch

    return torch


def _part(params, prefix):
    return {k[len(prefix):]: v for k, v in params.items() if k.startswith(prefix)}


class TorchAgent:
    """Trainer.update with torch autograd in place of the hand-written backward (see above)."""

    def __init__(self, config, schedule, seed=0):
        torch = _torch()
        recipe = ("compositional", "lambda_return", "policy_gradient", 1, "m3lstm", "actor")
        got = (config.critic, config.critic_target, config.actor_loss, config.target_every,
               config.arch, config.action_choice)
        if got != recipe:
            raise ValueError(f"config: the twin implements the default recipe (critic, "
                             f"critic_target, actor_loss, target_every, arch, action_choice) = "
                             f"{recipe}, got {got}")
        self.trainer = Trainer(config, schedule, seed)     # layouts, rng, replay store, eps
        self.config, self.hidden = config, config.hidden_sizes
        self.p = to_torch(self.trainer.params)
        self.q = to_torch(self.trainer.pred_params)
        self.opt = torch.optim.Adam(self.p.values(), lr=config.lr)
        self.opt_pred = torch.optim.Adam(self.q.values(), lr=config.lr)

    def base(self, p, x, state=None):
        """The M3LSTM over x (T, B, D): (features (T, B, F), z (T, B, L), final state)."""
        torch = _torch()
        if state is None:
            B, dt = x.shape[1], x.dtype
            state = tuple(tuple(torch.zeros(B, w, dtype=dt) for w in widths)
                          for widths in (self.hidden, self.hidden, [1] * len(self.hidden)))
        h, z, final = m3lstm_forward(_part(p, "base/"), x, state, self.hidden,
                                     self.trainer.slope(), self.config.gating)
        return torch.cat(h, dim=-1), torch.cat(z, dim=-1), final

    def collect(self, layouts, eps, follow):
        """rollout.collect with the base and the actor stepped in torch (no graph)."""
        torch, c, rng = _torch(), self.config, self.trainer.rng
        B = len(layouts)
        env = VectorTaxi([lay.length for lay in layouts], delivery_reward=c.delivery_reward,
                         step_penalty=c.step_penalty)
        env.max_steps = c.max_steps_factor * env.lengths
        obs, info = env.reset(seed=0, options={"layouts": layouts})
        prev_a, prev_r, state = np.full(B, -1), np.zeros(B), None
        keys = ("actions", "rewards", "obs_next", "term", "end", "mask", "pos", "carrying",
                "packet")
        xs, rec = [], {k: [] for k in keys}
        W, b = self.p["actor/W"], self.p["actor/b"]
        with torch.no_grad():
            while True:
                x = make_input(c, obs, prev_a, prev_r)
                xs.append(x)
                f, _, state = self.base(self.p, torch.from_numpy(x)[None], state)
                pi = torch.softmax(f[0] @ W + b, dim=-1).numpy()
                if info["done"].all():
                    break
                a = choose(pi, eps, rng, False)
                t = len(rec["actions"])
                for i, plan in enumerate(follow):
                    if plan is not None and t < len(plan):
                        a[i] = plan[t]
                mask = ~info["done"]
                before = (info["pos"], info["carrying"], info["packet"])
                obs, r, term, trunc, info = env.step(a)
                for k, v in zip(rec, (a, r, obs, term, term | trunc, mask, *before)):
                    rec[k].append(v)
                prev_a, prev_r = a, r
        ro = {k: np.stack(v) for k, v in rec.items()}
        ro["x"] = np.stack(xs)
        ro["term"], ro["end"] = ro["term"].astype(float), ro["end"].astype(float)
        ro["steps"], ro["delivered"] = info["elapsed"].copy(), ro["term"].any(axis=0)
        ro["layouts"] = list(layouts)
        return ro

    def losses(self, ro, z_penalty=None):
        """The agent's and the predictor's losses over one rollout (dict of NumPy arrays), as
        torch scalars with their graphs: (agent loss, predictor loss). z_penalty: the indicators'
        L1 cost (config.z_penalty if None; Trainer.update passes 0 before z_penalty_start)."""
        torch, c = _torch(), self.config
        T, B = ro["actions"].shape
        mask = torch.from_numpy(ro["mask"].astype(float))
        n = max(1, int(ro["mask"].sum()))
        # predictor (line 17) and the intrinsic reward r' = r + c error (line 11)
        xp = torch.from_numpy(predictor_inputs(_Inputs(ro)))
        fp, _, _ = self.base(self.q, xp)
        y = fp @ self.q["out/W"] + self.q["out/b"]
        logit, r_hat = y[..., :4], y[..., 4]
        obs_next, r = torch.from_numpy(ro["obs_next"]), torch.from_numpy(ro["rewards"])
        bce = torch.nn.functional.binary_cross_entropy_with_logits(
            logit, obs_next, reduction="none").sum(-1)
        l_pred = (mask * (bce + 0.5 * (r_hat - r) ** 2)).sum() / n
        err = torch.where(mask > 0, ((obs_next - torch.sigmoid(logit)) ** 2).sum(-1), 0.0)
        r_prime = (ro["rewards"] + c.intrinsic_c * err.detach().numpy()
                   - c.noop_penalty * wasted(ro, ro["actions"], ro["mask"], ro["layouts"]))
        # the base over the episode, the compositional critic (Eqs. 12, 13) and the actor
        feats, z, _ = self.base(self.p, torch.from_numpy(ro["x"]))
        V_l = torch.cat([h @ self.p[f"critic/w_V{k}"] + self.p[f"critic/b_V{k}"] for k, h in
                         enumerate(torch.split(feats, list(self.hidden), dim=-1), 1)], dim=-1)
        A = feats @ self.p["critic/W_A"] + self.p["critic/b_A"]
        Q = V_l.sum(-1, keepdim=True) + A - A.mean(-1, keepdim=True)
        logp = torch.log_softmax(feats @ self.p["actor/W"] + self.p["actor/b"], dim=-1)
        pi = logp.exp()
        # lines 13-14: targets in reverse on the detached values
        V = (pi * Q).sum(-1).detach().numpy()
        adv, y_t = lambda_returns(r_prime, V, ro["term"], ro["end"], ro["mask"], c.gamma,
                                  c.gae_lambda)
        a = torch.from_numpy(ro["actions"])[..., None]
        Q_a = Q[:T].gather(-1, a)[..., 0]
        l_c = c.value_coef * 0.5 * (mask * (Q_a - torch.from_numpy(y_t)) ** 2).sum() / n
        H = -(pi[:T] * logp[:T]).sum(-1)
        w = mask * torch.from_numpy(adv) / n
        l_a = -(w * logp[:T].gather(-1, a)[..., 0]).sum() - c.entropy_coef * (mask * H).sum() / n
        # Eq. (13): each layer's V_l on its telescoping part of y (targets.telescoping_targets)
        zs = z.detach().numpy()
        parts = torch.from_numpy(telescoping_targets(r_prime, zs[:T] > 0.5, y_t, ro["end"],
                                                     ro["mask"], c.gamma))
        e = mask[..., None] * (V_l[:T] - parts)
        l_seg = c.value_coef * 0.5 * (e ** 2).sum() / n
        # the indicators' L1 cost: z_penalty * sum of every z over the valid steps / n
        lam = c.z_penalty if z_penalty is None else z_penalty
        if lam > 0:
            l_seg = l_seg + lam * (mask[..., None] * z[:T]).sum() / n
        return l_c + l_a + l_seg, l_pred

    def update(self):
        """One pass of Algorithm 1 lines 4-19, as Trainer.update (no history or checks)."""
        torch, tr, c = _torch(), self.trainer, self.config
        B, rng = c.num_agents, tr.rng
        lengths = tr.schedule.lengths(tr.episodes, B, rng)
        layouts = [sample_layout(rng, int(L), c.start, c.p_no_packet) for L in lengths]
        eps = tr.exploration()
        follow = tr.store.choose(layouts, decayed(c.replay_start, tr.episodes,
                                                  c.replay_decay_episodes), rng)
        ro = self.collect(layouts, eps, follow)
        loss, l_pred = self.losses(ro, c.z_penalty if tr.episodes >= c.z_penalty_start else 0.0)
        self.opt.zero_grad()
        self.opt_pred.zero_grad()
        (loss + l_pred).backward()
        torch.nn.utils.clip_grad_norm_(self.p.values(), c.clip_norm)
        torch.nn.utils.clip_grad_norm_(self.q.values(), c.clip_norm)
        for group in self.opt.param_groups:
            group["lr"] = tr.learning_rate()
        self.opt.step()
        self.opt_pred.step()
        tr.store.record(layouts, ro["actions"], ro["steps"], ro["delivered"])
        tr.updates += 1
        tr.episodes += B
        return ro


class _Inputs:
    """The two Rollout fields predictor_inputs reads."""

    def __init__(self, ro):
        self.x, self.actions = ro["x"], ro["actions"]
