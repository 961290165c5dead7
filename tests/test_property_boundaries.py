"""The boundary properties of every public class of tests/property_builders.py's registry (the
same classes, draws and shapes as tests/test_properties.py):

    4. backward refuses a wrong upstream gradient: each dout / dstate array in turn given with an
       extra leading axis of 1 (a shape NumPy would broadcast silently) and with a NaN entry
       raises a ValueError naming what it expected (core/validate.py's messages), never a
       silently wrong gradient;
    5. no returned array is an array of the cache: editing every array forward returned, and
       every array a first backward returned, in place leaves a second backward bit for bit;
    6. no cached array is the caller's: editing every input in place after forward leaves
       backward bit for bit;
    7. one dtype per call: a float64 module given float32 inputs (and float32 douts) returns
       only float64 arrays, outputs and gradients alike (inputs are cast once, at the boundary).
"""

import numpy as np
import pytest
from property_builders import BUILDERS
from test_properties import (
    CLASS_DRAWS,
    DRAWS,
    _id,
    build,
    cast_tree,
    copies,
    draw_dims,
    random_dout,
)

from hrl_from_scratch.core.gradcheck import flatten, unflatten_like

# test_properties' draws, plus the first draw with K = 2 (peepholes, Gaussian visible units), which
# the default three draws do not reach
K2 = next(k for k in range(DRAWS, 100) if draw_dims(k)["K"] == 2)
BOUNDARY_DRAWS = CLASS_DRAWS + [(c, K2) for c in sorted(BUILDERS)]


def _leaves(tree):
    return [a for a in flatten(tree) if isinstance(a, np.ndarray)]


def _results(d):
    """Every array of a backward's (dinputs, grads), in a fixed order."""
    dinputs, grads = d
    return _leaves(dinputs) + [grads[k] for k in sorted(grads)]


def _same(before, after, what):
    assert len(before) == len(after), f"{what}: a different number of arrays"
    for k, (a, b) in enumerate(zip(before, after)):
        assert a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes(), \
            f"{what}: array {k} changed (max |diff| {np.max(np.abs(a - b)):.3g})"


def _edit(arrays, rng):
    """Add a random amount to every writeable float array, in place."""
    for a in arrays:
        if isinstance(a, np.ndarray) and a.dtype.kind == "f" and a.flags.writeable:
            a += rng.normal(size=a.shape).astype(a.dtype)


def _start(cls_draw):
    cls_name, k = cls_draw
    module, inputs, _, rng, _ = build(cls_name, k, np.float64)
    out, cache = module.forward(*inputs)
    return module, inputs, out, cache, random_dout(out, np.random.default_rng(k), np.float64)


@pytest.mark.parametrize("cls_draw", BOUNDARY_DRAWS, ids=_id)
def test_wrong_upstream_gradients_are_refused(cls_draw):
    module, _, out, cache, dout = _start(cls_draw)
    leaves = flatten(dout)
    for j, g in enumerate(leaves):
        if not isinstance(g, np.ndarray):
            continue
        nan = g.copy()
        nan.flat[nan.size // 2] = np.nan
        for bad, what in ((g[None], "an extra leading axis"), (nan, "a NaN")):
            wrong = unflatten_like(dout, leaves[:j] + [bad] + leaves[j + 1:])
            with pytest.raises(ValueError, match="expected") as e:
                module.backward(wrong, cache)
            assert "could not be broadcast" not in str(e.value), \
                f"{_id(cls_draw)}: dout leaf {j} with {what} reached NumPy: {e.value}"


@pytest.mark.parametrize("cls_draw", BOUNDARY_DRAWS, ids=_id)
def test_editing_returned_arrays_leaves_backward_unchanged(cls_draw):
    module, _, out, cache, dout = _start(cls_draw)
    dout_saved = copies(dout)
    first = module.backward(dout, cache)
    saved = copies(_results(first))
    _edit(_leaves(out) + _results(first), np.random.default_rng(1))
    dout = unflatten_like(dout, dout_saved)
    _same(saved, _results(module.backward(dout, cache)),
          f"{_id(cls_draw)}: backward after editing what forward and backward returned")


@pytest.mark.parametrize("cls_draw", BOUNDARY_DRAWS, ids=_id)
def test_editing_inputs_after_forward_leaves_backward_unchanged(cls_draw):
    module, inputs, out, cache, dout = _start(cls_draw)
    saved = copies(_results(module.backward(dout, cache)))
    _edit(_leaves(inputs), np.random.default_rng(2))
    _same(saved, _results(module.backward(dout, cache)),
          f"{_id(cls_draw)}: backward after editing forward's inputs")


@pytest.mark.parametrize("cls_name", sorted(BUILDERS))
def test_float32_inputs_into_a_float64_module_give_float64_only(cls_name):
    module, inputs, _, rng, _ = build(cls_name, 1, np.float64)
    out, cache = module.forward(*cast_tree(inputs, np.float32))
    dout = random_dout(out, rng, np.float32)
    arrays = [("output", a) for a in _leaves(out)]
    arrays += [("gradient", a) for a in _results(module.backward(dout, cache))]
    mixed = [(what, a.dtype) for what, a in arrays if a.dtype.kind == "f" and a.dtype != np.float64]
    assert not mixed, f"{cls_name}: float32 in a float64 module's results: {mixed}"
