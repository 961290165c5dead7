"""The Module protocol every network in the project follows (see CONTRIBUTING.md).

    params: dict[str, np.ndarray]                      named with the paper's symbols
    forward(*inputs) -> (out, cache)
    backward(dout, cache) -> (dinputs, grads)          dinputs: one entry per input of forward
                                                       grads: exactly the keys of params

A Module holds parameters, never activations: everything backward needs travels in the cache that
forward returned, so two forward passes can be in flight at once and BPTT is a reversed loop over
a list of step caches. Backward never writes into `dout` or `cache`; it allocates new arrays.

Shapes: a batch of row vectors, x of shape (B, D), and `x @ W` with W of shape (D, n_out). The
dissertation writes `W x` for one column vector; `x @ W` is the same map on a batch of rows.
"""

import numpy as np


class Module:
    """Base class: a dict of named parameters plus forward and backward."""

    def __init__(self):
        self.params = {}

    def forward(self, *inputs):
        """Return (out, cache)."""
        raise NotImplementedError

    def backward(self, dout, cache):
        """Return (dinputs, grads) with grads keyed exactly like self.params."""
        raise NotImplementedError

    def zero_grads(self):
        """A grads dict of zeros keyed like params: the starting point for accumulating."""
        return {k: np.zeros_like(v) for k, v in self.params.items()}

    def num_params(self):
        """Total number of scalar parameters."""
        return int(sum(v.size for v in self.params.values()))

    def astype(self, dtype):
        """Cast every parameter to `dtype` (float64 by default; float32 where a caller asks)."""
        self.params = {k: v.astype(dtype) for k, v in self.params.items()}
        return self

    def __repr__(self):
        shapes = ", ".join(f"{k}{tuple(v.shape)}" for k, v in self.params.items())
        return f"{type(self).__name__}({shapes})"
