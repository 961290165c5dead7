"""Tests of the M3LSTM: operations of Eqs. (7)-(8), gating modes, API, equivalence with the LSTM."""

import copy

import numpy as np
import pytest

from hrl_from_scratch.core.functional import hard_sigmoid
from hrl_from_scratch.core.gradcheck import flatten, randomize_params, registered_cases
from hrl_from_scratch.fast.m3lstm import FastM3LSTM
from hrl_from_scratch.rnn import m3lstm_cases
from hrl_from_scratch.rnn.lstm import gate_slice
from hrl_from_scratch.rnn.m3lstm import M3LSTM, M3Output, M3State
from hrl_from_scratch.rnn.slope import SlopeSchedule, binarize, straight_through_backward


def make(L=2, H=4, D=3, gating="soft", top_indicator=True, peepholes=False, seed=0):
    rng = np.random.default_rng(seed)
    model = M3LSTM(D, (H,) * L, rng, gating=gating, top_indicator=top_indicator,
                   peepholes=peepholes)
    randomize_params(model, rng, 0.5)
    return model, rng


def test_cases_registered():
    names = registered_cases()
    for kind in ("soft_L2", "soft_L3_peep_notop", "discrete_frozen_L2", "straight_through",
                 "straight_through_L2"):
        assert f"m3lstm_{kind}" in names
    assert m3lstm_cases.EPS == 1e-4


def test_parameter_names_and_shapes():
    model = M3LSTM(3, (5, 4), np.random.default_rng(0), peepholes=True, top_indicator=False)
    p = model.params
    assert p["W1"].shape == (3, 21) and p["U1"].shape == (5, 21) and p["U_td1"].shape == (4, 21)
    assert p["W2"].shape == (5, 16) and p["U2"].shape == (4, 16) and "U_td2" not in p
    assert p["p_f1"].shape == (5,) and p["b2"].shape == (16,)
    assert np.all(p["b1"][gate_slice("f", 5)] == 1.0) and p["b1"][gate_slice("z", 5)] == 0.0
    assert np.all(p["b1"][gate_slice("i", 5)] == 0.0)
    assert gate_slice("z", 5) == slice(20, 21) and gate_slice("f", 5, through="o") == slice(0, 15)


@pytest.mark.parametrize("gating", ["soft", "discrete"])
def test_copy_step_is_bit_identical(gating):
    model, rng = make(L=2, gating=gating)
    model.params["b1"][gate_slice("z", 4)] = -1e3  # layer 1 never fires: z^1 = 0
    state = M3State(tuple(rng.normal(size=(3, 4)) for _ in range(2)),
                    tuple(rng.normal(size=(3, 4)) for _ in range(2)),
                    (np.ones((3, 1)), np.zeros((3, 1))))
    out, _ = model.forward(rng.normal(size=(1, 3, 3)), state)
    z, new = tuple(a[0] for a in out.z), out.final
    assert np.all(z[0] == 0.0)
    assert np.array_equal(new.h[1], state.h[1]) and np.array_equal(new.m[1], state.m[1])
    assert not np.allclose(new.h[0], state.h[0])  # layer 1 (z_prev = 1) flushed instead


def test_forward_copy_with_given_z():
    model, rng = make(L=2, gating="discrete")
    x = rng.normal(size=(6, 2, 3))
    z_given = (np.zeros((6, 2, 1)), np.zeros((6, 2, 1)))
    out, _ = model.forward(x, z_given=z_given)
    for t in range(1, 6):
        assert np.array_equal(out.h[1][t], out.h[1][0])
    assert np.all(out.h[1][0] == 0.0)  # from the zero state, layer 2 only ever copied zeros


@pytest.mark.parametrize("gating", ["soft", "discrete"])
def test_first_layer_never_copies(gating):
    model, rng = make(L=3, gating=gating)
    out, cache = model.forward(rng.normal(size=(8, 4, 3)))
    for step in cache["steps"]:
        assert np.all(step[0].zC == 0.0)
    assert np.all(np.abs(np.diff(out.h[0], axis=0)) > 0)


@pytest.mark.parametrize("gating", ["soft", "discrete"])
def test_top_layer_never_flushes_without_indicator(gating):
    model, rng = make(L=2, gating=gating, top_indicator=False)
    model.params["b1"][gate_slice("z", 4)] = 0.5
    out, cache = model.forward(rng.normal(size=(10, 4, 3)), model.initial_state(4))
    assert np.all(out.z[1] == 0.0) and model.params["b2"].shape == (16,)
    assert all(np.all(step[1].zF == 0.0) for step in cache["steps"])
    assert np.any(out.z[0] > 0)  # layer 1 did fire, so layer 2 did update


def test_top_indicator_flushes_top_layer():
    model, rng = make(L=2, gating="discrete")
    model.params["b2"][gate_slice("z", 4)] = 1e3
    _, cache = model.forward(rng.normal(size=(4, 2, 3)))
    assert all(np.all(step[1].zF == 1.0) for step in cache["steps"][1:])


def test_indicator_values_per_mode():
    rng = np.random.default_rng(1)
    x = rng.normal(size=(7, 3, 3))
    soft, _ = make(gating="soft", seed=4)
    disc = copy.deepcopy(soft)
    disc.gating = "discrete"
    out_s, cache_s = soft.forward(x, slope=2.0)
    out_d, _ = disc.forward(x, slope=2.0)
    s_z = np.stack([step[0].s_z for step in cache_s["steps"]])
    assert np.allclose(out_s.z[0], hard_sigmoid(s_z, 2.0), atol=0, rtol=0)
    assert set(np.unique(out_d.z[0])) <= {0.0, 1.0} and set(np.unique(out_d.z[1])) <= {0.0, 1.0}
    assert np.array_equal(binarize(np.array([0.2, 0.5, 0.51])), np.array([0.0, 0.0, 1.0]))


def test_straight_through_reaches_the_z_bias():
    """One step, one layer, a loss on z only: d b_z = sum dz * a/2 over rows inside |s_z| < 1/a."""
    model, rng = make(L=1, gating="discrete", seed=5)
    x = rng.normal(size=(1, 6, 3))
    _out, cache = model.forward(x, slope=1.5)
    dz = rng.normal(size=(1, 6, 1))
    dout = M3Output(h=None, z=(dz,), final=None)
    _, grads = model.backward(dout, cache)
    s_z = cache["steps"][0][0].s_z
    expect = np.sum(straight_through_backward(dz[0], s_z, 1.5))
    assert np.isclose(grads["b1"][gate_slice("z", 4)][0], expect, rtol=1e-12, atol=0)
    assert 0 < np.sum(np.abs(1.5 * s_z) < 1) < 6  # both sides of the kink are exercised


def test_straight_through_check_catches_a_wrong_estimator(monkeypatch):
    """The model-level check fails when backward drops the hard sigmoid's factor (plain identity):
    so it really tests the definition, not just that the code runs."""
    from hrl_from_scratch.rnn import m3lstm_step
    monkeypatch.setattr(m3lstm_step, "straight_through_backward", lambda dz, s_z, a: dz)
    rows = m3lstm_cases.straight_through_model_case("st_identity", 2, False, True)
    assert not all(r.passed for r in rows)


def test_surrogate_forward_equals_the_discrete_forward():
    model, rng = make(L=2, gating="discrete", seed=3)
    x = rng.normal(size=(5, 2, 3))
    sur = m3lstm_cases.Surrogate(model)
    out0, _ = sur.forward(x, model.initial_state(2))      # records the offsets
    out1, _ = sur.forward(x, model.initial_state(2))      # replays them
    assert all(np.allclose(a, b, rtol=0, atol=1e-15) for a, b in zip(flatten(out0), flatten(out1)))
    assert set(np.unique(out0.z[0])) <= {0.0, 1.0}


def test_recorder_matches_forward_exactly():
    """The recorder runs the same layer-step functions as forward: bit-identical, and its cache
    gives backward the same gradients bit for bit. The fast twin (fast/m3lstm.py) sums in another
    order: within 1e-12, the same indicators."""
    model, rng = make(L=3, gating="discrete", peepholes=True)
    fast = FastM3LSTM(3, (4,) * 3, np.random.default_rng(0), gating="discrete", peepholes=True)
    fast.params.update({k: v.copy() for k, v in model.params.items()})
    x = rng.normal(size=(6, 2, 3))
    ref, cache = model.forward(x, slope=1.7)
    out, _ = fast.forward(x, slope=1.7)
    rec = model.recorder(2, 6, slope=1.7)
    for t in range(6):
        h, z = rec.step(x[t])
        for k in range(3):
            assert np.array_equal(h[k], ref.h[k][t]) and np.array_equal(z[k], ref.z[k][t])
            np.testing.assert_allclose(h[k], out.h[k][t], rtol=0, atol=1e-12)
            assert np.array_equal(z[k], out.z[k][t])
    dout = M3Output(tuple(rng.normal(size=a.shape) for a in ref.h), None, None)
    g_ref, g_rec = model.backward(dout, cache)[1], model.backward(dout, rec.cache())[1]
    assert all(np.array_equal(g_ref[k], g_rec[k]) for k in g_ref)


def test_concat_and_split():
    model = M3LSTM(2, (3, 5, 2), np.random.default_rng(0))
    h = tuple(np.random.default_rng(k).normal(size=(4, 2, n)) for k, n in enumerate((3, 5, 2)))
    feat = model.concat_h(h)
    assert feat.shape == (4, 2, 10)
    assert all(np.array_equal(a, b) for a, b in zip(model.split_h(feat), h))


def test_none_gradients_mean_zero_and_inputs_untouched():
    model, rng = make(L=2)
    x = rng.normal(size=(5, 2, 3))
    out, cache = model.forward(x)
    dh = tuple(rng.normal(size=a.shape) for a in out.h)
    full = M3Output(dh, tuple(np.zeros_like(z) for z in out.z),
                    M3State(*(tuple(np.zeros_like(a) for a in part) for part in out.final)))
    before = copy.deepcopy(full)
    (dx1, _ds1), g1 = model.backward(full, cache)
    (dx2, _ds2), g2 = model.backward(M3Output(dh, None, None), cache)
    assert np.array_equal(dx1, dx2) and all(np.array_equal(g1[k], g2[k]) for k in g1)
    assert all(np.array_equal(a, b) for a, b in zip(flatten(full), flatten(before)))


def test_same_seed_same_model():
    a = M3LSTM(3, (4, 4), np.random.default_rng(7))
    b = M3LSTM(3, (4, 4), np.random.default_rng(7))
    assert all(np.array_equal(a.params[k], b.params[k]) for k in a.params)


def test_slope_schedule():
    s = SlopeSchedule(a_max=5.0, rate=0.04)
    assert s(0) == 1.0 and np.isclose(s(50), 3.0) and s(1000) == 5.0
    with pytest.raises(ValueError, match="a_max"):
        SlopeSchedule(a_max=0.5)


@pytest.mark.parametrize("kwargs, arg", [
    ({"hidden_sizes": ()}, "hidden_sizes"), ({"hidden_sizes": (4, 0)}, "hidden_sizes"),
    ({"slope": 0.0}, "slope"), ({"slope": -1.0}, "slope"), ({"gating": "hard"}, "gating"),
    ({"input_size": 0}, "input_size"), ({"rng": 3}, "rng"),
])
def test_bad_constructor_arguments(kwargs, arg):
    args = {"input_size": 3, "hidden_sizes": (4, 4), "rng": np.random.default_rng(0)}
    args.update(kwargs)
    with pytest.raises(ValueError, match=arg):
        M3LSTM(**args)


def test_bad_forward_inputs():
    model, rng = make(L=2)
    with pytest.raises(ValueError, match="x"):
        model.forward(rng.normal(size=(5, 2, 4)))
    with pytest.raises(ValueError, match="x"):
        model.forward(rng.normal(size=(5, 3)))
    with pytest.raises(ValueError, match=r"state0.h\[1\]"):
        s = model.initial_state(2)
        model.forward(rng.normal(size=(5, 2, 3)), s._replace(h=(s.h[0], np.zeros((2, 3)))))
    with pytest.raises(ValueError, match="state0"):
        model.forward(rng.normal(size=(5, 2, 3)), model.initial_state(3))
    with pytest.raises(ValueError, match="slope"):
        model.forward(rng.normal(size=(5, 2, 3)), slope=0.0)
    with pytest.raises(ValueError, match="z_given"):
        model.forward(rng.normal(size=(5, 2, 3)), z_given=(np.zeros((5, 2, 1)),))
    with pytest.raises(ValueError, match="x"):
        model.forward(rng.normal(size=(1, 2, 2)), model.initial_state(2))


def test_update_everywhere_equals_plain_lstm():
    """A 1-layer M3LSTM that always updates (z^0 = 1, z^1 = 0) is the LSTM, values and grads."""
    lstm_mod = pytest.importorskip("hrl_from_scratch.rnn.lstm")
    rng = np.random.default_rng(11)
    D, H, T, B = 3, 4, 6, 2
    for peepholes in (False, True):
        for top in (False, True):
            m3 = M3LSTM(D, (H,), rng, top_indicator=top, peepholes=peepholes)
            randomize_params(m3, rng, 0.5)
            lstm = lstm_mod.LSTM(D, H, rng, peepholes=peepholes)
            for k in lstm.params:
                lstm.params[k][...] = m3.params[f"{k}1"][..., :4 * H] if k in "WUb" \
                    else m3.params[f"{k}1"]
            x = rng.normal(size=(T, B, D))
            z_given = (np.zeros((T, B, 1)),) if top else None
            out, c3 = m3.forward(x, z_given=z_given)
            (hs, final), cl = lstm.forward(x)
            assert np.allclose(out.h[0], hs, rtol=1e-13, atol=1e-14)
            assert np.allclose(out.final.m[0], final.m, rtol=1e-13, atol=1e-14)
            dh = rng.normal(size=hs.shape)
            (dx3, _, *_), g3 = m3.backward(M3Output((dh,), None, None), c3)
            (dxl, _), gl = lstm.backward((dh, None), cl)
            assert np.allclose(dx3, dxl, rtol=1e-12, atol=1e-14)
            for k in gl:
                g = g3[f"{k}1"][..., :4 * H] if k in "WUb" else g3[f"{k}1"]
                assert np.allclose(g, gl[k], rtol=1e-12, atol=1e-14), k


@pytest.mark.parametrize("cls", [M3LSTM, FastM3LSTM])
@pytest.mark.parametrize("T", [1, 3])
def test_no_returned_array_shares_memory_with_an_input(cls, T):
    """Outputs and final state are the module's own arrays at every T (at T = 1 with z_given,
    out.final.z[k] is not a view of the caller's z_given[k])."""
    rng = np.random.default_rng(5)
    model = cls(3, (4, 2), rng, gating="discrete")
    x = rng.normal(size=(T, 2, 3))
    state0 = m3lstm_cases.random_state(rng, 2, H=4, batch=2)
    state0 = state0._replace(h=(state0.h[0], state0.h[1][:, :2]), m=(state0.m[0],
                                                                      state0.m[1][:, :2]))
    z_given = tuple(rng.integers(0, 2, size=(T, 2, 1)).astype(float) for _ in range(2))
    out, _ = model.forward(x, state0, z_given=z_given)
    for a in flatten(out):
        for b in [x, *flatten(state0), *z_given]:
            assert not np.shares_memory(a, b)
