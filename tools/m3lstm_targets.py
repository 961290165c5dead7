"""Measure the boundary toy's target and print it: boundary F1 of z^1 against the word ends.

    OMP_NUM_THREADS=1 python tools/m3lstm_targets.py          (3 seeds, a few minutes each)
    OMP_NUM_THREADS=1 python tools/m3lstm_targets.py 1        (only the seeds named)
    OMP_NUM_THREADS=1 python tools/m3lstm_targets.py --recipe ends 0   (boundary_toy.ENDS_RECIPE)
    OMP_NUM_THREADS=1 python tools/m3lstm_targets.py --jobs 3   (3 seeds at once, same numbers)

Discrete gating, slope annealing on, the default recipe of hrl_from_scratch.tasks.boundary_toy
(train's defaults), or with --recipe ends the third search's (ENDS_RECIPE, about 10 minutes a
seed; docs/experiments/boundary_toy_searches.md); F1 exact to the step against the true word
ends, on 64 fresh sequences of 60 symbols (first 5 steps skipped). Target: median over 3 seeds
>= 0.9. For each seed it also trains a lone layer 1 (an LSTM of the same size, same recipe) and
prints both next-symbol losses on the same fresh sequences: the 2-layer loss below the lone one
is what shows the toy needs layer 2.
"""

import argparse
import functools
import os
import time

import numpy as np

from hrl_from_scratch.sweep import add_sweep_arguments, run_seeds
from hrl_from_scratch.tasks import boundary_toy

SEEDS = (0, 1, 2)


def one_seed(seed, **train_kw):
    """Train and score one seed: (f1, f1 within one step, the lines to print)."""
    t0 = time.perf_counter()
    model, head, hist = boundary_toy.train(seed=seed, progress=False, **train_kw)
    ev = {k: train_kw[k] for k in ("rule", "p_rule") if k in train_kw}
    p, r, f1, loss = boundary_toy.evaluate(model, head, hist["slope"], **ev)
    f1_tol = boundary_toy.evaluate(model, head, hist["slope"], tolerance=1, **ev)[2]
    t_m3 = time.perf_counter() - t0
    lone_kw = {**train_kw, "hidden_sizes": model.hidden_sizes[:1]}
    lone, lone_head, lone_hist = boundary_toy.train(seed=seed, progress=False, **lone_kw)
    lone_loss = boundary_toy.evaluate(lone, lone_head, lone_hist["slope"], **ev)[3]
    where = boundary_toy.firing_by_position(model, hist["slope"], **ev)
    ends = {(w[0], len(w) - 1) for w in boundary_toy.words_of(ev.get("rule", "sum"))}
    lines = [f"seed {seed}: z^1 fires at (word's first symbol, position): " + ", ".join(
                 f"{k}{'*' if k in ends else ''} {v:.2f}" for k, v in where.items())
             + "  (*: ends)",
             f"seed {seed}: precision {p:.3f}  recall {r:.3f}  F1 {f1:.3f} (within one step "
             f"{f1_tol:.3f})  firing rate "
             f"{hist['rate'][-1]:.3f}  eval loss {loss:.3f} (lone layer 1 "
             f"{model.hidden_sizes[0]} units: {lone_loss:.3f})  ({t_m3:.0f} s + "
             f"{time.perf_counter() - t0 - t_m3:.0f} s)"]
    return f1, f1_tol, lines


def boundary_target(seeds=SEEDS, jobs=1, backend="loky", **train_kw):
    f1s, f1s_tol, start = [], [], time.perf_counter()
    for f1, f1_tol, lines in run_seeds(functools.partial(one_seed, **train_kw), seeds, jobs,
                                       backend):
        f1s.append(f1)
        f1s_tol.append(f1_tol)
        print("\n".join(lines), flush=True)
    print(f"boundary toy, discrete z^1, exact F1: per seed {np.round(f1s, 3)}, median "
          f"{np.median(f1s):.3f} (target >= 0.9); within one step (one firing per end, not the "
          f"target's metric): per seed {np.round(f1s_tol, 3)}, median {np.median(f1s_tol):.3f}; "
          f"wall time {time.perf_counter() - start:.0f} s "
          f"with OMP_NUM_THREADS={os.environ.get('OMP_NUM_THREADS', 'unset')}, jobs {jobs}")
    return f1s


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("seeds", type=int, nargs="*", default=SEEDS)
    parser.add_argument("--recipe", choices=("default", "ends"), default="default")
    add_sweep_arguments(parser)
    args = parser.parse_args()
    boundary_target(tuple(args.seeds), args.jobs, args.backend,
                    **(boundary_toy.ENDS_RECIPE if args.recipe == "ends" else {}))
