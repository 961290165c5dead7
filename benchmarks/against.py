"""Bench rows against what a user would pick instead, timed in turns in one run:

    actor-critic update: Trainer.update against benchmarks/torch_agent.TorchAgent.update (the same
        agent in torch with autograd), default preset, tracks of length 10, episodes per second;
    RBM fit: train_rbm against sklearn.neural_network.BernoulliRBM.fit on scikit-learn's digits
        (8 x 8 images binarised at half intensity, 1500 rows to train, 297 held out), the same
        settings: 64 hidden units, PCD-1, lr 0.1, minibatches of 10, 10 epochs, no momentum, no
        weight decay, weights N(0, 0.01^2), zero biases; time per fit and the held-out
        pseudo-likelihood (exact: every bit, not sklearn's one random bit per row).

Speed is a ratio here, never a test. Ratios below 1 mean ours is faster. One fit's
pseudo-likelihood varies by about 0.5 nats from seed to seed (either library); rbm_seed_sweep
compares the two over many seeds:

    python -c "from benchmarks.against import rbm_seed_sweep; print(rbm_seed_sweep(30))"
"""

import numpy as np

from hrl_from_scratch.core.functional import softplus

AC_PRESET, AC_LENGTH = "default", 10
RBM_SETTINGS = dict(n_hidden=64, lr=0.1, batch_size=10, epochs=10)
RBM_TRAIN_ROWS = 1500


def actor_critic_pair(torch, preset=AC_PRESET, length=AC_LENGTH, seed=0):
    """(ours, theirs, episodes per call): two zero-argument callables, one update each."""
    from benchmarks.torch_agent import TorchAgent
    from hrl_from_scratch.agents.config import Config
    from hrl_from_scratch.agents.curriculum import Schedule
    from hrl_from_scratch.agents.trainer import Trainer

    config = Config.preset(preset)
    ours = Trainer(config, Schedule.fixed(length), seed)
    theirs = TorchAgent(config, Schedule.fixed(length), seed) if torch is not None else None
    return ours.update, None if theirs is None else theirs.update, config.num_agents


def digits(seed=0):
    """scikit-learn's digits, binarised at half intensity, split (train, held out)."""
    from sklearn.datasets import load_digits

    X = (load_digits().data / 16.0 > 0.5).astype(float)
    order = np.random.default_rng(seed).permutation(len(X))
    return X[order[:RBM_TRAIN_ROWS]], X[order[RBM_TRAIN_ROWS:]]


def pseudo_likelihood(W, a, b, v):
    """Mean over rows of sum_i log p(v_i | v_-i) = -softplus(F(v) - F(v with bit i flipped)),
    F(v) = -a v - sum_j softplus(b_j + (v W)_j) the free energy of Eq. (5)."""
    def free_energy(x):
        return -x @ a - softplus(b + x @ W).sum(axis=-1)

    F = free_energy(v)
    total = np.zeros(len(v))
    for i in range(v.shape[1]):
        flipped = v.copy()
        flipped[:, i] = 1.0 - flipped[:, i]
        total -= softplus(F - free_energy(flipped))
    return float(total.mean())


def rbm_fit_pair(seed=0):
    """(ours, theirs, score): fit callables that return (W, a, b), and score(W, a, b), the
    held-out pseudo-likelihood. theirs is None without scikit-learn."""
    from hrl_from_scratch.rbm.cd import CDConfig, train_rbm
    from hrl_from_scratch.rbm.rbm import RBM

    try:
        train, held_out = digits(seed)
        from sklearn.neural_network import BernoulliRBM
    except ImportError:
        return None, None, None
    s = RBM_SETTINGS
    config = CDConfig(k=1, persistent=True, lr=s["lr"], epochs=s["epochs"],
                      batch_size=s["batch_size"], momentum=(0.0, 0.0), weight_decay=0.0,
                      anneal=False, record=False)

    def ours():
        rng = np.random.default_rng(seed)
        rbm = RBM(train.shape[1], s["n_hidden"], rng)
        train_rbm(rbm, train, rng, config, progress=False)
        return rbm.params["W"], rbm.params["a"], rbm.params["b"]

    def theirs():
        rbm = BernoulliRBM(n_components=s["n_hidden"], learning_rate=s["lr"],
                           batch_size=s["batch_size"], n_iter=s["epochs"], random_state=seed)
        rbm.fit(train)
        return rbm.components_.T, rbm.intercept_visible_, rbm.intercept_hidden_

    return ours, theirs, lambda W, a, b: pseudo_likelihood(W, a, b, held_out)


def rbm_seed_sweep(n_seeds):
    """Held-out pseudo-likelihood of both fits over seeds 0 .. n_seeds - 1 (each seed its own
    split of the digits, our initial weights and scikit-learn's random_state): the means, and
    ours minus theirs paired by seed with its standard error. None without scikit-learn."""
    ours_pl, theirs_pl = [], []
    for seed in range(n_seeds):
        ours, theirs, score = rbm_fit_pair(seed)
        if theirs is None:
            return None
        ours_pl.append(score(*ours()))
        theirs_pl.append(score(*theirs()))
    diff = np.subtract(ours_pl, theirs_pl)
    se = float(diff.std(ddof=1) / np.sqrt(n_seeds)) if n_seeds > 1 else float("nan")
    return {"seeds": n_seeds, "ours": float(np.mean(ours_pl)), "theirs": float(np.mean(theirs_pl)),
            "ours_minus_theirs": float(diff.mean()), "standard_error": se,
            "ours_better_seeds": int((diff > 0).sum())}
