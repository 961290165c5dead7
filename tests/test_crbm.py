import numpy as np
import pytest

from hrl_from_scratch.core.gradcheck import randomize_params
from hrl_from_scratch.rbm import Group, Layout
from hrl_from_scratch.rbm.cd import CDConfig
from hrl_from_scratch.rbm.clamped import (
    ClampedEnumeration,
    clamped_gibbs,
    exact_clamped,
    group_posterior,
)
from hrl_from_scratch.rbm.crbm import CRBM, history_windows
from hrl_from_scratch.rbm.crbm_cd import train_crbm

MIXED = Layout([Group("x", "bernoulli", 2), Group("s", "softmax", 3)])


def test_history_is_newest_first_with_zero_padding():
    seq = np.arange(12.0).reshape(4, 1, 3)
    v, u = history_windows(seq, 2)
    np.testing.assert_array_equal(u[3, 0], [6, 7, 8, 3, 4, 5])   # [v_2, v_1] at t = 3
    np.testing.assert_array_equal(u[0, 0], np.zeros(6))
    v, u = history_windows(seq, 2, pad=False)
    assert v.shape == (2, 1, 3)
    with pytest.raises(ValueError, match="n"):
        history_windows(seq, 4, pad=False)


def test_dynamic_biases_against_direct_expansion_of_the_energy():
    rng = np.random.default_rng(0)
    crbm = randomize_params(CRBM(Layout([Group("g", "gaussian", 3)]), 2, 2, rng), rng)
    v, h, u = rng.normal(size=(1, 3)), np.array([[1.0, 0.0]]), rng.normal(size=(1, 6))
    A, B, W, a, b = (crbm.params[k] for k in "ABWab")
    direct = sum(0.5 * (v[0, i] - a[i] - sum(u[0, k] * A[k, i] for k in range(6))) ** 2
                 for i in range(3))
    direct -= sum(h[0, j] * (b[j] + sum(u[0, k] * B[k, j] for k in range(6))) for j in range(2))
    direct -= sum(v[0, i] * W[i, j] * h[0, j] for i in range(3) for j in range(2))
    assert crbm.energy(v, h, u)[0] == pytest.approx(direct, rel=1e-12)


def test_gaussian_crbm_log_z_against_numerical_integration():
    rng = np.random.default_rng(1)
    crbm = randomize_params(CRBM(Layout([Group("g", "gaussian", 2)]), 3, 1, rng), rng)
    u = rng.normal(size=(1, 2))
    xs = np.linspace(-15, 15, 801)
    X, Y = np.meshgrid(xs, xs)
    pts = np.stack([X.ravel(), Y.ravel()], 1)
    F = crbm.free_energy(pts, np.repeat(u, len(pts), 0))
    assert crbm.log_z(u)[0] == pytest.approx(np.log(np.exp(-F).sum() * (xs[1] - xs[0]) ** 2),
                                             abs=1e-6)


def test_clamped_gibbs_matches_exact_conditional():
    rng = np.random.default_rng(2)
    crbm = randomize_params(CRBM(MIXED, 3, 1, rng), rng, scale=1.0)
    v = np.repeat(np.array([[1.0, 0.0, 0.0, 0.0, 0.0]]), 2000, 0)
    u = np.repeat(rng.normal(size=(1, 5)), 2000, 0)
    clamp = np.array([True, True, False, False, False])
    exact_marg, _, _ = exact_clamped(crbm, v[:1], u[:1], clamp)
    res = clamped_gibbs(crbm, v, u, clamp, n_steps=40, rng=rng, burn_in=10)
    est = res.marginals[:, 2:].mean(0)
    np.testing.assert_allclose(est, exact_marg[0, 2:], atol=4 * 0.5 / np.sqrt(2000 * 10))
    np.testing.assert_allclose(group_posterior(crbm, v[:1], u[:1], "s")[0], exact_marg[0, 2:],
                               rtol=1e-10)
    assert np.all(res.v[:, :2] == v[:, :2])


@pytest.mark.parametrize("side", [(), ("s",)])
def test_clamped_enumeration_equals_exact_clamped_under_changing_fields(side):
    # what stack.infer runs: one enumeration, re-solved under several top-down fields
    rng = np.random.default_rng(5)
    layout = Layout([Group("x", "bernoulli", 2), Group("s", "softmax", 3),
                     Group("y", "bernoulli", 1)])
    crbm = randomize_params(CRBM(layout, 4, 2, rng, hidden_side=side), rng, scale=1.0)
    v = rng.random((3, 6))
    u = rng.normal(size=(3, 12))
    for clamp in ([True, True, False, False, False, False], [False, False, True, True, True,
                                                                True]):
        clamp = np.array(clamp)
        solve = ClampedEnumeration(crbm, v, u, clamp)
        for field in (None, rng.normal(size=(3, 4)), 30 * rng.normal(size=(3, 4))):
            for fast, ref in zip(solve(field), exact_clamped(crbm, v, u, clamp, field)):
                np.testing.assert_allclose(fast, ref, rtol=1e-12, atol=1e-15)
    with pytest.raises(ValueError, match="hidden_field"):
        solve(np.zeros((3, 5)))


def test_crbm_learns_a_deterministic_sequence():
    # frames cycle e_0 -> e_1 -> e_2: the history alone predicts the next one-hot frame
    rng = np.random.default_rng(3)
    layout = Layout([Group("s", "softmax", 3)])
    seq = np.eye(3)[np.arange(60) % 3][:, None, :]
    v, u = history_windows(seq, 1, pad=False)
    crbm = CRBM(layout, 4, 1, rng)
    train_crbm(crbm, v[:, 0], u[:, 0], rng, CDConfig(k=1, lr=0.1, epochs=100, batch_size=20),
               progress=False)
    p = group_posterior(crbm, v[:, 0] * 0 + 1 / 3, u[:, 0], "s")
    assert np.mean(p.argmax(1) == v[:, 0].argmax(1)) == 1.0


def test_bad_inputs_name_the_argument():
    rng = np.random.default_rng(4)
    crbm = CRBM(MIXED, 3, 2, rng)
    with pytest.raises(ValueError, match="u"):
        crbm.free_energy(np.zeros((2, 5)), np.zeros((2, 4)))
    with pytest.raises(ValueError, match="order"):
        CRBM(MIXED, 3, 0, rng)
    with pytest.raises(ValueError, match="clamp"):
        clamped_gibbs(crbm, np.zeros((1, 5)), np.zeros((1, 10)), np.ones(4, bool), 2, rng)


def test_hidden_side_units_couple_to_the_visible_units_only():
    """A label beside the hidden layer: its W rows are masked out of every hidden input, its
    gradient there is zero, and Gibbs sampling (which would ignore V) is refused."""
    from hrl_from_scratch.rbm.crbm_exact import exact_conditional_gradient
    rng = np.random.default_rng(4)
    layout = Layout([Group("x", "bernoulli", 2), Group("label", "softmax", 2)])
    crbm = CRBM(layout, 3, 1, rng, scale=0.5, hidden_side=("label",))
    crbm.params["W"][2:] = 5.0                       # ignored: the label is not connected to h
    v = np.array([[1.0, 0.0, 0.0, 1.0], [0.0, 1.0, 1.0, 0.0]])
    u = rng.normal(size=(2, 4))
    flipped = v.copy()
    flipped[:, 2:] = flipped[:, 2:][:, ::-1]
    assert np.allclose(crbm.p_h(v, u), crbm.p_h(flipped, u))
    assert np.all(exact_conditional_gradient(crbm, v, u)["W"][2:] == 0)
    (_, _), grads = crbm.backward(np.ones(2), crbm.forward(v, u)[1])
    assert np.all(grads["W"][2:] == 0) and grads["V"].shape == (2, 2)
    with pytest.raises(ValueError, match="hidden-side"):
        crbm.visible_input(np.zeros((2, 3)), u)
    with pytest.raises(ValueError, match="hidden_side"):
        CRBM(layout, 3, 1, rng, hidden_side=("x", "label"))
