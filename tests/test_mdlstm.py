import numpy as np
import pytest

from hrl_from_scratch.core.gradcheck import randomize_params
from hrl_from_scratch.fast import FastMDLSTM2D
from hrl_from_scratch.rnn import (
    LSTM,
    MDLSTM2D,
    LSTMState,
    MDLSTMCell,
    MDLSTMSequence,
    gate_slice,
)
from hrl_from_scratch.rnn.mdlstm import (
    anti_diagonals,
    predecessor_counts,
    predecessors,
    sweep_order,
)

B, D, H = 2, 3, 2


@pytest.mark.parametrize("grid", [(3, 4), (4, 3), (1, 5), (4, 4)])
@pytest.mark.parametrize("temporal", [False, True])
def test_vectorised_sweep_equals_loop_reference_exactly(grid, temporal):
    """The forward of the anti-diagonal twin gives the reference loop's bits (the same products
    per cell; only backward sums in another order, tests/test_fast_mdlstm.py)."""
    rng = np.random.default_rng(grid[0] * 10 + grid[1])
    ref = randomize_params(MDLSTM2D(D, H, grid, rng, temporal=temporal), rng)
    layer = FastMDLSTM2D(D, H, grid, rng, temporal=temporal)
    layer.params = {k: v.copy() for k, v in ref.params.items()}
    x = rng.normal(size=(B,) + grid + (D,))
    prev = None
    if temporal:
        shape = (4, B) + grid + (H,)
        prev = LSTMState(rng.normal(size=shape), rng.normal(size=shape))
    (y, state), _ = layer.forward(x, prev)
    (y_ref, state_ref), _ = ref.forward(x, prev)
    np.testing.assert_array_equal(y, y_ref)
    np.testing.assert_array_equal(state.h, state_ref.h)
    np.testing.assert_array_equal(state.m, state_ref.m)


def test_anti_diagonals_cover_the_grid_once_in_causal_order():
    R, C = 3, 4
    seen = np.zeros((R, C), int)
    for k, (rs, cs) in enumerate(anti_diagonals(R, C)):
        assert np.all(rs + cs == k)
        seen[rs, cs] += 1
    assert np.all(seen == 1)
    np.testing.assert_array_equal(predecessor_counts(2, 2, False), [[1, 1], [1, 2]])


@pytest.mark.parametrize("direction", ["tl", "tr", "bl", "br"])
def test_sweep_order_visits_every_cell_once_after_its_predecessors(direction):
    R, C = 3, 4
    order = sweep_order(R, C, direction)
    assert sorted(order) == [(r, c) for r in range(R) for c in range(C)]
    place = {cell: n for n, cell in enumerate(order)}
    start = order[0]
    assert all(p is None for p in predecessors(*start, R, C, direction).values())
    for cell in order:
        for pos in predecessors(*cell, R, C, direction).values():
            if pos is not None:
                assert place[pos] < place[cell]
                assert abs(pos[0] - cell[0]) + abs(pos[1] - cell[1]) == 1


@pytest.mark.parametrize("direction, corner", [("tl", (0, 0)), ("tr", (0, 3)), ("bl", (2, 0)),
                                               ("br", (2, 3))])
def test_each_sublayer_sees_only_cells_behind_it(direction, corner):
    """Perturbing the input at the sweep's far corner changes only that cell's output; at the
    starting corner it changes every cell (each one lies downstream)."""
    rng = np.random.default_rng(1)
    layer = randomize_params(MDLSTM2D(D, H, (3, 4), rng, directions=(direction,)), rng)
    x = rng.normal(size=(B, 3, 4, D))
    (y, _), _ = layer.forward(x)
    far = (2 - corner[0], 3 - corner[1])
    for (r, c), n_changed in ((far, 1), (corner, 12)):
        x2 = x.copy()
        x2[:, r, c] += 1.0
        (y2, _), _ = layer.forward(x2)
        changed = np.abs(y2 - y).max(axis=(0, 3)) > 0
        assert changed.sum() == n_changed and changed[r, c]


def test_all_four_sublayers_give_every_cell_the_whole_grid():
    rng = np.random.default_rng(2)
    layer = randomize_params(MDLSTM2D(D, H, (3, 4), rng), rng)
    x = rng.normal(size=(B, 3, 4, D))
    (y, _), _ = layer.forward(x)
    for r, c in ((0, 0), (2, 3), (1, 2)):
        x2 = x.copy()
        x2[:, r, c] += 1.0
        (y2, _), _ = layer.forward(x2)
        assert np.all(np.abs(y2 - y).max(axis=(0, 3)) > 0)


def test_averaged_cell_keeps_the_cell_bounded_where_graves_grows():
    """Forget gates saturated open, i*g = 1 everywhere: a Graves cell's m counts the monotone
    paths to each cell (binomial, ~2^(r+c)); the averaged cell's m grows at most by 1 per step."""
    rng = np.random.default_rng(3)
    R = C = 8
    layer = MDLSTM2D(1, 1, (R, C), rng, directions=("tl",))
    p = layer.params
    p["W"][:], p["U_up"][:], p["U_left"][:] = 0.0, 0.0, 0.0
    p["b"][:] = 30.0  # f_up, f_left, i, o -> 1, g -> 1
    (_, state), _ = layer.forward(np.zeros((1, R, C, 1)))
    assert state.m.max() <= R + C - 1 + 1e-9
    assert state.m[0, 0, -1, -1, 0] == pytest.approx(R + C - 1, rel=1e-9)


def test_a_one_by_T_chain_is_an_lstm():
    """On a 1 x C grid with one sublayer each cell has one predecessor (its left neighbour): the
    averaged cell is then exactly the 1-D LSTM with the same weights."""
    rng = np.random.default_rng(4)
    C = 6
    layer = randomize_params(MDLSTM2D(D, H, (1, C), rng, directions=("tl",)), rng)
    lstm = LSTM(D, H, rng)
    p, cell = layer.params, layer.cell
    cols = [cell.gate_slice(g) for g in ("f_left", "i", "o", "g")]
    lstm.params["W"] = np.concatenate([p["W"][0][:, s] for s in cols], axis=1)
    lstm.params["U"] = np.concatenate([p["U_left"][0][:, s] for s in cols], axis=1)
    lstm.params["b"] = np.concatenate([p["b"][0][s] for s in cols])
    x = rng.normal(size=(B, 1, C, D))
    (y, _), _ = layer.forward(x)
    (hs, _), _ = lstm.forward(np.transpose(x[:, 0], (1, 0, 2)))
    np.testing.assert_allclose(y[:, 0], np.transpose(hs, (1, 0, 2)), atol=1e-14)
    assert gate_slice("f", H) == slice(0, H)


def test_sequence_carries_state_across_steps_and_chunks():
    rng = np.random.default_rng(5)
    seq = randomize_params(MDLSTMSequence(D, H, (2, 3), rng), rng)
    x = rng.normal(size=(6, B, D))
    (ys, final), _ = seq.forward(x)
    (y1, s1), _ = seq.forward(x[:2])
    (y2, s2), _ = seq.forward(x[2:], s1)
    np.testing.assert_allclose(np.concatenate([y1, y2]), ys, atol=1e-14)
    np.testing.assert_allclose(s2.m, final.m, atol=1e-14)
    assert ys.shape == (6, B, 2 * 3 * H)


@pytest.mark.parametrize("with_state0", [False, True])
def test_shared_input_path_equals_the_per_cell_path(with_state0):
    """A (T, B, D) input takes the shared path (x W once per sublayer, dW and dx from the
    cell-summed gradient); the same input given per cell (T, B, R, C, D) takes the per-cell path.
    Both must agree in the outputs, the final state and every gradient (to 1e-12: the sums run
    in another order)."""
    rng = np.random.default_rng(6)
    R, C, T = 2, 3, 4
    seq = randomize_params(MDLSTMSequence(D, H, (R, C), rng), rng)
    x = rng.normal(size=(T, B, D))
    x_cells = np.ascontiguousarray(np.broadcast_to(x[:, :, None, None], (T, B, R, C, D)))
    shape = (4, B, R, C, H)
    state0 = (LSTMState(rng.normal(size=shape), rng.normal(size=shape)) if with_state0
              else None)
    dys = rng.normal(size=(T, B, R * C * H))
    dfinal = LSTMState(rng.normal(size=shape), rng.normal(size=shape))
    (ys, fin), c = seq.forward(x, state0)
    (ys_c, fin_c), c_c = seq.forward(x_cells, state0)
    (dx, ds0), g = seq.backward((dys, dfinal), c)
    (dx_c, ds0_c), g_c = seq.backward((dys, dfinal), c_c)
    assert dx.shape == x.shape and dx_c.shape == x_cells.shape
    pairs = [(ys, ys_c), (fin.h, fin_c.h), (fin.m, fin_c.m), (dx, dx_c.sum(axis=(2, 3)))]
    pairs += [(g[k], g_c[k]) for k in g_c]
    if with_state0:
        pairs += [(ds0.h, ds0_c.h), (ds0.m, ds0_c.m)]
    else:
        assert ds0 is None and ds0_c is None
    for a, b in pairs:
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-12)


@pytest.mark.parametrize("make, arg", [
    (lambda: MDLSTM2D(D, H, (0, 3), np.random.default_rng(0)), "grid rows"),
    (lambda: MDLSTM2D(D, H, (3, 0), np.random.default_rng(0)), "grid cols"),
    (lambda: MDLSTM2D(D, H, 3, np.random.default_rng(0)), "grid"),
    (lambda: MDLSTM2D(D, H, (2, 2), np.random.default_rng(0), directions=("up",)), "directions"),
    (lambda: MDLSTMCell(D, 0, np.random.default_rng(0)), "hidden_size"),
])
def test_bad_construction_names_the_argument(make, arg):
    with pytest.raises(ValueError, match=arg):
        make()


@pytest.mark.parametrize("call, arg", [
    (lambda L: L.forward(np.zeros((B, 3, 3, D))), "x"),
    (lambda L: L.forward(np.zeros((B, 2, 3))), "x"),
    (lambda L: L.forward(np.zeros((B, 2, 3, D)),
                         LSTMState(np.zeros((4, B, 2, 3, H)), np.zeros((4, B, 2, 3, H + 1)))),
     "state_prev.m"),
])
def test_bad_input_names_the_argument(call, arg):
    layer = MDLSTM2D(D, H, (2, 3), np.random.default_rng(0), temporal=True)
    with pytest.raises(ValueError, match=arg):
        call(layer)


def test_sequence_rejects_wrong_rank_and_state_shape():
    seq = MDLSTMSequence(D, H, (2, 2), np.random.default_rng(0))
    with pytest.raises(ValueError, match="x"):
        seq.forward(np.zeros((4, D)))
    good = np.zeros((4, B, 2, 2, H))
    with pytest.raises(ValueError, match="state0.m"):
        seq.forward(np.zeros((3, B, D)), LSTMState(good, np.zeros((4, B, 2, 3, H))))
    with pytest.raises(ValueError, match="state0"):
        seq.forward(np.zeros((3, B, D)), (good, good, good))
