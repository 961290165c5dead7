"""Contrastive divergence (Eq. 2) and persistent CD, with the training recipe of Hinton's guide.

CD-k starts a Gibbs chain at the data, v_0 -> h_0 -> v_1 -> ... -> v_k, and estimates the
log-likelihood gradient as data statistics minus chain statistics:
    dW ~ <v h^T>_0 - <v h^T>_k,   da ~ <v>_0 - <v>_k,   db ~ <h>_0 - <h>_k.
Persistent CD (PCD, Tieleman 2008) keeps the chain's state from one update to the next instead
of restarting it at the data. The state kept is the binary hidden sample h_k, so an update's
chain goes h -> v_1 -> h_1 -> ... -> v_k -> h_k (scikit-learn's BernoulliRBM cuts its chain at
h too). Cutting it at v instead is as valid: with the parameters held fixed both are the same
Gibbs chain, observed at a different half-step. Cutting at h costs one p(h | v) pass and one
matrix product less per update, because the p(h | v_k) of the statistics also gives h_k.
Following the guide: the chain is driven by binary hidden samples, statistics
are collected from the probabilities p(h | v); momentum 0.5 for the first epochs, then 0.9;
L2 weight decay on W only (not on biases). Gaussian visibles use noise-free reconstructions
(the mean a + W h), as in Taylor's CRBM code and the guide.
"""

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from tqdm.auto import tqdm

from hrl_from_scratch.core.threads import limit_threads
from hrl_from_scratch.core.validate import check_array, check_float, check_int, check_rng


class CDEstimate(NamedTuple):
    grads: dict       # ascent direction: an estimate of d mean log P(v) / d theta
    chain: np.ndarray | None  # PCD: the chain's final binary hidden sample h_k; CD-k: None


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

    CD-k (chain None): the chain starts at the data, v_0 -> h_0 -> v_1 -> ... -> v_k.
    Persistent CD: `chain` holds binary hidden states (B', H), the h_k of the previous update,
    and the chain goes on h -> v_1 -> h_1 -> ... -> v_k -> h_k; the new h_k is returned in
    CDEstimate.chain for the next update. B' may differ from v0's B.
    """
    v0 = check_array("v0", v0, shape=(None, rbm.n_visible))
    k = check_int("k", k, low=1)
    check_rng("rng", rng)
    if sample_visible is None:
        sample_visible = not rbm.layout.gaussian.any()
    positive = statistics(rbm, v0, rbm.p_h_given_v(v0))
    if chain is None:
        v = v0
        for _ in range(k):
            h, _ = rbm.sample_h(v, rng)
            v = reconstruct(rbm, h, rng, sample_visible)
        p_k, h = rbm.p_h_given_v(v), None
    else:
        h = check_array("chain", chain, shape=(None, rbm.n_hidden))
        for _ in range(k):
            v = reconstruct(rbm, h, rng, sample_visible)
            h, p_k = rbm.sample_h(v, rng)
    negative = statistics(rbm, v, p_k)
    return CDEstimate({name: positive[name] - negative[name] for name in positive}, h)


def bernoulli_cd_gradient(params, v0, k, rng, chain=None):
    """cd_gradient for an RBM whose visible units are all Bernoulli, without its checks: the
    minibatch step of train_rbm, which checked the data once (and enters np.errstate once per
    epoch, not per step). The same chain (for PCD `chain` holds hidden states, as there), the
    same random draws in the same order, and the positive p(h | v_0) reused for CD's first h
    sample (it is the same number); tests hold it to cd_gradient within 1e-12. sigm as in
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

    def draw(p):                               # a binary sample with probabilities p
        return (rng.random(p.shape) < p).astype(W.dtype)

    p0 = sigm_of(v0 @ W, minus_b)              # p(h | v_0)
    h = draw(p0) if chain is None else chain   # CD-k's h_0 is a sample of p(h | v_0)
    for step in range(k):
        p_v = sigm_of(h @ W.T, minus_a)
        v = np.less(rng.random(p_v.shape), p_v, out=p_v)   # v ~ p(v | h), over p(v | h)
        p = sigm_of(v @ W, minus_b)
        if chain is not None or step < k - 1:  # CD-k ends at v_k; PCD keeps h_k
            h = draw(p)
    dW = v0.T @ p0
    dW -= v.T @ p
    dW /= n
    sums = np.add.reduce                                   # np.mean's sum without its wrapper
    return CDEstimate({"W": dW, "a": sums(v0 - v, 0) / n, "b": sums(p0 - p, 0) / n},
                      None if chain is None else h)


@limit_threads
def train_rbm(rbm, data, rng, config=None, progress=True, monitor=None):
    """Minibatch CD-k / PCD training with momentum and weight decay; returns per-epoch records.

    Each record holds the epoch, the mean free energy of the data and the reconstruction error
    (a poor measure of learning, per the guide, but a cheap sign of life); config.record=False
    skips them (about a quarter of a 10-epoch fit at batch 10). monitor: None, or a function
    rbm -> {name: number} whose numbers join each record (for a tiny model, the exact
    log-likelihood: `lambda m: {"log_likelihood": exact.log_likelihood(m, data)}`). Raises
    FloatingPointError naming the update if a parameter would become NaN or inf; the parameters
    then hold the last finite update's values. They are updated in place (apply_update).
    """
    config = CDConfig() if config is None else config
    data = check_array("data", data, shape=(None, rbm.n_visible))
    check_rng("rng", rng)
    n = data.shape[0]
    velocity = {name: np.zeros_like(p) for name, p in rbm.params.items()}
    chain = None        # PCD: hidden samples of p(h | v) at random rows of the data
    if config.persistent:
        chain, _ = rbm.sample_h(data[rng.integers(0, n, size=min(config.batch_size, n))], rng)
    spare = spare_arrays(rbm.params)
    history = []
    # the plain RBM (Bernoulli visibles, sampled) takes the unchecked minibatch step
    lean = not rbm.layout.gaussian.any() and config.sample_visible in (None, True) and all(
        g.kind == "bernoulli" for g in rbm.layout.groups)
    epochs = range(config.epochs)                # tqdm only when shown: it costs ~10 ms to make
    for epoch in tqdm(epochs, desc="CD training") if progress else epochs:
        mom = config.momentum[0] if epoch < config.momentum_switch else config.momentum[1]
        lr = config.lr * (min(1.0, 2.0 * (1.0 - epoch / config.epochs)) if config.anneal else 1.0)
        shuffled = data[rng.permutation(n)]     # one copy per epoch: each minibatch a view
        # exp in the lean step's sigm may overflow to inf, which gives the right limit 0; an
        # update that overflows still raises, because apply_update checks every new value
        with np.errstate(over="ignore"):
            for start in range(0, n, config.batch_size):
                batch = shuffled[start:start + config.batch_size]
                part = chain[: batch.shape[0]] if config.persistent else None
                if lean:
                    est = _bernoulli_cd(rbm.params["W"], rbm.params["a"], rbm.params["b"],
                                        batch, config.k, rng, part)
                else:
                    est = cd_gradient(rbm, batch, config.k, rng, chain=part,
                                      sample_visible=config.sample_visible)
                if config.persistent:
                    chain = est.chain if len(est.chain) == len(chain) else np.concatenate(
                        [est.chain, chain[batch.shape[0]:]], axis=0)
                apply_update(rbm.params, velocity, est.grads, lr, mom, config.weight_decay,
                             where=f"epoch {epoch}, batch starting at row {start}", spare=spare)
        if config.record and (epoch == config.epochs - 1
                              or epoch % max(1, config.epochs // 50) == 0):
            recon = rbm.p_v_given_h(rbm.p_h_given_v(data))
            history.append({"epoch": epoch, "free_energy": float(rbm.free_energy(data).mean()),
                            "recon_error": float(np.mean((data - recon) ** 2)),
                            **({} if monitor is None else monitor(rbm))})
    return history


def spare_arrays(params):
    """(arrays, buffer) for apply_update's spare: one 1-D buffer as long as all of params, and a
    view of it of each parameter's name and shape."""
    buffer = np.empty(sum(p.size for p in params.values()), np.result_type(*params.values()))
    arrays, start = {}, 0
    for name, p in params.items():
        arrays[name] = buffer[start:start + p.size].reshape(p.shape)
        start += p.size
    return arrays, buffer


def apply_update(params, velocity, grads, lr, momentum, weight_decay, where, spare=None):
    """velocity = momentum * velocity + lr * (grad - weight_decay * W); param += velocity.

    The parameters are updated in place, and only once every new value is finite: a failed
    update raises FloatingPointError naming the parameter and `where` and leaves the parameters
    as they were. The new values go first to spare arrays (spare_arrays(params), made here if
    None: train_rbm keeps one), whose buffer's dot product with itself proves them all finite at
    once: it is NaN or inf whenever one of them is (and otherwise only if their squares
    overflow, which the exact check per parameter then clears).
    """
    new, buffer = spare_arrays(params) if spare is None else spare
    for name, param in params.items():
        step = grads[name]
        if weight_decay and name in ("W", "A", "B"):
            step = step - weight_decay * param
        vel = velocity[name]
        if momentum:
            vel *= momentum
            vel += lr * step
        else:
            np.multiply(step, lr, out=vel)
        np.add(param, vel, out=new[name])
    if not math.isfinite(buffer @ buffer):
        for name, x in new.items():
            if not np.isfinite(x).all():
                raise FloatingPointError(f"CD update of {name!r} became NaN or inf at {where}; "
                                         f"lower the learning rate (lr={lr})")
    for name, x in new.items():
        np.copyto(params[name], x)
