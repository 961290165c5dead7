"""What any predictor of the cart's next observation can reach, per held-out track length, with
no training: the Bayes ceiling given the last n frames (cart_bayes.WindowTable) for growing n,
and given the whole past (cart_bayes.belief_filter). Same test traces as tools/rbm_targets.py.

    OMP_NUM_THREADS=1 python tools/cart_ceilings.py            (about 3 CPU minutes)
    OMP_NUM_THREADS=1 python tools/cart_ceilings.py --per-length 200 --max-window 12   (quick)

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
    """The held-out traces of tools/rbm_targets.py for track length L."""
    return expert_traces([L], 10, np.random.default_rng(100 + L))


def scores(predict, tests):
    """Fraction of next-observation bits correct, per length."""
    return [float(np.mean(cart_bayes.bits_correct(
        np.stack([predict(tr) for tr in tests[L]], axis=1),
        np.stack([tr.obs for tr in tests[L]], axis=1)))) for L in HELD_OUT_LENGTHS]


def row(name, s, extra=""):
    cells = "  ".join(f"{x:.3f}" for x in s)
    print(f"{name:>12}  {cells}   mean {np.mean(s):.3f}{extra}", flush=True)


def main(per_length, max_window):
    tests = {L: test_traces(L) for L in HELD_OUT_LENGTHS}
    sample = expert_traces(HELD_OUT_LENGTHS, per_length, np.random.default_rng(1))
    print(f"next-observation bits correct; columns: track lengths {HELD_OUT_LENGTHS}; "
          f"tables counted on {len(sample)} traces")
    row("copy", scores(cart_bayes.copy_previous, tests))
    for n in range(max_window + 1):
        table = cart_bayes.WindowTable(sample, n)
        row("majority" if n == 0 else f"window {n}", scores(table.predict, tests),
            f"   (unseen windows: {table.unseen})")
    row("whole past", scores(lambda tr: cart_bayes.belief_filter(tr, HELD_OUT_LENGTHS), tests))


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--per-length", type=int, default=2000,
                        help="sample traces per length and level-3 policy for the tables")
    parser.add_argument("--max-window", type=int, default=24, help="largest window n (frames)")
    args = parser.parse_args()
    main(args.per_length, args.max_window)
