"""Hardening: the public API refuses bad input with a ValueError that names the argument.

Walks every constructor, forward, backward, environment method, optimiser and CLI command with
wrong ranks, wrong shapes, wrong dtypes, NaN and inf, empty arrays, negative and zero sizes and
unknown option strings. A wrong shape must never broadcast silently into a wrong answer. The CLI
exits 2 with one line naming the option. Checkpoints: truncated, foreign and pickled files each
give one CheckpointError (a ValueError).
"""

import io
import zipfile

import numpy as np
import pytest

from hrl_from_scratch.cli import main
from hrl_from_scratch.core.io import (
    CheckpointError,
    assign_params,
    load_checkpoint,
    save_checkpoint,
)
from hrl_from_scratch.core.layers import DuelingHead, Linear
from hrl_from_scratch.core.optim import SGD, Adam, RMSprop
from hrl_from_scratch.envs.cart_delivery import CartDelivery
from hrl_from_scratch.envs.taxi import Taxi1D
from hrl_from_scratch.envs.vector import VectorTaxi
from hrl_from_scratch.fast import FastLSTM, FastM3LSTM
from hrl_from_scratch.rbm.cd import CDConfig, cd_gradient
from hrl_from_scratch.rbm.crbm import CRBM
from hrl_from_scratch.rbm.rbm import RBM
from hrl_from_scratch.rbm.units import Group, Layout
from hrl_from_scratch.rnn.lstm import LSTM, LSTMCell, LSTMState
from hrl_from_scratch.rnn.m3lstm import M3LSTM, M3Output, M3State
from hrl_from_scratch.rnn.mdlstm import MDLSTM2D, MDLSTMSequence
from hrl_from_scratch.rnn.mdlstm_cell import MDLSTMCell
from hrl_from_scratch.rnn.rnn_cell import RNN, RNNCell
from hrl_from_scratch.rnn.slope import SlopeSchedule
from hrl_from_scratch.rnn.stacked import BidirectionalLSTM, StackedLSTM


def rng():
    return np.random.default_rng(0)


def raises_naming(name, fn, *args, **kwargs):
    """fn(*args) must raise ValueError whose message starts with (or contains) `name`."""
    with pytest.raises(ValueError) as e:
        fn(*args, **kwargs)
    assert name in str(e.value), f"message {str(e.value)!r} does not name {name!r}"
    return e.value


# ------------------------------------------------------------------------- constructors
CRBM_LAYOUT = Layout([Group("v", "bernoulli", 3)])
CONSTRUCTORS = {
    "Linear n_in=0": ("n_in", lambda: Linear(0, 3, rng())),
    "Linear n_out=-1": ("n_out", lambda: Linear(3, -1, rng())),
    "Linear n_in float": ("n_in", lambda: Linear(2.5, 3, rng())),
    "Linear rng None": ("rng", lambda: Linear(3, 3, None)),
    "Linear rng legacy": ("rng", lambda: Linear(3, 3, np.random.RandomState(0))),
    "DuelingHead n_actions=0": ("n_actions", lambda: DuelingHead(3, 0, rng())),
    "RNNCell hidden_size=0": ("hidden_size", lambda: RNNCell(3, 0, rng())),
    "RNN input_size=-2": ("input_size", lambda: RNN(-2, 3, rng())),
    "LSTMCell input_size=0": ("input_size", lambda: LSTMCell(0, 3, rng())),
    "LSTM hidden_size bool": ("hidden_size", lambda: LSTM(3, True, rng())),
    "LSTM rng int": ("rng", lambda: LSTM(3, 4, 0)),
    "StackedLSTM no layers": ("hidden_sizes", lambda: StackedLSTM(3, [], rng())),
    "StackedLSTM zero layer": ("hidden_sizes", lambda: StackedLSTM(3, [4, 0], rng())),
    "BidirectionalLSTM hidden=0": ("hidden_size", lambda: BidirectionalLSTM(3, 0, rng())),
    "M3LSTM no layers": ("hidden_sizes", lambda: M3LSTM(3, (), rng())),
    "M3LSTM negative layer": ("hidden_sizes", lambda: M3LSTM(3, (4, -4), rng())),
    "M3LSTM gating unknown": ("gating", lambda: M3LSTM(3, (4,), rng(), gating="hard")),
    "M3LSTM slope zero": ("slope", lambda: M3LSTM(3, (4,), rng(), slope=0.0)),
    "M3LSTM slope nan": ("slope", lambda: M3LSTM(3, (4,), rng(), slope=float("nan"))),
    "M3LSTM z_bias inf": ("z_bias", lambda: M3LSTM(3, (4,), rng(), z_bias=float("inf"))),
    "MDLSTMCell dims repeated": ("dims", lambda: MDLSTMCell(3, 2, rng(), dims=("up", "up"))),
    "MDLSTMCell n_directions=5": ("n_directions", lambda: MDLSTMCell(3, 2, rng(), n_directions=5)),
    "MDLSTM2D grid rows=0": ("grid", lambda: MDLSTM2D(3, 2, (0, 4), rng())),
    "MDLSTM2D grid not pair": ("grid", lambda: MDLSTM2D(3, 2, (4,), rng())),
    "MDLSTM2D direction unknown": ("directions", lambda: MDLSTM2D(3, 2, (2, 2), rng(), ("up",))),
    "MDLSTMSequence no directions": ("directions",
                                     lambda: MDLSTMSequence(3, 2, (2, 2), rng(), ())),
    "MDLSTMSequence hidden=0": ("hidden_size", lambda: MDLSTMSequence(3, 0, (2, 2), rng())),
    "RBM n_visible=0": ("n_visible", lambda: RBM(0, 3, rng())),
    "RBM visible unknown": ("visible", lambda: RBM(3, 3, rng(), visible="poisson")),
    "RBM scale negative": ("scale", lambda: RBM(3, 3, rng(), scale=-1.0)),
    "CRBM order=0": ("order", lambda: CRBM(CRBM_LAYOUT, 4, 0, rng())),
    "CRBM layout not Layout": ("layout", lambda: CRBM([3], 4, 1, rng())),
    "Group kind unknown": ("kind", lambda: Group("v", "poisson", 3)),
    "CDConfig k=0": ("k", lambda: CDConfig(k=0)),
    "CDConfig lr negative": ("lr", lambda: CDConfig(lr=-0.1)),
    "SlopeSchedule a_max below a_0": ("a_max", lambda: SlopeSchedule(a_max=0.5)),
    "Taxi1D length=1": ("length", lambda: Taxi1D(length=1)),
    "Taxi1D start unknown": ("start", lambda: Taxi1D(start="middle")),
    "Taxi1D p_no_packet>1": ("p_no_packet", lambda: Taxi1D(p_no_packet=1.5)),
    "Taxi1D max_steps=0": ("max_steps", lambda: Taxi1D(max_steps=0)),
    "Taxi1D render_mode unknown": ("render_mode", lambda: Taxi1D(render_mode="human")),
    "VectorTaxi num_envs=0": ("num_envs", lambda: VectorTaxi(10, 0)),
    "VectorTaxi lengths empty": ("length", lambda: VectorTaxi([])),
    "VectorTaxi length too short": ("length[1]", lambda: VectorTaxi([10, 2])),
    "VectorTaxi auto_reset string": ("auto_reset", lambda: VectorTaxi(10, 2, auto_reset="yes")),
    "VectorTaxi seed negative": ("seed", lambda: VectorTaxi(10, 2, seed=-1)),
    "CartDelivery length=2": ("length", lambda: CartDelivery(2)),
}


@pytest.mark.parametrize("case", list(CONSTRUCTORS))
def test_constructor_refuses(case):
    name, build = CONSTRUCTORS[case]
    raises_naming(name, build)


# ------------------------------------------------------------------------- optimisers
def _params():
    return {"W": np.ones((2, 3)), "b": np.zeros(3)}


OPTIMISER_CASES = {
    "SGD lr=0": ("lr", lambda: SGD(_params(), lr=0.0)),
    "SGD momentum>1": ("momentum", lambda: SGD(_params(), momentum=1.5)),
    "SGD nesterov without momentum": ("nesterov", lambda: SGD(_params(), nesterov=True)),
    "Adam beta1 nan": ("beta1", lambda: Adam(_params(), beta1=float("nan"))),
    "RMSprop eps=0": ("eps", lambda: RMSprop(_params(), eps=0.0)),
    "step missing key": ("grads", lambda: SGD(_params()).step({"W": np.ones((2, 3))})),
    "step wrong shape": ("grads['b']", lambda: SGD(_params()).step(
        {"W": np.ones((2, 3)), "b": np.ones((1, 3))})),
    "step nan gradient": ("grads['W']", lambda: Adam(_params()).step(
        {"W": np.full((2, 3), np.nan), "b": np.zeros(3)})),
}


@pytest.mark.parametrize("case", list(OPTIMISER_CASES))
def test_optimiser_refuses(case):
    name, call = OPTIMISER_CASES[case]
    raises_naming(name, call)


# ------------------------------------------------------------------------- forward inputs
def bad_variants(x):
    """Wrong rank (both ways), wrong last size, int dtype, NaN, inf, empty batch, a list."""
    nan, inf = x.copy(), x.copy()
    nan.flat[0], inf.flat[-1] = np.nan, -np.inf
    return {
        "rank+1": x[None],
        "rank-1": x[0],
        "last size": np.concatenate([x, x[..., :1]], axis=-1),
        "int dtype": np.round(x).astype(np.int64),
        "bool dtype": x > 0,
        "complex dtype": x.astype(np.complex128),
        "nan": nan,
        "inf": inf,
        "empty": x[:0],
        "list": x.tolist(),
    }


def _seq(T=3, B=2, D=3):
    return rng().normal(size=(T, B, D))


# name of the argument, the good input, and a function of it that runs the forward pass
FORWARDS = {
    "Linear": ("x", rng().normal(size=(2, 3)), lambda x: Linear(3, 2, rng()).forward(x)),
    "DuelingHead": ("h", rng().normal(size=(2, 3)), lambda x: DuelingHead(3, 4, rng()).forward(x)),
    "RNNCell": ("x", rng().normal(size=(2, 3)),
                lambda x: RNNCell(3, 4, rng()).forward(x, RNNCell(3, 4, rng()).zero_state(2))),
    "LSTMCell": ("x", rng().normal(size=(2, 3)),
                 lambda x: LSTMCell(3, 4, rng()).forward(x, LSTMCell(3, 4, rng()).zero_state(2))),
    "RNN": ("x", _seq(), lambda x: RNN(3, 4, rng()).forward(x)),
    "LSTM": ("x", _seq(), lambda x: LSTM(3, 4, rng()).forward(x)),
    "StackedLSTM": ("x", _seq(), lambda x: StackedLSTM(3, [4, 2], rng()).forward(x)),
    "BidirectionalLSTM": ("x", _seq(), lambda x: BidirectionalLSTM(3, 4, rng()).forward(x)),
    "M3LSTM": ("x", _seq(), lambda x: M3LSTM(3, (4, 2), rng()).forward(x)),
    "FastM3LSTM": ("x", _seq(), lambda x: FastM3LSTM(3, (4, 2), rng()).forward(x)),
    "FastLSTM": ("x", _seq(), lambda x: FastLSTM(3, 4, rng()).forward(x)),
    "MDLSTM2D": ("x", rng().normal(size=(2, 2, 3, 3)),
                 lambda x: MDLSTM2D(3, 2, (2, 3), rng()).forward(x)),
    "MDLSTMSequence": ("x", _seq(), lambda x: MDLSTMSequence(3, 2, (2, 2), rng()).forward(x)),
    "RBM": ("v", rng().random((4, 3)), lambda v: RBM(3, 2, rng()).forward(v)),
    "RBM.free_energy": ("v", rng().random((4, 3)), lambda v: RBM(3, 2, rng()).free_energy(v)),
    "CRBM": ("v", rng().random((4, 3)),
             lambda v: CRBM(CRBM_LAYOUT, 2, 2, rng()).forward(v, np.zeros((4, 6)))),
    "cd_gradient": ("v0", rng().random((4, 3)), lambda v: cd_gradient(RBM(3, 2, rng()), v, 1,
                                                                      rng())),
}


@pytest.mark.parametrize("kind", list(bad_variants(np.zeros((2, 2, 2)))))
@pytest.mark.parametrize("module", list(FORWARDS))
def test_forward_refuses(module, kind):
    name, good, call = FORWARDS[module]
    call(good)  # the good input passes
    bad = bad_variants(good)[kind]
    raises_naming(name, call, bad)


def _lstm_states(B=2, H=4):
    return LSTMState(np.zeros((B, H)), np.zeros((B, H)))


STATE_CASES = {
    "LSTM state0 wrong batch": ("state0.h", lambda: LSTM(3, 4, rng()).forward(
        _seq(), _lstm_states(B=3))),
    "LSTM state0 not a tuple": ("state0", lambda: LSTM(3, 4, rng()).forward(_seq(), np.zeros(4))),
    "LSTM state0 nan": ("state0.m", lambda: LSTM(3, 4, rng()).forward(
        _seq(), LSTMState(np.zeros((2, 4)), np.full((2, 4), np.nan)))),
    "LSTM truncate=0": ("truncate", lambda: LSTM(3, 4, rng()).forward(_seq(), truncate=0)),
    "LSTMCell state not LSTMState": ("state", lambda: LSTMCell(3, 4, rng()).forward(
        np.zeros((2, 3)), (np.zeros((2, 4)),))),
    "M3LSTM state0 wrong layers": ("state0", lambda: M3LSTM(3, (4, 2), rng()).forward(
        _seq(), M3LSTM(3, (4,), rng()).initial_state(2))),
    "M3LSTM state0 z width": ("state0.z[0]", lambda: M3LSTM(3, (4,), rng()).forward(
        _seq(), M3State((np.zeros((2, 4)),), (np.zeros((2, 4)),), (np.zeros((2, 4)),)))),
    "M3LSTM slope negative": ("slope", lambda: M3LSTM(3, (4,), rng()).forward(_seq(), slope=-1.)),
    "M3LSTM z_given wrong T": ("z_given[0]", lambda: M3LSTM(3, (4,), rng()).forward(
        _seq(), z_given=(np.zeros((2, 2, 1)),))),
    "M3LSTM initial_state batch=0": ("batch", lambda: M3LSTM(3, (4,), rng()).initial_state(0)),
    "MDLSTM2D state_prev without temporal": ("state_prev", lambda: MDLSTM2D(
        3, 2, (2, 2), rng()).forward(np.zeros((1, 2, 2, 3)), _lstm_states())),
    "MDLSTM2D state_prev wrong shape": ("state_prev.h", lambda: MDLSTM2D(
        3, 2, (2, 2), rng(), temporal=True).forward(
        np.zeros((1, 2, 2, 3)), LSTMState(np.zeros((4, 1, 2, 2, 3)), np.zeros((4, 1, 2, 2, 2))))),
    "MDLSTMSequence x per-cell wrong grid": ("x", lambda: MDLSTMSequence(
        3, 2, (2, 2), rng()).forward(np.zeros((3, 1, 2, 3, 3)))),
    "cd_gradient k=0": ("k", lambda: cd_gradient(RBM(3, 2, rng()), np.zeros((2, 3)), 0, rng())),
    "cd_gradient rng None": ("rng", lambda: cd_gradient(RBM(3, 2, rng()), np.zeros((2, 3)), 1,
                                                        None)),
    "CRBM history wrong width": ("u", lambda: CRBM(CRBM_LAYOUT, 2, 2, rng()).forward(
        np.zeros((4, 3)), np.zeros((4, 5)))),
}


@pytest.mark.parametrize("case", list(STATE_CASES))
def test_state_and_option_refused(case):
    name, call = STATE_CASES[case]
    raises_naming(name, call)


# ------------------------------------------------------------------------- backward douts
def _backward_cases():
    """(name of the gradient argument, module, forward output's cache, a good dout, bad douts)."""
    r = rng()
    cases = {}
    lin = Linear(3, 2, r)
    _, c = lin.forward(r.normal(size=(4, 3)))
    cases["Linear"] = ("dy", lin, c, r.normal(size=(4, 2)),
                       {"extra column": r.normal(size=(4, 3)),
                        "broadcast row": r.normal(size=(1, 2)), "nan": np.full((4, 2), np.nan)})
    head = DuelingHead(3, 2, r)
    _, c = head.forward(r.normal(size=(4, 3)))
    cases["DuelingHead"] = ("dQ", head, c, r.normal(size=(4, 2)),
                            {"broadcast column": r.normal(size=(4, 1)),
                             "inf": np.full((4, 2), np.inf)})
    lstm = LSTM(3, 4, r)
    _, c = lstm.forward(_seq())
    cases["LSTM"] = ("dhs", lstm, c, (r.normal(size=(3, 2, 4)), None),
                     {"broadcast unit axis": (r.normal(size=(3, 2, 1)), None),
                      "missing time axis": (r.normal(size=(2, 4)), None),
                      "nan": (np.full((3, 2, 4), np.nan), None),
                      "dfinal wrong": (None, _lstm_states(B=1))})
    stacked = StackedLSTM(3, [4, 2], r)
    _, c = stacked.forward(_seq())
    cases["StackedLSTM"] = ("dhs", stacked, c, (r.normal(size=(3, 2, 2)), None),
                            {"broadcast unit axis": (r.normal(size=(3, 2, 1)), None)})
    m3 = M3LSTM(3, (4, 2), r)
    out, c = m3.forward(_seq())
    good = M3Output((r.normal(size=(3, 2, 4)), r.normal(size=(3, 2, 2))), None, None)
    cases["M3LSTM"] = ("dout.h[1]", m3, c, good,
                       {"broadcast unit axis": M3Output((good.h[0], r.normal(size=(3, 2, 1))),
                                                        None, None),
                        "wrong layer count": M3Output((good.h[0],), None, None)})
    md = MDLSTM2D(3, 2, (2, 3), r)
    _, c = md.forward(r.normal(size=(2, 2, 3, 3)))
    cases["MDLSTM2D"] = ("dy", md, c, (r.normal(size=(2, 2, 3, 2)), None),
                         {"broadcast unit axis": (r.normal(size=(2, 2, 3, 1)), None),
                          "nan": (np.full((2, 2, 3, 2), np.nan), None)})
    seq = MDLSTMSequence(3, 2, (2, 2), r)
    _, c = seq.forward(_seq())
    cases["MDLSTMSequence"] = ("dys", seq, c, (r.normal(size=(3, 2, 8)), None),
                               {"broadcast": (r.normal(size=(3, 2, 1)), None)})
    rbm = RBM(3, 2, r)
    _, c = rbm.forward(r.random((4, 3)))
    cases["RBM"] = ("dF", rbm, c, r.normal(size=4), {"broadcast": r.normal(size=1),
                                                     "nan": np.full(4, np.nan)})
    return cases


BACKWARD = _backward_cases()
BACKWARD_IDS = [(m, k) for m, case in BACKWARD.items() for k in case[4]]


@pytest.mark.parametrize("module,kind", BACKWARD_IDS, ids=[f"{m}-{k}" for m, k in BACKWARD_IDS])
def test_backward_refuses_wrong_gradient(module, kind):
    name, mod, cache, good, bad = BACKWARD[module]
    mod.backward(good, cache)  # the good gradient passes
    if kind == "dfinal wrong":
        name = "dfinal"
    raises_naming(name.split("[")[0].split(".")[0], mod.backward, bad[kind], cache)


# ------------------------------------------------------------------------- environments
def _taxi():
    env = Taxi1D(length=6)
    env.reset(seed=0)
    return env


def _vec(B=3):
    env = VectorTaxi(6, B, seed=0)
    env.reset()
    return env


ENV_CASES = {
    "Taxi1D step action=4": ("action", lambda: _taxi().step(4)),
    "Taxi1D step action=-1": ("action", lambda: _taxi().step(-1)),
    "Taxi1D step float": ("action", lambda: _taxi().step(1.0)),
    "Taxi1D step string": ("action", lambda: _taxi().step("left")),
    "Taxi1D step array": ("action", lambda: _taxi().step(np.array([1, 2]))),
    "Taxi1D reset seed negative": ("seed", lambda: Taxi1D(6).reset(seed=-1)),
    "Taxi1D reset unknown option": ("options", lambda: Taxi1D(6).reset(options={"lenght": 6})),
    "Taxi1D reset layout off track": ("options", lambda: Taxi1D(6).reset(
        options={"base": 0, "cart": 9})),
    "VectorTaxi step wrong count": ("actions", lambda: _vec().step(np.zeros(4, dtype=int))),
    "VectorTaxi step 2-D": ("actions", lambda: _vec().step(np.zeros((3, 1), dtype=int))),
    "VectorTaxi step floats": ("actions", lambda: _vec().step(np.zeros(3))),
    "VectorTaxi step out of range": ("actions", lambda: _vec().step(np.array([0, 1, 7]))),
    "VectorTaxi step list": ("actions", lambda: _vec().step([0, 1, 2])),
    "VectorTaxi step empty": ("actions", lambda: _vec().step(np.zeros(0, dtype=int))),
    "VectorTaxi reset unknown option": ("options", lambda: _vec().reset(options={"seed": 1})),
    "VectorTaxi reset lengths count": ("num_envs", lambda: _vec().reset(
        options={"lengths": [6, 6]})),
    "VectorTaxi reset seed negative": ("seed", lambda: _vec().reset(seed=-5)),
    "CartDelivery reset start off track": ("start", lambda: CartDelivery(5).reset(5, rng())),
    "CartDelivery reset rng None": ("rng", lambda: CartDelivery(5).reset(0, None)),
    "CartDelivery step action=7": ("action", lambda: _cart().step(7)),
    "CartDelivery step float": ("action", lambda: _cart().step(1.5)),
    "CartDelivery step string": ("action", lambda: _cart().step("left")),
}


def _cart():
    env = CartDelivery(5)
    env.reset(0, rng())
    return env


@pytest.mark.parametrize("case", list(ENV_CASES))
def test_env_refuses(case):
    name, call = ENV_CASES[case]
    raises_naming(name, call)


# ------------------------------------------------------------------------- checkpoints
def _saved(tmp_path):
    r = rng()
    net = LSTM(3, 4, r)
    return save_checkpoint(tmp_path / "ck.npz", net.params, config={"H": 4}, rng=r), net


def _truncate(tmp_path, keep):
    path, _ = _saved(tmp_path)
    data = open(path, "rb").read()
    bad = tmp_path / "bad.npz"
    bad.write_bytes(data[:int(len(data) * keep)])
    return bad


def _zip_with(tmp_path, members):
    bad = tmp_path / "bad.npz"
    with zipfile.ZipFile(bad, "w") as z:
        for name, payload in members.items():
            z.writestr(name, payload)
    return bad


def _npy(a, allow_pickle=False):
    buf = io.BytesIO()
    np.save(buf, a, allow_pickle=allow_pickle)
    return buf.getvalue()


def _ours(**override):
    members = {"params/W.npy": _npy(np.ones(3)), "__config__.npy": _npy(np.array("{}")),
               "__rng__.npy": _npy(np.array("null")), "__format__.npy": _npy(np.array(1))}
    members.update(override)
    return members


CHECKPOINT_FILES = {
    "truncated to 10%": lambda p: _truncate(p, 0.1),
    "truncated to 90%": lambda p: _truncate(p, 0.9),
    "one byte short": lambda p: _truncate(p, 0.9999),
    "empty file": lambda p: _truncate(p, 0.0),
    "not a zip": lambda p: (p / "bad.npz", (p / "bad.npz").write_text("hello"))[0],
    "pickled object array": lambda p: _zip_with(p, _ours(**{"params/W.npy": _npy(
        np.array([{"a": 1}], dtype=object), allow_pickle=True)})),
    "foreign npz (no format)": lambda p: _zip_with(p, {"W.npy": _npy(np.ones(3))}),
    "garbage member": lambda p: _zip_with(p, _ours(**{"params/W.npy": b"garbage"})),
    "bad config JSON": lambda p: _zip_with(p, _ours(**{"__config__.npy": _npy(np.array("{x"))})),
    "config not a dict": lambda p: _zip_with(p, _ours(**{"__config__.npy": _npy(np.array("[1]"))})),
    "format not a number": lambda p: _zip_with(p, _ours(**{"__format__.npy": _npy(
        np.array("one"))})),
    "format from the future": lambda p: _zip_with(p, _ours(**{"__format__.npy": _npy(
        np.array(99))})),
}


@pytest.mark.parametrize("case", list(CHECKPOINT_FILES))
def test_bad_checkpoint_gives_one_clear_error(tmp_path, case):
    path = CHECKPOINT_FILES[case](tmp_path)
    with pytest.raises(CheckpointError) as e:
        load_checkpoint(path)
    assert isinstance(e.value, ValueError)
    assert "checkpoint" in str(e.value) and "\n" not in str(e.value)


def test_checkpoint_rng_state_from_another_generator(tmp_path):
    path = _zip_with(tmp_path, _ours(**{"__rng__.npy": _npy(np.array(
        '{"bit_generator": "NoSuchGenerator"}'))}))
    with pytest.raises(CheckpointError, match="generator"):
        load_checkpoint(path).rng()


@pytest.mark.parametrize("other", [dict(D=3, H=5), dict(D=2, H=4), dict(peepholes=True)])
def test_checkpoint_from_another_architecture(tmp_path, other):
    path, _ = _saved(tmp_path)
    arch = dict(D=3, H=4, peepholes=False) | other
    net = LSTM(arch["D"], arch["H"], rng(), peepholes=arch["peepholes"])
    with pytest.raises(CheckpointError, match="checkpoint"):
        assign_params(net.params, load_checkpoint(path).params)


# ------------------------------------------------------------------------- command line
CLI_OWN_CHECKS = {
    "gradcheck unknown case": (["gradcheck", "--case", "nope"], "--case"),
    "bench zero threads": (["bench", "--quick", "--threads", "0"], "--threads"),
    "bench out in missing folder": (["bench", "--quick", "--out", "/no/such/dir/b.md"], "--out"),
}


@pytest.mark.parametrize("case", list(CLI_OWN_CHECKS))
def test_cli_own_checks_exit_2_with_one_line(case, capsys):
    argv, name = CLI_OWN_CHECKS[case]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and name in err[0]


CLI_ARGPARSE = {
    "no command": ([], "command"),
    "unknown command": (["fly"], "fly"),
    "unknown option": (["equations", "--colour"], "--colour"),
    "threads not an int": (["bench", "--threads", "two"], "--threads"),
}


@pytest.mark.parametrize("case", list(CLI_ARGPARSE))
def test_cli_argparse_errors_exit_2_with_one_line(case, capsys):
    argv, name = CLI_ARGPARSE[case]
    with pytest.raises(SystemExit) as e:
        main(argv)
    assert e.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and name in err[0] and "error" in err[0]


# ------------------------------------------------------------------------- agents (Algorithm 1)
def _config(**kw):
    from hrl_from_scratch.agents.config import Config

    return Config(**kw)


def _trainer(**kw):
    from hrl_from_scratch.agents.config import Config
    from hrl_from_scratch.agents.trainer import Trainer

    return Trainer(Config.preset("dissertation"), **kw)


AGENT_CASES = {
    "Config arch unknown": ("arch", lambda: _config(arch="gru")),
    "Config gating unknown": ("gating", lambda: _config(gating="hard")),
    "Config gamma > 1": ("gamma", lambda: _config(gamma=1.5)),
    "Config lr nan": ("lr", lambda: _config(lr=float("nan"))),
    "Config num_agents=0": ("num_agents", lambda: _config(num_agents=0)),
    "Config hidden_sizes zero": ("hidden_sizes", lambda: _config(hidden_sizes=(5, 0))),
    "Config.preset unknown": ("preset", lambda: __import__(
        "hrl_from_scratch.agents.config", fromlist=["Config"]).Config.preset("huge")),
    "Config.from_dict unknown key": ("config", lambda: __import__(
        "hrl_from_scratch.agents.config", fromlist=["Config"]).Config.from_dict({"gama": 0.9})),
    "Trainer seed negative": ("seed", lambda: _trainer(seed=-1)),
}


@pytest.mark.parametrize("case", list(AGENT_CASES))
def test_agent_api_refuses(case):
    name, call = AGENT_CASES[case]
    raises_naming(name, call)


def _pickled_checkpoint(tmp_path):
    return _zip_with(tmp_path, _ours(**{"params/W.npy": _npy(
        np.array([{"a": 1}], dtype=object), allow_pickle=True)}))


CLI_AGENT_CASES = {
    "train length too short": (lambda p: ["train", "--length", "2", "--out", str(p)], "--length"),
    "train agents zero": (lambda p: ["train", "--agents", "0", "--out", str(p)], "--agents"),
    "train unknown --set key": (lambda p: ["train", "--set", "gama=0.9", "--out", str(p)],
                                "gama"),
    "train resume without checkpoint": (lambda p: ["train", "--resume", "--out", str(p)],
                                        "--resume"),
    "evaluate missing checkpoint": (lambda p: ["evaluate", str(p / "none.npz")], "CHECKPOINT"),
    "evaluate pickled checkpoint": (lambda p: ["evaluate", str(_pickled_checkpoint(p))],
                                    "CHECKPOINT"),
}


@pytest.mark.parametrize("case", list(CLI_AGENT_CASES))
def test_cli_agent_commands_exit_2_with_one_line(case, tmp_path, capsys):
    argv, name = CLI_AGENT_CASES[case]
    assert main(argv(tmp_path)) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and name in err[0]
