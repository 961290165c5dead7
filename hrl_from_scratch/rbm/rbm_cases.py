"""Gradcheck cases: the RBM's and the CRBM's free energy (Eq. 5), and the exact log-likelihood
gradient of a tiny RBM (Eq. 4) by enumeration against finite differences, and the same for the
conditional log-likelihood of a small discrete CRBM (crbm_exact.py)."""

import numpy as np

from hrl_from_scratch.core.gradcheck import (
    TOL_STEP,
    check_function,
    check_module,
    randomize_params,
    register_case,
)
from hrl_from_scratch.rbm import exact
from hrl_from_scratch.rbm.crbm import CRBM
from hrl_from_scratch.rbm.crbm_exact import conditional_log_likelihood, exact_conditional_gradient
from hrl_from_scratch.rbm.rbm import RBM
from hrl_from_scratch.rbm.units import Group, Layout


def _free_energy_case(name, visible, seed):
    rng = np.random.default_rng(seed)
    rbm = randomize_params(RBM(5, 4, rng, visible=visible), rng)
    v = rng.normal(size=(3, 5))
    w = rng.normal(size=3)
    arrays = dict(rbm.params, v=v)

    def f():
        return float(w @ rbm.free_energy(v))

    F, cache = rbm.forward(v)
    (dv,), grads = rbm.backward(w, cache)
    return check_function(name, f, arrays, dict(grads, v=dv), TOL_STEP)


@register_case("rbm_free_energy_bernoulli")
def rbm_free_energy_bernoulli():
    return _free_energy_case("rbm_free_energy_bernoulli", "bernoulli", 3)


@register_case("rbm_free_energy_gaussian")
def rbm_free_energy_gaussian():
    return _free_energy_case("rbm_free_energy_gaussian", "gaussian", 11)


@register_case("rbm_exact_log_likelihood")
def rbm_exact_log_likelihood():
    rng = np.random.default_rng(12)
    rbm = randomize_params(RBM(5, 4, rng), rng, scale=1.0)
    v = (rng.random((6, 5)) < 0.5).astype(np.float64)
    return check_function("rbm_exact_log_likelihood", lambda: exact.log_likelihood(rbm, v),
                          rbm.params, exact.log_likelihood_grad(rbm, v), TOL_STEP)


@register_case("crbm_free_energy")
def crbm_free_energy():
    rng = np.random.default_rng(5)
    layout = Layout([Group("x", "bernoulli", 2), Group("g", "gaussian", 2),
                     Group("s", "softmax", 3)])
    crbm = randomize_params(CRBM(layout, 4, 2, rng), rng)
    # inputs of unit size keep the quadratic Gaussian term small, so finite-difference rounding
    # (machine eps * |L| / eps) stays far below the gradient entries; at eps 1e-6 it still
    # reached 1.1e-7 relative on a small entry of A, so the step is 1e-5 (the loss is smooth)
    v, u = 0.5 * rng.normal(size=(3, 7)), 0.5 * rng.normal(size=(3, 14))
    return check_module("crbm_free_energy", crbm, (v, u), TOL_STEP, rng, eps=1e-5)


@register_case("crbm_exact_conditional_log_likelihood")
def crbm_exact_conditional_log_likelihood():
    rng = np.random.default_rng(21)
    layout = Layout([Group("x", "bernoulli", 2), Group("s", "softmax", 3)])
    crbm = randomize_params(CRBM(layout, 4, 2, rng), rng, scale=1.0)
    v = np.concatenate([(rng.random((6, 2)) < 0.5), np.eye(3)[rng.integers(0, 3, 6)]], axis=1)
    u = rng.normal(size=(6, 10))
    # eps 1e-5: the loss is O(1) (a log-sum-exp over 32 configurations) and some gradient entries
    # are ~1e-3, so the rounding of a 1e-6 step (~1e-10 absolute) alone reaches 1e-7 relative
    return check_function("crbm_exact_conditional_log_likelihood",
                          lambda: float(conditional_log_likelihood(crbm, v, u).mean()),
                          crbm.params, exact_conditional_gradient(crbm, v, u), TOL_STEP,
                          eps=1e-5)


def _hidden_side_crbm(rng, scale):
    """A CRBM with a softmax label and a reward bit beside the hidden layer (crbm.py)."""
    layout = Layout([Group("x", "bernoulli", 2), Group("s", "softmax", 3),
                     Group("label", "softmax", 2), Group("reward", "bernoulli", 1)])
    crbm = randomize_params(CRBM(layout, 3, 1, rng, hidden_side=("label", "reward")), rng,
                            scale=scale)
    v = np.concatenate([(rng.random((5, 2)) < 0.5), np.eye(3)[rng.integers(0, 3, 5)],
                        np.eye(2)[rng.integers(0, 2, 5)], rng.random((5, 1)) < 0.5], axis=1)
    return crbm, v.astype(np.float64), rng.normal(size=(5, 8))


@register_case("crbm_hidden_side_free_energy")
def crbm_hidden_side_free_energy():
    rng = np.random.default_rng(22)
    crbm, v, u = _hidden_side_crbm(rng, 0.5)
    v = v + 0.3 * rng.normal(size=v.shape)      # the free energy's gradient in v as well
    return check_module("crbm_hidden_side_free_energy", crbm, (v, u), TOL_STEP, rng, eps=1e-5)


@register_case("crbm_hidden_side_exact_conditional_log_likelihood")
def crbm_hidden_side_exact_conditional_log_likelihood():
    rng = np.random.default_rng(23)
    crbm, v, u = _hidden_side_crbm(rng, 1.0)
    return check_function("crbm_hidden_side_exact_conditional_log_likelihood",
                          lambda: float(conditional_log_likelihood(crbm, v, u).mean()),
                          crbm.params, exact_conditional_gradient(crbm, v, u), TOL_STEP,
                          eps=1e-5)
