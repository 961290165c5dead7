"""Weight initialisers. Each takes an explicit np.random.Generator: no global np.random."""

import numpy as np

from hrl_from_scratch.core.validate import check_float, check_rng


def uniform(rng, shape, low=-0.1, high=0.1):
    """Entries drawn from U(low, high)."""
    check_rng("rng", rng)
    return rng.uniform(low, high, size=shape)


def normal(rng, shape, std=0.01, mean=0.0):
    """Entries drawn from N(mean, std^2); std 0.01 is Hinton's RBM recipe."""
    check_rng("rng", rng)
    check_float("std", std, low=0.0)
    return rng.normal(mean, std, size=shape)


def xavier_uniform(rng, fan_in, fan_out, gain=1.0):
    """Glorot & Bengio (2010): U(-r, r) with r = gain * sqrt(6 / (fan_in + fan_out))."""
    r = gain * np.sqrt(6.0 / (fan_in + fan_out))
    return uniform(rng, (fan_in, fan_out), -r, r)


def orthogonal(rng, shape, gain=1.0):
    """A (rows, cols) matrix with orthonormal rows or columns (Saxe et al. 2014), times gain.

    From the QR decomposition of a Gaussian matrix, with the signs of R's diagonal folded into Q
    so that the result is uniformly distributed over orthogonal matrices.
    """
    check_rng("rng", rng)
    rows, cols = shape
    a = rng.normal(size=(max(rows, cols), min(rows, cols)))
    q, r = np.linalg.qr(a)
    q = q * np.sign(np.diag(r))
    if rows < cols:
        q = q.T
    return gain * q[:rows, :cols]
