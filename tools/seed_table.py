"""The per-seed table of a taxi recipe: train each seed, evaluate it greedily, one JSON row each.

    OMP_NUM_THREADS=1 python tools/seed_table.py --seeds 0 1 2 [--preset default]
        [--schedule 6:16000,6-15] [--episodes 72000] [--length 10] [--eval-episodes 1000]
        [--eval-seed 12345] [--out runs/table] [--jobs 2] [--backend loky]

A row is what `hrl-from-scratch train --preset P --schedule S --episodes N --seed SEED
--out OUT/seedSEED` then `hrl-from-scratch evaluate OUT/seedSEED/checkpoint.npz --length L
--episodes E --seed EVAL --json` print (the report), plus the seed and the seconds of training.
--jobs N trains N seeds at once in separate processes (hrl_from_scratch.sweep); every row equals
the one --jobs 1 gives.
"""

import argparse
import functools
import json
import os
import time

from hrl_from_scratch.agents.config import PRESETS, Config
from hrl_from_scratch.agents.curriculum import Schedule
from hrl_from_scratch.agents.evaluate import evaluate_agent
from hrl_from_scratch.agents.trainer import Trainer
from hrl_from_scratch.sweep import add_sweep_arguments, run_seeds


def one_seed(seed, preset, schedule, episodes, length, eval_episodes, eval_seed, out=None):
    """Train seed `seed` and evaluate it: the evaluation report with seed and train_seconds."""
    t0 = time.perf_counter()
    trainer = Trainer(Config.preset(preset), Schedule.parse(schedule), seed)
    folder = None if out is None else os.path.join(out, f"seed{seed}")
    trainer.train(episodes, out=folder, progress=False)
    seconds = time.perf_counter() - t0
    report = evaluate_agent(trainer.agent, trainer.predictor, trainer.config, length,
                            eval_episodes, eval_seed)
    report = {k: v for k, v in report.items() if k != "seed"}
    return {"seed": seed, "eval_seed": eval_seed, **report, "train_seconds": round(seconds, 1)}


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    p.add_argument("--preset", default="default", choices=tuple(PRESETS))
    p.add_argument("--schedule", default="6:16000,6-15")
    p.add_argument("--episodes", type=int, default=72_000)
    p.add_argument("--length", type=int, default=10)
    p.add_argument("--eval-episodes", type=int, default=1000)
    p.add_argument("--eval-seed", type=int, default=12345)
    p.add_argument("--out", default=None, help="folder for each seed's checkpoint (seedS/)")
    add_sweep_arguments(p)
    args = p.parse_args(argv)
    fn = functools.partial(one_seed, preset=args.preset, schedule=args.schedule,
                           episodes=args.episodes, length=args.length,
                           eval_episodes=args.eval_episodes, eval_seed=args.eval_seed,
                           out=args.out)
    rows = []
    for row in run_seeds(fn, args.seeds, args.jobs, args.backend):
        rows.append(row)
        print(json.dumps(row), flush=True)
    return rows


if __name__ == "__main__":
    main()
