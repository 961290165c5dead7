"""Measure the targets of issue 3 and print them.

    OMP_NUM_THREADS=1 python tools/rbm_targets.py          (about 1.5 minutes on one thread)
"""

import numpy as np

from hrl_from_scratch.envs.cart_delivery import expert_traces
from hrl_from_scratch.rbm import RBM, cart_eval, exact
from hrl_from_scratch.rbm.cd import CDConfig, train_rbm
from hrl_from_scratch.rbm.datasets import bars_and_stripes
from hrl_from_scratch.rbm.stack import CRBMStack

TRAIN_LENGTHS = range(4, 11)


def bas_target():
    data, lls = bars_and_stripes(3), []
    for seed in range(5):
        rng = np.random.default_rng(seed)
        rbm = RBM(9, 16, rng).init_visible_bias(data)
        train_rbm(rbm, data, rng, CDConfig(), progress=False)
        lls.append(exact.log_likelihood(rbm, data))
    print(f"bars-and-stripes 3x3, 16 hidden, default recipe: per seed {np.round(lls, 3)}, "
          f"median {np.median(lls):.3f} nats (target >= -3.0, optimum {-np.log(14):.3f})")


def cart_targets():
    rng = np.random.default_rng(0)
    stack = CRBMStack(rng)
    stack.fit(expert_traces(TRAIN_LENGTHS, 20, rng), rng, progress=False)
    for name, lengths in (("training lengths", list(TRAIN_LENGTHS)), ("length 20", [20])):
        wins = [cart_eval.closed_loop(stack, L, top, 20, rng).success
                for L in lengths for top in (0, 1)]
        print(f"closed loop, top label pinned, {name}: {np.mean(np.concatenate(wins)):.3f} "
              f"of episodes complete 4 alternating deliveries in 4 (L + 4) steps")
    acc, bits, aucs = [], [], []
    for L in (5, 7, 9, 20):
        traces = expert_traces([L], 10, np.random.default_rng(100 + L))
        rep = cart_eval.replay(stack, traces)
        acc.append(cart_eval.label_accuracy(rep, traces))
        b, a = cart_eval.prediction_scores(rep, traces)
        bits.append(b)
        aucs.append(a)
    acc = np.array(acc)
    print(f"held-out label inference (lengths 5, 7, 9, 20): level 2 {acc[:, 0].mean():.3f}, "
          f"level 3 {acc[:, 1].mean():.3f} (after a 3-step burn-in)")
    print(f"next-observation bits correct {np.mean(bits):.3f}; reward ROC AUC {np.mean(aucs):.3f}")


if __name__ == "__main__":
    bas_target()
    cart_targets()
