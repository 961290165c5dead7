import numpy as np
import pytest

from hrl_from_scratch.cases import load_all_cases
from hrl_from_scratch.core.gradcheck import (
    TOL_STEP,
    check_module,
    randomize_params,
    rel_error,
    run_case,
)
from hrl_from_scratch.core.layers import Linear


class WrongBiasLinear(Linear):
    """A Linear whose backward forgets to sum db over the batch (takes the first row only)."""

    def backward(self, dy, cache):
        dinputs, grads = super().backward(dy, cache)
        grads["b"] = dy[0]
        return dinputs, grads


class WrongInputLinear(Linear):
    """A Linear whose backward uses W instead of W^T's transpose pattern (dx scaled wrong)."""

    def backward(self, dy, cache):
        (dx,), grads = super().backward(dy, cache)
        return (2.0 * dx,), grads


@pytest.mark.parametrize("cls, bad", [(WrongBiasLinear, "b"), (WrongInputLinear, "input[0]")])
def test_a_wrong_backward_fails_the_check(cls, bad):
    rng = np.random.default_rng(0)
    layer = randomize_params(cls(4, 3, rng), rng)
    results = {r.name: r for r in check_module("mutant", layer, (rng.normal(size=(5, 4)),),
                                               TOL_STEP, rng)}
    assert not results[bad].passed
    assert all(r.passed for name, r in results.items() if name != bad)


def test_rel_error_definition():
    assert rel_error(1.0, 1.0) == 0.0
    assert rel_error(0.0, 0.0) == 0.0
    np.testing.assert_allclose(rel_error(1.0, 3.0), 0.5)


def test_randomize_params_reaches_biases():
    rng = np.random.default_rng(0)
    layer = randomize_params(Linear(3, 2, rng), rng)
    assert np.all(layer.params["b"] != 0.0)


@pytest.mark.parametrize("name", load_all_cases())
def test_registered_case_passes(name):
    results = run_case(name)
    assert results, f"case {name} checked nothing"
    failed = [(r.name, r.max_rel_error) for r in results if not r.passed]
    assert not failed, f"{name}: {failed}"


def test_unknown_case_is_a_value_error():
    with pytest.raises(ValueError, match="case"):
        run_case("no such case")
