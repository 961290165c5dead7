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
- the outer product of the batch means, <v> <p(h|v)>^T, instead of the mean of the outer
  products v^T p(h|v) / B;
- the negative phase from the probabilities p(v | h) instead of the sampled v_k;
- the negative phase's hidden statistics p(h | v_{k-1}) (from the step that drew v_k) instead of
  p(h | v_k);
- statistics from the binary samples h instead of the probabilities p(h | v);
- Bernoulli draws of one's own (rng.binomial, ...) or in another order than the one above: then
  the chain differs from the library's.
"""

import functools
import os
import sys

import numpy as np

from hrl_from_scratch.core.gradcheck import randomize_params
from hrl_from_scratch.exercises.report import Case, near, run, scale_of
from hrl_from_scratch.rbm.cd import cd_gradient, statistics
from hrl_from_scratch.rbm.rbm import RBM

EXERCISE = "cd_gradient"
SOLUTION = (statistics, cd_gradient)   # shown after the exercise
NAMES = ("grads['W']", "grads['a']", "grads['b']")
_PACKAGE = os.path.dirname(os.path.dirname(os.path.abspath(__file__))) + os.sep


def stub(rbm, v0, k, rng):
    """Eq. (2): data statistics minus the statistics after k Gibbs steps, as {"W", "a", "b"}."""
    raise NotImplementedError("write cd_gradient")


class RecordingGenerator(np.random.Generator):
    """A Generator that notes which of its methods code outside this package calls: draws the
    student makes with rng directly (rng.binomial, rng.random, ...) rather than through
    rbm.sample_h / rbm.sample_v."""

    def __init__(self, seed):
        super().__init__(np.random.PCG64(seed))
        self.own_draws = []

    def __getattribute__(self, name):
        attr = super().__getattribute__(name)
        if name.startswith("_") or name == "own_draws" or not callable(attr):
            return attr
        caller = sys._getframe(1).f_code.co_filename
        if not os.path.abspath(caller).startswith(_PACKAGE):
            super().__getattribute__("own_draws").append(name)
        return attr


def _setup(seed, B, D, H, k):
    rng = np.random.default_rng(seed)
    rbm = randomize_params(RBM(D, H, rng), rng)
    v0 = (rng.random((B, D)) < 0.5).astype(float)
    return rbm, v0, k, RecordingGenerator(seed + 1)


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


def _difference(pos, neg):
    return named({name: pos[name] - neg[name] for name in pos})


def mistakes(rbm, v0, k, make_rng):
    """(hint, grads) of the typical mistakes, each on the chain it draws from a generator seeded
    like the library's (make_rng() gives a fresh one)."""
    rng = make_rng()
    v, hs, ps, vs = v0, [], [], [v0]
    for _ in range(k):
        h, p = rbm.sample_h(v, rng)
        v = rbm.sample_v(h, rng)
        hs.append(h), ps.append(p), vs.append(v)
    p0, pk = rbm.p_h_given_v(v0), rbm.p_h_given_v(v)
    right_pos, right_neg = statistics(rbm, v0, p0), statistics(rbm, v, pk)
    h_extra, _ = rbm.sample_h(v, rng)          # one more draw: the sampled h_k
    mean_v = rbm.p_v_given_h(hs[-1])           # p(v | h_{k-1}) in place of the sampled v_k
    rng, mean_chain = make_rng(), v0           # p(v | h) in place of every sampled v
    for _ in range(k):
        mean_chain = rbm.p_v_given_h(rbm.sample_h(mean_chain, rng)[0])
    p_v_hint = ("The exercise wants the sampled v_k (v = rbm.sample_v(h, rng)) at the end of the "
                "chain, not the probabilities p(v | h) (rbm.p_v_given_h): sample v at every "
                "step, the last one included.")

    def means(v_, p_):
        return {"W": np.outer(v_.mean(axis=0), p_.mean(axis=0)), "a": v_.mean(axis=0),
                "b": p_.mean(axis=0)}

    return [
        ("<v h^T> is the mean over the batch of each row's outer product, v^T p(h|v) / B, not "
         "the outer product of the means <v> <p(h|v)>^T.", _difference(means(v0, p0),
                                                                        means(v, pk))),
        (p_v_hint, _difference(right_pos, statistics(rbm, mean_v, rbm.p_h_given_v(mean_v)))),
        (p_v_hint, _difference(right_pos, statistics(rbm, mean_chain,
                                                     rbm.p_h_given_v(mean_chain)))),
        ("The negative phase pairs v_k with p(h | v_k), rbm.p_h_given_v(v_k) computed after the "
         "last step; yours uses p(h | v_{k-1}), the probabilities of the step that produced v_k.",
         _difference(right_pos, statistics(rbm, v, ps[-1]))),
        ("The statistics use the probabilities p(h | v) (rbm.p_h_given_v), not binary samples "
         "of h: yours takes a sampled h at the chain's end.",
         _difference(right_pos, statistics(rbm, v, h_extra))),
        ("The statistics use the probabilities p(h | v) (rbm.p_h_given_v), not binary samples "
         "of h: yours takes the sampled h_0 in the data term.",
         _difference(statistics(rbm, v0, hs[0]), right_neg)),
    ]


def _same(got, want):
    return all(got.get(name) is not None and np.shape(got[name]) == np.shape(want[name])
               and np.allclose(got[name], want[name], rtol=1e-9, atol=1e-12) for name in want)


def diagnose(case, mismatch, got, args):
    if mismatch.got is None:
        return 'Return the dict {"W": dW, "a": da, "b": db}.'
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
    for hint, wrong in mistakes(rbm, v0, k, lambda: case.make()[3]):
        if _same(got, wrong):
            return hint
    others = {steps: named(cd_gradient(rbm, v0, steps, case.make()[3]).grads)[mismatch.name]
              for steps in (k - 1, k + 1) if steps >= 1}
    same = [steps for steps, other in others.items()
            if np.allclose(mismatch.got, other, rtol=1e-9, atol=1e-12)]
    if len(same) == 1:
        return f"Your chain runs {same[0]} Gibbs steps instead of k = {k}."
    own = sorted(set(args[3].own_draws))   # last: draws of one's own can also be the library's
    if own:
        return (f"Your function draws from rng itself (rng.{', rng.'.join(own)}): draw only "
                "through h, _ = rbm.sample_h(v, rng) and v = rbm.sample_v(h, rng), so that your "
                "chain is the library's draw for draw and the two can be compared.")
    return ""


def check_cd_gradient(fn):
    """Check cd_gradient(rbm, v0, k, rng) against rbm.cd.cd_gradient with the same seed."""
    return run(EXERCISE, fn, cases(), unpack, diagnose,
               "rbm.cd.cd_gradient run on an identically seeded generator",
               coverage="batch 1, one visible and one hidden unit, k from 1 to 5")
