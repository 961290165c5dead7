"""Exercise (notebook 03): the backward pass of one LSTM step.

Task. The forward step (rnn/lstm.py, LSTMCell.step_forward, no peepholes) is, with
s = x W + h_prev U + b split into the slices f | i | o | g:
    f, i, o = sigm(s_f), sigm(s_i), sigm(s_o);   g = tanh(s_g)
    m = f * m_prev + i * g;   h = o * tanh(m)
Given dh = dL/dh and dm_next = dL/dm (what step t + 1 sends back into this step's cell), return
the gradients of the step's inputs and parameters:
    dm   = dm_next + dh * o * (1 - tanh(m)^2)
    ds_o = dh * tanh(m) * o (1 - o);   ds_f = dm * m_prev * f (1 - f)
    ds_i = dm * g * i (1 - i);         ds_g = dm * i * (1 - g^2)
    dm_prev = dm * f;   dh_prev = ds U^T;   dx = ds W^T
    dW = x^T ds;   dU = h_prev^T ds;   db = sum over the batch of ds

Signature and shapes (B rows, D inputs, H cells):
    lstm_step_backward(cell, dstate, cache) -> (dx, dstate_prev, grads)
    cell: an LSTMCell; cell.params["W"] (D, 4H), ["U"] (H, 4H), ["b"] (4H,); gate_slice("f", H)
        gives the columns of a gate.
    dstate: LSTMState(h=dh (B, H), m=dm_next (B, H))
    cache: (x, h_prev, m_prev, f, i, o, g, m, tanh_m), as step_forward returns it; x (B, D),
        the rest (B, H).
    dx (B, D); dstate_prev: LSTMState(dh_prev (B, H), dm_prev (B, H));
    grads: {"W": (D, 4H), "U": (H, 4H), "b": (4H,)}
It mirrors the method LSTMCell.step_backward(self, dstate, cache), with the cell for self.

Solution: `hrl_from_scratch.rnn.lstm.LSTMCell.step_backward`.

Typical mistakes:
- a missing transpose: dW = ds^T x, or dx = ds W (the shapes say which);
- a forgotten gate derivative: ds_f without f (1 - f), ds_g without 1 - g^2;
- dm_next not added into dm, so the cell-state gradient from step t + 1 is dropped;
- dm_prev = dm_next * f (or dm_prev missing): the cell-state gradient not carried to the
  previous step;
- the tanh(m) path of dh left out of dm;
- db as the batch mean instead of the sum.
"""

import functools

import numpy as np

from hrl_from_scratch.core.gradcheck import randomize_params, rel_error
from hrl_from_scratch.exercises.report import TOL, Case, central_differences, join_hints, run
from hrl_from_scratch.rnn.lstm import GATES, LSTMCell, LSTMState, gate_slice

EXERCISE = "lstm_step_backward"
NAMES = ("grads['b']", "grads['W']", "grads['U']", "dx", "dstate_prev.h", "dstate_prev.m")


def stub(cell, dstate, cache):
    """(LSTMState(dh, dm_next), cache) -> (dx, LSTMState(dh_prev, dm_prev), {"W", "U", "b"})."""
    raise NotImplementedError("write lstm_step_backward")


def _setup(seed, B, D, H, upstream):
    rng = np.random.default_rng(seed)
    cell = randomize_params(LSTMCell(D, H, rng), rng)
    x, h_prev, m_prev = rng.normal(size=(B, D)), rng.normal(size=(B, H)), rng.normal(size=(B, H))
    _, cache = cell.step_forward(x, LSTMState(h_prev, m_prev))
    dh = rng.normal(size=(B, H)) * (upstream != "dm_next only")
    dm = rng.normal(size=(B, H)) * (upstream != "dh only")
    return cell, LSTMState(dh, dm), cache


def flatten_result(dx, dstate_prev, grads):
    """The student's (or library's) outputs under the names the report uses."""
    return {"grads['b']": grads.get("b"), "grads['W']": grads.get("W"),
            "grads['U']": grads.get("U"), "dx": dx, "dstate_prev.h": dstate_prev[0],
            "dstate_prev.m": dstate_prev[1]}


def _numeric(cell, dstate, cache):
    x, h_prev, m_prev = (a.copy() for a in cache[:3])

    def loss():
        st, _ = cell.step_forward(x, LSTMState(h_prev, m_prev))
        return float(np.sum(st.h * dstate.h) + np.sum(st.m * dstate.m))

    return central_differences(loss, {"grads['W']": cell.params["W"], "grads['U']":
                                      cell.params["U"], "grads['b']": cell.params["b"],
                                      "dx": x, "dstate_prev.h": h_prev, "dstate_prev.m": m_prev})


PROBE_HINTS = {
    "dh only": "Here dm_next = 0, so every gradient comes through h = o tanh(m): "
               "ds_o = dh tanh(m) o (1 - o), and dm = dh o (1 - tanh(m)^2).",
    "dm_next only": "Here dh = 0 and only the cell gradient dm_next arrives from step t + 1: "
                    "dm must start from dm_next, and dm_prev = dm * f carries it on.",
    "both": "",
}


@functools.cache   # the same cases every call: built once
def cases():
    specs = [(1, 1, 1, "dh only"), (2, 3, 2, "dm_next only"), (3, 2, 3, "both"),
             (1, 4, 1, "both"), (4, 1, 2, "both")]
    out = []
    for n, (B, D, H, upstream) in enumerate(specs):
        def make(seed=200 + n, B=B, D=D, H=H, upstream=upstream):
            return _setup(seed, B, D, H, upstream)

        cell, dstate, cache = make()
        expected = flatten_result(*cell.step_backward(dstate, cache))
        numeric = _numeric(cell, dstate, cache) if n < 3 else {}
        out.append(Case(f"B={B}, D={D}, H={H}, upstream {upstream}", make,
                        ("cell", "dstate", "cache"), {k: expected[k] for k in NAMES}, numeric,
                        PROBE_HINTS[upstream]))
    return out


def unpack(result, case):
    if not (isinstance(result, tuple) and len(result) == 3):
        raise ValueError("expected the tuple (dx, dstate_prev, grads), got "
                         f"{type(result).__name__}" + (f" of length {len(result)}"
                                                       if isinstance(result, tuple) else "") + ".")
    dx, dstate_prev, grads = result
    if not (isinstance(dstate_prev, tuple) and len(dstate_prev) == 2):
        raise ValueError("expected dstate_prev = LSTMState(dh_prev, dm_prev), got "
                         f"{type(dstate_prev).__name__}.")
    if not isinstance(grads, dict):
        raise ValueError(f"expected grads as a dict with keys W, U, b, got {type(grads).__name__}.")
    return flatten_result(dx, dstate_prev, grads)


GATE_HINTS = {
    "f": "ds_f = dm * m_prev * f * (1 - f): the forget gate sees dm and needs the sigmoid's "
         "derivative f (1 - f).",
    "i": "ds_i = dm * g * i * (1 - i): the input gate sees dm and needs the sigmoid's derivative.",
    "o": "ds_o = dh * tanh(m) * o * (1 - o): the output gate sees dh (not dm) and needs the "
         "sigmoid's derivative.",
    "g": "ds_g = dm * i * (1 - g^2): the proposal g = tanh(s_g) needs tanh's derivative 1 - g^2.",
}
OUTPUT_HINTS = {
    "grads['b']": "db = ds.sum(axis=0), shape (4H,), with ds the four slices f | i | o | g.",
    "grads['W']": "dW = x^T ds, shape (D, 4H).",
    "grads['U']": "dU = h_prev^T ds, shape (H, 4H) (h_prev, the state the step read).",
    "dx": "dx = ds W^T, shape (B, D).",
    "dstate_prev.h": "dh_prev = ds U^T, shape (B, H).",
    "dstate_prev.m": "dm_prev = dm * f, with dm = dm_next + dh * o * (1 - tanh(m)^2): the "
                     "cell-state gradient is carried to the previous step through the forget "
                     "gate.",
}


def gate_of(name, index, H):
    """The gate whose column holds the worst entry of a (.., 4H) gradient, or None."""
    if index is None or not name.startswith("grads"):
        return None
    return GATES[index[-1] // H]


def diagnose(case, mismatch, got):
    cell, _, cache = case.make()
    H, B = cell.hidden_size, cache[0].shape[0]
    if mismatch.index is None:                       # a shape: the output's own rule says it
        return OUTPUT_HINTS.get(mismatch.name, "")
    if (mismatch.name == "grads['b']" and B > 1
            and np.allclose(mismatch.got * B, mismatch.want, rtol=1e-9, atol=1e-12)):
        return "db is the sum of ds over the batch rows, not their mean."
    gate = gate_of(mismatch.name, mismatch.index, H)
    if gate is not None and mismatch.name != "grads['b']" and got.get("grads['b']") is not None \
            and np.allclose(got["grads['b']"], case.expected["grads['b']"], rtol=1e-6):
        return OUTPUT_HINTS[mismatch.name] + " (db is right, so ds is right.)"
    if gate is not None and mismatch.name == "grads['b']":
        wrong = [k for k in GATES if rel_error(mismatch.got[gate_slice(k, H)],
                                               mismatch.want[gate_slice(k, H)]).max() > TOL]
        if {"f", "i", "g"} <= set(wrong):
            return join_hints(f"The slices {', '.join(wrong)} of ds are all wrong, so dm itself "
                              "is wrong, before any gate: dm = dm_next + dh * o * "
                              "(1 - tanh(m)^2).", case.hint)
    if gate is not None:
        cols = f"{gate_slice(gate, H).start}:{gate_slice(gate, H).stop}"
        return join_hints(f"The worst entry is in the {gate} slice (columns {cols}). "
                          + GATE_HINTS[gate], case.hint)
    return join_hints(OUTPUT_HINTS.get(mismatch.name, ""), case.hint)


def check_lstm_step_backward(fn):
    """Check lstm_step_backward(cell, dstate, cache) against LSTMCell.step_backward."""
    return run(EXERCISE, fn, cases(), unpack, diagnose,
               "LSTMCell.step_backward (and central differences in the first three)")
