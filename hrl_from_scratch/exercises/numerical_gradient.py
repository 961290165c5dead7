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
- (fp - fm) / 2 * eps: by operator precedence that multiplies by eps instead of dividing;
- f(x - eps) - f(x + eps): the wrong sign;
- a fixed step inside the function instead of the eps it is given (the checker passes two);
- x not put back (left at x - eps), or put back by adding eps again, which rounding leaves a
  little off: later entries are then differenced at a shifted point;
- x[k] on a matrix is a whole row: iterate over every entry (x.reshape(-1) is a view of x).
"""

import functools

import numpy as np

from hrl_from_scratch.core.gradcheck import numerical_grad
from hrl_from_scratch.exercises.report import Case, run

EPS = 1e-4   # the checker's step: big enough that a one-sided difference is clearly worse
BIG_EPS = 3e-2   # a second step, at which a central difference differs visibly from the exact
#                  derivative: a function that ignores its eps argument fails there

EXERCISE = "numerical_grad"
SOLUTION = (numerical_grad,)   # shown after the exercise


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


def _case(n, label, shape, fun, exact, eps=EPS):
    def make():
        x = np.random.default_rng(100 + n).normal(size=shape)
        return (lambda: fun(x)), x, eps

    f, x, _ = make()
    if eps != EPS:
        label += f", eps = {eps:g}"
    # at the big step a central difference is itself 1e-4 off the exact derivative: compared
    # with the library's only
    return Case(label, make, ("f", "x", "eps"), {"grad": numerical_grad(f, x, eps)},
                {"grad": exact(x)} if eps == EPS else {}, numeric_label="the exact derivative",
                info={"eps": eps, "exact": exact(x)})


@functools.cache   # the same cases every call: built once
def cases():
    out = [_case(n, *spec) for n, spec in enumerate(FUNCTIONS)]
    return out + [_case(n, *FUNCTIONS[n], eps=BIG_EPS) for n in (1, 3)]


def _mistake(case, *, one_sided=False, rows=False):
    """The typical mistakes that move more than one entry at a time or skip a point, recomputed on
    this case to recognise them: the forward difference (f(x + eps) - f(x)) / eps, or the central
    difference of a whole row x[k] of a matrix at a time."""
    f, x, eps = case.make()
    base = f()
    flat = x if rows else x.reshape(-1)
    out = np.zeros_like(x)
    out_flat = out if rows else out.reshape(-1)
    for k in range(len(flat)):
        old = flat[k].copy() if rows else flat[k]
        flat[k] = old + eps
        up = f()
        flat[k] = old - eps
        down = f()
        flat[k] = old
        out_flat[k] = (up - base) / eps if one_sided else (up - down) / (2 * eps)
    return out


def _same(a, b):
    return np.allclose(a, b, rtol=1e-9, atol=0)


def diagnose(case, mismatch, got, args):
    if mismatch.got is None or mismatch.got.shape != mismatch.want.shape:
        return "Return an array of x's shape (np.zeros_like(x) to start)."
    eps = case.info["eps"]

    def times(c):
        return _same(mismatch.got, c * mismatch.want)

    if times(2.0):
        return "Divide by 2 eps: the two points x + eps and x - eps are 2 eps apart."
    if times(-1.0):
        return "The sign: it is f(x + eps) - f(x - eps), the upper point first."
    if times(eps * eps):
        return ("Operator precedence: (fp - fm) / 2 * eps is ((fp - fm) / 2) * eps, which "
                "multiplies by eps; write (fp - fm) / (2 * eps).")
    if _same(mismatch.got, _mistake(case, one_sided=True)):
        return ("That is the one-sided difference (f(x + eps) - f(x)) / eps, whose error is "
                "O(eps); the central difference evaluates f at x + eps and x - eps and has error "
                "O(eps^2).")
    if x_is_matrix(case) and _same(mismatch.got, _mistake(case, rows=True)):
        return ("x[k] on a matrix is a whole row, so each of your differences moved a whole row: "
                "visit every entry, e.g. through flat = x.reshape(-1), a view that writes into x.")
    exact = case.info["exact"]
    if eps != EPS and (np.max(np.abs(mismatch.got - exact))
                       < 0.01 * np.max(np.abs(mismatch.want - exact))):
        return (f"Yours is much closer to the exact derivative than a central difference with the "
                f"eps = {eps:g} this case passes: your function does not use its eps argument "
                "(a fixed step inside it?).")
    return ""


def x_is_matrix(case):
    shape = case.make()[1].shape
    return len(shape) == 2 and shape[1] > 1


def check_numerical_gradient(fn):
    """Check numerical_grad(f, x, eps) against the library's and the exact derivative."""
    return run(EXERCISE, fn, cases(), lambda g, case: {"grad": g}, diagnose,
               "core.gradcheck.numerical_grad", coverage="a vector, a matrix, shapes (1,) and "
               f"(3, 1), eps {EPS:g} and {BIG_EPS:g}",
               writes_problem="x must come back exactly as it was.",
               writes_hint="Save old = x[k], set x[k] = old + eps, evaluate, set x[k] = old - eps, "
                           "evaluate, then write x[k] = old back exactly.")
