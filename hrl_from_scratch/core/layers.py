"""Feed-forward layers: Linear (y = x W + b) and the dueling head of Eq. (12)."""

import numpy as np

from hrl_from_scratch.core import init
from hrl_from_scratch.core.module import Module
from hrl_from_scratch.core.validate import check_grad, check_input, check_int, check_rng


class Linear(Module):
    """y = x W + b, with x of shape (B, n_in), W of shape (n_in, n_out), b of shape (n_out,)."""

    def __init__(self, n_in, n_out, rng, dtype=np.float64):
        super().__init__()
        self.n_in = check_int("n_in", n_in, low=1)
        self.n_out = check_int("n_out", n_out, low=1)
        check_rng("rng", rng)
        self.params = {
            "W": init.xavier_uniform(rng, self.n_in, self.n_out).astype(dtype),
            "b": np.zeros(self.n_out, dtype=dtype),
        }

    def forward(self, x, copy=True):
        """y = x W + b. x is copied in (cast to the parameters' dtype): the cache is the layer's
        own array, whatever the caller does with x afterwards. copy=False keeps x itself in the
        cache, for the library's own loops, which never edit x before the backward."""
        x = check_input("x", x, (None, self.n_in), self.params["W"].dtype, copy)
        return x @ self.params["W"] + self.params["b"], x

    def backward(self, dy, cache):
        """dx = dy W^T, dW = x^T dy, db = sum over the batch of dy."""
        x = cache
        dy = check_grad("dy", dy, (x.shape[0], self.n_out), self.params["W"].dtype)
        grads = {"W": x.T @ dy, "b": dy.sum(axis=0)}
        return (dy @ self.params["W"].T,), grads


class DuelingHead(Module):
    """Eq. (12): Q(s, a) = V(s) + A(s, a), from a feature vector h of shape (B, n_in).

    V = h w_V + b_V (one value per row), A = h W_A + b_A (one advantage per action), and
        Q = V + (A - mean_a A).
    Departure: the text writes the bare Q = V + A. Any constant can move between V and A without
    changing Q, so V and A are not identifiable from Q alone; subtracting the mean advantage
    (Wang et al. 2016, "Dueling Network Architectures") pins V to the mean of Q over actions.
    """

    def __init__(self, n_in, n_actions, rng, dtype=np.float64):
        super().__init__()
        self.n_in = check_int("n_in", n_in, low=1)
        self.n_actions = check_int("n_actions", n_actions, low=1)
        check_rng("rng", rng)
        self.params = {
            "w_V": init.xavier_uniform(rng, self.n_in, 1).astype(dtype),
            "b_V": np.zeros(1, dtype=dtype),
            "W_A": init.xavier_uniform(rng, self.n_in, self.n_actions).astype(dtype),
            "b_A": np.zeros(self.n_actions, dtype=dtype),
        }

    def value_and_advantage(self, h):
        """V of shape (B, 1) and A of shape (B, n_actions), the two streams of Fig. 20."""
        p = self.params
        return h @ p["w_V"] + p["b_V"], h @ p["W_A"] + p["b_A"]

    def forward(self, h, copy=True):
        """Eq. (12): Q = V + (A - mean_a A). h is copied in, unless copy=False (as Linear)."""
        h = check_input("h", h, (None, self.n_in), self.params["W_A"].dtype, copy)
        V, A = self.value_and_advantage(h)
        Q = V + A - A.mean(axis=1, keepdims=True)
        return Q, h

    def backward(self, dQ, cache):
        """dV = sum_a dQ; dA = dQ - mean_a dQ (the mean subtraction's Jacobian, transposed)."""
        h, p = cache, self.params
        dQ = check_grad("dQ", dQ, (h.shape[0], self.n_actions), p["W_A"].dtype)
        dV = dQ.sum(axis=1, keepdims=True)
        dA = dQ - dQ.mean(axis=1, keepdims=True)
        grads = {"w_V": h.T @ dV, "b_V": dV.sum(axis=0), "W_A": h.T @ dA, "b_A": dA.sum(axis=0)}
        dh = dV @ p["w_V"].T + dA @ p["W_A"].T
        return (dh,), grads
