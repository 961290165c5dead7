"""Contrastive divergence (Eq. 2) and persistent CD, with the training recipe of Hinton's guide.

CD-k starts a Gibbs chain at the data, v_0 -> h_0 -> v_1 -> ... -> v_k, and estimates the
log-likelihood gradient as data statistics minus chain statistics:
    dW ~ <v h^T>_0 - <v h^T>_k,   da ~ <v>_0 - <v>_k,   db ~ <h>_0 - <h>_k.
Persistent CD (PCD) keeps the chain's state from one update to the next instead of restarting
it at the data. Following the guide: the chain is driven by binary hidden samples, statistics
are collected from the probabilities p(h | v); momentum 0.5 for the first epochs, then 0.9;
L2 weight decay on W only (not on biases). Gaussian visibles use noise-free reconstructions
(the mean a + W h), as in Taylor's CRBM code and the guide.
"""

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from tqdm.auto import tqdm

from hrl_from_scratch.core.threads import limit_threads
from hrl_from_scratch.core.validate import check_array, check_float, check_int, check_rng


class CDEstimate(NamedTuple):
    grads: dict       # ascent direction: an estimate of d mean log P(v) / d theta
    chain: np.ndarray  # the negative chain's final visible state (kept by PCD)


@dataclass
class CDConfig:
    """The library's default recipe: CD-5, lr 0.1 annealed to 0 over the second half, minibatches
    of 100, momentum 0.5 for 5 epochs then 0.9, weight cost 1e-4. On bars-and-stripes 3x3 this
    beat PCD-1 and CD-1 (tools/rbm_targets.py measures it)."""

    k: int = 5
    persistent: bool = False
    lr: float = 0.1
    epochs: int = 3000
    batch_size: int = 100
    momentum: tuple = (0.5, 0.9)
    momentum_switch: int = 5      # epochs at the first momentum
    weight_decay: float = 1e-4
    anneal: bool = True           # lr constant for the first half, then linearly to zero
    sample_visible: bool | None = None  # None: sample Bernoulli visibles, mean for Gaussian ones
    record: bool = True           # train_rbm's history (free energy, reconstruction error of the
    #                               whole data set about 50 times); False: an empty history

    def __post_init__(self):
        check_int("k", self.k, low=1)
        check_float("lr", self.lr, low=0.0, low_open=True)
        check_int("epochs", self.epochs, low=1)
        check_int("batch_size", self.batch_size, low=1)
        check_float("weight_decay", self.weight_decay, low=0.0)
        check_int("momentum_switch", self.momentum_switch, low=0)
        for m in self.momentum:
            check_float("momentum", m, low=0.0, high=1.0)


def statistics(rbm, v, p_h):
    """<v h^T>, <-dE/da>, <h> of a batch (the terms of Eq. 2), averaged over rows."""
    da, _ = rbm.layout.energy_term_grad(v, rbm.params["a"])
    n = v.shape[0]
    return {"W": v.T @ p_h / n, "a": -da.mean(axis=0), "b": p_h.mean(axis=0)}


def reconstruct(rbm, h, rng, sample_visible):
    """v ~ p(v | h) if sample_visible, else its mean E[v | h]."""
    return rbm.sample_v(h, rng) if sample_visible else rbm.p_v_given_h(h)


def cd_gradient(rbm, v0, k, rng, chain=None, sample_visible=None):
    """Eq. (2): Delta w ~ <v_i h_j>_0 - <v_i h_j>_k, from a k-step Gibbs chain.

    The chain starts at v0 (CD-k) or at `chain` (persistent CD). Returns CDEstimate.
    """
    v0 = check_array("v0", v0, shape=(None, rbm.n_visible))
    k = check_int("k", k, low=1)
    check_rng("rng", rng)
    if sample_visible is None:
        sample_visible = not rbm.layout.gaussian.any()
    positive = statistics(rbm, v0, rbm.p_h_given_v(v0))
    v = v0 if chain is None else check_array("chain", chain, shape=(None, rbm.n_visible))
    for _ in range(k):
        h, _ = rbm.sample_h(v, rng)
        v = reconstruct(rbm, h, rng, sample_visible)
    negative = statistics(rbm, v, rbm.p_h_given_v(v))
    return CDEstimate({name: positive[name] - negative[name] for name in positive}, v)


def bernoulli_cd_gradient(params, v0, k, rng, chain=None):
    """cd_gradient for an RBM whose visible units are all Bernoulli, without its checks: the
    minibatch step of train_rbm, which checked the data once. The same chain, the same random
    draws in the same order, and the positive p(h | v_0) reused for CD's first h sample (it is
    the same number); tests hold it to cd_gradient within 1e-12. sigm as in
    core/functional.sigmoid_into (within 5e-16 of functional.sigmoid), with the bias added in the
    same pass as the sign flip; exp may overflow to inf there, which gives the limit 0."""
    with np.errstate(over="ignore"):
        return _bernoulli_cd(params["W"], params["a"], params["b"], v0, k, rng, chain)


def _bernoulli_cd(W, a, b, v0, k, rng, chain):
    n, minus_a, minus_b = v0.shape[0], -a, -b

    def sigm_of(x, minus_bias):
        """sigm(x + bias) = 1 / (1 + exp(-x - bias)) in place: four passes over x."""
        np.subtract(minus_bias, x, out=x)
        np.exp(x, out=x)
        x += 1.0
        return np.reciprocal(x, out=x)

    def p_h(v):                                # p(h | v) = sigm(v W + b)
        return sigm_of(v @ W, minus_b)

    p0 = p_h(v0)
    v, p = (v0, p0) if chain is None else (chain, None)
    for _ in range(k):
        p = p_h(v) if p is None else p
        h = (rng.random(p.shape) < p).astype(W.dtype)
        v = (rng.random(v0.shape) < sigm_of(h @ W.T, minus_a)).astype(W.dtype)
        p = None
    pk = p_h(v)
    dW = v0.T @ p0
    dW -= v.T @ pk
    dW /= n
    sums = np.add.reduce                                   # np.mean's sum without its wrapper
    return CDEstimate({"W": dW, "a": (sums(v0, 0) - sums(v, 0)) / n,
                       "b": (sums(p0, 0) - sums(pk, 0)) / n}, v)


@limit_threads
def train_rbm(rbm, data, rng, config=None, progress=True, monitor=None):
    """Minibatch CD-k / PCD training with momentum and weight decay; returns per-epoch records.

    Each record holds the epoch, the mean free energy of the data and the reconstruction error
    (a poor measure of learning, per the guide, but a cheap sign of life); config.record=False
    skips them (about a quarter of a 10-epoch fit at batch 10). monitor: None, or a function
    rbm -> {name: number} whose numbers join each record (for a tiny model, the exact
    log-likelihood: `lambda m: {"log_likelihood": exact.log_likelihood(m, data)}`). Raises
    FloatingPointError naming the update if a parameter becomes NaN or inf.
    """
    config = CDConfig() if config is None else config
    data = check_array("data", data, shape=(None, rbm.n_visible))
    check_rng("rng", rng)
    n = data.shape[0]
    velocity = {name: np.zeros_like(p) for name, p in rbm.params.items()}
    chain = data[rng.integers(0, n, size=min(config.batch_size, n))] if config.persistent else None
    history = []
    # the plain RBM (Bernoulli visibles, sampled) takes the unchecked minibatch step
    lean = not rbm.layout.gaussian.any() and config.sample_visible in (None, True) and all(
        g.kind == "bernoulli" for g in rbm.layout.groups)
    epochs = range(config.epochs)                # tqdm only when shown: it costs ~10 ms to make
    for epoch in tqdm(epochs, desc="CD training") if progress else epochs:
        mom = config.momentum[0] if epoch < config.momentum_switch else config.momentum[1]
        lr = config.lr * (min(1.0, 2.0 * (1.0 - epoch / config.epochs)) if config.anneal else 1.0)
        order = rng.permutation(n)
        for start in range(0, n, config.batch_size):
            batch = data[order[start:start + config.batch_size]]
            part = chain[: batch.shape[0]] if config.persistent else None
            if lean:
                est = bernoulli_cd_gradient(rbm.params, batch, config.k, rng, part)
            else:
                est = cd_gradient(rbm, batch, config.k, rng, chain=part,
                                  sample_visible=config.sample_visible)
            if config.persistent:
                chain = est.chain if len(est.chain) == len(chain) else np.concatenate(
                    [est.chain, chain[batch.shape[0]:]], axis=0)
            apply_update(rbm.params, velocity, est.grads, lr, mom, config.weight_decay,
                         where=f"epoch {epoch}, batch starting at row {start}")
        if config.record and (epoch == config.epochs - 1
                              or epoch % max(1, config.epochs // 50) == 0):
            recon = rbm.p_v_given_h(rbm.p_h_given_v(data))
            history.append({"epoch": epoch, "free_energy": float(rbm.free_energy(data).mean()),
                            "recon_error": float(np.mean((data - recon) ** 2)),
                            **({} if monitor is None else monitor(rbm))})
    return history


def apply_update(params, velocity, grads, lr, momentum, weight_decay, where):
    """velocity = momentum * velocity + lr * (grad - weight_decay * W); param += velocity."""
    for name in params:
        step = grads[name]
        if weight_decay and name in ("W", "A", "B"):
            step = step - weight_decay * params[name]
        vel = velocity[name]
        if momentum:
            vel *= momentum
            vel += lr * step
        else:
            np.multiply(step, lr, out=vel)
        new = params[name] + vel
        if not np.isfinite(new).all():
            raise FloatingPointError(f"CD update of {name!r} became NaN or inf at {where}; "
                                     f"lower the learning rate (lr={lr})")
        params[name] = new
