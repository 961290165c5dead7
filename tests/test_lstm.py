import numpy as np
import pytest

from hrl_from_scratch.core.gradcheck import randomize_params
from hrl_from_scratch.rnn import (
    GATES,
    LSTM,
    RNN,
    BidirectionalLSTM,
    LSTMCell,
    LSTMState,
    StackedLSTM,
    gate_slice,
)

B, D, H, T = 3, 4, 5, 7


def _lstm(seed=0, peepholes=False):
    rng = np.random.default_rng(seed)
    return randomize_params(LSTM(D, H, rng, peepholes=peepholes), rng), rng


def test_gate_order_and_parameter_shapes():
    layer = LSTM(D, H, np.random.default_rng(0), peepholes=True)
    assert GATES == ("f", "i", "o", "g")
    p = layer.params
    assert p["W"].shape == (D, 4 * H) and p["U"].shape == (H, 4 * H) and p["b"].shape == (4 * H,)
    assert all(p[k].shape == (H,) for k in ("p_f", "p_i", "p_o"))
    np.testing.assert_array_equal(p["b"][gate_slice("f", H)], 1.0)
    assert not p["b"][gate_slice("i", H).start:].any()


def test_forget_gate_slice_drives_the_cell_carry():
    """With f saturated open and i shut, the cell is carried unchanged: the slice really is f."""
    cell = LSTMCell(D, H, np.random.default_rng(0))
    cell.params["W"][:] = 0.0
    cell.params["U"][:] = 0.0
    cell.params["b"][:] = 0.0
    cell.params["b"][gate_slice("f", H)] = 50.0
    cell.params["b"][gate_slice("i", H)] = -50.0
    m = np.random.default_rng(1).normal(size=(B, H))
    state, _ = cell.forward(np.ones((B, D)), LSTMState(np.zeros((B, H)), m))
    np.testing.assert_allclose(state.m, m, atol=1e-20)


def test_sequence_equals_loop_of_cell_steps():
    """LSTM is the loop of LSTMCell steps (rnn/sequence.py): bit for bit the cell's module form.
    Its fast twin is held to it in tests/test_fast.py."""
    layer, rng = _lstm(1, peepholes=True)
    x = rng.normal(size=(T, B, D))
    (hs, final), _ = layer.forward(x)
    state = layer.cell.zero_state(B)
    for t in range(T):
        state, _ = layer.cell.forward(x[t], state)
        assert np.array_equal(hs[t], state.h)
    assert np.array_equal(final.m, state.m)


def test_final_state_chains_into_the_next_chunk():
    layer, rng = _lstm(2)
    x = rng.normal(size=(T, B, D))
    (hs, final), _ = layer.forward(x)
    (h1, s1), _ = layer.forward(x[:3])
    (h2, s2), _ = layer.forward(x[3:], s1)
    np.testing.assert_allclose(np.concatenate([h1, h2]), hs, atol=1e-14)
    np.testing.assert_allclose(s2.m, final.m, atol=1e-14)


def test_truncated_bptt_equals_detached_chunks():
    layer, rng = _lstm(3)
    x, dhs = rng.normal(size=(T, B, D)), rng.normal(size=(T, B, H))
    (_, _), cache = layer.forward(x, truncate=3)
    (dx, _), grads = layer.backward((dhs, None), cache)
    state, total = None, {k: 0.0 for k in layer.params}
    dx_chunks = []
    for a in range(0, T, 3):
        (_, state), c = layer.forward(x[a:a + 3], state)
        (dxc, _), g = layer.backward((dhs[a:a + 3], None), c)
        dx_chunks.append(dxc)
        total = {k: total[k] + g[k] for k in total}
    np.testing.assert_allclose(dx, np.concatenate(dx_chunks), atol=1e-12)
    for k in grads:
        np.testing.assert_allclose(grads[k], total[k], atol=1e-12)
    (_, _), full = layer.forward(x)
    (dx_full, _), _ = layer.backward((dhs, None), full)
    assert not np.allclose(dx_full, dx)
    (_, _), long = layer.forward(x, truncate=T)
    np.testing.assert_array_equal(layer.backward((dhs, None), long)[0][0], dx_full)


def test_backward_does_not_write_into_its_arguments():
    layer, rng = _lstm(4, peepholes=True)
    x = rng.normal(size=(T, B, D))
    (hs, _), cache = layer.forward(x)
    dhs = rng.normal(size=hs.shape)
    dfin = LSTMState(rng.normal(size=(B, H)), rng.normal(size=(B, H)))
    copies = (dhs.copy(), dfin.h.copy(), dfin.m.copy())
    a = layer.backward((dhs, dfin), cache)
    b = layer.backward((dhs, dfin), cache)
    np.testing.assert_array_equal(dhs, copies[0])
    np.testing.assert_array_equal(dfin.m, copies[2])
    for k in a[1]:
        np.testing.assert_array_equal(a[1][k], b[1][k])


def test_no_state0_gives_no_state0_gradient():
    layer, rng = _lstm(5)
    (hs, _), cache = layer.forward(rng.normal(size=(T, B, D)))
    (dx, dstate0), _ = layer.backward((np.ones_like(hs), None), cache)
    assert dstate0 is None and dx.shape == (T, B, D)


def test_bidirectional_backward_half_reads_the_future():
    rng = np.random.default_rng(6)
    layer = BidirectionalLSTM(D, H, rng)
    x = rng.normal(size=(T, B, D))
    (hs, _), _ = layer.forward(x)
    x2 = x.copy()
    x2[-1] += 1.0
    (hs2, _), _ = layer.forward(x2)
    np.testing.assert_array_equal(hs[0, :, :H], hs2[0, :, :H])
    assert not np.allclose(hs[0, :, H:], hs2[0, :, H:])


def test_stacked_shapes():
    rng = np.random.default_rng(7)
    layer = StackedLSTM(D, (6, 2), rng)
    (hs, finals), _ = layer.forward(rng.normal(size=(T, B, D)))
    assert hs.shape == (T, B, 2) and finals[0].h.shape == (B, 6)


@pytest.mark.parametrize("make, arg", [
    (lambda L: L.forward(np.zeros((T, D))), "x"),
    (lambda L: L.forward(np.zeros((T, B, D + 1))), "x"),
    (lambda L: L.forward(np.zeros((T, B, D)), LSTMState(np.zeros((B, H)), np.zeros((B, H + 1)))),
     "state0.m"),
    (lambda L: L.forward(np.zeros((T, B, D)), truncate=0), "truncate"),
    (lambda L: L.cell.forward(np.zeros((B, D)), (np.zeros((B, H)),)), "state"),
])
def test_bad_input_names_the_argument(make, arg):
    layer = LSTM(D, H, np.random.default_rng(0))
    with pytest.raises(ValueError, match=arg):
        make(layer)


@pytest.mark.parametrize("kwargs, arg", [(dict(input_size=0), "input_size"),
                                         (dict(hidden_size=0), "hidden_size")])
def test_bad_constructor_names_the_argument(kwargs, arg):
    args = dict(input_size=D, hidden_size=H, rng=np.random.default_rng(0)) | kwargs
    with pytest.raises(ValueError, match=arg):
        LSTM(**args)
    with pytest.raises(ValueError, match=arg):
        RNN(**args)
