"""Measure the RBM and CRBM targets of Sec. 3.1-3.2 and print them.

    OMP_NUM_THREADS=1 python tools/rbm_targets.py          (about 5 CPU minutes on one thread)
    OMP_NUM_THREADS=1 python tools/rbm_targets.py --level1-cd   (level 1 trained with CD-1,
                                                  the recipe before crbm_exact.py, for comparison)
    OMP_NUM_THREADS=1 python tools/rbm_targets.py --level1-order 19   (level 1 sees 19 frames, the
                                                  window that reaches the whole-past ceiling)
    OMP_NUM_THREADS=1 python tools/rbm_targets.py --level1-labels hidden   (level 1's label and
                                                  reward beside the hidden layer, Sec. 3.2)
    --skip-bas                                    (only the cart stack)
    OMP_NUM_THREADS=1 python tools/rbm_targets.py --jobs 2   (the 5 bars-and-stripes seeds two
                                                  at a time; the same numbers)
"""

import argparse

import numpy as np

from hrl_from_scratch.envs.cart_delivery import expert_traces
from hrl_from_scratch.rbm import RBM, cart_eval, exact
from hrl_from_scratch.rbm.cd import CDConfig, train_rbm
from hrl_from_scratch.rbm.datasets import bars_and_stripes
from hrl_from_scratch.rbm.stack import CRBMStack, StackConfig
from hrl_from_scratch.sweep import add_sweep_arguments, run_seeds

TRAIN_LENGTHS = range(4, 11)
HELD_OUT_LENGTHS = (5, 7, 9, 20)


def bas_seed(seed):
    """The exact log-likelihood of one seed's RBM on bars-and-stripes 3x3."""
    data, rng = bars_and_stripes(3), np.random.default_rng(seed)
    rbm = RBM(9, 16, rng).init_visible_bias(data)
    train_rbm(rbm, data, rng, CDConfig(), progress=False)
    return exact.log_likelihood(rbm, data)


def bas_target(jobs=1, backend="loky"):
    lls = list(run_seeds(bas_seed, range(5), jobs, backend))
    print(f"bars-and-stripes 3x3, 16 hidden, default recipe: per seed {np.round(lls, 3)}, "
          f"median {np.median(lls):.3f} nats (target >= -3.0, optimum {-np.log(14):.3f})")


def cart_targets(level1_cd=False, level1_order=None, level1_labels="visible"):
    rng = np.random.default_rng(0)
    config = StackConfig(level1_labels=level1_labels)
    if level1_cd:
        config.level1_exact = None
    if level1_order is not None:
        config.order = (level1_order,) + tuple(config.order[1:])
    stack = CRBMStack(rng, config)
    stack.fit(expert_traces(TRAIN_LENGTHS, 20, rng), rng, progress=False)
    for name, lengths in (("training lengths", list(TRAIN_LENGTHS)), ("length 20", [20])):
        wins = [cart_eval.closed_loop(stack, L, top, 20, rng).success
                for L in lengths for top in (0, 1)]
        print(f"closed loop, top label pinned, {name}: {np.mean(np.concatenate(wins)):.3f} "
              f"of episodes complete 4 alternating deliveries in 4 (L + 4) steps")
    acc, aucs, scores = [], [], []
    # for the window tables: enough traces that a window of up to 24 frames is (almost) always met
    sample = expert_traces(HELD_OUT_LENGTHS, 1000, np.random.default_rng(1))
    for L in HELD_OUT_LENGTHS:
        traces = expert_traces([L], 10, np.random.default_rng(100 + L))
        rep = cart_eval.replay(stack, traces)
        acc.append(cart_eval.label_accuracy(rep, traces))
        aucs.append(cart_eval.prediction_scores(rep, traces)[1])
        scores.append(cart_eval.obs_scores(rep, traces, sample, HELD_OUT_LENGTHS,
                                           stack.levels[0].order))
    acc = np.array(acc)
    print(f"held-out label inference (lengths 5, 7, 9, 20): level 2 {acc[:, 0].mean():.3f}, "
          f"level 3 {acc[:, 1].mean():.3f} (after a 3-step burn-in)")
    print(f"reward ROC AUC {np.mean(aucs):.3f}")
    obs_report(scores, stack.levels[0].order)


def obs_report(scores, n):
    """Next-observation bits (mean over the held-out lengths) beside baselines and ceilings."""
    mean = {k: np.mean([getattr(s, k) for s in scores]) for k in cart_eval.ObsScores._fields}
    def per_length(key):
        return ", ".join(f"{L}: {getattr(s, key):.3f}" for L, s in zip(HELD_OUT_LENGTHS, scores))

    print(f"next-observation bits correct (p(obs_t | history), all steps): CRBM stack "
          f"{mean['crbm']:.3f} (per length {per_length('crbm')}; target >= 0.95)")
    print(f"  baselines: copy obs_(t-1) {mean['copy_previous']:.3f}, "
          f"per-bit majority {mean['majority']:.3f}")
    print(f"  Bayes ceilings: last {n} frames (what level 1 sees) {mean['window']:.3f}, "
          f"whole past (exact filter, lengths uniform over 5, 7, 9, 20) {mean['full_past']:.3f}")
    print(f"  per length: last {n} frames {per_length('window')}; "
          f"whole past {per_length('full_past')}")
    gain = {k: (mean["crbm"] - mean["majority"]) / (mean[k] - mean["majority"])
            for k in ("window", "full_past")}
    print(f"  CRBM / ceiling: {mean['crbm'] / mean['window']:.3f} of the {n}-frame ceiling "
          f"({gain['window']:.2f} of its gain over the majority), "
          f"{mean['crbm'] / mean['full_past']:.3f} of the whole-past ceiling "
          f"({gain['full_past']:.2f} of its gain)")
    print(f"  on the predictable bits: CRBM {mean['crbm_window_predictable']:.3f} on the "
          f"{mean['window_predictable']:.3f} of bits the last {n} frames determine, "
          f"{mean['crbm_past_predictable']:.3f} on the {mean['past_predictable']:.3f} "
          f"the whole past determines")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--level1-cd", action="store_true",
                        help="train level 1 of the stack with CD-1 instead of the exact gradient")
    parser.add_argument("--level1-order", type=int, default=None,
                        help="frames in level 1's history (default: StackConfig's)")
    parser.add_argument("--level1-labels", choices=("visible", "hidden"), default="visible",
                        help="where level 1's policy label and reward sit (StackConfig)")
    parser.add_argument("--skip-bas", action="store_true",
                        help="skip the bars-and-stripes target")
    add_sweep_arguments(parser)
    args = parser.parse_args()
    if not args.skip_bas:
        bas_target(args.jobs, args.backend)
    cart_targets(args.level1_cd, args.level1_order, args.level1_labels)
