import numpy as np
import pytest

from hrl_from_scratch.core.gradcheck import randomize_params
from hrl_from_scratch.rbm import RBM, Group, Layout, exact


@pytest.mark.parametrize("D,H", [(5, 3), (3, 6), (8, 8)])
def test_log_z_by_visible_equals_by_hidden(D, H):
    rng = np.random.default_rng(D + H)
    rbm = randomize_params(RBM(D, H, rng), rng, scale=1.0)
    assert exact.log_z_by_visible(rbm) == pytest.approx(exact.log_z_by_hidden(rbm), abs=1e-10)


def test_likelihood_normalises_and_poe_form_agrees():
    rng = np.random.default_rng(1)
    rbm = randomize_params(RBM(5, 4, rng), rng, scale=1.0)
    V = exact.binary_states(5)
    logp = -rbm.free_energy(V) - exact.log_partition(rbm)
    assert np.exp(logp).sum() == pytest.approx(1.0, abs=1e-12)
    np.testing.assert_allclose(exact.log_experts(rbm, V).sum(1), -rbm.free_energy(V), rtol=1e-12)
    np.testing.assert_allclose(exact.poe_probability(rbm, V), np.exp(logp), rtol=1e-10)


def test_gaussian_log_z_against_numerical_integration():
    rng = np.random.default_rng(2)
    rbm = randomize_params(RBM(2, 3, rng, visible="gaussian"), rng, scale=0.5)
    xs = np.linspace(-12, 12, 601)
    X, Y = np.meshgrid(xs, xs)
    pts = np.stack([X.ravel(), Y.ravel()], 1)
    numeric = np.log(np.exp(-rbm.free_energy(pts)).sum() * (xs[1] - xs[0]) ** 2)
    assert exact.log_z_by_hidden(rbm) == pytest.approx(numeric, abs=1e-6)


def test_poe_conditional_over_a_softmax_group():
    rng = np.random.default_rng(3)
    layout = Layout([Group("s", "bernoulli", 2), Group("a", "softmax", 3)])
    rbm = randomize_params(RBM(5, 3, rng, layout=layout), rng, scale=1.0)
    s = np.array([[1.0, 0.0, 0, 0, 0]])
    p = exact.poe_conditional(rbm.free_energy, s, layout, "a")
    joint = [np.exp(-rbm.free_energy(np.array([[1.0, 0, *np.eye(3)[k]]]))[0]) for k in range(3)]
    np.testing.assert_allclose(p[0], np.array(joint) / np.sum(joint), rtol=1e-12)
    with pytest.raises(ValueError, match="group"):
        exact.poe_conditional(rbm.free_energy, s, layout, "s")


def test_too_large_to_enumerate_is_refused():
    rng = np.random.default_rng(4)
    with pytest.raises(ValueError, match="enumerate|ais"):
        exact.log_partition(RBM(21, 21, rng))
