import numpy as np
import pytest

from hrl_from_scratch.core.layers import DuelingHead, Linear


def test_linear_forward_is_xW_plus_b():
    rng = np.random.default_rng(0)
    lin = Linear(3, 2, rng)
    lin.params["b"] = rng.normal(size=2)
    x = rng.normal(size=(4, 3))
    y, _ = lin.forward(x)
    np.testing.assert_allclose(y, x @ lin.params["W"] + lin.params["b"])


@pytest.mark.parametrize("bad, fragment", [
    (np.zeros((4, 5)), "expected shape (any, 3), got (4, 5)"),
    (np.zeros(3), "expected shape (any, 3), got an array of shape (3,)"),
    (np.zeros((4, 3), dtype=int), "expected a float array"),
    (np.full((2, 3), np.nan), "finite"),
    (np.zeros((0, 3)), "expected shape (any, 3), got (0, 3)"),
])
def test_linear_rejects_bad_input_naming_the_argument(bad, fragment):
    lin = Linear(3, 2, np.random.default_rng(0))
    with pytest.raises(ValueError) as e:
        lin.forward(bad)
    assert str(e.value).startswith("x:") and fragment in str(e.value)


@pytest.mark.parametrize("n_in, n_out", [(0, 2), (3, -1), (2.5, 2)])
def test_linear_rejects_bad_sizes(n_in, n_out):
    with pytest.raises(ValueError, match="n_in|n_out"):
        Linear(n_in, n_out, np.random.default_rng(0))


def test_linear_rejects_global_random():
    with pytest.raises(ValueError, match="rng"):
        Linear(3, 2, rng=0)


def test_dueling_head_decomposition():
    rng = np.random.default_rng(1)
    head = DuelingHead(5, 4, rng)
    h = rng.normal(size=(6, 5))
    Q, _ = head.forward(h)
    V, A = head.value_and_advantage(h)
    # V is the mean of Q over actions; Q - V is the centred advantage
    np.testing.assert_allclose(Q.mean(axis=1, keepdims=True), V)
    np.testing.assert_allclose(Q - V, A - A.mean(axis=1, keepdims=True))


def test_backward_does_not_write_into_its_inputs():
    rng = np.random.default_rng(2)
    head = DuelingHead(5, 3, rng)
    h = rng.normal(size=(4, 5))
    Q, cache = head.forward(h)
    dQ = rng.normal(size=Q.shape)
    dQ0, h0 = dQ.copy(), h.copy()
    head.backward(dQ, cache)
    np.testing.assert_array_equal(dQ, dQ0)
    np.testing.assert_array_equal(h, h0)


def test_same_seed_same_arrays():
    a = DuelingHead(5, 3, np.random.default_rng(7)).params
    b = DuelingHead(5, 3, np.random.default_rng(7)).params
    for k in a:
        np.testing.assert_array_equal(a[k], b[k])
