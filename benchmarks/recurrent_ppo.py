"""The default agent beside sb3-contrib's RecurrentPPO on the same taxi, on one thread each.

    OMP_NUM_THREADS=1 python -m benchmarks.recurrent_ppo            # the full table (~1 h)
    OMP_NUM_THREADS=1 python -m benchmarks.recurrent_ppo --quick    # seconds: the CI version

Both learn the 1-D taxi (hrl_from_scratch/envs) on track lengths 6-15 from the inputs the default
recipe's M3LSTM reads: the 4 observation bits, the previous action one-hot and the previous
reward (agents/rollout.make_input builds both). Rewards: +1 on delivery, -0.05 per step; an
episode ends after 4 x length steps.

    RecurrentPPO: MlpLstmPolicy, one LSTM of 32 units (actor and critic each, sb3's default
        separate critic LSTM), no layers after it (net_arch pi = vf = []), gamma 0.95, entropy
        0.01, lr 3e-4, n_steps 128, batch 320, the other settings sb3-contrib's defaults (10
        epochs, GAE lambda 0.95, clip 0.2); ten Gymnasium environments, one per length 6..15
        (envs/gym_taxi.py, packets always present). These settings were not tuned.
    ours: Trainer with the default recipe (Config()), on the schedule given
        (default "6-15": every length from the first episode; "6:16000,6-15" is the demo's).

Every `eval_every` environment steps each is evaluated greedily (argmax action) on the same
1,000 held-out length-10 episodes (agents/evaluate.evaluation_layouts, seed 12345): success and
the mean over episodes of its steps / the scripted Bayes-optimal policy's steps. The table gives
the environment steps, wall and CPU seconds of training (evaluation excluded) at the first
evaluation with success >= 0.99 and ratio <= 1.01, and the final success and ratio on lengths
10, 20 and 30 (lengths 20 and 30 never trained). Environment steps count one per track and step
for both (sb3's num_timesteps; ours: the steps of every episode of an update).
"""

import argparse
import json
import signal
import time

import numpy as np

from hrl_from_scratch.agents.baselines import scripted_steps
from hrl_from_scratch.agents.config import Config
from hrl_from_scratch.agents.curriculum import Schedule
from hrl_from_scratch.agents.evaluate import evaluation_layouts
from hrl_from_scratch.agents.rollout import collect, make_input
from hrl_from_scratch.agents.trainer import Trainer
from hrl_from_scratch.envs.vector import VectorTaxi

LENGTHS = tuple(range(6, 16))
EVAL_LENGTH, EVAL_SEED, FINAL_LENGTHS = 10, 12345, (10, 20, 30)
SUCCESS_MIN, RATIO_MAX = 0.99, 1.01
PPO_SETTINGS = dict(learning_rate=3e-4, n_steps=128, batch_size=320, gamma=0.95, ent_coef=0.01)
PPO_POLICY = dict(lstm_hidden_size=32, n_lstm_layers=1, net_arch=dict(pi=[], vf=[]))
FULL = dict(ppo_steps=600_000, ours_episodes=72_000, eval_every=20_000, eval_episodes=1000)
# `kill -USR1 PID` ends the training in progress early; its final evaluation then runs as usual
STOP = {"now": False}
QUICK = dict(ppo_steps=2_560, ours_episodes=256, eval_every=1_280, eval_episodes=100)


def recipe():
    """The default recipe's config: its input flags decide what both agents read."""
    return Config()


# ------------------------------------------------------------------------ greedy evaluation
def score(steps, delivered, layouts):
    """(success rate, mean over episodes of steps / the scripted policy's steps)."""
    scripted = scripted_steps(layouts, 4 * layouts[0].length)
    return float(np.mean(delivered)), float(np.mean(np.asarray(steps) / scripted))


def greedy_ppo(model, layouts, config):
    """RecurrentPPO's deterministic actions on every layout in lockstep: (steps, delivered)."""
    B = len(layouts)
    env = VectorTaxi([lay.length for lay in layouts], delivery_reward=config.delivery_reward,
                     step_penalty=config.step_penalty)
    env.max_steps = config.max_steps_factor * env.lengths
    obs, info = env.reset(seed=0, options={"layouts": layouts})
    prev_a, prev_r, state, start = np.full(B, -1), np.zeros(B), None, np.ones(B, bool)
    delivered = np.zeros(B, bool)
    while not info["done"].all():
        x = make_input(config, obs, prev_a, prev_r).astype(np.float32)
        a, state = model.predict(x, state=state, episode_start=start, deterministic=True)
        start[:] = False
        obs, r, term, _, info = env.step(a)
        delivered |= term
        prev_a, prev_r = a, r
    return info["elapsed"].copy(), delivered


def ppo_evaluation(model, config, length, episodes):
    layouts = evaluation_layouts(length, episodes, EVAL_SEED)
    return score(*greedy_ppo(model, layouts, config), layouts)


def ours_evaluation(trainer, length, episodes):
    layouts = evaluation_layouts(length, episodes, EVAL_SEED)
    rng = np.random.default_rng(0)
    steps, delivered = [], []
    for i in range(0, len(layouts), 250):
        ro = collect(trainer.agent, trainer.config, layouts[i:i + 250], rng, greedy=True)
        steps.append(ro.steps)
        delivered.append(ro.delivered)
    return score(np.concatenate(steps), np.concatenate(delivered), layouts)


# ------------------------------------------------------------------------ the clock
class Clock:
    """Training time only: wall and CPU seconds, with the evaluations' time taken out."""

    def __init__(self):
        self.wall, self.cpu = time.perf_counter(), time.process_time()
        self.paused_wall = self.paused_cpu = 0.0

    def pause(self, fn):
        w, c = time.perf_counter(), time.process_time()
        out = fn()
        self.paused_wall += time.perf_counter() - w
        self.paused_cpu += time.process_time() - c
        return out

    def read(self):
        return (time.perf_counter() - self.wall - self.paused_wall,
                time.process_time() - self.cpu - self.paused_cpu)


class Progress:
    """The evaluations along training and the first that meets the criterion."""

    def __init__(self, name, log):
        self.name, self.log, self.curve, self.first = name, log, [], None

    def record(self, steps, wall, cpu, success, ratio):
        self.curve.append(dict(steps=int(steps), wall=wall, cpu=cpu, success=success,
                               ratio=ratio))
        if self.first is None and success >= SUCCESS_MIN and ratio <= RATIO_MAX:
            self.first = self.curve[-1]
        self.log(f"{self.name}: {steps:,} steps, {cpu:.0f} s CPU: success {success:.3f}, "
                 f"ratio {ratio:.3f}")


# ------------------------------------------------------------------------ RecurrentPPO
def ppo_env(length, config, seed):
    """One Gymnasium taxi of `length` whose observation is make_input's [bits, a_{t-1}, r_{t-1}]."""
    import gymnasium
    from gymnasium import spaces

    from hrl_from_scratch.envs.gym_taxi import GymTaxi1D

    class PreviousActionReward(gymnasium.Wrapper):
        def __init__(self, env):
            super().__init__(env)
            self.observation_space = spaces.Box(-1.0, 1.0, (config.input_size,), np.float32)

        def _x(self, obs, a, r):
            return make_input(config, obs[None], np.array([a]), np.array([r]))[0].astype(
                np.float32)

        def reset(self, **kwargs):
            obs, info = self.env.reset(**kwargs)
            return self._x(obs, -1, 0.0), info

        def step(self, action):
            obs, r, term, trunc, info = self.env.step(int(action))
            return self._x(obs, int(action), r), r, term, trunc, info

    env = PreviousActionReward(GymTaxi1D(length=length, max_steps=config.max_steps_factor *
                                         length, delivery_reward=config.delivery_reward,
                                         step_penalty=config.step_penalty))
    env.reset(seed=seed)
    return env


def run_ppo(budget, seed=0, log=print):
    """Train RecurrentPPO for budget["ppo_steps"] steps; returns (Progress, final scores)."""
    from sb3_contrib import RecurrentPPO
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.vec_env import DummyVecEnv

    config = recipe()
    venv = DummyVecEnv([lambda L=L, k=k: ppo_env(L, config, seed * 100 + k)
                        for k, L in enumerate(LENGTHS)])
    model = RecurrentPPO("MlpLstmPolicy", venv, policy_kwargs=PPO_POLICY, seed=seed,
                         device="cpu", verbose=0, **PPO_SETTINGS)
    progress, clock = Progress("RecurrentPPO", log), Clock()
    every, episodes = budget["eval_every"], budget["eval_episodes"]

    class Evaluate(BaseCallback):
        def __init__(self):
            super().__init__()
            self.next = every

        def _on_step(self):
            if self.num_timesteps >= self.next:
                self.next += every
                wall, cpu = clock.read()
                s, r = clock.pause(lambda: ppo_evaluation(model, config, EVAL_LENGTH,
                                                          episodes))
                progress.record(self.num_timesteps, wall, cpu, s, r)
            return not STOP["now"]

    model.learn(total_timesteps=budget["ppo_steps"], callback=Evaluate())
    STOP["now"] = False
    final = {L: ppo_evaluation(model, config, L, episodes) for L in FINAL_LENGTHS}
    return progress, clock.read(), int(model.num_timesteps), final


# ------------------------------------------------------------------------ ours
def run_ours(budget, schedule="6-15", seed=0, log=print):
    """Train the default agent for budget["ours_episodes"] episodes; as run_ppo."""
    trainer = Trainer(recipe(), Schedule.parse(schedule), seed)
    progress, clock = Progress(f"ours ({schedule})", log), Clock()
    steps, next_eval = 0, budget["eval_every"]
    while trainer.episodes < budget["ours_episodes"] and not STOP["now"]:
        ro = trainer.update()
        steps += int(ro.steps.sum())
        if steps >= next_eval:
            next_eval += budget["eval_every"]
            wall, cpu = clock.read()
            s, r = clock.pause(lambda: ours_evaluation(trainer, EVAL_LENGTH,
                                                       budget["eval_episodes"]))
            progress.record(steps, wall, cpu, s, r)
    STOP["now"] = False
    final = {L: ours_evaluation(trainer, L, budget["eval_episodes"]) for L in FINAL_LENGTHS}
    return progress, clock.read(), steps, final


# ------------------------------------------------------------------------ the table
def row(name, progress, total, steps, final):
    first = progress.first
    reach = ("not reached", "-", "-") if first is None else (
        f"{first['steps']:,}", f"{first['wall']:.0f}", f"{first['cpu']:.0f}")
    cells = [f"{final[L][0]:.3f} / {final[L][1]:.3f}" for L in FINAL_LENGTHS]
    rate = steps / max(total[1], 1e-9)
    return (name, *reach, f"{steps:,}", f"{total[1]:.0f}", f"{rate:,.0f}", *cells)


HEAD = ("agent", "steps to criterion", "wall s", "CPU s", "steps trained", "CPU s in all",
        "steps per CPU s", *(f"length {L}: success / ratio" for L in FINAL_LENGTHS))


def markdown(rows):
    lines = ["| " + " | ".join(HEAD) + " |", "|" + "|".join("---" for _ in HEAD) + "|"]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="a few seconds (CI)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--schedule", action="append", default=None,
                        help="our agent's schedule(s), default 6-15 (repeat for several)")
    parser.add_argument("--skip-ppo", action="store_true", help="only our agent")
    parser.add_argument("--skip-ours", action="store_true", help="only RecurrentPPO")
    parser.add_argument("--json", default=None, help="also write every evaluation here")
    args = parser.parse_args(argv)
    budget = QUICK if args.quick else FULL
    from hrl_from_scratch.core.threads import blas_threads
    try:
        import torch
    except ImportError:
        torch = None

    def log(msg):
        print(msg, flush=True)

    signal.signal(signal.SIGUSR1, lambda *_: STOP.update(now=True))
    rows, curves = [], {}

    def done(name, result):
        progress, total, steps, final = result
        rows.append(row(name, progress, total, steps, final))
        curves[name] = dict(curve=progress.curve, final={str(L): s for L, s in final.items()},
                            total_wall=total[0], total_cpu=total[1], steps=steps)
        log(markdown(rows[-1:]))
        if args.json:   # after every agent, so that a long run keeps what it has
            with open(args.json, "w") as f:
                json.dump(curves, f, indent=1)

    with blas_threads(1):
        if torch is not None:
            torch.set_num_threads(1)
        for schedule in [] if args.skip_ours else args.schedule or ["6-15"]:
            done(f"default agent, schedule {schedule}",
                 run_ours(budget, schedule, args.seed, log))
        if not args.skip_ppo:
            done("RecurrentPPO (sb3-contrib)", run_ppo(budget, args.seed, log))
    print(f"\nevaluated every {budget['eval_every']:,} steps on {budget['eval_episodes']:,} "
          f"held-out episodes; criterion: success >= {SUCCESS_MIN} and ratio <= {RATIO_MAX} "
          f"on length {EVAL_LENGTH}; one thread each\n\n{markdown(rows)}")
    return rows


if __name__ == "__main__":
    main()
