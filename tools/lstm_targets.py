"""Measure the targets of Sec. 3.3.1-3.3.2 and print the numbers and the times.

    OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 MKL_NUM_THREADS=1 python tools/lstm_targets.py
    (--only recall | literal | memory to run one part; --hidden-size N: units per counter cell)

1. Delayed recall at a delay of 50 steps: an LSTM and a tanh RNN, 32 units each, Adam (3e-3),
   batches of 32, clipping at global norm 1, trained until 200 validation sequences are all
   recalled or the budget is spent; accuracy on 1,000 held-out sequences (chance 25%).
2. The modulo counter with K = 8 on a 4 x 4 grid with four sublayers, both variants: trained
   until 200 validation sequences of length 4K = 32 are counted perfectly; per-step accuracy on
   1,000 fresh held-out sequences of length 32, and on their rollover steps alone.

Times are wall-clock and CPU seconds of the training alone. On a shared machine the wall time
includes waiting for a core, so each line also says how busy the machine was.
"""

import argparse
import os

import numpy as np

from hrl_from_scratch.rnn.train import accuracy
from hrl_from_scratch.tasks.delayed_recall import delayed_recall_batch, train_recall
from hrl_from_scratch.tasks.modulo_counter import (
    counter_batch,
    evaluate,
    target_settings,
    train_counter,
)


def load():
    return "load average {:.1f} {:.1f} {:.1f}".format(*os.getloadavg())


def recall(delay=50, seed=0):
    test = delayed_recall_batch(np.random.default_rng(20_000), 1000, delay)
    for cell, steps in (("lstm", 1500), ("rnn", 1500)):
        model, hist, t = train_recall(cell, delay, seed=seed, steps=steps, progress=False)
        print(f"delayed recall, delay {delay}, {cell}: {len(hist['step'])} updates, "
              f"wall {t['wall']:.1f} s, cpu {t['cpu']:.1f} s; held-out accuracy "
              f"{accuracy(model, *test):.4f} on 1000 sequences (chance 0.25); best validation "
              f"{max(hist['eval']):.3f} ({load()})", flush=True)


def counter(variant, K=8, seed=0, hidden_size=None):
    cfg = target_settings(variant, K)
    if hidden_size is not None:
        cfg["hidden_size"] = hidden_size
    model, hist, t = train_counter(variant, K, seed, progress=False, **cfg)
    test = counter_batch(np.random.default_rng(30_000), 1000, K, variant=variant)
    res = evaluate(model, test[0], test[1], test[3])
    wrong = round((1.0 - res["accuracy"]) * res["n_steps"])
    print(f"modulo counter {variant}, K={K}, {cfg}: {len(hist['step'])} updates, "
          f"wall {t['wall']:.1f} s, cpu {t['cpu']:.1f} s; held-out per-step accuracy "
          f"{res['accuracy']:.6f} ({wrong} wrong of {res['n_steps']} steps of 1000 sequences of "
          f"length {4 * K}), at the {res['n_rollovers']} rollovers "
          f"{res['rollover_accuracy']:.6f} ({load()})", flush=True)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", choices=("recall", "literal", "memory"))
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--hidden-size", type=int, default=None,
                    help="units per cell of the counter (default: target_settings')")
    args = ap.parse_args(argv)
    print(f"OMP_NUM_THREADS={os.environ.get('OMP_NUM_THREADS')}, {os.cpu_count()} cores, "
          f"{load()}", flush=True)
    if args.only in (None, "recall"):
        recall(seed=args.seed)
    for variant in ("literal", "memory"):
        if args.only in (None, variant):
            counter(variant, seed=args.seed, hidden_size=args.hidden_size)


if __name__ == "__main__":
    main()
