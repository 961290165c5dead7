"""Exercise (notebook 06): the GAE targets of the critic, computed in reverse.

Task. For each track b and step t, with the value V_t of the state before step t and V_{t+1}
after it (Schulman et al. 2016, generalized advantage estimation):
    delta_t = r_t + gamma (1 - term_t) V_{t+1} - V_t
    A_t     = delta_t + gamma lam (1 - end_t) A_{t+1},   A_T = 0, from t = T - 1 down to 0
    y_t     = A_t + V_t                                   (the critic's target)
and A_t = y_t = 0 wherever mask_t is False. term_t = 1 marks a delivery (no value after it);
end_t = 1 marks the last step of an episode (a delivery or max steps), after which A_{t+1}
belongs to the next episode; V_T bootstraps an episode the window cuts off.

Signature and shapes (T steps, B tracks):
    lambda_returns(r, V, term, end, mask, gamma, lam) -> (A, y)
    r, term, end: float (T, B); mask: bool (T, B); V: (T + 1, B); gamma, lam: floats in [0, 1];
    A, y: (T, B).

Solution: `hrl_from_scratch.agents.targets.lambda_returns`.

Typical mistakes:
- a forward loop: A_{t+1} is still 0 when A_t is computed, so A = delta;
- gamma instead of gamma * lam in the recursion;
- (1 - end_t) left out: the next episode's advantage leaks back into this one;
- (1 - term_t) left out: a value is bootstrapped after a delivery;
- y = A (the + V_t forgotten), or the mask not applied.
"""

import functools

import numpy as np

from hrl_from_scratch.agents.targets import lambda_returns
from hrl_from_scratch.exercises.report import Case, join_hints, run

EXERCISE = "lambda_returns"
SOLUTION = (lambda_returns,)   # shown after the exercise


def stub(r, V, term, end, mask, gamma, lam):
    """GAE in reverse: delta_t = r_t + gamma (1 - term_t) V_{t+1} - V_t,
    A_t = delta_t + gamma lam (1 - end_t) A_{t+1}; returns (A, y = A + V), zero off the mask."""
    raise NotImplementedError("write lambda_returns")


def unrolled(r, V, term, end, mask, gamma, lam):
    """The same targets as the definition: A_t = sum_l (gamma lam)^l delta_{t+l} up to the end of
    t's episode, by a double loop (a second reference, independent of the recursion)."""
    T = r.shape[0]
    delta = r + gamma * (1.0 - term) * V[1:] - V[:T]
    A = np.zeros_like(r)
    for t in range(T):
        for b in range(r.shape[1]):
            weight, total = 1.0, 0.0
            for u in range(t, T):
                total += weight * delta[u, b]
                if end[u, b]:
                    break
                weight *= gamma * lam
            A[t, b] = total
    A = np.where(mask, A, 0.0)
    return A, np.where(mask, A + V[:T], 0.0)


def _setup(seed, T, B, ends, terms, stop_mask, gamma, lam):
    """ends / terms: lists of (t, b) where an episode ends / a delivery happens; stop_mask: the
    (t, b) after which a track has finished (mask False from t + 1 on)."""
    rng = np.random.default_rng(seed)
    r, V = rng.normal(size=(T, B)), rng.normal(size=(T + 1, B))
    term, end, mask = np.zeros((T, B)), np.zeros((T, B)), np.ones((T, B), bool)
    for t, b in ends + terms:
        end[t, b] = 1.0
    for t, b in terms:
        term[t, b] = 1.0
    for t, b in stop_mask:
        end[t, b] = 1.0
        mask[t + 1:, b] = False
    return r, V, term, end, mask, gamma, lam


SPECS = [   # label, T, B, ends (max steps), terms (deliveries), finished tracks, gamma, lam, hint
    ("one running episode, T=4, B=1", 4, 1, [], [], [], 0.9, 0.8,
     "A_t = delta_t + gamma lam A_{t+1}, from t = T - 1 down to 0 with A_T = 0, and "
     "delta_t = r_t + gamma V_{t+1} - V_t."),
    ("a delivery inside the window, T=5, B=2", 5, 2, [], [(2, 0)], [], 0.95, 0.9,
     "After a delivery (term_t = 1) there is no next value: delta_t = r_t - V_t; and "
     "end_t = 1 there too, so A_{t+1} (the next episode) does not flow back."),
    ("an episode cut by max steps, T=6, B=3", 6, 3, [(1, 1), (3, 2)], [], [], 0.9, 0.7,
     "Cut by max steps (end_t = 1, term_t = 0): delta_t still bootstraps gamma V_{t+1}, but "
     "A_{t+1} belongs to the next episode: multiply it by (1 - end_t)."),
    ("finished tracks (mask False), T=5, B=2", 5, 2, [], [(1, 1)], [(2, 0), (1, 1)], 0.95, 0.95,
     "Where mask is False the track has finished: A and y are 0 there."),
    ("one step, T=1, B=1", 1, 1, [], [], [], 0.99, 0.5, ""),
]


@functools.cache   # the same cases every call: built once
def cases():
    out = []
    for n, (label, T, B, ends, terms, stop, gamma, lam, hint) in enumerate(SPECS):
        def make(seed=700 + n, T=T, B=B, ends=ends, terms=terms, stop=stop, gamma=gamma, lam=lam):
            return _setup(seed, T, B, ends, terms, stop, gamma, lam)

        args = make()
        A, y = lambda_returns(*args)
        A2, y2 = unrolled(*args)
        out.append(Case(label, make, ("r", "V", "term", "end", "mask", "gamma", "lam"),
                        {"A": A, "y": y}, {"A": A2, "y": y2}, hint,
                        numeric_label="the unrolled sum"))
    return out


def unpack(result, case):
    if not (isinstance(result, tuple) and len(result) == 2):
        raise ValueError(f"expected the pair (A, y), got {type(result).__name__}.")
    return {"A": result[0], "y": result[1]}


def wrong_versions(r, V, term, end, mask, gamma, lam):
    """(hint, A, y) of each typical mistake, to recognise them."""
    T = r.shape[0]
    A0, _ = lambda_returns(r, V, term, end, mask, gamma, 0.0)
    A1, _ = lambda_returns(r, V, term, end, mask, gamma, 1.0)
    Ae, _ = lambda_returns(r, V, term, term, mask, gamma, lam)
    At, _ = lambda_returns(r, V, np.zeros_like(term), end, mask, gamma, lam)
    Am, ym = lambda_returns(r, V, term, end, np.ones_like(mask), gamma, lam)
    A, y = lambda_returns(r, V, term, end, mask, gamma, lam)
    return [
        ("Your A is just delta_t: A_{t+1} was still 0 when A_t was computed. Loop backwards, "
         "for t in reversed(range(T)).", A0, None),
        ("The recursion discounts A_{t+1} by gamma * lam, not by gamma alone.", A1, None),
        ("Episodes cut by max steps leak: A_{t+1} must be multiplied by (1 - end_t), not only "
         "(1 - term_t).", Ae, None),
        ("After a delivery there is no next value: multiply gamma V_{t+1} by (1 - term_t).",
         At, None),
        ("y is the critic's target A_t + V_t, not A_t.", A, A),
        ("Apply the mask: A and y are 0 where a track has finished.", Am, ym),
        ("y = A + V_t must be 0 off the mask too.", A, np.where(mask, A, 0.0) + V[:T]),
    ]


def diagnose(case, mismatch, got, args):
    if mismatch.index is None:
        return "A and y have the shape (T, B) of r."
    right_A, right_y = case.expected["A"], case.expected["y"]
    for hint, A, y in wrong_versions(*case.make()):
        if np.allclose(A, right_A) and (y is None or np.allclose(y, right_y)):
            continue   # this mistake makes no difference in this case
        same_A = got.get("A") is not None and np.shape(got["A"]) == A.shape and np.allclose(
            got["A"], A, rtol=1e-9, atol=1e-12)
        same_y = y is None or (got.get("y") is not None and np.shape(got["y"]) == y.shape
                               and np.allclose(got["y"], y, rtol=1e-9, atol=1e-12))
        if same_A and same_y:
            return hint
    t, b = mismatch.index
    args = case.make()
    where = (f"Step t={t} of track {b}: term {args[2][t, b]:.0f}, end {args[3][t, b]:.0f}, "
             f"mask {bool(args[4][t, b])}.")
    return join_hints(where, case.hint)


def check_gae(fn):
    """Check lambda_returns(r, V, term, end, mask, gamma, lam) against agents.targets'."""
    return run(EXERCISE, fn, cases(), unpack, diagnose, "agents.targets.lambda_returns",
               coverage="one step, one track, deliveries, max-steps cuts and finished tracks")
