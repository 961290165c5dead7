"""The transfer target of Sec. 3.4.5: median over seeds of the episodes (all agents) to 95%
training success on random lengths 6-15, from the length-6 model against from scratch.

    python tools/transfer_experiment.py [--preset default] [--seeds 0 1 2] [--first-budget 40000]
        [--budget 60000] [--jobs 3] [--backend loky]

Prints one JSON line per seed (None: the budget ran out) and the medians. --jobs N runs N seeds
at once in separate processes (hrl_from_scratch.sweep); the rows are those of --jobs 1.
"""

import argparse
import functools
import json
import time

import numpy as np

from hrl_from_scratch.agents.config import PRESETS, Config
from hrl_from_scratch.agents.transfer import transfer_experiment
from hrl_from_scratch.sweep import add_sweep_arguments, run_seeds


def one_seed(seed, preset, first_budget, budget):
    t0 = time.time()
    r = transfer_experiment(Config.preset(preset), seed, first_budget, budget)
    row = {k: r[k] for k in ("seed", "first_phase", "transferred", "scratch")}
    row["seconds"] = round(time.time() - t0, 1)
    return row


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    p.add_argument("--first-budget", type=int, default=40_000)
    p.add_argument("--budget", type=int, default=60_000)
    p.add_argument("--preset", default="default", choices=tuple(PRESETS))
    add_sweep_arguments(p)
    args = p.parse_args()
    fn = functools.partial(one_seed, preset=args.preset, first_budget=args.first_budget,
                           budget=args.budget)
    rows = []
    for row in run_seeds(fn, args.seeds, args.jobs, args.backend):
        rows.append(row)
        print(json.dumps(row), flush=True)
    for key in ("transferred", "scratch"):
        # a run whose budget ran out counts as more than the budget (a right-censored value)
        med = float(np.median([np.inf if r[key] is None else r[key] for r in rows]))
        print(f"median {key}: {med if np.isfinite(med) else f'> {args.budget} (not reached)'}")


if __name__ == "__main__":
    main()
