"""Algorithm 1's outer loop (lines 3-19) over batches of B parallel episodes, with checkpoints.

    trainer = Trainer(Config.preset("default"), Schedule.fixed(6), seed=0)
    trainer.train(episodes=20_000, out="runs/len6")      # tqdm bar: success, ratio, eps
    trainer = Trainer.load("runs/len6/checkpoint.npz")    # resume: continues bit for bit

Everything random (layouts, exploration, sampling, replay) draws from the one generator
`trainer.rng`, whose state the checkpoint saves with the weights, both Adam states, the target
network, the trajectory store, the counters and the training history; so a run resumed from
any checkpoint ends with exactly the weights of the uninterrupted run. A non-finite loss or
gradient raises FloatingPointError naming the update before anything is written.
"""

import os

import numpy as np
from tqdm.auto import tqdm

from hrl_from_scratch.agents.actor_critic import gradients, predictor_step
from hrl_from_scratch.agents.baselines import oracle_steps
from hrl_from_scratch.agents.config import Config
from hrl_from_scratch.agents.curriculum import Schedule
from hrl_from_scratch.agents.networks import ActorCritic, Predictor, flat_params
from hrl_from_scratch.agents.replay import TrajectoryStore, decayed
from hrl_from_scratch.agents.rollout import collect
from hrl_from_scratch.agents.tabular import OracleMDP, value_iteration
from hrl_from_scratch.core.io import (
    CheckpointError,
    assign_params,
    load_checkpoint,
    restore_rng,
    save_checkpoint,
)
from hrl_from_scratch.core.optim import Adam, clip_by_global_norm
from hrl_from_scratch.core.threads import limit_threads
from hrl_from_scratch.core.validate import check_int
from hrl_from_scratch.envs.taxi_rules import no_effect, sample_layout
from hrl_from_scratch.rnn.slope import SlopeSchedule

EPISODE_KEYS = ("episodes", "steps", "oracle_steps", "success", "length")
UPDATE_KEYS = ("update_episodes", "q_error_targets", "q_error_qstar", "eps", "loss_critic",
               "loss_actor", "loss_predictor", "entropy", "grad_norm")


def wasted(oracle, actions, mask, layouts):
    """(T, B) 1 where a running track's action changed nothing (taxi_rules.no_effect); oracle
    holds the (T, B) pos, carrying and packet when each action was chosen."""
    lengths = np.array([lay.length for lay in layouts])
    idle = no_effect(oracle["pos"], oracle["carrying"], oracle["packet"], lengths, actions)
    return (idle & mask).astype(float)


def build_networks(config, seed, reference=False):
    """The agent and the predictor, initialised from their own generator (seed, 'init'); the
    fast twins, or the readable references with reference=True (agents/networks.make_base)."""
    rng = np.random.default_rng([seed, 1])
    return ActorCritic(config, rng, reference), Predictor(config, rng, reference)


class Trainer:
    def __init__(self, config, schedule=None, seed=0, reference=False):
        self.config = config if isinstance(config, Config) else Config.from_dict(config)
        self.schedule = Schedule.fixed(6) if schedule is None else schedule
        self.seed = check_int("seed", seed, low=0)
        self.agent, self.predictor = build_networks(self.config, seed, reference)
        self.target = None
        if self.config.target_every > 1:  # the double network of Sec. 3.3.3
            self.target = ActorCritic(self.config, np.random.default_rng(0), reference)
            self._refresh_target()
        self.params = flat_params(self.agent.parts)
        self.pred_params = flat_params(self.predictor.parts)
        self.opt = Adam(self.params, lr=self.config.lr)  # line 1
        self.opt_pred = Adam(self.pred_params, lr=self.config.lr)
        self.rng = np.random.default_rng([seed, 0])
        self.store = TrajectoryStore(self.config.replay_max_size)
        self.updates = 0
        self.episodes = 0
        self.history = {k: [] for k in EPISODE_KEYS + UPDATE_KEYS}
        self._qstar = {}

    # ------------------------------------------------------------------ one update
    def exploration(self):
        """Line 19: eps decays linearly to eps_end (0 means 1 / (length + 2), about one random
        action per episode of the current phase's longest track)."""
        c = self.config
        end = c.eps_end or 1.0 / (self.schedule.phase(self.episodes).max_length + 2)
        return decayed(c.eps_start, self.episodes, c.eps_decay_episodes, min(end, c.eps_start))

    def learning_rate(self):
        """Algorithm 1 line 2's constant lr, or, when lr_end > 0, a linear decay from lr at
        lr_decay_start episodes to lr_end lr_decay_episodes later.
        Departure: the text keeps lr fixed; annealing it lets the policy settle late in training
        without undoing the subgoal segmentation learnt earlier.
        Only the agent's lr follows this schedule; the predictor's Adam keeps config.lr for the
        whole run. The anneal was chosen to settle the policy; the predictor instead has to keep
        tracking the observations of a policy that still changes (its error is line 11's
        intrinsic reward and Fig. 28's prediction), and every shipped model was trained so.
        Decaying it too is untested."""
        c = self.config
        if c.lr_end <= 0.0:
            return c.lr
        return decayed(c.lr, max(0, self.episodes - c.lr_decay_start), c.lr_decay_episodes,
                       c.lr_end)

    def slope(self):
        """The indicators' hard-sigmoid slope a: config.slope, or, when slope_end > slope, the
        annealing a = min(slope_end, slope + rate * episodes) of rnn/slope.py (HM-LSTM Sec. 3.2:
        a steeper z~ and a narrower straight-through window as training goes on), with the rate
        that reaches slope_end after slope_anneal_episodes episodes."""
        c = self.config
        if c.slope_end <= c.slope:
            return c.slope
        rate = (c.slope_end - c.slope) / c.slope_anneal_episodes
        return SlopeSchedule(a_max=c.slope_end, rate=rate, a_0=c.slope)(self.episodes)

    def _apply_slope(self):
        nets = [self.agent, self.predictor] + ([self.target] if self.target is not None else [])
        for net in nets:
            if hasattr(net.base, "net"):
                net.base.net.slope = self.slope()

    def update(self):
        """One pass of lines 4-19 over B episodes in lockstep; returns the rollout."""
        self._apply_slope()
        c, rng, k = self.config, self.rng, self.updates
        B = c.num_agents
        lengths = self.schedule.lengths(self.episodes, B, rng)
        layouts = [sample_layout(rng, int(L), c.start, c.p_no_packet) for L in lengths]  # line 4
        eps = self.exploration()
        ratio = decayed(c.replay_start, self.episodes, c.replay_decay_episodes)
        follow = self.store.choose(layouts, ratio, rng)                                 # line 8
        ro = collect(self.agent, c, layouts, rng, eps=eps, follow=follow)             # 5-12
        l_p, g_p, err = predictor_step(self.predictor, ro)                            # 10, 17
        idle = wasted(ro.oracle, ro.actions, ro.mask, ro.layouts)
        r_prime = ro.rewards + c.intrinsic_c * err - c.noop_penalty * idle             # line 11
        target = None
        if self.target is not None:
            target = (self.target, self._features(self.target, ro.x))
        c_loss = c if self.episodes >= c.z_penalty_start else c.replace(z_penalty=0.0)
        losses, grads, diag = gradients(self.agent, ro, c_loss, r_prime, target)      # 13-16
        total = sum(losses.values()) + l_p
        if not np.isfinite(total):
            raise FloatingPointError(f"update {k}: the loss is {total} (critic "
                                     f"{losses['critic']}, actor {losses['actor']}, predictor "
                                     f"{l_p}); training stopped, the last checkpoint is intact")
        try:
            grads, norm = clip_by_global_norm(grads, c.clip_norm)
            g_p, _ = clip_by_global_norm(g_p, c.clip_norm)
        except FloatingPointError as e:
            raise FloatingPointError(f"update {k}: {e}; training stopped, the last checkpoint "
                                     f"is intact") from None
        self.opt.lr = self.learning_rate()
        self.opt.step(grads)                                                           # line 18
        self.opt_pred.step(g_p)
        self.store.record(ro.layouts, ro.actions, ro.steps, ro.delivered)              # line 12
        self.updates += 1
        self.episodes += B
        if self.target is not None and self.updates % c.target_every == 0:
            self._refresh_target()
        self._log(ro, diag, losses, l_p, eps, norm)
        return ro

    def _features(self, net, x):
        return net.base.forward_sequence(x)[0]

    def _refresh_target(self):
        for name, part in self.agent.parts.items():
            for key, v in part.params.items():
                self.target.parts[name].params[key][...] = v

    def q_star_error(self, ro, Q):
        """Fig. 33: mean |Q(s_t, a_t) - Q*(s_t, a_t)| over valid steps, Q* of the oracle MDP."""
        T = ro.actions.shape[0]
        lengths = np.array([lay.length for lay in ro.layouts])
        total, n = 0.0, 0
        for L in np.unique(lengths).tolist():     # the tracks of one length share one Q*
            if L not in self._qstar:
                mdp = OracleMDP(L, self.config.delivery_reward, self.config.step_penalty)
                self._qstar[L] = (mdp, value_iteration(mdp, self.config.gamma)[0])
            mdp, Qs = self._qstar[L]
            cols = np.flatnonzero(lengths == L)
            m = ro.mask[:, cols]
            o = {k: v[:, cols][m] for k, v in ro.oracle.items()}
            idx = mdp.index(o["pos"], o["carrying"], o["packet"], o["base"])
            a = ro.actions[:, cols][m]
            Q_a = Q[:T][:, cols][m][np.arange(len(a)), a]
            total += float(np.abs(Q_a - Qs[idx, a]).sum())
            n += int(m.sum())
        return total / max(n, 1)

    def _log(self, ro, diag, losses, l_p, eps, norm):
        h = self.history
        for b, lay in enumerate(ro.layouts):
            if lay.packet is None:
                continue
            h["episodes"].append(self.episodes - len(ro.layouts) + b + 1)
            h["steps"].append(int(ro.steps[b]))
            h["oracle_steps"].append(oracle_steps(lay))
            h["success"].append(bool(ro.delivered[b]))
            h["length"].append(lay.length)
        h["update_episodes"].append(self.episodes)
        h["q_error_targets"].append(diag["q_error_targets"])
        h["q_error_qstar"].append(self.q_star_error(ro, diag["Q"]))
        h["eps"].append(eps)
        h["loss_critic"].append(losses["critic"])
        h["loss_actor"].append(losses["actor"])
        h["loss_predictor"].append(l_p)
        h["entropy"].append(diag["entropy"])
        h["grad_norm"].append(norm)

    # ------------------------------------------------------------------ the loop
    def recent(self, n=200):
        """Success rate and mean length / oracle length over the last n episodes."""
        s = self.history["success"][-n:]
        if not s:
            return float("nan"), float("nan")
        r = np.array(self.history["steps"][-n:]) / np.array(self.history["oracle_steps"][-n:])
        return float(np.mean(s)), float(np.mean(np.minimum(r, 2.0)))

    @limit_threads
    def train(self, episodes, out=None, progress=True, until_success=None, window=400,
              should_stop=None):
        """Run updates until at least `episodes` episodes in total (all agents; every update
        runs one episode per agent, so the count is rounded up to whole batches). out: folder for
        checkpoint.npz, written every config.checkpoint_every updates and at the end.
        until_success: stop early once the recent success rate (last `window`) reaches it.
        should_stop: a function asked after every update (the CLI's Ctrl-C flag); True ends the
        run there, with the checkpoint written as at the end."""
        episodes = check_int("episodes", episodes, low=0)
        bar = tqdm(total=episodes, initial=min(self.episodes, episodes), disable=not progress,
                   desc="train", unit="ep", mininterval=1.0)
        try:
            while self.episodes < episodes:
                self.update()
                bar.update(self.config.num_agents)
                if self.updates % 10 == 0:
                    s, r = self.recent()
                    bar.set_postfix(success=f"{s:.2f}", ratio=f"{r:.2f}",
                                    eps=f"{self.exploration():.3f}", refresh=False)
                if out is not None and self.updates % self.config.checkpoint_every == 0:
                    self.save(checkpoint_path(out))
                if until_success is not None and len(self.history["success"]) >= window \
                        and self.recent(window)[0] >= until_success:
                    break
                if should_stop is not None and should_stop():
                    break
        finally:
            bar.close()
        self._apply_slope()  # the networks carry the slope reached, as after Trainer.load
        if out is not None:
            self.save(checkpoint_path(out))
        return self

    # ------------------------------------------------------------------ checkpoints
    def save(self, path):
        params = {f"agent/{k}": v for k, v in self.params.items()}
        params.update({f"predictor/{k}": v for k, v in self.pred_params.items()})
        if self.target is not None:
            params.update({f"target/{k}": v for k, v in flat_params(self.target.parts).items()})
        optim = {f"agent/{k}": v for k, v in self.opt.state_dict().items()}
        optim.update({f"predictor/{k}": v for k, v in self.opt_pred.state_dict().items()})
        extra = {"updates": np.array(self.updates), "episodes": np.array(self.episodes)}
        extra.update({f"store/{k}": v for k, v in self.store.state_dict().items()})
        extra.update({f"history/{k}": np.array(v, dtype=float) for k, v in self.history.items()})
        meta = {"agent_config": self.config.to_dict(), "schedule": self.schedule.to_text(),
                "seed": self.seed, "kind": "taxi_actor_critic"}
        return save_checkpoint(path, params, meta, self.rng, optim, extra)

    @classmethod
    def load(cls, path, schedule=None, reference=False):
        """The trainer saved at `path`; CheckpointError (naming the reason) for any other file.
        reference: build the readable reference networks instead of the fast twins."""
        ck = load_checkpoint(path)
        kind = ck.config.get("kind")
        if kind == "taxi_trainer":
            raise CheckpointError(f"checkpoint: {os.fspath(path)!r} is a shipped model (the "
                                  f"trained weights without the optimiser state and generator "
                                  f"of its run): it can be evaluated but not resumed; "
                                  f"hrl_from_scratch.pretrained loads it")
        if kind != "taxi_actor_critic":
            raise CheckpointError(f"checkpoint: {os.fspath(path)!r} is a file of this library "
                                  f"but not a training checkpoint of the taxi agent (kind "
                                  f"{kind!r})")
        try:
            return cls._from_checkpoint(ck, schedule, reference)
        except KeyError as e:
            raise CheckpointError(f"checkpoint: {os.fspath(path)!r} is not a checkpoint of this "
                                  f"library's trainer: the entry {e} is missing") from None
        except ValueError as e:
            if isinstance(e, CheckpointError):
                raise
            raise CheckpointError(f"checkpoint: {os.fspath(path)!r} is not a checkpoint of this "
                                  f"library's trainer: {e}") from None

    @classmethod
    def _from_checkpoint(cls, ck, schedule, reference=False):
        sched = Schedule.parse(ck.config["schedule"]) if schedule is None else schedule
        tr = cls(Config.from_stored(ck.config["agent_config"]), sched, ck.config["seed"], reference)
        section = lambda p: {k[len(p):]: v for k, v in ck.params.items() if k.startswith(p)}  # noqa: E731
        assign_params(tr.params, section("agent/"), "checkpoint")
        assign_params(tr.pred_params, section("predictor/"), "checkpoint")
        if tr.target is not None:
            assign_params(flat_params(tr.target.parts), section("target/"), "checkpoint")
        opt = {k[6:]: v for k, v in ck.optim.items() if k.startswith("agent/")}
        tr.opt.load_state_dict(opt)
        tr.opt_pred.load_state_dict({k[10:]: v for k, v in ck.optim.items()
                                     if k.startswith("predictor/")})
        tr.rng = restore_rng(ck.rng_state)
        tr.updates, tr.episodes = int(ck.extra["updates"]), int(ck.extra["episodes"])
        tr.store.load_state_dict({"keys": ck.extra["store/keys"],
                                  "actions": ck.extra["store/actions"]})
        for k in tr.history:
            v = ck.extra[f"history/{k}"]
            tr.history[k] = [bool(x) for x in v] if k == "success" else v.tolist()
        tr._apply_slope()  # evaluation runs at the slope training reached
        return tr


def checkpoint_path(out):
    return os.path.join(os.fspath(out), "checkpoint.npz")
