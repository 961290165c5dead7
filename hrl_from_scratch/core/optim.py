"""Optimisers that update a params dict in place from a grads dict with the same keys.

Each keeps its state (velocities, moments, step count) in plain dicts of arrays so that a
checkpoint can save and restore it exactly (`state_dict` / `load_state_dict`).
"""

import numpy as np

from hrl_from_scratch.core.validate import check_float


def _check_grads(params, grads):
    if set(grads) != set(params):
        raise ValueError(f"grads: expected the keys {sorted(params)}, got {sorted(grads)}")
    for k, g in grads.items():
        if np.shape(g) != params[k].shape:
            raise ValueError(f"grads[{k!r}]: expected shape {params[k].shape}, got {np.shape(g)}")
        if not np.all(np.isfinite(g)):
            raise ValueError(f"grads[{k!r}]: expected finite values, got NaN or inf")


class Optimizer:
    """Shared bookkeeping: the params dict it updates and named per-parameter state slots."""

    slots = ()

    def __init__(self, params, lr):
        self.params = params
        self.lr = check_float("lr", lr, low=0.0, low_open=True)
        self.t = 0
        self.state = {s: {k: np.zeros_like(v) for k, v in params.items()} for s in self.slots}

    def step(self, grads):
        _check_grads(self.params, grads)
        self.t += 1
        for k in self.params:
            self._update(k, grads[k])

    def state_dict(self):
        """Flat dict of arrays: {'t': ..., 'slot/name': ...}, ready for io.save_checkpoint."""
        flat = {"t": np.array(self.t)}
        for s, d in self.state.items():
            flat.update({f"{s}/{k}": v.copy() for k, v in d.items()})
        return flat

    def load_state_dict(self, flat):
        self.t = int(flat["t"])
        for s, d in self.state.items():
            for k in d:
                d[k] = np.array(flat[f"{s}/{k}"], dtype=self.params[k].dtype)


class SGD(Optimizer):
    """v <- mu v + g; theta <- theta - lr v (Nesterov: theta <- theta - lr (g + mu v))."""

    slots = ("v",)

    def __init__(self, params, lr=1e-2, momentum=0.0, nesterov=False):
        super().__init__(params, lr)
        self.momentum = check_float("momentum", momentum, low=0.0, high=1.0)
        if nesterov and self.momentum == 0.0:
            raise ValueError("nesterov: expected momentum > 0 with nesterov=True, got momentum 0")
        self.nesterov = bool(nesterov)

    def _update(self, k, g):
        v = self.state["v"][k]
        v *= self.momentum
        v += g
        self.params[k] -= self.lr * (g + self.momentum * v if self.nesterov else v)


class Adam(Optimizer):
    """Kingma & Ba (2015), bias-corrected; lr 1e-3 as in Algorithm 1 of the dissertation.

    m <- b1 m + (1 - b1) g;  v <- b2 v + (1 - b2) g^2
    theta <- theta - lr * m_hat / (sqrt(v_hat) + eps),
    with m_hat = m / (1 - b1^t) and v_hat = v / (1 - b2^t).
    """

    slots = ("m", "v")

    def __init__(self, params, lr=1e-3, beta1=0.9, beta2=0.999, eps=1e-8):
        super().__init__(params, lr)
        self.beta1 = check_float("beta1", beta1, low=0.0, high=1.0)
        self.beta2 = check_float("beta2", beta2, low=0.0, high=1.0)
        self.eps = check_float("eps", eps, low=0.0, low_open=True)

    def _update(self, k, g):
        m, v = self.state["m"][k], self.state["v"][k]
        m *= self.beta1
        m += (1.0 - self.beta1) * g
        v *= self.beta2
        v += (1.0 - self.beta2) * g * g
        m_hat = m / (1.0 - self.beta1**self.t)
        v_hat = v / (1.0 - self.beta2**self.t)
        self.params[k] -= self.lr * m_hat / (np.sqrt(v_hat) + self.eps)


class RMSprop(Optimizer):
    """Tieleman & Hinton (2012): s <- rho s + (1 - rho) g^2; theta <- theta - lr g/sqrt(s + eps)."""

    slots = ("s",)

    def __init__(self, params, lr=1e-3, rho=0.9, eps=1e-8):
        super().__init__(params, lr)
        self.rho = check_float("rho", rho, low=0.0, high=1.0)
        self.eps = check_float("eps", eps, low=0.0, low_open=True)

    def _update(self, k, g):
        s = self.state["s"][k]
        s *= self.rho
        s += (1.0 - self.rho) * g * g
        self.params[k] -= self.lr * g / np.sqrt(s + self.eps)


def global_norm(grads):
    """sqrt(sum over every array of sum(g^2))."""
    return float(np.sqrt(sum(float(np.sum(g * g)) for g in grads.values())))


def clip_by_global_norm(grads, max_norm):
    """Scale every gradient by min(1, max_norm / global_norm); return (new grads, the norm).

    A non-finite norm raises: a NaN gradient must stop training, not be clipped into the weights.

    Departure: Algorithm 1 line 18 is plain gradient descent; every taxi preset clips the
    agent's and the predictor's gradients at global norm 1.0 (config clip_norm). On the default
    recipe (training seed 0, the demo's budget) the norm exceeds 1.0 on 7 of 2,250 updates
    (median 0.13, largest 1.78); trained without it (clip_norm=1e9) the agent still meets the
    success and steps targets (1.000, 1.024 x the scripted steps) with best-layer F1 0.783.
    """
    max_norm = check_float("max_norm", max_norm, low=0.0, low_open=True)
    norm = global_norm(grads)
    if not np.isfinite(norm):
        raise FloatingPointError(f"clip_by_global_norm: the gradient norm is {norm}")
    scale = min(1.0, max_norm / max(norm, 1e-12))
    return {k: g * scale for k, g in grads.items()}, norm
