"""Gradcheck cases for the averaged-forget MDLSTM: one cell (2-D and with time), a whole sweep
on a non-square 3 x 4 grid with one sublayer and with all four, and the grid recurrent in time."""

import numpy as np

from hrl_from_scratch.core.gradcheck import (
    TOL_BPTT,
    TOL_STEP,
    check_module,
    randomize_params,
    register_case,
)
from hrl_from_scratch.rnn.lstm import LSTMState
from hrl_from_scratch.rnn.mdlstm import MDLSTM2D, MDLSTMSequence
from hrl_from_scratch.rnn.mdlstm_cell import MDLSTMCell

EPS = 1e-5  # see lstm_cases.py: keeps the difference's rounding noise below the tolerance
B, D, H, GRID = 2, 3, 2, (3, 4)


def _states(rng, shape, n):
    return tuple(LSTMState(rng.normal(size=shape), rng.normal(size=shape)) for _ in range(n))


def _cell_case(name, dims, seed):
    rng = np.random.default_rng(seed)
    cell = randomize_params(MDLSTMCell(D, H, rng, dims=dims, n_directions=4), rng)
    M = 5
    inv_n = 1.0 / rng.integers(1, len(dims) + 1, size=(M, 1))
    inputs = (rng.normal(size=(4, M, D)), _states(rng, (4, M, H), len(dims)), inv_n)
    return check_module(name, cell, inputs, TOL_STEP, rng, eps=EPS)


@register_case("mdlstm_cell")
def mdlstm_cell_case():
    return _cell_case("mdlstm_cell", ("up", "left"), 20)


@register_case("mdlstm_cell_temporal")
def mdlstm_cell_temporal_case():
    return _cell_case("mdlstm_cell_temporal", ("up", "left", "time"), 21)


@register_case("mdlstm_sweep_one_direction")
def mdlstm_sweep_one_case():
    rng = np.random.default_rng(22)
    layer = randomize_params(MDLSTM2D(D, H, GRID, rng, directions=("br",)), rng)
    return check_module("mdlstm_sweep_one_direction", layer,
                        (rng.normal(size=(B,) + GRID + (D,)),), TOL_BPTT, rng, eps=EPS)


@register_case("mdlstm_sweep_four_directions")
def mdlstm_sweep_four_case():
    rng = np.random.default_rng(25)
    layer = randomize_params(MDLSTM2D(D, H, GRID, rng), rng)
    return check_module("mdlstm_sweep_four_directions", layer,
                        (rng.normal(size=(B,) + GRID + (D,)),), TOL_BPTT, rng, eps=EPS)


@register_case("mdlstm_sweep_four_directions_temporal")
def mdlstm_sweep_four_temporal_case():
    rng = np.random.default_rng(23)
    layer = randomize_params(MDLSTM2D(D, H, GRID, rng, temporal=True), rng)
    (state0,) = _states(rng, (4, B) + GRID + (H,), 1)
    return check_module("mdlstm_sweep_four_directions_temporal", layer,
                        (rng.normal(size=(B,) + GRID + (D,)), state0), TOL_BPTT, rng, eps=EPS)


@register_case("mdlstm_sequence")
def mdlstm_sequence_case():
    rng = np.random.default_rng(24)
    layer = randomize_params(MDLSTMSequence(D, H, (2, 3), rng), rng)
    (state0,) = _states(rng, (4, B, 2, 3, H), 1)
    return check_module("mdlstm_sequence", layer, (rng.normal(size=(5, B, D)), state0),
                        TOL_BPTT, rng, eps=EPS)
