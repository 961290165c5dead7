"""The MDLSTM's fast twins (fast/mdlstm.py) against the readable reference (rnn/mdlstm.py): the
same parameters and inputs, then every output, the final state and every gradient (parameters,
input, initial state) within 1e-12 relative to the reference's scale, at odd shapes: grids
1 x 1, 1 x C and R x 1, batch and width 1, one sublayer and four, with and without time."""

import numpy as np
import pytest
from test_fast import assert_close, compare, twins

from hrl_from_scratch.fast import FastMDLSTM2D, FastMDLSTMSequence
from hrl_from_scratch.rnn.lstm import LSTMState
from hrl_from_scratch.rnn.mdlstm import DIRECTIONS, MDLSTM2D, MDLSTMSequence

GRIDS = [(1, 1), (1, 4), (3, 1), (3, 4)]
SHAPES = [(1, 1, 1), (2, 3, 2), (3, 2, 1)]                                  # B, D, H
DIRS = [("tl",), ("br",), ("tr", "bl"), tuple(DIRECTIONS)]


def _state(rng, nd, B, grid, H):
    return LSTMState(rng.normal(size=(nd, B) + grid + (H,)), rng.normal(size=(nd, B) + grid + (H,)))


@pytest.mark.parametrize("grid", GRIDS)
@pytest.mark.parametrize("B, D, H", SHAPES)
@pytest.mark.parametrize("directions", DIRS, ids="-".join)
@pytest.mark.parametrize("temporal, given", [(False, False), (True, False), (True, True)])
def test_fast_mdlstm2d_equals_the_reference(grid, B, D, H, directions, temporal, given):
    ref, fast, rng = twins(MDLSTM2D, FastMDLSTM2D, D, H, grid, directions=directions,
                           temporal=temporal)
    inputs = (rng.normal(size=(B,) + grid + (D,)),)
    if given:
        inputs += (_state(rng, len(directions), B, grid, H),)
    compare(ref, fast, inputs, rng)


@pytest.mark.parametrize("which", ["dy only", "dstate only"])
def test_fast_mdlstm2d_with_a_partial_dout(which):
    ref, fast, rng = twins(MDLSTM2D, FastMDLSTM2D, 2, 3, (2, 3), temporal=True, seed=3)
    inputs = (rng.normal(size=(2, 2, 3, 2)), _state(rng, 4, 2, (2, 3), 3))
    (_, cache_r), (_, cache_f) = ref.forward(*inputs), fast.forward(*inputs)
    dy, dstate = rng.normal(size=(2, 2, 3, 3)), _state(rng, 4, 2, (2, 3), 3)
    dout = (dy, None) if which == "dy only" else (None, dstate)
    ((dx_r, dp_r), g_r), ((dx_f, dp_f), g_f) = ref.backward(dout, cache_r), \
        fast.backward(dout, cache_f)
    for name in g_r:
        assert_close(g_f[name], g_r[name], name)
    for a, b, what in ((dx_f, dx_r, "dx"), (dp_f.h, dp_r.h, "dh0"), (dp_f.m, dp_r.m, "dm0")):
        assert_close(a, b, what)


@pytest.mark.parametrize("grid", GRIDS)
@pytest.mark.parametrize("T, B, D, H", [(1, 1, 1, 1), (4, 2, 3, 2), (3, 1, 2, 1)])
@pytest.mark.parametrize("shared", [True, False])
@pytest.mark.parametrize("given", [False, True])
@pytest.mark.parametrize("directions", [("bl",), tuple(DIRECTIONS)], ids="-".join)
def test_fast_mdlstm_sequence_equals_the_reference(grid, T, B, D, H, shared, given, directions):
    ref, fast, rng = twins(MDLSTMSequence, FastMDLSTMSequence, D, H, grid, directions=directions)
    x = rng.normal(size=(T, B, D) if shared else (T, B) + grid + (D,))
    inputs = (x, _state(rng, len(directions), B, grid, H)) if given else (x,)
    compare(ref, fast, inputs, rng)


def test_fast_mdlstm_sequence_states_match_the_reference():
    ref, fast, rng = twins(MDLSTMSequence, FastMDLSTMSequence, 2, 2, (2, 3), seed=5)
    x = rng.normal(size=(3, 2, 2))
    (_, cache_r), (_, cache_f) = (m.forward(x, return_states=True) for m in (ref, fast))
    for s_r, s_f in zip(cache_r[3], cache_f[3], strict=True):
        np.testing.assert_allclose(s_f.h, s_r.h, rtol=0, atol=1e-12)
        np.testing.assert_allclose(s_f.m, s_r.m, rtol=0, atol=1e-12)


def test_fast_mdlstm_in_float32_matches_the_float64_reference():
    ref, fast, rng = twins(MDLSTMSequence, FastMDLSTMSequence, 2, 2, (2, 2), seed=6)
    fast.astype(np.float32)
    x = rng.normal(size=(4, 2, 2))
    (ys_r, _), _ = ref.forward(x)
    (ys_f, _), _ = fast.forward(x.astype(np.float32))
    assert ys_f.dtype == np.float32
    np.testing.assert_allclose(ys_f, ys_r, rtol=0, atol=1e-5)


def test_mdlstm_twins_share_the_reference_api():
    """Subclasses with the reference's public methods and nothing more."""
    for ref, fast in ((MDLSTM2D, FastMDLSTM2D), (MDLSTMSequence, FastMDLSTMSequence)):
        assert issubclass(fast, ref)
        public = {n for n in dir(fast) if not n.startswith("_")}
        assert public == {n for n in dir(ref) if not n.startswith("_")}
