"""A small supervised trainer for sequence models: per-step softmax cross-entropy on a masked
set of steps, clipping by global norm, an optimiser from core, a tqdm bar.

    model = SequenceClassifier(LSTM(D, H, rng), n_classes, rng)
    history = fit(model, sample_batch, steps, rng)

`sample_batch(rng) -> (x (T, B, D), targets (T, B) ints, mask (T, B) bools)`; the loss is the
mean cross-entropy over the steps where mask is True.
"""

import numpy as np
from tqdm.auto import tqdm

from hrl_from_scratch.core.functional import log_softmax, softmax
from hrl_from_scratch.core.layers import Linear
from hrl_from_scratch.core.optim import SGD, Adam, RMSprop, clip_by_global_norm
from hrl_from_scratch.core.threads import limit_threads
from hrl_from_scratch.core.validate import (
    check_array,
    check_choice,
    check_float,
    check_int,
    check_rng,
)
from hrl_from_scratch.rnn.composite import Composite

OPTIMIZERS = {"adam": Adam, "rmsprop": RMSprop, "sgd": SGD}


class SequenceClassifier(Composite):
    """A recurrent layer (any layer with forward(x) -> ((ys, final), cache)) and a Linear readout
    applied at every step: logits_t = y_t W_out + b_out.

    forward(x (T, B, D)) -> (logits (T, B, C), cache); backward(dlogits, cache) -> ((dx,), grads).
    """

    def __init__(self, recurrent, n_classes, rng, n_features=None):
        if n_features is None:
            n_features = getattr(recurrent, "output_size", recurrent.hidden_size)
        super().__init__({"rnn": recurrent, "out": Linear(n_features, n_classes, rng)})
        self.n_classes = n_classes

    def features(self, x):
        """The recurrent layer's per-step output ys and its cache."""
        self._sync()
        (ys, _), cache = self.layers["rnn"].forward(x)
        return ys, cache

    def forward(self, x):
        ys, c_rnn = self.features(x)
        T, B = ys.shape[:2]
        logits, c_out = self.layers["out"].forward(ys.reshape(T * B, -1))
        return logits.reshape(T, B, -1), (c_rnn, c_out, ys.shape)

    def backward(self, dlogits, cache):
        c_rnn, c_out, shape = cache
        self._sync()
        (dys,), g_out = self.layers["out"].backward(dlogits.reshape(-1, self.n_classes), c_out)
        (dx, _), g_rnn = self.layers["rnn"].backward((dys.reshape(shape), None), c_rnn)
        grads = {}
        self._merge("out", g_out, grads)
        self._merge("rnn", g_rnn, grads)
        return (dx,), grads


def cross_entropy(logits, targets, mask):
    """Mean over masked steps of -log softmax(logits)[target]; returns (loss, dlogits)."""
    check_array("targets", targets, shape=logits.shape[:2], dtype_kind="i")
    check_array("mask", mask, shape=logits.shape[:2], dtype_kind=None)
    n = max(int(mask.sum()), 1)
    logp = log_softmax(logits, axis=-1)
    picked = np.take_along_axis(logp, targets[..., None], axis=-1)[..., 0]
    loss = -float((picked * mask).sum()) / n
    dlogits = softmax(logits, axis=-1)
    np.put_along_axis(dlogits, targets[..., None],
                      np.take_along_axis(dlogits, targets[..., None], axis=-1) - 1.0, axis=-1)
    return loss, dlogits * (mask[..., None] / n)


def accuracy(model, x, targets, mask):
    """Fraction of masked steps whose argmax logit is the target."""
    logits, _ = model.forward(x)
    hit = logits.argmax(axis=-1) == targets
    return float(hit[mask.astype(bool)].mean())


@limit_threads
def fit(model, sample_batch, steps, rng, optimizer="adam", lr=1e-2, max_norm=1.0,
        eval_every=0, evaluate=None, stop_at=None, progress=True, opt=None):
    """Train `model` for up to `steps` updates; return a history dict of lists.

    Each update: a batch from sample_batch(rng), forward, cross-entropy, backward, clip by global
    norm, optimiser step. Every `eval_every` updates `evaluate(model)` is recorded (an accuracy,
    say); training stops early once it reaches `stop_at`. A non-finite loss or gradient raises
    FloatingPointError naming the update. opt: an optimiser from core.optim over model.params to
    continue with (its moments carry over, e.g. between the stages of a curriculum); if None a
    new one of kind `optimizer` with rate `lr` is made.
    """
    check_int("steps", steps, low=1)
    check_rng("rng", rng)
    check_choice("optimizer", optimizer, set(OPTIMIZERS))
    check_float("lr", lr, low=0.0, low_open=True)
    if opt is None:
        opt = OPTIMIZERS[optimizer](model.params, lr=lr)
    history = {"step": [], "loss": [], "grad_norm": [], "eval_step": [], "eval": []}
    bar = tqdm(range(steps), disable=not progress, desc="fit")
    for step in bar:
        x, targets, mask = sample_batch(rng)
        logits, cache = model.forward(x)
        loss, dlogits = cross_entropy(logits, targets, mask)
        if not np.isfinite(loss):
            raise FloatingPointError(f"fit: the loss is {loss} at update {step}")
        _, grads = model.backward(dlogits, cache)
        try:
            grads, norm = clip_by_global_norm(grads, max_norm)
        except FloatingPointError as err:
            raise FloatingPointError(f"fit: update {step}: {err}") from err
        opt.step(grads)
        history["step"].append(step)
        history["loss"].append(loss)
        history["grad_norm"].append(norm)
        if eval_every and evaluate is not None and (step + 1) % eval_every == 0:
            score = evaluate(model)
            history["eval_step"].append(step + 1)
            history["eval"].append(score)
            bar.set_postfix(loss=f"{loss:.3f}", eval=f"{score:.3f}")
            if stop_at is not None and score >= stop_at:
                break
    return history
