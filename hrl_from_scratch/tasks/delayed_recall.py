"""Delayed recall: show one of n symbols, then `delay` distractor steps, then on a cue name the
symbol.

    t = 0:               x = one-hot(symbol)                 (channels 0 .. n-1)
    t = 1 .. delay:      x = one-hot(random distractor)      (channels n .. n + n_distractors - 1)
    t = delay + 1:       x = cue                             (the last channel); target = symbol
Only the cue step is scored, so chance is 1/n. The distractors matter: with blank steps an RNN
whose U starts orthogonal just rotates the first input along and recalls it easily; a stream of
inputs it must learn to ignore is what separates it from the LSTM. The gradient reaching t = 0
from the cue passes through `delay + 1` recurrent Jacobians: the plain RNN's product of
diag(1 - h^2) U^T shrinks geometrically, while the LSTM's cell path multiplies only by forget
gates near 1.
"""

import time

import numpy as np

from hrl_from_scratch.core.threads import limit_threads
from hrl_from_scratch.core.validate import check_choice, check_float, check_int, check_rng
from hrl_from_scratch.rnn.lstm import LSTM
from hrl_from_scratch.rnn.rnn_cell import RNN
from hrl_from_scratch.rnn.train import SequenceClassifier, accuracy, fit


def delayed_recall_batch(rng, batch_size, delay, n_symbols=4, n_distractors=4):
    """(x (delay + 2, B, n_symbols + n_distractors + 1), targets (T, B) int, mask (T, B) bool)."""
    check_rng("rng", rng)
    B = check_int("batch_size", batch_size, low=1)
    delay = check_int("delay", delay, low=0)
    n = check_int("n_symbols", n_symbols, low=2)
    n_d = check_int("n_distractors", n_distractors, low=1)
    T = delay + 2
    symbols = rng.integers(0, n, size=B)
    x = np.zeros((T, B, n + n_d + 1))
    x[0, np.arange(B), symbols] = 1.0
    distractors = n + rng.integers(0, n_d, size=(delay, B))
    x[1:T - 1][np.arange(delay)[:, None], np.arange(B)[None, :], distractors] = 1.0
    x[-1, :, -1] = 1.0
    targets = np.zeros((T, B), dtype=np.int64)
    targets[-1] = symbols
    mask = np.zeros((T, B), dtype=bool)
    mask[-1] = True
    return x, targets, mask


def _recall_sampler(batch_size, delay, n_symbols):
    def sample(rng):
        return delayed_recall_batch(rng, batch_size, delay, n_symbols)
    return sample


def _recall_scorer(val):
    def score(model):
        return accuracy(model, *val)
    return score


@limit_threads
def train_recall(cell="lstm", delay=50, hidden_size=32, seed=0, steps=1500, batch_size=32,
                 lr=3e-3, n_symbols=4, eval_every=25, n_val=200, progress=True,
                 forget_bias=None):
    """Train a SequenceClassifier over an LSTM or a tanh RNN (`cell` "lstm" or "rnn") on delayed
    recall with Adam and global-norm clipping at 1, until n_val held-out validation sequences are
    all recalled or `steps` updates. forget_bias: the LSTM's initial forget-gate bias (None: the
    LSTM's default, 1; the RNN has no forget gate, so it takes only None). Returns (model,
    history, timing) as train_counter does."""
    check_choice("cell", cell, {"lstm", "rnn"})
    delay = check_int("delay", delay, low=0)
    if forget_bias is not None:
        if cell != "lstm":
            raise ValueError(f"forget_bias: only the LSTM has a forget gate; expected None for "
                             f"cell={cell!r}, got {forget_bias!r}")
        forget_bias = check_float("forget_bias", forget_bias)
    rng = np.random.default_rng(seed)
    val = delayed_recall_batch(np.random.default_rng(seed + 10_000), n_val, delay, n_symbols)
    if cell == "lstm":
        extra = {} if forget_bias is None else {"forget_bias": forget_bias}
        layer = LSTM(val[0].shape[2], hidden_size, rng, **extra)
    else:
        layer = RNN(val[0].shape[2], hidden_size, rng)
    model = SequenceClassifier(layer, n_symbols, rng)
    wall, cpu = time.perf_counter(), time.process_time()
    history = fit(model, _recall_sampler(batch_size, delay, n_symbols), steps, rng, lr=lr,
                  max_norm=1.0, eval_every=eval_every, evaluate=_recall_scorer(val), stop_at=1.0,
                  progress=progress)
    timing = {"wall": time.perf_counter() - wall, "cpu": time.process_time() - cpu}
    return model, history, timing
