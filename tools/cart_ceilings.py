"""What any predictor of the cart's next observation can reach, per held-out track length, with
no training: the Bayes ceiling given the last n frames (cart_bayes.WindowTable) for growing n,
and given the whole past (cart_bayes.belief_filter). Same test traces as tools/rbm_targets.py.

    OMP_NUM_THREADS=1 python tools/cart_ceilings.py            (about 3 CPU minutes)
    OMP_NUM_THREADS=1 python tools/cart_ceilings.py --per-length 200 --max-window 12   (quick)
    OMP_NUM_THREADS=1 python tools/cart_ceilings.py --lengths 4 5 6 7 8 9 10 --max-window 0

The last one asks what can be reached on the training lengths of tools/rbm_targets.py (4-10):
the whole-past row is the Bayes optimum for a predictor that knows only that the length is one
of them; the "length known" row is the optimum when the exact length is told as well.

The window tables are counted on `--per-length` expert traces per length and level-3 policy
(lengths mixed as in the test); a window the sample never met gets the bits' marginal, and the
number of such steps is printed (0 means the table is the exact ceiling for that sample).
"""

import argparse

import numpy as np

from hrl_from_scratch.envs import cart_bayes
from hrl_from_scratch.envs.cart_delivery import expert_traces

HELD_OUT_LENGTHS = (5, 7, 9, 20)


def test_traces(L):
    """The held-out traces of tools/rbm_targets.py for track length L (same seeds for any L)."""
    return expert_traces([L], 10, np.random.default_rng(100 + L))


def scores(predict, tests):
    """Fraction of next-observation bits correct, per length."""
    return [float(np.mean(cart_bayes.bits_correct(
        np.stack([predict(tr) for tr in traces], axis=1),
        np.stack([tr.obs for tr in traces], axis=1)))) for traces in tests.values()]


def row(name, s, extra=""):
    cells = "  ".join(f"{x:.3f}" for x in s)
    print(f"{name:>12}  {cells}   mean {np.mean(s):.3f}{extra}", flush=True)


def main(lengths, per_length, max_window):
    tests = {L: test_traces(L) for L in lengths}
    sample = expert_traces(lengths, per_length, np.random.default_rng(1))
    print(f"next-observation bits correct; columns: track lengths {tuple(lengths)}; "
          f"tables counted on {len(sample)} traces")
    row("copy", scores(cart_bayes.copy_previous, tests))
    for n in range(max_window + 1):
        table = cart_bayes.WindowTable(sample, n)
        row("majority" if n == 0 else f"window {n}", scores(table.predict, tests),
            f"   (unseen windows: {table.unseen})")
    row("whole past", scores(lambda tr: cart_bayes.belief_filter(tr, lengths), tests))
    row("length known", scores(lambda tr: cart_bayes.belief_filter(tr, [tr.length]), tests))


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--lengths", type=int, nargs="+", default=list(HELD_OUT_LENGTHS),
                        help="track lengths to test on (default: the held-out lengths of "
                             "tools/rbm_targets.py); the whole-past prior is uniform over them")
    parser.add_argument("--per-length", type=int, default=2000,
                        help="sample traces per length and level-3 policy for the tables")
    parser.add_argument("--max-window", type=int, default=24, help="largest window n (frames)")
    args = parser.parse_args()
    if min(args.lengths) < 3:
        parser.error(f"--lengths: expected track lengths >= 3, got {args.lengths}")
    main(args.lengths, args.per_length, args.max_window)
