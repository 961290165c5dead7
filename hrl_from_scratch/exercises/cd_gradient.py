"""Exercise (notebook 01): the CD-k estimate of the RBM's log-likelihood gradient, Eq. (2).

Task. Start a Gibbs chain at the data, v_0 -> h_0 -> v_1 -> ... -> v_k, and return data
statistics minus chain statistics, averaged over the B rows of the batch:
    dW = <v p(h|v)^T>_0 - <v p(h|v)^T>_k,   da = <v>_0 - <v>_k,   db = <p(h|v)>_0 - <p(h|v)>_k
(the ascent direction: add it to the parameters). The chain is driven by binary samples; the
statistics use the probabilities p(h | v) = sigm(b + v W), as in Hinton's guide. One step of the
chain is
    h, _ = rbm.sample_h(v, rng)      (h ~ p(h | v), binary)
    v = rbm.sample_v(h, rng)         (v ~ p(v | h), binary)
Draw in exactly this order, k times, from the generator you are given: the checker hands your
function a generator seeded like the one it gives the library, so the same draws in the same
order give the same chain, and the two answers can be compared number for number. (CD-k is not
the gradient of anything computable, so there are no central differences to compare with.)

Signature and shapes (B rows, D visible, H hidden units):
    cd_gradient(rbm, v0, k, rng) -> grads
    rbm: an RBM (rbm.params["W"] (D, H), ["a"] (D,), ["b"] (H,); rbm.p_h_given_v(v) (B, H),
        rbm.sample_h, rbm.sample_v); v0: binary float (B, D); k: an int >= 1;
        rng: a np.random.Generator.
    grads: {"W": (D, H), "a": (D,), "b": (H,)}  (returning the library's CDEstimate works too)

Solution: `hrl_from_scratch.rbm.cd.cd_gradient` (with `rbm.cd.statistics`).

Typical mistakes:
- the wrong sign: chain minus data (that is the gradient of the negative log-likelihood);
- summing over the batch instead of averaging;
- k - 1 or k + 1 steps of the chain;
- the chain never moving (v not updated in the loop), so both phases are the data;
- statistics from the binary samples h instead of the probabilities p(h | v), or drawing in
  another order than the one above (then the chain differs from the library's).
"""

import functools

import numpy as np

from hrl_from_scratch.core.gradcheck import randomize_params
from hrl_from_scratch.exercises.report import Case, join_hints, near, run, scale_of
from hrl_from_scratch.rbm.cd import cd_gradient
from hrl_from_scratch.rbm.rbm import RBM

EXERCISE = "cd_gradient"
NAMES = ("grads['W']", "grads['a']", "grads['b']")


def stub(rbm, v0, k, rng):
    """Eq. (2): data statistics minus the statistics after k Gibbs steps, as {"W", "a", "b"}."""
    raise NotImplementedError("write cd_gradient")


def _setup(seed, B, D, H, k):
    rng = np.random.default_rng(seed)
    rbm = randomize_params(RBM(D, H, rng), rng)
    v0 = (rng.random((B, D)) < 0.5).astype(float)
    return rbm, v0, k, np.random.default_rng(seed + 1)


def named(grads):
    return {f"grads['{k}']": grads.get(k) for k in ("W", "a", "b")}


@functools.cache   # the same cases every call: built once
def cases():
    specs = [(3, 5, 4, 2), (1, 3, 2, 1), (4, 1, 3, 2), (6, 4, 1, 3), (5, 5, 4, 5)]
    out = []
    for n, (B, D, H, k) in enumerate(specs):
        def make(seed=800 + 2 * n, B=B, D=D, H=H, k=k):
            return _setup(seed, B, D, H, k)

        out.append(Case(f"B={B}, D={D}, H={H}, k={k}", make, ("rbm", "v0", "k", "rng"),
                        named(cd_gradient(*make()).grads)))
    return out


def unpack(result, case):
    grads = getattr(result, "grads", result)
    if not isinstance(grads, dict):
        raise ValueError(f"expected a dict with keys W, a, b, got {type(result).__name__}.")
    return named(grads)


def diagnose(case, mismatch, got):
    if mismatch.index is None:
        return ("dW = v^T p(h|v) / B has shape (D, H)." if mismatch.name == "grads['W']" else
                "Average the statistics over the batch rows (axis 0).")
    rbm, v0, k, _ = case.make()
    c = scale_of(mismatch.got, mismatch.want)
    if near(c, -1.0) or np.allclose(mismatch.got, -mismatch.want, rtol=1e-9, atol=1e-12):
        return ("The wrong sign in CD: it is the data statistics minus the chain statistics, "
                "<.>_0 - <.>_k, the direction in which the log-likelihood rises.")
    if v0.shape[0] > 1 and np.allclose(mismatch.got, v0.shape[0] * mismatch.want, rtol=1e-9,
                                       atol=1e-12):
        return "Average over the batch: divide the sums by B (or use .mean(axis=0))."
    if not any(np.any(g) for g in got.values() if g is not None):
        return "Every gradient is zero: the chain never moved (v must be updated in the loop)."
    others = {steps: named(cd_gradient(rbm, v0, steps, case.make()[3]).grads)[mismatch.name]
              for steps in (k - 1, k + 1) if steps >= 1}
    same = [steps for steps, other in others.items()
            if np.allclose(mismatch.got, other, rtol=1e-9, atol=1e-12)]
    if len(same) == 1:
        return f"Your chain runs {same[0]} Gibbs steps instead of k = {k}."
    return join_hints("Check that the chain draws exactly h, _ = rbm.sample_h(v, rng) then "
                      "v = rbm.sample_v(h, rng), k times and nothing else, and that both phases "
                      "use the probabilities p(h | v) (rbm.p_h_given_v), at v_0 and at v_k.")


def check_cd_gradient(fn):
    """Check cd_gradient(rbm, v0, k, rng) against rbm.cd.cd_gradient with the same seed."""
    return run(EXERCISE, fn, cases(), unpack, diagnose,
               "rbm.cd.cd_gradient run on an identically seeded generator",
               coverage="batch 1, one visible and one hidden unit, k from 1 to 5")
