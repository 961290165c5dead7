"""Exercise (notebook 06): the backward pass of the dueling head, Eq. (12).

Task. The head (core/layers.py, DuelingHead) maps features h (B, n_in) to
    V = h w_V + b_V   (B, 1),   A = h W_A + b_A   (B, n_actions),   Q = V + (A - mean_a A).
Given dQ = dL/dQ, return the gradients:
    dV = sum over actions of dQ                    (V feeds every action's Q)
    dA = dQ - mean over actions of dQ              (the mean subtraction's Jacobian, transposed)
    dw_V = h^T dV;  db_V = sum over rows of dV;  dW_A = h^T dA;  db_A = sum over rows of dA
    dh = dV w_V^T + dA W_A^T                        (both streams)

Signature and shapes:
    dueling_head_backward(head, dQ, cache) -> ((dh,), grads)
    head: a DuelingHead; head.params["w_V"] (n_in, 1), ["b_V"] (1,), ["W_A"] (n_in, n_actions),
        ["b_A"] (n_actions,); dQ (B, n_actions); cache: h (B, n_in), as forward returns it.
    dh (B, n_in); grads with the keys of head.params and their shapes.
    (dh, grads) without the one-element tuple is accepted too.
It mirrors DuelingHead.backward(self, dQ, cache), with the head for self.

Solution: `hrl_from_scratch.core.layers.DuelingHead.backward`.

Typical mistakes:
- dA = dQ: the mean subtraction forgotten in backward (it is there in forward);
- dV as the mean of dQ over actions instead of the sum;
- a missing transpose: dW_A = dA^T h;
- dh from one stream only;
- db_A or db_V as a batch mean instead of a sum.
"""

import functools

import numpy as np

from hrl_from_scratch.core.gradcheck import randomize_params
from hrl_from_scratch.core.layers import DuelingHead
from hrl_from_scratch.exercises.report import (
    BACKWARD_WRITES_HINT,
    BACKWARD_WRITES_PROBLEM,
    Case,
    central_differences,
    join_hints,
    run,
)

EXERCISE = "dueling_head_backward"
SOLUTION = (DuelingHead.backward,)   # shown after the exercise
NAMES = ("grads['b_V']", "grads['w_V']", "grads['b_A']", "grads['W_A']", "dh")


def stub(head, dQ, cache):
    """Eq. (12) backward: dV = sum_a dQ, dA = dQ - mean_a dQ; returns ((dh,), grads)."""
    raise NotImplementedError("write dueling_head_backward")


def _setup(seed, B, n_in, n_actions):
    rng = np.random.default_rng(seed)
    head = randomize_params(DuelingHead(n_in, n_actions, rng), rng)
    _, cache = head.forward(rng.normal(size=(B, n_in)))
    return head, rng.normal(size=(B, n_actions)), cache


def flatten_result(dinputs, grads):
    dh = dinputs[0] if isinstance(dinputs, tuple) else dinputs
    return {"dh": dh, **{f"grads['{k}']": grads.get(k) for k in ("w_V", "b_V", "W_A", "b_A")}}


def _numeric(head, dQ, h):
    h = h.copy()

    def loss():
        return float(np.sum(head.forward(h)[0] * dQ))

    arrays = {f"grads['{k}']": head.params[k] for k in ("w_V", "b_V", "W_A", "b_A")}
    return central_differences(loss, {**arrays, "dh": h})


@functools.cache   # the same cases every call: built once
def cases():
    specs = [(1, 3, 4), (3, 1, 2), (2, 4, 4), (5, 2, 1)]
    out = []
    for n, (B, n_in, n_actions) in enumerate(specs):
        def make(seed=600 + n, B=B, n_in=n_in, n_actions=n_actions):
            return _setup(seed, B, n_in, n_actions)

        head, dQ, cache = make()
        expected = flatten_result(*head.backward(dQ, cache))
        hint = ("With one action A - mean_a A is 0, so dA = 0: does yours vanish?"
                if n_actions == 1 else "")
        out.append(Case(f"B={B}, n_in={n_in}, n_actions={n_actions}", make,
                        ("head", "dQ", "cache"), {k: expected[k] for k in NAMES},
                        _numeric(head, dQ, cache), hint))
    return out


def unpack(result, case):
    if not (isinstance(result, tuple) and len(result) == 2 and isinstance(result[1], dict)):
        raise ValueError("expected ((dh,), grads) with grads a dict keyed like head.params.")
    dinputs = result[0]
    if isinstance(dinputs, list) or (isinstance(dinputs, tuple) and len(dinputs) != 1):
        kind = type(dinputs).__name__
        raise ValueError(f"the gradients of the inputs are a {kind} of length {len(dinputs)}; "
                         "expected the one-element tuple (dh,), as every Module's backward "
                         "returns them: write return (dh,), grads.")
    return flatten_result(*result)


HINTS = {
    "grads['b_V']": "db_V = the sum over rows of dV, with dV = sum over actions of dQ.",
    "grads['w_V']": "dw_V = h^T dV, with dV = dQ.sum(axis=1, keepdims=True), shape (n_in, 1).",
    "grads['b_A']": "db_A = the sum over rows of dA, with dA = dQ - dQ.mean(axis=1, "
                    "keepdims=True): Q subtracts the mean advantage, so its gradient does too.",
    "grads['W_A']": "dW_A = h^T dA, shape (n_in, n_actions), with dA = dQ - mean_a dQ.",
    "dh": "dh = dV w_V^T + dA W_A^T: h feeds both streams.",
}


def diagnose(case, mismatch, got, args):
    head, dQ, h = case.make()
    if mismatch.index is None:
        return HINTS[mismatch.name]
    B, n_actions = dQ.shape

    def times(c):   # is yours the expected value times c?
        return np.allclose(mismatch.got, c * mismatch.want, rtol=1e-9, atol=1e-12)

    if mismatch.name.endswith("_V']") and n_actions > 1 and times(1 / n_actions):
        return "dV is the sum of dQ over the actions, not the mean: V is added to every Q."
    if mismatch.name.startswith("grads['b") and B > 1 and times(1 / B):
        return "Sum the bias gradient over the batch rows; a mean divides it by B."
    if mismatch.name.endswith("_A']"):
        no_mean = {"grads['b_A']": dQ.sum(axis=0), "grads['W_A']": h.T @ dQ}[mismatch.name]
        if np.allclose(mismatch.got, no_mean, rtol=1e-9, atol=1e-12):
            return ("dA = dQ forgets the mean subtraction: Q = V + A - mean_a A, so "
                    "dA = dQ - mean_a dQ.")
    return join_hints(HINTS[mismatch.name], case.hint)


def check_dueling_head_backward(fn):
    """Check dueling_head_backward(head, dQ, cache) against DuelingHead.backward."""
    return run(EXERCISE, fn, cases(), unpack, diagnose,
               "DuelingHead.backward and central differences",
               coverage="batch 1, width 1, one action and a square W_A included",
               writes_problem=BACKWARD_WRITES_PROBLEM, writes_hint=BACKWARD_WRITES_HINT)
