"""Builders for tests/test_properties.py: one per public class with forward and backward.

Each builder takes the drawn sizes d (B, T, D, H, L, R, C, A, K; see test_properties.draw_dims)
and a generator, and returns (module, inputs, eps) in float64; eps is the central difference's
step (1e-5, or 1e-4 where gradients pass through several gates, as in the registered cases).
"""

import numpy as np


def _normal(rng, *shape):
    return rng.normal(size=shape)


def _lstm_state(rng, *shape):
    from hrl_from_scratch.rnn.lstm import LSTMState

    return LSTMState(_normal(rng, *shape), _normal(rng, *shape))


def b_linear(d, rng):
    from hrl_from_scratch.core.layers import Linear

    return Linear(d["D"], d["H"], rng), (_normal(rng, d["B"], d["D"]),), 1e-6


def b_dueling(d, rng):
    from hrl_from_scratch.core.layers import DuelingHead

    return DuelingHead(d["D"], d["A"], rng), (_normal(rng, d["B"], d["D"]),), 1e-6


def b_rnn_cell(d, rng):
    from hrl_from_scratch.rnn.rnn_cell import RNNCell, RNNState

    x, s = _normal(rng, d["B"], d["D"]), RNNState(_normal(rng, d["B"], d["H"]))
    return RNNCell(d["D"], d["H"], rng), (x, s), 1e-5


def b_rnn(d, rng):
    from hrl_from_scratch.rnn.rnn_cell import RNN, RNNState

    x, s = _normal(rng, d["T"], d["B"], d["D"]), RNNState(_normal(rng, d["B"], d["H"]))
    return RNN(d["D"], d["H"], rng), (x, s), 1e-5


def b_lstm_cell(d, rng):
    from hrl_from_scratch.rnn.lstm import LSTMCell

    peep = d["K"] == 2
    x, s = _normal(rng, d["B"], d["D"]), _lstm_state(rng, d["B"], d["H"])
    return LSTMCell(d["D"], d["H"], rng, peepholes=peep), (x, s), 1e-5


def b_lstm(d, rng):
    from hrl_from_scratch.rnn.lstm import LSTM

    peep = d["K"] == 2
    x, s = _normal(rng, d["T"], d["B"], d["D"]), _lstm_state(rng, d["B"], d["H"])
    return LSTM(d["D"], d["H"], rng, peepholes=peep), (x, s), 1e-5


def b_sequence_layer(d, rng):
    from hrl_from_scratch.rnn.lstm import LSTMCell
    from hrl_from_scratch.rnn.sequence import SequenceLayer

    x, s = _normal(rng, d["T"], d["B"], d["D"]), _lstm_state(rng, d["B"], d["H"])
    cell = LSTMCell(d["D"], d["H"], rng, peepholes=d["K"] == 2)
    return SequenceLayer(cell), (x, s), 1e-5


def b_stacked(d, rng):
    from hrl_from_scratch.rnn.stacked import StackedLSTM

    sizes = tuple(int(h) for h in rng.integers(1, d["H"] + 1, size=d["L"]))
    sizes = (d["H"],) + sizes[1:]
    states = tuple(_lstm_state(rng, d["B"], h) for h in sizes)
    layer = StackedLSTM(d["D"], sizes, rng, peepholes=d["K"] == 2)
    return layer, (_normal(rng, d["T"], d["B"], d["D"]), states), 1e-5


def b_bidirectional(d, rng):
    from hrl_from_scratch.rnn.stacked import BidirectionalLSTM

    states = (_lstm_state(rng, d["B"], d["H"]), _lstm_state(rng, d["B"], d["H"]))
    layer = BidirectionalLSTM(d["D"], d["H"], rng, peepholes=d["K"] == 2)
    return layer, (_normal(rng, d["T"], d["B"], d["D"]), states), 1e-5


def b_classifier(d, rng):
    from hrl_from_scratch.rnn.lstm import LSTM
    from hrl_from_scratch.rnn.train import SequenceClassifier

    model = SequenceClassifier(LSTM(d["D"], d["H"], rng), d["A"], rng)
    return model, (_normal(rng, d["T"], d["B"], d["D"]),), 1e-5


def b_m3lstm(d, rng):
    from hrl_from_scratch.rnn.m3lstm import M3LSTM
    from hrl_from_scratch.rnn.m3lstm_cases import random_state

    L = d["L"]
    model = M3LSTM(d["D"], (d["H"],) * L, rng, slope=1.3, top_indicator=d["K"] != 3,
                   peepholes=d["K"] == 2)
    s0 = random_state(rng, L, H=d["H"], batch=d["B"])
    return model, (_normal(rng, d["T"], d["B"], d["D"]), s0), 1e-4


def b_fast_lstm(d, rng):
    from hrl_from_scratch.fast.lstm import FastLSTM

    peep = d["K"] == 2
    x, s = _normal(rng, d["T"], d["B"], d["D"]), _lstm_state(rng, d["B"], d["H"])
    return FastLSTM(d["D"], d["H"], rng, peepholes=peep), (x, s), 1e-5


def b_fast_m3lstm(d, rng):
    from hrl_from_scratch.fast.m3lstm import FastM3LSTM

    model, inputs, eps = b_m3lstm(d, rng)
    fast = FastM3LSTM(d["D"], model.hidden_sizes, np.random.default_rng(0), slope=model.slope,
                      top_indicator=model.top_indicator, peepholes=model.peepholes)
    fast.params.update(model.params)
    return fast, inputs, eps


def b_mdlstm_cell(d, rng):
    from hrl_from_scratch.rnn.mdlstm_cell import MDLSTMCell

    dims = ("up", "left", "time") if d["K"] == 3 else ("up", "left")
    M = d["B"] * d["R"]
    cell = MDLSTMCell(d["D"], d["H"], rng, dims=dims, n_directions=4)
    inv_n = 1.0 / rng.integers(1, len(dims) + 1, size=(M, 1))
    preds = tuple(_lstm_state(rng, 4, M, d["H"]) for _ in dims)
    return cell, (_normal(rng, 4, M, d["D"]), preds, inv_n), 1e-5


def b_mdlstm2d(d, rng, cls=None):
    from hrl_from_scratch.rnn.mdlstm import DIRECTIONS, MDLSTM2D

    temporal = d["K"] == 3
    directions = tuple(DIRECTIONS) if d["A"] != 1 else ("br",)
    layer = (cls or MDLSTM2D)(d["D"], d["H"], (d["R"], d["C"]), rng, directions=directions,
                     temporal=temporal)
    x = _normal(rng, d["B"], d["R"], d["C"], d["D"])
    if not temporal:
        return layer, (x,), 1e-5
    state = _lstm_state(rng, len(directions), d["B"], d["R"], d["C"], d["H"])
    return layer, (x, state), 1e-5


def b_fast_mdlstm2d(d, rng):
    from hrl_from_scratch.fast.mdlstm import FastMDLSTM2D

    return b_mdlstm2d(d, rng, FastMDLSTM2D)


def b_mdlstm_sequence(d, rng, cls=None):
    from hrl_from_scratch.rnn.mdlstm import MDLSTMSequence

    R, C = min(d["R"], 2), min(d["C"], 2)     # a grid per time step: kept small for speed
    layer = (cls or MDLSTMSequence)(d["D"], d["H"], (R, C), rng)
    state = _lstm_state(rng, 4, d["B"], R, C, d["H"])
    return layer, (_normal(rng, d["T"], d["B"], d["D"]), state), 1e-5


def b_fast_mdlstm_sequence(d, rng):
    from hrl_from_scratch.fast.mdlstm import FastMDLSTMSequence

    return b_mdlstm_sequence(d, rng, FastMDLSTMSequence)


def b_rbm(d, rng):
    from hrl_from_scratch.rbm.rbm import RBM

    visible = "gaussian" if d["K"] == 2 else "bernoulli"
    return (RBM(d["D"], d["H"], rng, visible=visible), (_normal(rng, d["B"], d["D"]),), 1e-6)


def b_crbm(d, rng):
    from hrl_from_scratch.rbm.crbm import CRBM
    from hrl_from_scratch.rbm.units import Group, Layout

    groups = [Group("x", "bernoulli", d["D"]), Group("g", "gaussian", d["R"])]
    if d["C"] > 1:
        groups.append(Group("s", "softmax", d["C"]))
    layout = Layout(groups)
    crbm = CRBM(layout, d["H"], d["K"], rng)
    v = 0.5 * _normal(rng, d["B"], layout.size)
    u = 0.5 * _normal(rng, d["B"], d["K"] * layout.size)
    return crbm, (v, u), 1e-5


def b_critic(d, rng):
    from hrl_from_scratch.agents.networks import CompositionalCritic

    sizes = (d["H"],) * d["L"]
    critic = CompositionalCritic(sizes, d["A"], rng)
    return critic, (_normal(rng, d["B"] * d["T"], sum(sizes)),), 1e-6


class PredictorModule:
    """The agent's Predictor as a Module: out = (p_next_obs, r_hat), dout -> pre-sigmoid dy."""

    def __init__(self, predictor):
        from hrl_from_scratch.agents.networks import flat_params

        self.predictor, self.params = predictor, flat_params(predictor.parts)

    def forward(self, x):
        p, r, cache = self.predictor.forward(x)
        return (p, r), (cache, p.copy())       # the adapter's own copy of what it returns

    def backward(self, dout, cache):
        from hrl_from_scratch.core.validate import check_grad

        (dp, dr), (inner, p) = dout, cache      # checked like Predictor.backward checks dy
        dp, dr = check_grad("dp", dp, p.shape, p.dtype), check_grad("dr", dr, p.shape[:2], p.dtype)
        dy = np.concatenate([dp * p * (1.0 - p), dr[..., None]], axis=-1)
        g_base, g_out = self.predictor.backward(dy, inner)
        return (None,), {**{f"base/{k}": v for k, v in g_base.items()},
                         **{f"out/{k}": v for k, v in g_out.items()}}

    def astype(self, dtype):
        for part in self.predictor.parts.values():      # the base steps its net or cell
            inner = getattr(part, "net", None) or getattr(part, "cell", None) or part
            inner.astype(dtype)
            part.params = inner.params
        return PredictorModule(self.predictor)


def b_predictor(d, rng):
    from hrl_from_scratch.agents.config import Config
    from hrl_from_scratch.agents.networks import Predictor

    arch = "lstm" if d["L"] == 1 else "m3lstm"
    config = Config(arch=arch, hidden_sizes=(d["H"],) * (1 if arch == "lstm" else d["L"]),
                    slope=1.3)
    module = PredictorModule(Predictor(config, rng))
    x = _normal(rng, d["T"], d["B"], 8)
    x[..., :4] = x[..., :4] > 0
    return module, (x,), 1e-4


BUILDERS = {
    "hrl_from_scratch.core.layers.Linear": b_linear,
    "hrl_from_scratch.core.layers.DuelingHead": b_dueling,
    "hrl_from_scratch.rnn.rnn_cell.RNNCell": b_rnn_cell,
    "hrl_from_scratch.rnn.rnn_cell.RNN": b_rnn,
    "hrl_from_scratch.rnn.lstm.LSTMCell": b_lstm_cell,
    "hrl_from_scratch.rnn.lstm.LSTM": b_lstm,
    "hrl_from_scratch.rnn.sequence.SequenceLayer": b_sequence_layer,
    "hrl_from_scratch.rnn.stacked.StackedLSTM": b_stacked,
    "hrl_from_scratch.rnn.stacked.BidirectionalLSTM": b_bidirectional,
    "hrl_from_scratch.rnn.train.SequenceClassifier": b_classifier,
    "hrl_from_scratch.rnn.m3lstm.M3LSTM": b_m3lstm,
    "hrl_from_scratch.fast.lstm.FastLSTM": b_fast_lstm,
    "hrl_from_scratch.fast.m3lstm.FastM3LSTM": b_fast_m3lstm,
    "hrl_from_scratch.rnn.mdlstm_cell.MDLSTMCell": b_mdlstm_cell,
    "hrl_from_scratch.rnn.mdlstm.MDLSTM2D": b_mdlstm2d,
    "hrl_from_scratch.rnn.mdlstm.MDLSTMSequence": b_mdlstm_sequence,
    "hrl_from_scratch.fast.mdlstm.FastMDLSTM2D": b_fast_mdlstm2d,
    "hrl_from_scratch.fast.mdlstm.FastMDLSTMSequence": b_fast_mdlstm_sequence,
    "hrl_from_scratch.rbm.rbm.RBM": b_rbm,
    "hrl_from_scratch.rbm.crbm.CRBM": b_crbm,
    "hrl_from_scratch.agents.networks.CompositionalCritic": b_critic,
    "hrl_from_scratch.agents.networks.Predictor": b_predictor,
}
# Abstract bases: their forward is the subclass's.
ABSTRACT = {"hrl_from_scratch.core.module.Module", "hrl_from_scratch.rnn.composite.Composite",
            "hrl_from_scratch.rnn.sequence.StepCell"}
