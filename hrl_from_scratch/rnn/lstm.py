"""The LSTM cell of Fig. 5 and its sequence layer (Fig. 6), with hand-written backward steps.

Gate order f, i, o, g, as in Eq. (9). With s = x W + h_{t-1} U + b split into four H-wide slices:
    f = sigm(s_f + p_f * m_{t-1})        forget gate
    i = sigm(s_i + p_i * m_{t-1})        input gate
    g = tanh(s_g)                        cell proposal
    m_t = f * m_{t-1} + i * g            the cell (the UPDATE operation of Eq. (7))
    o = sigm(s_o + p_o * m_t)            output gate
    h_t = o * tanh(m_t)                  (Eq. (8) outside COPY)
The peepholes p_f, p_i, p_o are diagonal (one weight per unit) and optional.
Rows are batch entries: the text's `U h` for one column vector is `h @ U` here.
Shapes: W (D, 4H), U (H, 4H), b (4H,); the forget slice of b starts at 1.
"""

from typing import NamedTuple

import numpy as np

from hrl_from_scratch.core import init
from hrl_from_scratch.core.functional import sigmoid
from hrl_from_scratch.core.validate import check_int, check_rng
from hrl_from_scratch.rnn.sequence import SequenceLayer, StepCell

GATES = ("f", "i", "o", "g")


def gate_slice(name, H, gates=GATES + ("z",), through=None):
    """The columns of gate `name` in a pre-activation whose gates are laid side by side in the
    order `gates`, each H wide except the M3LSTM's boundary indicator "z" (1 wide, after g).

    The one gate-layout helper of the package: the LSTM (f | i | o | g), the M3LSTM
    (f | i | o | g | z), the MDLSTM (f_up | f_left [| f_time] | i | o | g, passed as `gates`)
    and their fast twins all reach a gate's block through it. through: the last gate of a run of
    neighbouring gates, e.g. gate_slice("f", H, through="o") is the f, i, o block.
    """
    k = gates.index(name)
    last = gates.index(name if through is None else through)
    if last < k:
        raise ValueError(f"through: expected a gate at or after {name!r} in {gates}, "
                         f"got {through!r}")
    return slice(k * H, last * H + (1 if gates[last] == "z" else H))


class LSTMState(NamedTuple):
    h: np.ndarray  # (B, H) hidden output
    m: np.ndarray  # (B, H) cell ("memory"), the dissertation's m


def init_lstm_params(rng, D, H, peepholes, forget_bias=1.0):
    """W: Xavier per gate; U: orthogonal per gate; b: zeros except forget_bias on the f slice."""
    W = np.concatenate([init.xavier_uniform(rng, D, H) for _ in GATES], axis=1)
    U = np.concatenate([init.orthogonal(rng, (H, H)) for _ in GATES], axis=1)
    b = np.zeros(gate_slice("g", H).stop)
    b[gate_slice("f", H)] = forget_bias
    params = {"W": W, "U": U, "b": b}
    if peepholes:
        params.update(p_f=np.zeros(H), p_i=np.zeros(H), p_o=np.zeros(H))
    return params


class LSTMCell(StepCell):
    """One LSTM step. forward(x (B, D), state) -> (state_new, cache), state = LSTMState(h, m)."""

    state_type = LSTMState

    def __init__(self, input_size, hidden_size, rng, peepholes=False, forget_bias=1.0,
                 dtype=np.float64):
        super().__init__()
        self.input_size = check_int("input_size", input_size, low=1)
        self.hidden_size = check_int("hidden_size", hidden_size, low=1)
        check_rng("rng", rng)
        self.peepholes = bool(peepholes)
        params = init_lstm_params(rng, self.input_size, self.hidden_size, self.peepholes,
                                  forget_bias)
        self.params = {k: v.astype(dtype) for k, v in params.items()}

    def zero_state(self, B, dtype=np.float64):
        z = np.zeros((B, self.hidden_size), dtype=dtype)
        return LSTMState(z, z.copy())

    def step_forward(self, x, state):
        """f, i, o, g from s = x W + h_prev U + b (+ peepholes); m = f m_prev + i g; h = o tanh m.
        """
        p, H = self.params, self.hidden_size
        h_prev, m_prev = state
        s = x @ p["W"] + h_prev @ p["U"] + p["b"]
        s_f, s_i = s[:, gate_slice("f", H)], s[:, gate_slice("i", H)]
        s_o, s_g = s[:, gate_slice("o", H)], s[:, gate_slice("g", H)]
        if self.peepholes:
            s_f = s_f + p["p_f"] * m_prev
            s_i = s_i + p["p_i"] * m_prev
        f, i, g = sigmoid(s_f), sigmoid(s_i), np.tanh(s_g)
        m = f * m_prev + i * g
        if self.peepholes:
            s_o = s_o + p["p_o"] * m
        o = sigmoid(s_o)
        tanh_m = np.tanh(m)
        h = o * tanh_m
        cache = (x, h_prev, m_prev, f, i, o, g, m, tanh_m)
        return LSTMState(h, m), cache

    def step_backward(self, dstate, cache):
        """(dstate_new, cache) -> (dx, dstate_prev, grads).

        dm = dm_next + dh o (1 - tanh^2 m) [+ ds_o p_o]; ds_o = dh tanh(m) o (1 - o);
        ds_f = dm m_prev f (1 - f); ds_i = dm g i (1 - i); ds_g = dm i (1 - g^2);
        dm_prev = dm f [+ ds_f p_f + ds_i p_i]; dh_prev = ds U^T; dx = ds W^T.
        """
        p, H = self.params, self.hidden_size
        x, h_prev, m_prev, f, i, o, g, m, tanh_m = cache
        dh, dm_next = dstate
        ds_o = dh * tanh_m * o * (1.0 - o)
        dm = dm_next + dh * o * (1.0 - tanh_m * tanh_m)
        if self.peepholes:
            dm = dm + ds_o * p["p_o"]
        ds_f = dm * m_prev * f * (1.0 - f)
        ds_i = dm * g * i * (1.0 - i)
        ds_g = dm * i * (1.0 - g * g)
        dm_prev = dm * f
        ds = np.empty((x.shape[0], gate_slice("g", H).stop), dtype=np.result_type(x, dh))
        ds[:, gate_slice("f", H)], ds[:, gate_slice("i", H)] = ds_f, ds_i
        ds[:, gate_slice("o", H)], ds[:, gate_slice("g", H)] = ds_o, ds_g
        grads = {"W": x.T @ ds, "U": h_prev.T @ ds, "b": ds.sum(axis=0)}
        if self.peepholes:
            dm_prev = dm_prev + ds_f * p["p_f"] + ds_i * p["p_i"]
            grads.update(p_f=(ds_f * m_prev).sum(axis=0), p_i=(ds_i * m_prev).sum(axis=0),
                         p_o=(ds_o * m).sum(axis=0))
        return ds @ p["W"].T, LSTMState(ds @ p["U"].T, dm_prev), grads


class LSTM(SequenceLayer):
    """An LSTM over x (T, B, D): the loop of LSTMCell steps of rnn/sequence.py (Fig. 6 unrolled).

    forward(x, state0=None, truncate=None) -> ((hs (T, B, H), final LSTMState), cache)
    backward((dhs, dfinal), cache) -> ((dx, dstate0), grads)    (dstate0 is None if state0 was)
    This is the readable reference; fast/lstm.FastLSTM computes the same with the input
    projections and the weight gradients taken out of the time loop.
    """

    def __init__(self, input_size, hidden_size, rng, peepholes=False, forget_bias=1.0,
                 dtype=np.float64):
        super().__init__(LSTMCell(input_size, hidden_size, rng, peepholes, forget_bias, dtype))
        self.peepholes = self.cell.peepholes
