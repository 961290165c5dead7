"""The M3LSTM's sequence fast path (rnn/m3lstm_sequence.py, used by M3LSTM.forward/backward)
against the loop over the layer-step functions (M3LSTM.forward_reference/backward_reference)."""

import copy

import numpy as np
import pytest

from hrl_from_scratch.core.gradcheck import randomize_params
from hrl_from_scratch.rnn.m3lstm import M3LSTM, M3Output, M3State

T, B, D = 7, 5, 3


def make(hidden_sizes, gating, peepholes, top_indicator, seed=0):
    rng = np.random.default_rng(seed)
    net = M3LSTM(D, hidden_sizes, rng, gating=gating, peepholes=peepholes,
                 top_indicator=top_indicator)
    return randomize_params(net, rng, 0.5), rng


def random_state(rng, hidden_sizes):
    return M3State(tuple(rng.normal(size=(B, H)) for H in hidden_sizes),
                   tuple(rng.normal(size=(B, H)) for H in hidden_sizes),
                   tuple(rng.uniform(size=(B, 1)) for _ in hidden_sizes))


def flat_outputs(out):
    return list(out.h) + list(out.z) + [a for part in out.final for a in part]


def assert_close(a, b, what):
    """Within 1e-12 of the reference, relative to the reference's scale (at least 1)."""
    err = np.max(np.abs(a - b)) / max(1.0, np.max(np.abs(b)))
    assert err <= 1e-12, f"{what}: {err:.2e}"


@pytest.mark.parametrize("gating", ["soft", "discrete"])
@pytest.mark.parametrize("peepholes", [False, True])
@pytest.mark.parametrize("top_indicator", [True, False])
@pytest.mark.parametrize("hidden_sizes", [(4,), (4, 5), (4, 5, 3)])
@pytest.mark.parametrize("given", ["none", "state0", "state0+z_given"])
def test_fast_path_equals_the_step_loop(gating, peepholes, top_indicator, hidden_sizes, given):
    """Forward (h, z, final state) and backward (dx, dstate0, dz_given, every gradient), with
    gradients on every output (h, z and the final state) and a slope other than 1."""
    net, rng = make(hidden_sizes, gating, peepholes, top_indicator)
    x = rng.normal(size=(T, B, D))
    state0 = random_state(rng, hidden_sizes) if given != "none" else None
    z_given = (tuple(rng.uniform(size=(T, B, 1)) for _ in hidden_sizes)
               if given == "state0+z_given" else None)
    out, cache = net.forward(x, state0, 1.7, z_given)
    ref, cache_ref = net.forward_reference(x, state0, 1.7, z_given)
    for k, (a, b) in enumerate(zip(flat_outputs(out), flat_outputs(ref))):
        assert_close(a, b, f"output {k}")
    for t in range(T):
        for view, step in zip(cache["steps"][t], cache_ref["steps"][t]):
            for name in ("zF", "zU", "zC"):
                assert_close(getattr(view, name), getattr(step, name), name)
    dout = M3Output(tuple(rng.normal(size=h.shape) for h in out.h),
                    tuple(rng.normal(size=z.shape) for z in out.z),
                    M3State(*(tuple(rng.normal(size=a.shape) for a in part)
                              for part in out.final)))
    dinputs, grads = net.backward(dout, cache)
    dinputs_ref, grads_ref = net.backward_reference(dout, cache_ref)
    assert set(grads) == set(grads_ref) == set(net.params)
    for name in grads_ref:
        assert grads[name].shape == net.params[name].shape
        assert_close(grads[name], grads_ref[name], name)
    assert len(dinputs) == len(dinputs_ref)
    assert_close(dinputs[0], dinputs_ref[0], "dx")
    for field, a_part, b_part in zip("hmz", dinputs[1], dinputs_ref[1]):
        for a, b in zip(a_part, b_part):
            assert_close(a, b, f"dstate0.{field}")
    if z_given is not None:
        for a, b in zip(dinputs[2], dinputs_ref[2]):
            assert_close(a, b, "dz_given")


def test_discrete_indicators_are_binary_and_match_the_reference():
    net, rng = make((4, 5), "discrete", False, True, seed=3)
    x = rng.normal(size=(T, B, D))
    out, _ = net.forward(x)
    ref, _ = net.forward_reference(x)
    for z, z_ref in zip(out.z, ref.z):
        assert np.array_equal(z, z_ref) and set(np.unique(z)) <= {0.0, 1.0}


def test_partial_dout_and_float32():
    """None entries in dout, and a float32 net, checked against the float64 reference."""
    net, rng = make((4, 5), "soft", True, True, seed=1)
    x = rng.normal(size=(T, B, D))
    dh = rng.normal(size=(T, B, 5))
    dout = M3Output((None, dh), None, None)
    ref, c_ref = net.forward_reference(x)
    (dx_ref, _), g_ref = net.backward_reference(dout, c_ref)
    net32 = copy.deepcopy(net).astype(np.float32)
    out, c = net32.forward(x.astype(np.float32))
    (dx, _), g = net32.backward(M3Output((None, dh.astype(np.float32)), None, None), c)
    assert out.h[1].dtype == np.float32 and dx.dtype == np.float32
    np.testing.assert_allclose(out.h[1], ref.h[1], atol=1e-5)
    np.testing.assert_allclose(dx, dx_ref, atol=1e-4)
    for name in g_ref:
        assert g[name].dtype == np.float32
        scale = max(1.0, np.abs(g_ref[name]).max())
        np.testing.assert_allclose(g[name], g_ref[name], atol=1e-4 * scale)


def test_backward_does_not_write_into_its_arguments():
    net, rng = make((4, 5), "soft", True, True, seed=2)
    out, cache = net.forward(rng.normal(size=(T, B, D)), random_state(rng, (4, 5)))
    dout = M3Output(tuple(rng.normal(size=h.shape) for h in out.h), None,
                    M3State(*(tuple(rng.normal(size=a.shape) for a in part)
                              for part in out.final)))
    before = copy.deepcopy((dout, cache))
    net.backward(dout, cache)
    net.backward(dout, cache)    # a second backward over the same cache gives the same result
    for a, b in zip(dout.h + dout.final.h + dout.final.m + dout.final.z,
                    before[0].h + before[0].final.h + before[0].final.m + before[0].final.z):
        assert np.array_equal(a, b)
    for ly, ly_b in zip(cache["layers"], before[1]["layers"]):
        for name in ("R", "Y", "M", "TM", "IG", "Z", "ZU", "ZC"):
            assert np.array_equal(getattr(ly, name), getattr(ly_b, name), equal_nan=True)


@pytest.mark.parametrize("steps_per_block", [1, 2, 3])
def test_factor_blocks_do_not_change_the_result(monkeypatch, steps_per_block):
    """backward's factors computed for blocks of 1, 2 or 3 steps (as at 128 units) equal the
    step loop's gradients just as the whole-sequence block does."""
    from hrl_from_scratch.rnn import m3lstm_sequence
    net, rng = make((4, 5), "soft", True, True, seed=4)
    monkeypatch.setattr(m3lstm_sequence, "FACTOR_BLOCK", steps_per_block * B * 5)
    x = rng.normal(size=(T, B, D))
    state0 = random_state(rng, (4, 5))
    out, cache = net.forward(x, state0)
    ref, cache_ref = net.forward_reference(x, state0)
    dout = M3Output(tuple(rng.normal(size=h.shape) for h in out.h),
                    tuple(rng.normal(size=z.shape) for z in out.z), None)
    (dx, ds0), grads = net.backward(dout, cache)
    (dx_ref, ds0_ref), grads_ref = net.backward_reference(dout, cache_ref)
    assert_close(dx, dx_ref, "dx")
    for name in grads_ref:
        assert_close(grads[name], grads_ref[name], name)
    for a_part, b_part in zip(ds0, ds0_ref):
        for a, b in zip(a_part, b_part):
            assert_close(a, b, "dstate0")
