import numpy as np
import pytest

from hrl_from_scratch.core.gradcheck import randomize_params
from hrl_from_scratch.rbm import RBM
from hrl_from_scratch.rbm.exact import binary_states


def brute_joint(rbm):
    V, Hs = binary_states(rbm.n_visible), binary_states(rbm.n_hidden)
    E = np.array([[rbm.energy(v[None], h[None])[0] for h in Hs] for v in V])
    P = np.exp(-E)
    return V, Hs, P / P.sum()


@pytest.mark.parametrize("D,H", [(3, 2), (4, 3)])
def test_conditionals_match_brute_force_marginals(D, H):
    rng = np.random.default_rng(D * 10 + H)
    rbm = randomize_params(RBM(D, H, rng), rng, scale=1.0)
    V, Hs, P = brute_joint(rbm)
    # p(h_j = 1 | v) = sum_h h_j P(v, h) / P(v)
    np.testing.assert_allclose(rbm.p_h_given_v(V), (P @ Hs) / P.sum(1, keepdims=True), rtol=1e-10)
    np.testing.assert_allclose(rbm.p_v_given_h(Hs), (P.T @ V) / P.sum(0)[:, None], rtol=1e-10)


def test_free_energy_is_minus_log_sum_over_hidden():
    rng = np.random.default_rng(1)
    for visible in ("bernoulli", "gaussian"):
        rbm = randomize_params(RBM(4, 3, rng, visible=visible), rng, scale=1.0)
        v = rng.normal(size=(5, 4))
        E = np.stack([rbm.energy(v, np.repeat(h[None], 5, 0)) for h in binary_states(3)], 1)
        np.testing.assert_allclose(rbm.free_energy(v), -np.log(np.exp(-E).sum(1)), rtol=1e-12)


def test_free_energy_does_not_overflow():
    rng = np.random.default_rng(2)
    rbm = RBM(3, 2, rng)
    rbm.params["W"][:] = 500.0
    assert np.all(np.isfinite(rbm.free_energy(np.ones((2, 3)))))


def test_visible_bias_init_is_data_log_odds():
    rng = np.random.default_rng(3)
    data = (rng.random((200, 4)) < np.array([0.1, 0.5, 0.8, 0.3])).astype(float)
    rbm = RBM(4, 2, rng).init_visible_bias(data)
    p = data.mean(0)
    np.testing.assert_allclose(rbm.params["a"], np.log(p / (1 - p)))
    assert np.std(rbm.params["W"]) < 0.02 and np.all(rbm.params["b"] == 0)


def test_gibbs_sampling_is_reproducible_and_matches_model():
    rng = np.random.default_rng(4)
    rbm = randomize_params(RBM(3, 2, rng), rng, scale=1.0)
    s1 = rbm.sample(5000, 20, np.random.default_rng(7))
    s2 = rbm.sample(5000, 20, np.random.default_rng(7))
    np.testing.assert_array_equal(s1, s2)
    V, _, P = brute_joint(rbm)
    exact_mean = P.sum(1) @ V
    assert np.max(np.abs(s1.mean(0) - exact_mean)) < 4 * 0.5 / np.sqrt(5000)


def test_bad_inputs_name_the_argument():
    rng = np.random.default_rng(5)
    rbm = RBM(4, 3, rng)
    with pytest.raises(ValueError, match="v"):
        rbm.free_energy(np.zeros((2, 5)))
    with pytest.raises(ValueError, match="n_hidden"):
        RBM(4, 0, rng)
    with pytest.raises(ValueError, match="visible"):
        RBM(4, 3, rng, visible="poisson")
    with pytest.raises(ValueError, match="rng"):
        rbm.sample_h(np.zeros((1, 4)), 0)
