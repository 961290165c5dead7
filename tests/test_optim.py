import numpy as np
import pytest

from hrl_from_scratch.core.optim import SGD, Adam, RMSprop, clip_by_global_norm, global_norm


def _quadratic_grads(params, target):
    # L = 1/2 ||x - target||^2, dL/dx = x - target
    return {"x": params["x"] - target}


@pytest.mark.parametrize("make", [
    lambda p: Adam(p, lr=0.05),
    lambda p: SGD(p, lr=0.1, momentum=0.9),
    lambda p: SGD(p, lr=0.1, momentum=0.9, nesterov=True),
    lambda p: RMSprop(p, lr=0.01),
])
def test_converges_on_a_quadratic(make):
    target = np.array([1.0, -2.0, 3.0])
    params = {"x": np.zeros(3)}
    opt = make(params)
    for _ in range(2000):
        opt.step(_quadratic_grads(params, target))
    np.testing.assert_allclose(params["x"], target, atol=1e-3)


def test_sgd_momentum_matches_hand_computed_steps():
    params = {"x": np.array([1.0])}
    opt = SGD(params, lr=0.1, momentum=0.5)
    opt.step({"x": np.array([2.0])})  # v = 2, x = 1 - 0.2 = 0.8
    np.testing.assert_allclose(params["x"], [0.8])
    opt.step({"x": np.array([1.0])})  # v = 0.5 * 2 + 1 = 2, x = 0.8 - 0.2 = 0.6
    np.testing.assert_allclose(params["x"], [0.6])


def test_adam_first_step_is_lr_times_sign():
    # with bias correction, the first Adam step is lr * g / (|g| + eps) = lr * sign(g)
    params = {"x": np.array([0.0, 0.0])}
    Adam(params).step({"x": np.array([3.0, -0.2])})
    np.testing.assert_allclose(params["x"], [-1e-3, 1e-3], rtol=1e-6)


def test_optimizer_updates_in_place():
    x = np.zeros(2)
    params = {"x": x}
    Adam(params).step({"x": np.ones(2)})
    assert params["x"] is x and np.all(x < 0)


def test_state_dict_round_trip_continues_identically():
    target = np.array([1.0, 2.0])
    p1 = {"x": np.zeros(2)}
    o1 = Adam(p1, lr=0.1)
    for _ in range(3):
        o1.step(_quadratic_grads(p1, target))
    p2 = {"x": p1["x"].copy()}
    o2 = Adam(p2, lr=0.1)
    o2.load_state_dict(o1.state_dict())
    for _ in range(3):
        o1.step(_quadratic_grads(p1, target))
        o2.step(_quadratic_grads(p2, target))
    np.testing.assert_array_equal(p1["x"], p2["x"])


def test_clip_by_global_norm():
    grads = {"a": np.array([3.0]), "b": np.array([4.0])}
    clipped, norm = clip_by_global_norm(grads, 1.0)
    assert norm == 5.0
    np.testing.assert_allclose(global_norm(clipped), 1.0)
    same, _ = clip_by_global_norm(grads, 10.0)
    np.testing.assert_array_equal(same["a"], grads["a"])
    with pytest.raises(FloatingPointError):
        clip_by_global_norm({"a": np.array([np.nan])}, 1.0)


def test_bad_arguments():
    with pytest.raises(ValueError, match="lr"):
        Adam({"x": np.zeros(1)}, lr=-1.0)
    with pytest.raises(ValueError, match="grads"):
        Adam({"x": np.zeros(1)}).step({"y": np.zeros(1)})
    with pytest.raises(ValueError, match=r"grads\['x'\]"):
        Adam({"x": np.zeros(1)}).step({"x": np.zeros(2)})
    with pytest.raises(ValueError, match="max_norm"):
        clip_by_global_norm({"x": np.zeros(1)}, 0.0)
