"""Every fast twin (hrl_from_scratch/fast/) against its reference (rnn/): the same parameters, the
same inputs, and then every output, the final state and every gradient (inputs, initial state,
given indicators and every parameter) within 1e-12 relative to the reference's scale, at odd
shapes with batch, length and width 1 among them. tests/test_agent_fast_path.py does the same on
real agent rollouts."""

import copy
import itertools

import numpy as np
import pytest

from hrl_from_scratch.core.gradcheck import flatten, randomize_params, unflatten_like
from hrl_from_scratch.fast import FastLSTM, FastM3LSTM
from hrl_from_scratch.rnn.lstm import LSTM, LSTMState
from hrl_from_scratch.rnn.m3lstm import M3LSTM, M3Output, M3State


def assert_close(a, b, what):
    """Within 1e-12 of the reference, relative to the reference's scale (at least 1)."""
    assert a.shape == b.shape and a.dtype == b.dtype, f"{what}: {a.shape} {a.dtype}, " \
                                                      f"reference {b.shape} {b.dtype}"
    err = np.max(np.abs(a - b)) / max(1.0, np.max(np.abs(b)))
    assert err <= 1e-12, f"{what}: {err:.2e}"


def twins(cls_ref, cls_fast, *args, seed=0, **kwargs):
    """A randomised reference and its twin holding copies of the same parameters."""
    rng = np.random.default_rng(seed)
    ref = randomize_params(cls_ref(*args, rng, **kwargs), rng, 0.5)
    fast = cls_fast(*args, np.random.default_rng(0), **kwargs)
    assert set(fast.params) == set(ref.params)
    fast.params.update({k: v.copy() for k, v in ref.params.items()})
    return ref, fast, rng


def compare(ref, fast, inputs, rng, forward_kwargs=None, dout_mask=None):
    """Forward both, a random dout on every output (entries where dout_mask says False are None),
    backward both; every leaf of the outputs, dinputs and grads within 1e-12."""
    kw = forward_kwargs or {}
    out_r, cache_r = ref.forward(*inputs, **kw)
    out_f, cache_f = fast.forward(*inputs, **kw)
    for k, (a, b) in enumerate(zip(flatten(out_f), flatten(out_r), strict=True)):
        assert_close(a, b, f"output leaf {k}")
    leaves = flatten(out_r)
    mask = dout_mask or [True] * len(leaves)
    dout = unflatten_like(out_r, [rng.normal(size=a.shape) if m else None
                                  for a, m in zip(leaves, mask)])
    d_r, g_r = ref.backward(dout, cache_r)
    d_f, g_f = fast.backward(copy.deepcopy(dout), cache_f)
    assert set(g_f) == set(g_r) == set(ref.params)
    for name in g_r:
        assert_close(g_f[name], g_r[name], name)
    for k, (a, b) in enumerate(zip(flatten(d_f), flatten(d_r), strict=True)):
        assert (a is None) == (b is None), f"dinput leaf {k}"
        if b is not None:
            assert_close(a, b, f"dinput leaf {k}")
    return out_r, cache_r, cache_f


# ------------------------------------------------------------------------- LSTM
SHAPES = [(1, 1, 1, 1), (1, 3, 2, 1), (4, 1, 1, 3), (5, 2, 3, 4), (7, 5, 3, 8)]   # T, B, D, H


@pytest.mark.parametrize("T, B, D, H", SHAPES)
@pytest.mark.parametrize("peepholes", [False, True])
@pytest.mark.parametrize("truncate", [None, 2])
@pytest.mark.parametrize("given", [False, True])
def test_fast_lstm_equals_the_reference(T, B, D, H, peepholes, truncate, given):
    ref, fast, rng = twins(LSTM, FastLSTM, D, H, peepholes=peepholes)
    x = rng.normal(size=(T, B, D))
    state0 = LSTMState(rng.normal(size=(B, H)), rng.normal(size=(B, H))) if given else None
    compare(ref, fast, (x, state0), rng, {"truncate": truncate})


def test_fast_lstm_with_a_partial_dout():
    """dhs None, or dfinal None: the same gradients as the reference's."""
    ref, fast, rng = twins(LSTM, FastLSTM, 3, 4, peepholes=True)
    x = rng.normal(size=(6, 2, 3))
    state0 = LSTMState(rng.normal(size=(2, 4)), rng.normal(size=(2, 4)))
    dfinal = LSTMState(rng.normal(size=(2, 4)), rng.normal(size=(2, 4)))
    for dout in ((rng.normal(size=(6, 2, 4)), None), (None, dfinal)):
        (dx_r, ds_r), g_r = ref.backward(dout, ref.forward(x, state0)[1])
        (dx_f, ds_f), g_f = fast.backward(dout, fast.forward(x, state0)[1])
        for a, b in [(dx_f, dx_r), (ds_f.h, ds_r.h), (ds_f.m, ds_r.m)] + \
                [(g_f[k], g_r[k]) for k in g_r]:
            assert_close(a, b, "gradient")


def test_fast_lstm_in_float32_matches_the_float64_reference():
    ref, fast, rng = twins(LSTM, FastLSTM, 3, 4)
    x, dhs = rng.normal(size=(6, 2, 3)), rng.normal(size=(6, 2, 4))
    (hs_ref, _), c_ref = ref.forward(x)
    (dx_ref, _), g_ref = ref.backward((dhs, None), c_ref)
    fast32 = fast.astype(np.float32)
    (hs, _), c = fast32.forward(x.astype(np.float32))
    (dx, _), g = fast32.backward((dhs.astype(np.float32), None), c)
    assert hs.dtype == dx.dtype == np.float32 and all(v.dtype == np.float32 for v in g.values())
    np.testing.assert_allclose(hs, hs_ref, atol=1e-5)
    np.testing.assert_allclose(dx, dx_ref, atol=1e-4)
    for k in g_ref:
        np.testing.assert_allclose(g[k], g_ref[k], atol=1e-4)


# ------------------------------------------------------------------------- M3LSTM
def random_state(rng, B, hidden_sizes):
    return M3State(tuple(rng.normal(size=(B, H)) for H in hidden_sizes),
                   tuple(rng.normal(size=(B, H)) for H in hidden_sizes),
                   tuple(rng.uniform(size=(B, 1)) for _ in hidden_sizes))


M3_SHAPES = [(1, 1, 1, (1,)), (1, 2, 3, (4, 5)), (3, 1, 2, (1, 1, 1)), (7, 5, 3, (4, 5, 3)),
             (5, 3, 1, (6, 2))]                                            # T, B, D, hidden_sizes


@pytest.mark.parametrize("T, B, D, hidden_sizes", M3_SHAPES)
@pytest.mark.parametrize("gating, peepholes, top_indicator",
                         list(itertools.product(["soft", "discrete"], [False, True],
                                                [True, False])))
@pytest.mark.parametrize("given", ["none", "state0", "state0+z_given"])
def test_fast_m3lstm_equals_the_reference(T, B, D, hidden_sizes, gating, peepholes,
                                          top_indicator, given):
    """Forward (h, z, final state) and backward (dx, dstate0, dz_given, every gradient), with
    gradients on every output (h, z and the final state) and a slope other than 1."""
    ref, fast, rng = twins(M3LSTM, FastM3LSTM, D, hidden_sizes, gating=gating,
                           peepholes=peepholes, top_indicator=top_indicator)
    x = rng.normal(size=(T, B, D))
    state0 = random_state(rng, B, hidden_sizes) if given != "none" else None
    z_given = (tuple(rng.uniform(size=(T, B, 1)) for _ in hidden_sizes)
               if given == "state0+z_given" else None)
    _, cache_r, cache_f = compare(ref, fast, (x, state0), rng,
                                  {"slope": 1.7, "z_given": z_given})
    for t in range(T):
        for view, step in zip(cache_f["steps"][t], cache_r["steps"][t], strict=True):
            for name in ("zF", "zU", "zC"):
                assert_close(getattr(view, name), getattr(step, name), name)


def test_fast_m3lstm_with_a_partial_dout():
    ref, fast, rng = twins(M3LSTM, FastM3LSTM, 3, (4, 5), peepholes=True)
    x = rng.normal(size=(6, 2, 3))
    n = len(flatten(ref.forward(x)[0]))
    compare(ref, fast, (x, None), rng, dout_mask=[k == 1 for k in range(n)])


def test_fast_m3lstm_recorder_equals_its_forward_and_the_reference_recorder():
    """Stepping the twin's recorder gives its forward's cache (bit for bit the same gradients)
    and matches the reference's recorder within 1e-12."""
    ref, fast, rng = twins(M3LSTM, FastM3LSTM, 3, (4, 2), gating="discrete")
    x = rng.normal(size=(5, 2, 3))
    rec_r, rec_f = ref.recorder(2, 8, slope=1.3), fast.recorder(2, 8, slope=1.3)
    for x_t in x:
        for a, b in zip(flatten(rec_f.step(x_t)), flatten(rec_r.step(x_t)), strict=True):
            assert_close(a, b, "recorded step")
    out, cache = fast.forward(x, slope=1.3)
    dout = M3Output(tuple(rng.normal(size=h.shape) for h in out.h), None, None)
    (dx, _), g = fast.backward(dout, cache)
    (dx_rec, _), g_rec = fast.backward(dout, rec_f.cache())
    (dx_ref, _), g_ref = ref.backward(dout, rec_r.cache())
    assert np.array_equal(dx, dx_rec) and all(np.array_equal(g[k], g_rec[k]) for k in g)
    assert_close(dx_rec, dx_ref, "dx")
    for k in g_ref:
        assert_close(g_rec[k], g_ref[k], k)


def test_fast_m3lstm_discrete_indicators_are_binary_and_match_the_reference():
    ref, fast, rng = twins(M3LSTM, FastM3LSTM, 3, (4, 5), gating="discrete", seed=3)
    x = rng.normal(size=(7, 5, 3))
    for z, z_ref in zip(fast.forward(x)[0].z, ref.forward(x)[0].z):
        assert np.array_equal(z, z_ref) and set(np.unique(z)) <= {0.0, 1.0}


def test_fast_m3lstm_in_float32_matches_the_float64_reference():
    ref, fast, rng = twins(M3LSTM, FastM3LSTM, 3, (4, 5), peepholes=True, seed=1)
    x, dh = rng.normal(size=(7, 5, 3)), rng.normal(size=(7, 5, 5))
    out_r, c_r = ref.forward(x)
    (dx_ref, _), g_ref = ref.backward(M3Output((None, dh), None, None), c_r)
    fast32 = fast.astype(np.float32)
    out, c = fast32.forward(x.astype(np.float32))
    (dx, _), g = fast32.backward(M3Output((None, dh.astype(np.float32)), None, None), c)
    assert out.h[1].dtype == np.float32 and dx.dtype == np.float32
    np.testing.assert_allclose(out.h[1], out_r.h[1], atol=1e-5)
    np.testing.assert_allclose(dx, dx_ref, atol=1e-4)
    for name in g_ref:
        assert g[name].dtype == np.float32
        scale = max(1.0, np.abs(g_ref[name]).max())
        np.testing.assert_allclose(g[name], g_ref[name], atol=1e-4 * scale)


@pytest.mark.parametrize("steps_per_block", [1, 2, 3])
def test_factor_blocks_do_not_change_the_result(monkeypatch, steps_per_block):
    """backward's factors computed for blocks of 1, 2 or 3 steps (as at 128 units) equal the
    reference's gradients just as the whole-sequence block does."""
    from hrl_from_scratch.fast import m3lstm_backward

    B = 5
    ref, fast, rng = twins(M3LSTM, FastM3LSTM, 3, (4, 5), peepholes=True, seed=4)
    monkeypatch.setattr(m3lstm_backward, "FACTOR_BLOCK", steps_per_block * B * 5)
    compare(ref, fast, (rng.normal(size=(7, B, 3)), random_state(rng, B, (4, 5))), rng)


def test_twins_share_the_reference_api():
    """Subclasses with the reference's public methods and nothing more."""
    for ref, fast in ((LSTM, FastLSTM), (M3LSTM, FastM3LSTM)):
        assert issubclass(fast, ref)
        public = {n for n in dir(fast) if not n.startswith("_")}
        assert public == {n for n in dir(ref) if not n.startswith("_")}
