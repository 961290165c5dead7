"""M3LSTM gradient-check cases (CONTRIBUTING.md: soft cell exactly, discrete cell with z frozen,
straight-through rule against its definition). Every parameter is randomised, biases included,
and so is the initial state (z_0 in (0.1, 0.9), so the selectors of the first step are mixed).

eps = 1e-4 here rather than 1e-6: gradients that pass through several gates and selectors have
entries of order 1e-6, which the rounding noise of a 1e-6 difference (1e-16 |L| / eps) swamps;
the function is smooth near the checked point (the hard sigmoid's kinks are kept at least
KINK_MARGIN away, asserted), so the O(eps^2) truncation error stays near 1e-8.
"""

import copy
from contextlib import contextmanager

import numpy as np

from hrl_from_scratch.core.functional import hard_sigmoid
from hrl_from_scratch.core.gradcheck import (
    TOL_BPTT,
    TOL_STEP,
    check_function,
    check_module,
    flatten,
    randomize_params,
    register_case,
    unflatten_like,
)
from hrl_from_scratch.core.module import Module
from hrl_from_scratch.rnn import m3lstm_step
from hrl_from_scratch.rnn.m3lstm import M3LSTM, M3State
from hrl_from_scratch.rnn.slope import binarize, straight_through_backward

EPS = 1e-4
KINK_MARGIN = 0.05
MIN_GRAD = 1e-6
T, B, D, H = 5, 2, 3, 2


def random_state(rng, L, H=H, batch=B):
    """A random M3State: h, m ~ N(0, 1), z ~ U(0.1, 0.9)."""
    return M3State(tuple(rng.normal(size=(batch, H)) for _ in range(L)),
                   tuple(rng.normal(size=(batch, H)) for _ in range(L)),
                   tuple(rng.uniform(0.1, 0.9, size=(batch, 1)) for _ in range(L)))


def kink_distance(model, cache):
    """Smallest | |a s_z| - 1 | over every step and layer (distance to the hard sigmoid's kinks),
    or 0 when no s_z lies inside |a s_z| < 1 (then the indicator's gradient path goes unchecked)."""
    a_s = [np.abs(step.slope * step.s_z)
           for caches in cache["steps"] for step in caches if step.s_z is not None]
    if not a_s or not any((v < 1.0).any() for v in a_s):
        return 0.0
    return min(np.abs(v - 1.0).min() for v in a_s)


def make(L, peepholes, top_indicator, gating, seed):
    rng = np.random.default_rng(seed)
    model = M3LSTM(D, (H,) * L, rng, gating=gating, slope=1.3, top_indicator=top_indicator,
                   peepholes=peepholes)
    randomize_params(model, rng, 0.5)
    return model, rng, rng.normal(size=(T, B, D)), random_state(rng, L)


def smallest_gradient(model, inputs, rng):
    """min |entry| of the analytic gradients check_module will test (same R, drawn from a copy)."""
    out, cache = model.forward(*inputs)
    rng = copy.deepcopy(rng)
    R = unflatten_like(out, [rng.normal(size=np.shape(o)) for o in flatten(out)])
    dinputs, grads = model.backward(R, cache)
    return min(np.abs(a).min() for a in list(grads.values()) + flatten(dinputs))


def soft_case(name, L, peepholes, top_indicator):
    """Soft cell, exact. The point is the first seed whose s_z keep KINK_MARGIN from the kinks
    and whose analytic gradient entries are all >= MIN_GRAD in magnitude (smaller entries sit
    at the rounding floor of central differences, about 1e-11 absolute at eps = 1e-4)."""
    for seed in range(1, 50):
        model, rng, x, s0 = make(L, peepholes, top_indicator, "soft", seed)
        if (kink_distance(model, model.forward(x, s0)[1]) >= KINK_MARGIN
                and smallest_gradient(model, (x, s0), rng) >= MIN_GRAD):
            return check_module(name, model, (x, s0), TOL_BPTT, rng, eps=EPS)
    raise AssertionError(f"{name}: no seed in 1..49 gives a well-conditioned point")


class FrozenZ(Module):
    """Adapter: forward(x, state0, z_given) of an M3LSTM, so z_given is a checked input."""

    def __init__(self, model):
        super().__init__()
        self.model, self.params = model, model.params

    def forward(self, x, state0, z_given):
        return self.model.forward(x, state0, z_given=z_given)

    def backward(self, dout, cache):
        return self.model.backward(dout, cache)


def frozen_case(name, L, peepholes, top_indicator, seed=2):
    """Discrete cell with z given in {0, 1}: exact, including the gradient that reaches z."""
    model, rng, x, s0 = make(L, peepholes, top_indicator, "discrete", seed)
    z_given = tuple(rng.integers(0, 2, size=(T, B, 1)).astype(np.float64) for _ in range(L))
    return check_module(name, FrozenZ(model), (x, s0, z_given), TOL_BPTT, rng, eps=EPS)


def _soft(L, peepholes, top):
    return lambda: soft_case(_name("soft", L, peepholes, top), L, peepholes, top)


def _name(kind, L, peepholes, top):
    return f"m3lstm_{kind}_L{L}" + ("_peep" if peepholes else "") + ("" if top else "_notop")


for _L in (2, 3):
    for _peep in (False, True):
        for _top in (True, False):
            register_case(_name("soft", _L, _peep, _top))(_soft(_L, _peep, _top))

register_case("m3lstm_discrete_frozen_L2")(
    lambda: frozen_case("m3lstm_discrete_frozen_L2", 2, False, True))
register_case("m3lstm_discrete_frozen_L3_peep_notop")(
    lambda: frozen_case("m3lstm_discrete_frozen_L3_peep_notop", 3, True, False))


@register_case("m3lstm_straight_through")
def straight_through_case():
    """dL/ds_z = dz * d hard_sigm/ds_z (identity through the step), checked by differences of
    L(s_z) = sum(dz * hard_sigm(s_z; a)) at points kept away from the kinks |s_z| = 1/a."""
    rng = np.random.default_rng(3)
    results = []
    for a in (1.0, 2.5, 5.0):
        s_z = rng.uniform(-2.0 / a, 2.0 / a, size=(6, 1))
        s_z = np.where(np.abs(np.abs(a * s_z) - 1.0) < 0.05, 0.0, s_z)
        dz = rng.normal(size=s_z.shape)
        results += check_function(
            f"m3lstm_straight_through_a{a}",
            lambda dz=dz, s_z=s_z, a=a: float(np.sum(dz * hard_sigmoid(s_z, a))),
            {"s_z": s_z}, {"s_z": straight_through_backward(dz, s_z, a)}, TOL_STEP)
    return results


@contextmanager
def _indicator_replaced(fn):
    """Temporarily replace the indicator that the reference's step functions (m3lstm_step) call
    (restored even on error)."""
    original = m3lstm_step.indicator
    m3lstm_step.indicator = fn
    try:
        yield
    finally:
        m3lstm_step.indicator = original


class Surrogate(Module):
    """The function whose exact gradient the straight-through estimator is, by definition:
        z = z~ + c,   c = step(z~_0) - z~_0 held constant,
    with z~_0 the hard-sigmoid values at the checked point (parameters and inputs as given).
    At that point its forward values are the discrete cell's; d z / d s_z = d hard_sigm / d s_z.
    The first forward is the real discrete cell (its cache feeds the backward under test); later
    forwards, at perturbed points, replay the frozen offsets c in the order the cell asks for z."""

    def __init__(self, model):
        super().__init__()
        self.model, self.params, self.offsets = model, model.params, None

    def forward(self, x, state0):
        if self.offsets is None:
            out, cache = self.model.forward(x, state0)
            self.offsets = []
            for caches in cache["steps"]:
                for c in caches:
                    if c.s_z is not None:
                        z_tilde = hard_sigmoid(c.s_z, c.slope)
                        self.offsets.append(binarize(z_tilde) - z_tilde)
            return out, cache
        replay = iter(self.offsets)

        def surrogate_indicator(s_z, slope, gating):
            z_tilde = hard_sigmoid(s_z, slope)
            return z_tilde, z_tilde + next(replay)

        with _indicator_replaced(surrogate_indicator):
            return self.model.forward(x, state0)

    def backward(self, dout, cache):
        return self.model.backward(dout, cache)


def straight_through_model_case(name, L, peepholes, top_indicator):
    """The discrete cell's whole backward (straight-through at every step and layer) against
    central differences of Surrogate, over BPTT, every parameter and the initial state."""
    for seed in range(1, 50):
        model, rng, x, s0 = make(L, peepholes, top_indicator, "discrete", seed)
        if (kink_distance(model, model.forward(x, s0)[1]) >= KINK_MARGIN
                and smallest_gradient(Surrogate(model), (x, s0), rng) >= MIN_GRAD):
            return check_module(name, Surrogate(model), (x, s0), TOL_BPTT, rng, eps=EPS)
    raise AssertionError(f"{name}: no seed in 1..49 gives a well-conditioned point")


register_case("m3lstm_straight_through_L2")(
    lambda: straight_through_model_case("m3lstm_straight_through_L2", 2, False, True))
