"""Measure the target of issue 5 and print it: boundary F1 of z^1 on the boundary toy.

    OMP_NUM_THREADS=1 python tools/m3lstm_targets.py          (3 seeds, a few minutes each)

Discrete gating, slope annealing on (a = min(5, 1 + 0.04 * update / 30)), the default recipe of
hrl_from_scratch.tasks.boundary_toy.train; F1 exact to the step against the true word ends, on
64 fresh sequences of 60 symbols (first 5 steps skipped). Target: median over 3 seeds >= 0.9.
"""

import os
import time

import numpy as np

from hrl_from_scratch.tasks import boundary_toy

SEEDS = (0, 1, 2)


def boundary_target(seeds=SEEDS):
    f1s, start = [], time.perf_counter()
    for seed in seeds:
        t0 = time.perf_counter()
        model, _, hist = boundary_toy.train(seed=seed, progress=False)
        p, r, f1 = boundary_toy.evaluate(model, hist["slope"])
        f1s.append(f1)
        print(f"seed {seed}: precision {p:.3f}  recall {r:.3f}  F1 {f1:.3f}  "
              f"firing rate {hist['rate'][-1]:.3f}  final loss {np.mean(hist['loss'][-50:]):.3f}"
              f"  ({time.perf_counter() - t0:.0f} s)")
    print(f"boundary toy, discrete z^1, exact F1: per seed {np.round(f1s, 3)}, median "
          f"{np.median(f1s):.3f} (target >= 0.9); wall time {time.perf_counter() - start:.0f} s "
          f"with OMP_NUM_THREADS={os.environ.get('OMP_NUM_THREADS', 'unset')}")
    return f1s


if __name__ == "__main__":
    boundary_target()
