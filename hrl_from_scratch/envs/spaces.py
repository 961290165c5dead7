"""Two tiny space classes with Gymnasium's interface, so the envs need no Gymnasium to describe
what they accept and return.

Each has `shape`, `n`, `dtype`, `contains(x)` (also `x in space`) and `sample(rng)`, where `rng`
is an explicit np.random.Generator (no hidden global state).
"""

import numbers

import numpy as np

from hrl_from_scratch.core.validate import check_int, check_rng


class Discrete:
    """The integers 0 .. n-1 (the taxi's actions)."""

    def __init__(self, n):
        self.n = check_int("n", n, low=1)
        self.shape = ()
        self.dtype = np.dtype(np.int64)

    def contains(self, x):
        if isinstance(x, np.ndarray) and x.shape == () and x.dtype.kind in "iu":
            x = x.item()
        if isinstance(x, bool) or not isinstance(x, numbers.Integral):
            return False
        return 0 <= int(x) < self.n

    __contains__ = contains

    def sample(self, rng):
        return int(check_rng("rng", rng).integers(self.n))

    def __repr__(self):
        return f"Discrete({self.n})"


class MultiBinary:
    """Vectors of n entries, each 0 or 1 (the taxi's observation bits), stored as `dtype`.

    The taxi returns float64 bits because they are fed straight into networks; `contains`
    accepts any numeric array of the right shape whose entries are all 0 or 1.
    """

    def __init__(self, n, dtype=np.float64):
        self.n = check_int("n", n, low=1)
        self.shape = (self.n,)
        self.dtype = np.dtype(dtype)

    def contains(self, x):
        if not isinstance(x, np.ndarray) or x.shape != self.shape or x.dtype.kind not in "biuf":
            return False
        return bool(np.all((x == 0) | (x == 1)))

    __contains__ = contains

    def sample(self, rng):
        return check_rng("rng", rng).integers(0, 2, size=self.shape).astype(self.dtype)

    def __repr__(self):
        return f"MultiBinary({self.n})"
