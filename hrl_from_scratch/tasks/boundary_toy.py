"""Boundary toy for the M3LSTM: do the first layer's indicators find the ends of hidden "words"?

Data. Four fixed words over five symbols, WORDS = (0 1 2), (0 2 1 3), (3 1 0), (3 2 4 1), are
concatenated without separators. With probability p_rule = 0.8 the next word is the successor
of the word two back (w_n = w_{n-2} + 1 mod 4, rule "skip"), else a uniformly random word. The
model reads one-hot symbols and predicts the next one (cross-entropy); nothing names the ends.

Why the ends are learnable. Without the word-level rule the next symbol is uncertain exactly
right after an end (which word starts, then which of its two variants), and certain everywhere
else; the rule makes those two predictions certain too, but only for a memory that holds the last
two words. Layer 1 follows a word; an end is visible only in context (every last symbol also
occurs inside or at the start of another word). The readout reads h^1 only, so layer 2 (which
copies its state exactly between two firings of z^1) can reach the prediction only through the
top-down term of Eq. (10), z_{t-1}^1 h_{t-1}^2 U_td^1, which is open on the step after z^1 fires.
Firing at the last symbol of a word is therefore what (a) hands layer 2 the completed word and
(b) brings the word-level prediction back into layer 1 on the first symbol of the next word,
when the two uncertain predictions are made. A small cost on firing, z_penalty * mean(z^1),
removes the alternative of firing everywhere (then layer 2 is an ordinary LSTM layer).
Departure: neither the dissertation nor the HM-LSTM puts a cost on z; without it the trained
indicators fire on about two thirds of all steps (layers (4, 8), seed 0, 900 updates: recall
1.0, precision 0.44).
Measured (tools/m3lstm_targets.py, seeds 0, 1, 2): exact F1 0.934, 0.000, 0.412, median 0.412,
below the issue's target of 0.9: where z^1 fires it fires at ends (precision 1.0), but on some
seeds it dies for some or all words (the straight-through gradient is 0 outside |s_z| < 1/a).
On seeds 10, 11, 12 the default gives 0.506, 0.000, 0.673; a slope starting at a_0 = 0.25 or 0.5
(wider straight-through window) or layers (3, 10) do not help (notebook 05 lists the runs): without
any firing the loss is as low, so the firing cost decides between firing too often and never.

Metric: precision, recall and F1 of z^1 (discrete: fired = z > 0.5) against the true word ends,
exact to the step (z_t^1 = 1 at the last symbol of a word). No tolerance: words are 3-4 symbols
long, so a +-1 window would count nearly every step as "near an end".

    OMP_NUM_THREADS=1 python -m hrl_from_scratch.tasks.boundary_toy --seeds 3
"""

import argparse
import time
from typing import NamedTuple

import numpy as np
from tqdm.auto import tqdm

from hrl_from_scratch.core import init
from hrl_from_scratch.core.functional import log_softmax, softmax
from hrl_from_scratch.core.optim import Adam, clip_by_global_norm
from hrl_from_scratch.core.validate import check_choice, check_float, check_int, check_rng
from hrl_from_scratch.rnn.m3lstm import M3LSTM
from hrl_from_scratch.rnn.slope import SlopeSchedule

WORDS = ((0, 1, 2), (0, 2, 1, 3), (3, 1, 0), (3, 2, 4, 1))
VOCAB = 5
RULES = ("iid", "skip")


class Batch(NamedTuple):
    x: np.ndarray        # (T, B, V) one-hot symbols
    target: np.ndarray   # (T, B) the next symbol
    ends: np.ndarray     # (T, B) True where x_t is the last symbol of a word


def next_word(rng, history, n_words, rule, p_rule):
    """The next word's index: uniform ("iid"), or with probability p_rule the successor of the
    word two back ("skip": w_n = w_{n-2} + 1 mod K), which needs a memory spanning a whole word."""
    if rule == "skip" and len(history) >= 2 and rng.random() < p_rule:
        return (history[-2] + 1) % n_words
    return int(rng.integers(n_words))


def make_batch(rng, batch, T, words=WORDS, vocab=VOCAB, rule="skip", p_rule=0.8):
    """`batch` streams of T + 1 symbols from words chosen by next_word, as a Batch."""
    check_rng("rng", rng)
    batch, T = check_int("batch", batch, low=1), check_int("T", T, low=1)
    rule = check_choice("rule", rule, RULES)
    p_rule = check_float("p_rule", p_rule, low=0.0, high=1.0)
    sym = np.empty((T + 1, batch), dtype=np.int64)
    ends = np.zeros((T + 1, batch), dtype=bool)
    for b in range(batch):
        t, history = 0, []
        while t < T + 1:
            history.append(next_word(rng, history, len(words), rule, p_rule))
            w = words[history[-1]]
            n = min(len(w), T + 1 - t)
            sym[t:t + n, b] = w[:n]
            if n == len(w):
                ends[t + n - 1, b] = True
            t += n
    x = np.eye(vocab)[sym[:-1]]
    return Batch(x, sym[1:], ends[:-1])


class Readout:
    """Next-symbol logits y = h^1 W_y + b_y, and the mean cross-entropy with its gradient."""

    def __init__(self, n_in, vocab, rng):
        self.params = {"W_y": init.xavier_uniform(rng, n_in, vocab), "b_y": np.zeros(vocab)}

    def loss_and_grad(self, feat, target):
        """Mean cross-entropy over (T, B) and its gradient with respect to feat and the params."""
        T, B, F = feat.shape
        logits = feat @ self.params["W_y"] + self.params["b_y"]
        logp = log_softmax(logits)
        loss = -np.mean(np.take_along_axis(logp, target[..., None], axis=-1))
        dlogits = softmax(logits)
        np.put_along_axis(dlogits, target[..., None], np.take_along_axis(
            dlogits, target[..., None], axis=-1) - 1.0, axis=-1)
        dlogits /= T * B
        f2, d2 = feat.reshape(-1, F), dlogits.reshape(-1, dlogits.shape[-1])
        grads = {"W_y": f2.T @ d2, "b_y": d2.sum(axis=0)}
        return float(loss), dlogits @ self.params["W_y"].T, grads


def boundary_f1(z, ends):
    """Precision, recall and F1 of fired indicators (z > 0.5) against true ends, exact match."""
    fired, ends = np.asarray(z) > 0.5, np.asarray(ends, dtype=bool)
    if fired.shape != ends.shape:
        raise ValueError(f"z: expected the shape of ends {ends.shape}, got {fired.shape}")
    tp = float(np.sum(fired & ends))
    precision = tp / max(1.0, float(fired.sum()))
    recall = tp / max(1.0, float(ends.sum()))
    f1 = 0.0 if tp == 0 else 2 * precision * recall / (precision + recall)
    return precision, recall, f1


def train(seed=0, updates=1500, batch=32, T=40, hidden_sizes=(8, 8), gating="discrete",
          lr=1e-2, schedule=None, updates_per_epoch=30, clip=1.0, z_penalty=0.02,
          rule="skip", z_bias=0.0, penalty_warmup=0, progress=True):
    """Train an M3LSTM and a readout of h^1 on the toy; returns (model, readout, history).

    Loss: next-symbol cross-entropy + z_penalty * mean(z^1). Slope annealing (on by default):
    a = schedule(update / updates_per_epoch), schedule = SlopeSchedule(a_max=5, rate=0.04) (the
    HM-LSTM's). z_bias: initial bias of the z columns (0: undecided). penalty_warmup: ramp the
    firing cost linearly over that many updates (0: full cost from the start). history: "loss"
    (cross-entropy) and "rate" (mean z^1) per update, and the final "slope".
    """
    schedule = SlopeSchedule(a_max=5.0, rate=0.04) if schedule is None else schedule
    updates = check_int("updates", updates, low=1)
    upe = check_float("updates_per_epoch", updates_per_epoch, low=0.0, low_open=True)
    z_penalty = check_float("z_penalty", z_penalty, low=0.0)
    rng = np.random.default_rng(seed)
    model = M3LSTM(VOCAB, hidden_sizes, rng, gating=gating, z_bias=z_bias)
    readout = Readout(model.hidden_sizes[0], VOCAB, rng)
    opt = Adam({**model.params, **readout.params}, lr=lr)
    history = {"loss": [], "rate": []}
    for u in tqdm(range(updates), disable=not progress, desc="boundary toy"):
        slope = schedule(u / upe)
        data = make_batch(rng, batch, T, rule=rule)
        out, cache = model.forward(data.x, slope=slope)
        loss, dh1, g_ro = readout.loss_and_grad(out.h[0], data.target)
        if not np.isfinite(loss):
            raise FloatingPointError(f"boundary toy: loss is {loss} at update {u}")
        lam = z_penalty * min(1.0, (u + 1) / penalty_warmup) if penalty_warmup else z_penalty
        dz1 = np.full_like(out.z[0], lam / (T * batch))  # d(lam * mean z^1) / dz^1
        none = (None,) * (model.L - 1)
        _, g_m = model.backward(out._replace(h=(dh1,) + none, z=(dz1,) + none, final=None), cache)
        grads, _ = clip_by_global_norm({**g_m, **g_ro}, clip)
        opt.step(grads)
        history["loss"].append(loss)
        history["rate"].append(float(out.z[0].mean()))
    history["slope"] = slope
    return model, readout, history


def evaluate(model, slope, seed=123, batch=64, T=60, burn_in=5, rule="skip"):
    """(precision, recall, F1) of z^1 on fresh sequences, skipping the first burn_in steps."""
    data = make_batch(np.random.default_rng(seed), batch, T, rule=rule)
    out, _ = model.forward(data.x, slope=slope)
    return boundary_f1(out.z[0][burn_in:, :, 0], data.ends[burn_in:])


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=3, help="how many seeds")
    parser.add_argument("--first-seed", type=int, default=0, help="seeds first..first+seeds-1")
    parser.add_argument("--updates", type=int, default=1500)
    parser.add_argument("--gating", default="discrete", choices=("soft", "discrete"))
    parser.add_argument("--a0", type=float, default=1.0, help="initial slope of the schedule")
    parser.add_argument("--z-penalty", type=float, default=0.02)
    parser.add_argument("--hidden", type=int, nargs=2, default=(8, 8), metavar=("H1", "H2"))
    args = parser.parse_args(argv)
    schedule = SlopeSchedule(a_max=5.0, rate=0.04, a_0=args.a0)
    f1s, start = [], time.perf_counter()
    for seed in range(args.first_seed, args.first_seed + args.seeds):
        t0 = time.perf_counter()
        model, _, hist = train(seed, args.updates, gating=args.gating, schedule=schedule,
                               z_penalty=args.z_penalty, hidden_sizes=tuple(args.hidden),
                               progress=False)
        p, r, f1 = evaluate(model, hist["slope"])
        f1s.append(f1)
        print(f"seed {seed}: loss {np.mean(hist['loss'][-50:]):.3f}  precision {p:.3f}  "
              f"recall {r:.3f}  F1 {f1:.3f}  firing rate {hist['rate'][-1]:.3f}  "
              f"({time.perf_counter() - t0:.0f} s)")
    print(f"median F1 over {args.seeds} seeds: {np.median(f1s):.3f}   "
          f"wall time {time.perf_counter() - start:.1f} s")
    return f1s


if __name__ == "__main__":
    main()
