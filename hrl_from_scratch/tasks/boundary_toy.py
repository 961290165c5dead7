"""Boundary toy for the M3LSTM: do the first layer's indicators find the ends of hidden "words"?

Sequences are fixed words (short symbol strings that share symbols) concatenated in random order,
with no separator. The model reads one-hot symbols and predicts the next one (cross-entropy);
nothing tells it where words end. Within a word the next symbol is determined by the word's
prefix; after a word's last symbol it is a random word start. The segmentation is unique (each
word starts with its own symbol), but ends are only visible with memory: symbol 0 ends some
words and starts another.

The metric is boundary F1 of z^1 (the first layer's indicator, 1 = fires) against the true word
ends, exact to the step: z_t^1 = 1 at the last symbol of a word, so that layer 1 flushes on the
first symbol of the next word.

    python -m hrl_from_scratch.tasks.boundary_toy --seeds 3
"""

import argparse
import time
from typing import NamedTuple

import numpy as np
from tqdm.auto import tqdm

from hrl_from_scratch.core import init
from hrl_from_scratch.core.functional import log_softmax, softmax
from hrl_from_scratch.core.optim import Adam, clip_by_global_norm
from hrl_from_scratch.core.validate import check_int, check_rng
from hrl_from_scratch.rnn.m3lstm import M3LSTM
from hrl_from_scratch.rnn.slope import SlopeSchedule

WORDS = ((0, 1, 2), (1, 0), (2, 2, 1, 0), (3, 4, 3, 0))
VOCAB = 5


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


def make_batch(rng, batch, T, words=WORDS, vocab=VOCAB, rule="iid", p_rule=0.8):
    """`batch` streams of T + 1 symbols from words chosen by next_word, as a Batch."""
    check_rng("rng", rng)
    batch, T = check_int("batch", batch, low=1), check_int("T", T, low=1)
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
    """Next-symbol logits from every layer's h: y = [h^1; ...; h^L] W_y + b_y."""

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
    fired = np.asarray(z) > 0.5
    tp = float(np.sum(fired & ends))
    precision = tp / max(1.0, float(fired.sum()))
    recall = tp / max(1.0, float(ends.sum()))
    f1 = 0.0 if tp == 0 else 2 * precision * recall / (precision + recall)
    return precision, recall, f1


def train(seed=0, updates=1500, batch=32, T=40, hidden_sizes=(8, 8), gating="discrete",
          lr=1e-2, schedule=SlopeSchedule(a_max=5.0, rate=0.04), updates_per_epoch=10,
          clip=1.0, z_penalty=0.0, rule="iid", z_bias=0.0, progress=True):
    """Train an M3LSTM + readout on the toy. Slope a = schedule(update / updates_per_epoch).

    Returns (model, readout, history) with history["loss"] per update and the final slope.
    """
    rng = np.random.default_rng(seed)
    model = M3LSTM(VOCAB, hidden_sizes, rng, gating=gating, z_bias=z_bias)
    readout = Readout(sum(hidden_sizes), VOCAB, rng)
    params = {**model.params, **readout.params}
    opt = Adam(params, lr=lr)
    history = {"loss": []}
    for u in tqdm(range(updates), disable=not progress, desc="boundary toy"):
        slope = schedule(u / updates_per_epoch)
        data = make_batch(rng, batch, T, rule=rule)
        out, cache = model.forward(data.x, slope=slope)
        loss, dfeat, g_ro = readout.loss_and_grad(model.concat_h(out.h), data.target)
        if not np.isfinite(loss):
            raise FloatingPointError(f"boundary toy: loss is {loss} at update {u}")
        dz1 = np.full_like(out.z[0], z_penalty / (T * batch))  # d(z_penalty * mean z^1)
        dout = out._replace(h=model.split_h(dfeat), z=(dz1,) + (None,) * (model.L - 1),
                            final=None)
        _, g_m = model.backward(dout, cache)
        grads, _ = clip_by_global_norm({**g_m, **g_ro}, clip)
        opt.step(grads)
        history["loss"].append(loss)
        history.setdefault("rate", []).append(float(out.z[0].mean()))
    history["slope"] = slope
    return model, readout, history


def evaluate(model, slope, seed=123, batch=64, T=60, burn_in=5, rule="iid"):
    """(precision, recall, F1) of z^1 on fresh sequences, skipping the first burn_in steps."""
    data = make_batch(np.random.default_rng(seed), batch, T, rule=rule)
    out, _ = model.forward(data.x, slope=slope)
    return boundary_f1(out.z[0][burn_in:, :, 0], data.ends[burn_in:])


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--updates", type=int, default=1500)
    parser.add_argument("--gating", default="discrete", choices=("soft", "discrete"))
    args = parser.parse_args(argv)
    f1s, start = [], time.perf_counter()
    for seed in range(args.seeds):
        model, _, hist = train(seed, args.updates, gating=args.gating, progress=False)
        p, r, f1 = evaluate(model, hist["slope"])
        f1s.append(f1)
        print(f"seed {seed}: loss {np.mean(hist['loss'][-50:]):.3f}  precision {p:.3f}  "
              f"recall {r:.3f}  F1 {f1:.3f}")
    print(f"median F1 over {args.seeds} seeds: {np.median(f1s):.3f}   "
          f"wall time {time.perf_counter() - start:.1f} s")


if __name__ == "__main__":
    main()
