import numpy as np
import pytest

from hrl_from_scratch.core.gradcheck import randomize_params
from hrl_from_scratch.rbm import RBM, exact
from hrl_from_scratch.rbm.cd import CDConfig, apply_update, cd_gradient, train_rbm
from hrl_from_scratch.rbm.datasets import bars_and_stripes


def flat(g):
    return np.concatenate([g[k].ravel() for k in ("W", "a", "b")])


def cd_relative_error(k, rng_seed=0):
    """CD-k averaged over many chains per data vector, against the exact gradient."""
    rng = np.random.default_rng(11)
    rbm = randomize_params(RBM(6, 4, rng), rng, scale=1.0)
    data = (rng.random((8, 6)) < 0.5).astype(float)
    reps = np.repeat(data, 3000, axis=0)
    est = cd_gradient(rbm, reps, k, np.random.default_rng(rng_seed)).grads
    ex = flat(exact.log_likelihood_grad(rbm, data))
    return np.linalg.norm(flat(est) - ex) / np.linalg.norm(ex)


def test_cd_k_approaches_exact_gradient_as_k_grows():
    err = {k: np.mean([cd_relative_error(k, s) for s in range(2)]) for k in (1, 10, 20)}
    assert err[10] <= 0.03 and err[20] <= 0.03
    assert err[1] > 0.1, err


def test_training_raises_likelihood_on_bars_and_stripes():
    data = bars_and_stripes(3)
    rng = np.random.default_rng(0)
    rbm = RBM(9, 16, rng).init_visible_bias(data)
    before = exact.log_likelihood(rbm, data)
    train_rbm(rbm, data, rng, CDConfig(epochs=1000), progress=False)
    assert exact.log_likelihood(rbm, data) > max(before + 2.0, -4.0)


def test_persistent_chain_is_kept():
    rng = np.random.default_rng(1)
    rbm = randomize_params(RBM(4, 3, rng), rng)
    data = (rng.random((6, 4)) < 0.5).astype(float)
    hist = train_rbm(rbm, data, rng, CDConfig(epochs=3, persistent=True, batch_size=3), False)
    assert len(hist) == 3


def test_persistent_chain_carries_binary_hidden_states():
    rng = np.random.default_rng(4)
    rbm = randomize_params(RBM(5, 3, rng), rng)
    v0 = (rng.random((4, 5)) < 0.5).astype(float)
    h = (rng.random((6, 3)) < 0.5).astype(float)      # a chain of other length than the batch
    est = cd_gradient(rbm, v0, 2, np.random.default_rng(0), chain=h)
    assert est.chain.shape == (6, 3) and set(np.unique(est.chain)) <= {0.0, 1.0}
    # the chain h -> v_1 -> h_1 -> v_2 -> h_2, drawn by hand from the same generator
    draw = np.random.default_rng(0)
    for _ in range(2):
        v = rbm.sample_v(h, draw)
        h, p = rbm.sample_h(v, draw)
    np.testing.assert_array_equal(est.chain, h)
    want = (v0.T @ rbm.p_h_given_v(v0) / 4 - v.T @ p / 6)
    np.testing.assert_allclose(est.grads["W"], want, rtol=0, atol=1e-12)
    assert cd_gradient(rbm, v0, 2, np.random.default_rng(0)).chain is None   # CD-k keeps none
    with pytest.raises(ValueError, match="chain"):
        cd_gradient(rbm, v0, 1, rng, chain=v0)        # visible states are not a hidden chain


def test_divergence_stops_with_a_clear_error():
    rng = np.random.default_rng(2)
    rbm = RBM(4, 3, rng)
    rbm.params["b"][0] = np.nan   # a corrupted parameter: the first update must stop training
    data = (rng.random((20, 4)) < 0.5).astype(float)
    with pytest.raises(FloatingPointError, match="update of 'W'"):
        train_rbm(rbm, data, rng, CDConfig(epochs=5), progress=False)


def test_a_failed_update_leaves_the_parameters_as_they_were():
    rng = np.random.default_rng(5)
    rbm = randomize_params(RBM(4, 3, rng), rng)
    before = {name: p.copy() for name, p in rbm.params.items()}
    velocity = {name: np.zeros_like(p) for name, p in rbm.params.items()}
    grads = {name: np.ones_like(p) for name, p in rbm.params.items()}
    grads["b"][1] = np.inf                       # W and a alone would update fine
    with pytest.raises(FloatingPointError, match="update of 'b' became NaN or inf at here"):
        apply_update(rbm.params, velocity, grads, 0.1, 0.0, 0.0, where="here")
    for name, p in rbm.params.items():
        np.testing.assert_array_equal(p, before[name])


def test_training_that_overflows_stops_with_finite_parameters():
    rng = np.random.default_rng(6)
    rbm = RBM(4, 3, rng)
    data = (rng.random((20, 4)) < 0.5).astype(float)
    for persistent in (False, True):
        with pytest.raises(FloatingPointError, match="became NaN or inf at epoch"):
            train_rbm(rbm, data, rng, CDConfig(k=1, persistent=persistent, lr=1e308, epochs=50,
                                               batch_size=5), progress=False)
        assert all(np.isfinite(p).all() for p in rbm.params.values())


def test_bad_config_names_the_argument():
    with pytest.raises(ValueError, match="k"):
        CDConfig(k=0)
    with pytest.raises(ValueError, match="lr"):
        CDConfig(lr=-0.1)
    rng = np.random.default_rng(3)
    with pytest.raises(ValueError, match="k"):
        cd_gradient(RBM(3, 2, rng), np.zeros((2, 3)), 0, rng)


def test_train_rbm_monitor_adds_its_numbers_to_every_record():
    rng = np.random.default_rng(0)
    data = (rng.random((6, 4)) < 0.5).astype(float)
    rbm = RBM(4, 3, rng)
    hist = train_rbm(rbm, data, rng, CDConfig(epochs=4), progress=False,
                     monitor=lambda m: {"log_likelihood": exact.log_likelihood(m, data)})
    assert len(hist) == 4 and all("log_likelihood" in r and "free_energy" in r for r in hist)
    assert hist[-1]["log_likelihood"] == exact.log_likelihood(rbm, data)
