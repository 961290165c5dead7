import numpy as np
import pytest

from hrl_from_scratch.core import functional as F
from hrl_from_scratch.core.gradcheck import numerical_grad, rel_error

ELEMENTWISE = [
    (F.sigmoid, F.sigmoid_deriv),
    (F.tanh, F.tanh_deriv),
    (lambda x: F.hard_sigmoid(x, 2.0), lambda x: F.hard_sigmoid_deriv(x, 2.0)),
    (F.relu, F.relu_deriv),
    (F.softplus, F.softplus_deriv),
]


def _away_from_kinks(x):
    # hard_sigmoid(slope 2) has kinks at +-0.5, relu at 0: keep points off them
    for kink in (-0.5, 0.0, 0.5):
        x = np.where(np.abs(x - kink) < 1e-3, x + 0.01, x)
    return x


@pytest.mark.parametrize("f, df", ELEMENTWISE)
def test_derivative_matches_finite_differences(f, df):
    # elementwise, so the central difference is taken for all entries at once
    x, eps = _away_from_kinks(np.random.default_rng(0).normal(scale=2.0, size=50)), 1e-6
    num = (f(x + eps) - f(x - eps)) / (2 * eps)
    assert rel_error(df(x), num).max() < 1e-7


@pytest.mark.parametrize("f, df", ELEMENTWISE)
def test_extreme_inputs_are_finite_and_silent(f, df):
    x = np.array([-1e4, -800.0, -50.0, 0.3, 50.0, 800.0, 1e4])
    with np.errstate(over="raise", invalid="raise", divide="raise"):  # underflow to 0 is fine
        y, dy = f(x), df(x)
    assert np.all(np.isfinite(y)) and np.all(np.isfinite(dy))


def test_saturation_values():
    x = np.array([-1e4, 1e4])
    np.testing.assert_array_equal(F.sigmoid(x), [0.0, 1.0])
    np.testing.assert_array_equal(F.softplus(x), [0.0, 1e4])
    np.testing.assert_array_equal(F.hard_sigmoid(x, 1.0), [0.0, 1.0])


def test_hard_sigmoid_definition():
    x = np.linspace(-3, 3, 13)
    np.testing.assert_allclose(F.hard_sigmoid(x, 0.5), np.clip((0.5 * x + 1) / 2, 0, 1))
    assert F.hard_sigmoid_deriv(np.array([0.0]), 3.0)[0] == 1.5
    assert F.hard_sigmoid_deriv(np.array([0.4]), 3.0)[0] == 0.0


@pytest.mark.parametrize("scale", [1.0, 1e4])
def test_softmax_and_log_softmax(scale):
    x = np.random.default_rng(1).normal(size=(4, 5)) * scale
    with np.errstate(over="raise", invalid="raise", divide="raise"):
        p, lp = F.softmax(x), F.log_softmax(x)
    np.testing.assert_allclose(p.sum(axis=1), 1.0)
    assert np.all(np.isfinite(lp))
    np.testing.assert_allclose(np.exp(lp), p, atol=1e-12)


def test_softmax_backward_matches_finite_differences():
    rng = np.random.default_rng(2)
    x, R = rng.normal(size=(3, 4)), rng.normal(size=(3, 4))
    num = numerical_grad(lambda: float(np.sum(F.softmax(x) * R)), x)
    assert rel_error(F.softmax_backward(R, F.softmax(x)), num).max() < 1e-7
    num = numerical_grad(lambda: float(np.sum(F.log_softmax(x) * R)), x)
    assert rel_error(F.log_softmax_backward(R, x), num).max() < 1e-7


@pytest.mark.parametrize("dtype, atol", [(np.float64, 5e-16), (np.float32, 2.5e-7)])
@pytest.mark.parametrize("n", [40, 4096])   # tanh_into switches to its exp form at 256 entries
def test_in_place_sigmoid_and_tanh_match_the_reference_forms(dtype, atol, n):
    rng = np.random.default_rng(0)
    x = np.concatenate([rng.normal(scale=6.0, size=n - 8),
                        [-1e4, -750.0, -40.0, -1e-12, 0.0, 40.0, 400.0, 1e4]]).astype(dtype)
    with np.errstate(over="ignore"):
        s = F.sigmoid_into(x, np.empty_like(x))
        t = F.tanh_into(x, np.empty_like(x))
        y = x.copy()
        F.sigmoid_into(y, y)                                      # in place
    assert s.dtype == t.dtype == dtype
    np.testing.assert_allclose(s, F.sigmoid(x), rtol=4 * np.finfo(dtype).eps, atol=1e-300)
    np.testing.assert_allclose(t, np.tanh(x), rtol=0, atol=atol)
    np.testing.assert_array_equal(y, s)
    assert t[-1] == 1.0 and t[-8] == -1.0 and s[-1] == 1.0 and s[-8] == 0.0


def test_softplus_and_sigmoid_from_one_exp_match_the_two_functions():
    rng = np.random.default_rng(1)
    x = np.concatenate([rng.normal(scale=8.0, size=(4, 50)).ravel(),
                        [-1e4, -800.0, -40.0, -1e-12, 0.0, 1e-12, 40.0, 800.0, 1e4]])
    with np.errstate(over="raise", invalid="raise", divide="raise"):
        sp, s = F.softplus_and_sigmoid(x)
    np.testing.assert_allclose(sp, F.softplus(x), rtol=2 * np.finfo(float).eps, atol=1e-300)
    np.testing.assert_allclose(s, F.sigmoid(x), rtol=2 * np.finfo(float).eps, atol=1e-300)
    assert s[-1] == 1.0 and s[-9] == 0.0 and sp[-1] == 1e4 and sp[-9] == 0.0
