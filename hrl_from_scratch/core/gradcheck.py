"""Numerical gradient checks by central differences in float64, and the registry of named cases.

The check: pick a fixed random projection R with the shape of the output and the scalar loss
    L(theta, x) = sum(out * R).
Backward, fed dout = R, returns dL/dx and dL/dtheta. Central differences estimate the same numbers,
    dL/du ~ (L(u + eps) - L(u - eps)) / (2 eps),
for every entry u of every parameter and every input. They are compared by relative error
    |a - n| / max(1e-8, |a| + |n|).
float64 matters: with eps = 1e-6 the truncation error is O(eps^2) = 1e-12 while float32's rounding
(1e-7 relative, divided by eps) would swamp the difference entirely.

Outputs, dout, inputs and dinputs may be arrays or (nested) tuples of arrays, such as a sequence
layer's (hs, final_state). An input whose gradient is None (an integer label, a frozen gate) is
not checked.

Every cell registers a case with `@register_case(name)`; `hrl-from-scratch gradcheck` and the
tests run the same registry, so a cell without a case stands out.
"""

import difflib
from dataclasses import dataclass

import numpy as np

EPS = 1e-6
TOL_STEP = 1e-7  # one smooth step (CONTRIBUTING.md)
TOL_BPTT = 1e-5  # BPTT over T >= 5 steps, or stacked layers


@dataclass
class CheckResult:
    """One row of the gradcheck table: a case, one parameter or input, its worst relative error."""

    case: str
    name: str
    max_rel_error: float
    tol: float

    @property
    def passed(self):
        return bool(self.max_rel_error <= self.tol)


def rel_error(a, n):
    """Elementwise |a - n| / max(1e-8, |a| + |n|)."""
    a, n = np.asarray(a, dtype=np.float64), np.asarray(n, dtype=np.float64)
    return np.abs(a - n) / np.maximum(1e-8, np.abs(a) + np.abs(n))


def flatten(tree):
    """The arrays of a nested tuple/list (namedtuples included), in order; None entries kept."""
    if isinstance(tree, (tuple, list)):
        out = []
        for item in tree:
            out.extend(flatten(item))
        return out
    return [tree]


def unflatten_like(tree, leaves):
    """Rebuild the structure of `tree` from a flat list of leaves (inverse of flatten)."""
    leaves = list(leaves)

    def build(node):
        if isinstance(node, (tuple, list)):
            items = [build(item) for item in node]
            if hasattr(node, "_fields"):
                return type(node)(*items)
            return type(node)(items)
        return leaves.pop(0)

    return build(tree)


def projection_loss(out, R):
    """L = sum over every output array of sum(out * R)."""
    return float(sum(np.sum(o * r) for o, r in zip(flatten(out), flatten(R)) if o is not None))


def numerical_grad(f, x, eps=EPS):
    """Central-difference gradient of the scalar function f() with respect to the array x.

    x is perturbed in place, one entry at a time, and restored exactly afterwards.
    """
    grad = np.zeros_like(x, dtype=np.float64)
    flat, gflat = x.reshape(-1), grad.reshape(-1)
    for k in range(flat.size):
        old = flat[k]
        flat[k] = old + eps
        up = f()
        flat[k] = old - eps
        down = f()
        flat[k] = old
        gflat[k] = (up - down) / (2.0 * eps)
    return grad


def randomize_params(module, rng, scale=0.5):
    """Overwrite every parameter, biases included, with N(0, scale^2) entries in float64.

    Zero biases hide bias bugs (a missing `+ b` in backward has zero effect at b = 0), so every
    case starts from fully random parameters.
    """
    for k, v in module.params.items():
        module.params[k] = rng.normal(0.0, scale, size=v.shape)
    return module


def check_module(case, module, inputs, tol, rng=None, forward_kwargs=None, wrt=None, eps=EPS):
    """Check every parameter entry and every input entry of `module` against its backward.

    inputs: a tuple of the forward's positional inputs (arrays or nested tuples of arrays).
    wrt: indices of the inputs to check (default: every input whose dinput is not None).
    Returns one CheckResult per parameter and per checked input array.
    """
    rng = np.random.default_rng(0) if rng is None else rng
    kwargs = forward_kwargs or {}
    out, cache = module.forward(*inputs, **kwargs)
    R = unflatten_like(out, [None if o is None else rng.normal(size=np.shape(o))
                             for o in flatten(out)])
    dinputs, grads = module.backward(R, cache)
    if set(grads) != set(module.params):
        raise AssertionError(
            f"{case}: grads keys {sorted(grads)} differ from params keys {sorted(module.params)}"
        )

    def loss():
        return projection_loss(module.forward(*inputs, **kwargs)[0], R)

    results = []
    for name, p in module.params.items():
        num = numerical_grad(loss, p, eps)
        results.append(CheckResult(case, name, float(rel_error(grads[name], num).max()), tol))
    wrt = range(len(inputs)) if wrt is None else wrt
    for k in wrt:
        leaves_in, leaves_d = flatten(inputs[k]), flatten(dinputs[k])
        for j, (x, dx) in enumerate(zip(leaves_in, leaves_d)):
            if dx is None:
                continue
            num = numerical_grad(loss, x, eps)
            label = f"input[{k}]" if len(leaves_in) == 1 else f"input[{k}][{j}]"
            results.append(CheckResult(case, label, float(rel_error(dx, num).max()), tol))
    return results


def check_function(case, f, arrays, analytic, tol, eps=EPS):
    """Check analytic gradients of a scalar function f() of the arrays in the dict `arrays`.

    For quantities that are not Modules (a free energy, a log-likelihood): f reads the arrays,
    `analytic` maps the same names to their hand-derived gradients.
    """
    return [
        CheckResult(case, name, float(rel_error(analytic[name], numerical_grad(f, x, eps)).max()),
                    tol)
        for name, x in arrays.items()
    ]


_REGISTRY = {}


def register_case(name):
    """Decorator: register a zero-argument function returning a list of CheckResult."""

    def wrap(fn):
        if name in _REGISTRY:
            raise ValueError(f"name: gradcheck case {name!r} is already registered")
        _REGISTRY[name] = fn
        return fn

    return wrap


def registered_cases():
    """Names of every registered case, in registration order."""
    return list(_REGISTRY)


def case_module(name):
    """The dotted name of the module that registered the case."""
    return _REGISTRY[name].__module__


def closest_cases(name, n=5):
    """The registered names closest to `name` (difflib), for an error message."""
    names = registered_cases()
    close = difflib.get_close_matches(name, names, n=n, cutoff=0.6)
    return close or [c for c in names if name.lower() in c][:n]


def run_case(name):
    """Run one registered case and return its CheckResult rows."""
    if name not in _REGISTRY:
        close = closest_cases(name)
        hint = f"closest: {', '.join(close)}" if close else "none is close"
        raise ValueError(f"case: no registered case {name!r} ({hint}; "
                         f"{len(_REGISTRY)} cases registered)")
    return _REGISTRY[name]()
