"""The modulo counter of Sec. 3.3.2, learned by a 4 x 4 multidimensional multidirectional LSTM
with four directional sublayers, recurrent in time.

Two variants, K = 8 by default, sequences of length 4K:
  "literal" (as in the dissertation): the input at step t is the one-hot current number n_t of a
      counting sequence n_t = (n_0 + t) mod K with a random start n_0; the target is the next
      number (n_t + 1) mod K, including the rollover K - 1 -> 0.
  "memory": the input is only a tick bit b_t (1 with probability p_tick); the target is the
      running count (b_0 + ... + b_t) mod K, so the network has to keep the count itself.
Departure: the text does not say how the ticks of the memory variant arrive; random ticks make
the count depend on the whole history rather than on t alone.

Size: "each sublayer has 4 by 4 nodes" and Fig. 14 draws one activation per node, so a node is
one LSTM cell with a single unit, and a sublayer is the 4 x 4 grid of them (16 units): the
literal counter has hidden_size=1, as the text states.
Departure (memory variant only, which the text does not have): 4 units per cell; with the text's
1 unit per cell it counted only 0.708 of the held-out steps (0.636 of the rollovers) after the
recipe's 6,000 updates, where 4 units per cell are exact after 1,700 (tools/lstm_targets.py
--only memory --hidden-size 1; docs/experiments/crbm_and_counter_fidelity.md).

The targets (100% per-step accuracy on 1,000 held-out sequences of length 4K, and the training
times) are measured by tools/lstm_targets.py.
"""

import time

import numpy as np

from hrl_from_scratch.core.optim import Adam
from hrl_from_scratch.core.threads import limit_threads
from hrl_from_scratch.core.validate import check_choice, check_float, check_int, check_rng
from hrl_from_scratch.fast.mdlstm import FastMDLSTMSequence
from hrl_from_scratch.rnn.mdlstm import DIRECTIONS
from hrl_from_scratch.rnn.train import SequenceClassifier, fit

VARIANTS = ("literal", "memory")


def counter_batch(rng, batch_size, K=8, length=None, variant="literal", p_tick=0.5):
    """(x (T, B, D), targets (T, B), mask (T, B) all True, rollover (T, B) bool); T = 4K default.

    literal: D = K, x_t = one-hot(n_t), target (n_t + 1) mod K. memory: D = 1, x_t = b_t, target
    (b_0 + ... + b_t) mod K. rollover marks the steps whose target wraps round to 0.
    """
    check_rng("rng", rng)
    B = check_int("batch_size", batch_size, low=1)
    K = check_int("K", K, low=2)
    T = 4 * K if length is None else check_int("length", length, low=1)
    check_choice("variant", variant, set(VARIANTS))
    check_float("p_tick", p_tick, low=0.0, high=1.0, low_open=True)
    if variant == "literal":
        n = (rng.integers(0, K, size=B)[None, :] + np.arange(T)[:, None]) % K
        x = np.eye(K)[n]
        targets = (n + 1) % K
        rollover = n == K - 1
    else:
        ticks = (rng.random((T, B)) < p_tick).astype(np.int64)
        x = ticks[..., None].astype(np.float64)
        targets = np.cumsum(ticks, axis=0) % K
        rollover = (ticks == 1) & (targets == 0)
    return x, targets, np.ones((T, B), dtype=bool), rollover


def counter_model(K=8, variant="literal", rng=None, hidden_size=1, grid=(4, 4),
                  directions=tuple(DIRECTIONS)):
    """SequenceClassifier(MDLSTMSequence on a 4 x 4 grid, four sublayers) -> K logits per step,
    built as its fast twin (fast/mdlstm.py: same parameters, same results up to rounding);
    hidden_size units per cell (1: the text's 4 x 4 nodes per sublayer); directions: the
    sublayers' starting corners, a subset of "tl", "tr", "bl", "br" (default all four).

    The readout is linear in the flattened summed grid (R * C * hidden_size features).
    """
    check_rng("rng", rng)
    check_choice("variant", variant, set(VARIANTS))
    D = check_int("K", K, low=2) if variant == "literal" else 1
    return SequenceClassifier(FastMDLSTMSequence(D, hidden_size, grid, rng, tuple(directions)),
                              K, rng)


def evaluate(model, x, targets, rollover, chunk=250):
    """Per-step accuracy over every step, and over the rollover steps alone (argmax = target).

    The batch is run `chunk` sequences at a time to bound the memory the caches take.
    """
    hits = []
    for a in range(0, x.shape[1], chunk):
        logits, _ = model.forward(x[:, a:a + chunk])
        hits.append(logits.argmax(axis=-1) == targets[:, a:a + chunk])
    hit = np.concatenate(hits, axis=1)
    return {"accuracy": float(hit.mean()),
            "rollover_accuracy": float(hit[rollover].mean()) if rollover.any() else float("nan"),
            "n_rollovers": int(rollover.sum()), "n_steps": int(hit.size)}


def target_settings(variant, K=8):
    """The train_counter settings with which tools/lstm_targets.py measures the targets.

    literal: the text's 1 unit per cell, sequences of length 4K from the start, lr 2e-2 (100
    updates; with 2 units per cell 40, and at lr 1e-2 with 2 units 75). memory: 4 units per
    cell and a curriculum over the length (K, 2K, 4K, each stage at most 600 updates), then two
    annealing stages at 4K with lr 3e-3 and 1e-3; 1,000 validation sequences, checked every 50
    updates. (With stages of at most 400 updates and 500 validation sequences, seed 0 missed 2
    to 4 of the 32,000 held-out steps.)
    """
    check_choice("variant", variant, set(VARIANTS))
    if variant == "literal":
        return {"steps": 2000, "lr": 2e-2, "hidden_size": 1, "lengths": None, "eval_every": 10}
    return {"steps": 6000, "lr": (1e-2, 1e-2, 1e-2, 3e-3, 1e-3), "hidden_size": 4,
            "lengths": (K, 2 * K, 4 * K, 4 * K, 4 * K), "stage_steps": 600, "eval_every": 50,
            "n_val": 1000}


def check_directions(directions):
    """directions as a tuple of distinct names from DIRECTIONS; ValueError naming the argument."""
    names = (directions,) if isinstance(directions, str) else tuple(directions)
    if not names or len(set(names)) != len(names) or any(d not in DIRECTIONS for d in names):
        raise ValueError(f"directions: expected distinct names from {list(DIRECTIONS)} (e.g. "
                         f"('tl',)), got {directions!r}")
    return names


def _sampler(batch_size, K, length, variant):
    def sample(rng):
        return counter_batch(rng, batch_size, K, length, variant)[:3]
    return sample


def _scorer(val):
    def score(model):
        return evaluate(model, val[0], val[1], val[3])["accuracy"]
    return score


def _per_stage(name, value, n):
    """A number for every stage: one given for all, or a sequence of exactly n."""
    values = tuple(value) if isinstance(value, (tuple, list)) else (value,) * n
    if len(values) != n:
        raise ValueError(f"{name}: expected a number or {n} numbers (one per entry of "
                         f"lengths), got {value!r}")
    return values


@limit_threads
def train_counter(variant="literal", K=8, seed=0, steps=3000, batch_size=32, lr=1e-2,
                  hidden_size=1, lengths=None, stage_steps=None, eval_every=25, n_val=200,
                  progress=True, directions=tuple(DIRECTIONS)):
    """Adam with global-norm clipping at 1 on batches of fresh sequences, until a held-out
    validation set of n_val sequences is counted perfectly, or `steps` updates in all.

    lengths: a curriculum over sequence length, e.g. (K, 2K, 4K): train on sequences of length
    lengths[0] until a validation set of that length is perfect (or stage_steps updates), then
    go on to the next length with the same optimiser (default: (4K,), no curriculum). lr: one
    rate, or one per stage; repeating the last length with smaller rates anneals the final
    stage (each repeat again runs until its validation set is perfect). Returns (model,
    history, timing): history has per-update "step", "loss", the validation curve "eval_step",
    "eval", "stage_start", the update at which each stage began, and "lengths"; timing has
    "wall" and "cpu" seconds of the training. directions: the sublayers, as counter_model takes
    them (e.g. ("tl",) for one sublayer swept from the top-left corner).
    """
    check_choice("variant", variant, set(VARIANTS))
    directions = check_directions(directions)
    K = check_int("K", K, low=2)
    steps = check_int("steps", steps, low=1)
    lengths = (4 * K,) if lengths is None else tuple(check_int("lengths", L, low=1)
                                                     for L in lengths)
    if not lengths:
        raise ValueError("lengths: expected None or a non-empty sequence of ints, got ()")
    lrs = tuple(check_float("lr", r, low=0.0, low_open=True)
                for r in _per_stage("lr", lr, len(lengths)))
    cap = steps if stage_steps is None else check_int("stage_steps", stage_steps, low=1)
    rng = np.random.default_rng(seed)
    model = counter_model(K, variant, rng, hidden_size, directions=directions)
    opt = Adam(model.params, lr=lrs[0])
    history = {"step": [], "loss": [], "eval_step": [], "eval": [], "stage_start": [],
               "lengths": lengths}
    wall, cpu = time.perf_counter(), time.process_time()
    done = 0
    for n, L in enumerate(lengths):
        if done >= steps:
            break
        val = counter_batch(np.random.default_rng(seed + 10_000 + L), n_val, K, L, variant)
        opt.lr = lrs[n]
        budget = steps - done if n == len(lengths) - 1 else min(cap, steps - done)
        h = fit(model, _sampler(batch_size, K, L, variant), budget, rng, lr=lrs[n],
                max_norm=1.0, eval_every=eval_every, evaluate=_scorer(val), stop_at=1.0,
                progress=progress, opt=opt)
        history["stage_start"].append(done)
        history["step"] += [done + s for s in h["step"]]
        history["loss"] += h["loss"]
        history["eval_step"] += [done + s for s in h["eval_step"]]
        history["eval"] += h["eval"]
        done += len(h["step"])
    timing = {"wall": time.perf_counter() - wall, "cpu": time.process_time() - cpu}
    return model, history, timing
