import numpy as np
import pytest

from hrl_from_scratch.core.gradcheck import randomize_params
from hrl_from_scratch.rbm import Group, Layout
from hrl_from_scratch.rbm.clamped import free_configurations
from hrl_from_scratch.rbm.crbm import CRBM
from hrl_from_scratch.rbm.crbm_cd import crbm_cd_gradient
from hrl_from_scratch.rbm.crbm_exact import (
    _negative_free_energies,
    conditional_log_likelihood,
    exact_conditional_gradient,
)
from hrl_from_scratch.rbm.rbm_cases import crbm_exact_conditional_log_likelihood

MIXED = Layout([Group("x", "bernoulli", 2), Group("s", "softmax", 3)])


def test_conditional_likelihood_is_normalised_for_every_history():
    rng = np.random.default_rng(0)
    crbm = randomize_params(CRBM(MIXED, 3, 2, rng), rng, scale=1.0)
    configs = free_configurations(MIXED, np.zeros(5, dtype=bool))
    for u in rng.normal(size=(3, 1, 10)):
        p = np.exp(conditional_log_likelihood(crbm, configs, np.repeat(u, len(configs), 0)))
        assert p.sum() == pytest.approx(1.0, abs=1e-12)


@pytest.mark.parametrize("scale, side", [(1.0, ()), (1.0, ("s",)), (200.0, ())])
def test_free_energies_of_all_configurations_against_the_crbm_row_by_row(scale, side):
    # the separable exp(b_hat) exp(v W) path (scale 1) and the direct one (scale 200: inputs
    # that could overflow exp) against F(v | u) and p(h | v, u) of each configuration
    rng = np.random.default_rng(3)
    layout = Layout([Group("x", "bernoulli", 2), Group("s", "softmax", 3),
                     Group("y", "bernoulli", 1)])
    crbm = randomize_params(CRBM(layout, 4, 2, rng, hidden_side=side), rng, scale=scale)
    configs = free_configurations(layout, np.zeros(6, dtype=bool))
    u = rng.normal(size=(3, 12))
    neg_F, p_h = _negative_free_energies(crbm, u, configs)
    for b in range(3):
        rep = np.repeat(u[b:b + 1], len(configs), 0)
        np.testing.assert_allclose(neg_F[b], -crbm.free_energy(configs, rep), rtol=1e-12,
                                   atol=1e-12 * scale)
        np.testing.assert_allclose(p_h[b], crbm.p_h(configs, rep), rtol=1e-12, atol=1e-300)
    assert np.all(np.isfinite(neg_F))


def test_exact_gradient_against_finite_differences():
    results = crbm_exact_conditional_log_likelihood()
    assert results and all(r.passed for r in results)


def test_a_long_cd_chain_agrees_with_the_exact_gradient():
    rng = np.random.default_rng(1)
    crbm = randomize_params(CRBM(MIXED, 3, 1, rng), rng, scale=1.0)
    v = np.repeat(np.array([[1.0, 0, 0, 1, 0]]), 4000, axis=0)
    u = np.repeat(rng.normal(size=(1, 5)), 4000, axis=0)
    exact = exact_conditional_gradient(crbm, v, u)["W"]
    cd = crbm_cd_gradient(crbm, v, u, 50, rng)["W"]     # 4000 chains near equilibrium
    assert np.linalg.norm(cd - exact) / np.linalg.norm(exact) < 0.05


def test_gaussian_units_are_refused():
    rng = np.random.default_rng(2)
    crbm = CRBM(Layout([Group("g", "gaussian", 2)]), 2, 1, rng)
    with pytest.raises(ValueError, match="Gaussian"):
        exact_conditional_gradient(crbm, np.zeros((1, 2)), np.zeros((1, 2)))
