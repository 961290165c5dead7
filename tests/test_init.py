import numpy as np
import pytest

from hrl_from_scratch.core import init


def test_orthogonal_is_orthogonal():
    rng = np.random.default_rng(0)
    Q = init.orthogonal(rng, (6, 4))
    np.testing.assert_allclose(Q.T @ Q, np.eye(4), atol=1e-12)
    Q = init.orthogonal(rng, (3, 7))
    np.testing.assert_allclose(Q @ Q.T, np.eye(3), atol=1e-12)


def test_xavier_range_and_normal_std():
    rng = np.random.default_rng(1)
    W = init.xavier_uniform(rng, 50, 50)
    assert np.abs(W).max() <= np.sqrt(6 / 100)
    assert abs(init.normal(rng, (200, 200), std=0.01).std() - 0.01) < 1e-3


def test_same_seed_same_arrays_and_no_global_rng():
    a = init.uniform(np.random.default_rng(3), (4, 4))
    b = init.uniform(np.random.default_rng(3), (4, 4))
    np.testing.assert_array_equal(a, b)
    with pytest.raises(ValueError, match="rng"):
        init.normal(None, (2, 2))
