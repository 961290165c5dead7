"""Exercise (notebook 00): the numerical gradient by central differences.

Task. f is a scalar function that takes no arguments and reads the array x. Estimate its
gradient entry by entry with the central difference
    df/dx_k ~ (f(x + eps e_k) - f(x - eps e_k)) / (2 eps),
where e_k is 1 at entry k and 0 elsewhere. Perturb x in place (f reads x), one entry at a time,
and put the old value back exactly before moving on: x must come back unchanged, bit for bit.

Signature and shapes:
    numerical_grad(f, x, eps=1e-6) -> grad
    f: a function of no arguments returning a float; x: a float64 array of any shape (a vector,
    a matrix, shape (1,)); grad: an array of x's shape.

Solution: `hrl_from_scratch.core.gradcheck.numerical_grad`, the function every gradient check of
the library (and `hrl-from-scratch gradcheck`) is built on.

Typical mistakes:
- a one-sided difference (f(x + eps) - f(x)) / eps: its error is O(eps), not O(eps^2);
- dividing by eps instead of 2 eps (the gradient comes out twice too large);
- f(x - eps) - f(x + eps): the wrong sign;
- x not put back (left at x - eps), or put back by adding eps again, which rounding leaves a
  little off: later entries are then differenced at a shifted point;
- x[k] on a matrix is a whole row: iterate over every entry (x.reshape(-1) is a view of x).
"""

import functools

import numpy as np

from hrl_from_scratch.core.gradcheck import numerical_grad
from hrl_from_scratch.exercises.report import Case, join_hints, run

EPS = 1e-4   # the checker's step: big enough that a one-sided difference is clearly worse

EXERCISE = "numerical_grad"


def stub(f, x, eps=1e-6):
    """Central differences: grad[k] = (f at x_k + eps - f at x_k - eps) / (2 eps), for every k."""
    raise NotImplementedError("write numerical_grad")


# (label, shape, the function of x, its exact gradient)
FUNCTIONS = [
    ("x of shape (1,), f = sum(sin(x)^2)", (1,),
     lambda x: float(np.sum(np.sin(x) ** 2)), lambda x: np.sin(2 * x)),
    ("x of shape (4,), f = sum(c exp(x))", (4,),
     lambda x: float(np.sum(np.linspace(0.5, 2.0, 4) * np.exp(x))),
     lambda x: np.linspace(0.5, 2.0, 4) * np.exp(x)),
    ("x of shape (2, 3), f = sum((x M)^2)", (2, 3),
     lambda x: float(np.sum((x @ _M) ** 2)), lambda x: 2 * (x @ _M) @ _M.T),
    ("x of shape (3, 1), f = sum(w tanh(x))", (3, 1),
     lambda x: float(np.sum(_w * np.tanh(x))), lambda x: _w * (1 - np.tanh(x) ** 2)),
]
_M = np.array([[0.7, -1.2], [0.4, 0.9], [-1.5, 0.3]])
_w = np.array([[1.3], [-0.6], [2.1]])


def _case(n, label, shape, fun, exact):
    def make():
        x = np.random.default_rng(100 + n).normal(size=shape)
        return (lambda: fun(x)), x, EPS

    f, x, eps = make()
    hint = ("x[k] on a matrix is a whole row: visit every entry, e.g. through flat = "
            "x.reshape(-1), a view that writes into x." if len(shape) == 2 and shape[1] > 1 else "")
    return Case(label, make, ("f", "x", "eps"), {"grad": numerical_grad(f, x, eps)},
                {"grad": exact(x)}, hint, numeric_label="the exact derivative")


@functools.cache   # the same cases every call: built once
def cases():
    return [_case(n, *spec) for n, spec in enumerate(FUNCTIONS)]


def _one_sided(case):
    """The forward difference (f(x + eps) - f(x)) / eps, to recognise it."""
    f, x, eps = case.make()
    base, flat, out = f(), x.reshape(-1), np.zeros(x.size)
    for k in range(x.size):
        old = flat[k]
        flat[k] = old + eps
        out[k] = (f() - base) / eps
        flat[k] = old
    return out.reshape(x.shape)


def diagnose(case, mismatch, got):
    if mismatch.got is None or mismatch.got.shape != mismatch.want.shape:
        return join_hints("Return an array of x's shape (np.zeros_like(x) to start).", case.hint)
    def times(c):
        return np.allclose(mismatch.got, c * mismatch.want, rtol=1e-6, atol=0)

    if times(2.0):
        return "Divide by 2 eps: the two points x + eps and x - eps are 2 eps apart."
    if times(-1.0):
        return "The sign: it is f(x + eps) - f(x - eps), the upper point first."
    if np.allclose(mismatch.got, _one_sided(case), rtol=1e-9, atol=0):
        return ("That is the one-sided difference (f(x + eps) - f(x)) / eps, whose error is "
                "O(eps); the central difference evaluates f at x + eps and x - eps and has error "
                "O(eps^2).")
    return join_hints(case.hint, "Check that each entry is perturbed on its own and put back "
                                 "before the next one is perturbed.")


def check_numerical_gradient(fn):
    """Check numerical_grad(f, x, eps) against the library's and the exact derivative."""
    return run(EXERCISE, fn, cases(), lambda g, case: {"grad": g}, diagnose,
               "core.gradcheck.numerical_grad", coverage="a vector, a matrix, shapes (1,) and "
               "(3, 1)",
               writes_problem="x must come back exactly as it was.",
               writes_hint="Save old = x[k], set x[k] = old + eps, evaluate, set x[k] = old - eps, "
                           "evaluate, then write x[k] = old back exactly.")
