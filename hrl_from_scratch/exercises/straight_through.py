"""Exercise (notebook 05): the straight-through backward pass of the boundary indicator.

Task. The M3LSTM's indicator is z~ = hard_sigm(s_z; a) = max(0, min(1, (a s_z + 1) / 2)) and, in
discrete gating, z = 1[z~ > 0.5], a step whose derivative is 0 almost everywhere. The
straight-through estimator passes the gradient through the step as if it were the identity,
dL/dz~ = dL/dz, and then applies the hard sigmoid's derivative:
    dL/ds_z = dL/dz * a/2   inside the window |s_z| < 1/a,   0 outside.
(In soft gating, z = z~ and the same line is the exact chain rule.)

Signature and shapes:
    straight_through_backward(dz, s_z, slope) -> ds_z
    dz, s_z: arrays of one shape, (B, 1) in the M3LSTM; slope: the float a > 0;
    ds_z: the shape of s_z.

Solution: `hrl_from_scratch.rnn.slope.straight_through_backward` (with
`core.functional.hard_sigmoid_deriv`).

Typical mistakes:
- the plain identity, ds_z = dz (no a/2, no window);
- the window ignored: dz * a/2 everywhere, also where the hard sigmoid is flat;
- the factor a/2 left out inside the window;
- the window |s_z| < 1 instead of |s_z| < 1/a (right only at slope 1).
"""

import functools

import numpy as np

from hrl_from_scratch.core.functional import hard_sigmoid, hard_sigmoid_deriv
from hrl_from_scratch.exercises.report import (
    BACKWARD_WRITES_PROBLEM,
    Case,
    central_differences,
    run,
)
from hrl_from_scratch.rnn.slope import straight_through_backward

EXERCISE = "straight_through_backward"
SOLUTION = (straight_through_backward, hard_sigmoid_deriv)


def stub(dz, s_z, slope):
    """dL/ds_z = dL/dz * a/2 inside |s_z| < 1/a, 0 outside."""
    raise NotImplementedError("write straight_through_backward")


# s_z in units of 1/a: none within 0.1/a of a kink at +-1/a
SPECS = [
    ("slope a = 1, rows on both sides of the window", 1.0, [[0.3], [-0.6], [1.5], [-2.0], [0.9]],
     "Outside the window |s_z| < 1/a the hard sigmoid is flat (z~ is 0 or 1), so no gradient "
     "gets through there: ds_z = 0. That is the straight-through window."),
    ("slope a = 2, one row inside the window", 2.0, [[0.2]],
     "Inside the window the hard sigmoid rises with slope a/2: ds_z = dz * a/2."),
    ("slope a = 2.5, some rows with 1/a < |s_z| < 1", 2.5,
     [[0.2], [-0.3], [0.6], [-0.8], [1.5], [0.1]],
     "At slope a the window is |s_z| < 1/a = 0.4 here, not |s_z| < 1."),
    ("slope a = 5, a (3, 2) array", 5.0, [[0.05, -0.5], [0.15, 0.1], [-0.12, 2.0]], ""),
]


def _case(n, label, slope, s_z, hint):
    def make():
        s = np.array(s_z, dtype=float)
        return np.random.default_rng(400 + n).normal(size=s.shape), s, slope

    dz, s, a = make()

    def loss():   # the soft indicator z = z~: its exact derivative is the same line
        return float(np.sum(dz * hard_sigmoid(s, a)))

    return Case(label, make, ("dz", "s_z", "slope"),
                {"ds_z": straight_through_backward(dz, s, a)},
                central_differences(loss, {"ds_z": s}), hint)


@functools.cache   # the same cases every call: built once
def cases():
    return [_case(n, *spec) for n, spec in enumerate(SPECS)]


def wrong_versions(dz, s_z, a):
    """(hint, ds_z) of each typical mistake, to recognise them."""
    inside = np.abs(s_z) < 1.0 / a
    return [
        ("That is the plain identity. This library's straight-through (the HM-LSTM's) also "
         "multiplies by the hard sigmoid's derivative: a/2 inside |s_z| < 1/a, 0 outside.", dz),
        ("The factor a/2 is missing: inside the window ds_z = dz * a/2.", dz * inside),
        ("The window is ignored: outside |s_z| < 1/a the hard sigmoid is flat, so ds_z = 0 "
         "there.", dz * a / 2),
        ("The window is |s_z| < 1/a (it narrows as the slope grows), not |s_z| < 1.",
         dz * a / 2 * (np.abs(s_z) < 1.0)),
    ]


def diagnose(case, mismatch, got, args):
    if mismatch.got is None or mismatch.index is None:
        return "Return an array of the shape of s_z."
    dz, s_z, a = case.make()
    for hint, wrong in wrong_versions(dz, s_z, a):
        if np.allclose(mismatch.got, wrong, rtol=1e-12, atol=0):
            return hint
    inside = abs(s_z[mismatch.index]) < 1.0 / a
    return f"The worst entry is {'inside' if inside else 'outside'} the window |s_z| < 1/a."


def check_straight_through_backward(fn):
    """Check straight_through_backward(dz, s_z, slope) against rnn.slope's."""
    return run(EXERCISE, fn, cases(), lambda r, case: {"ds_z": r}, diagnose,
               "rnn.slope.straight_through_backward and the soft indicator's exact derivative",
               coverage="one row, slopes 1, 2, 2.5 and 5, both sides of the window",
               writes_problem=BACKWARD_WRITES_PROBLEM,
               writes_hint="return a new array (np.where or a product) instead of writing "
                           "into dz.")
