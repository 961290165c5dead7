"""Exercise (notebook 03): the backward pass of one LSTM step, peepholes included.

Task. The forward step (rnn/lstm.py, LSTMCell.step_forward) is, with s = x W + h_prev U + b
split into the slices f | i | o | g, and the diagonal peepholes p_f, p_i, p_o when
cell.peepholes is True (take them as 0 otherwise):
    f = sigm(s_f + p_f m_prev),  i = sigm(s_i + p_i m_prev),  g = tanh(s_g)
    m = f * m_prev + i * g,      o = sigm(s_o + p_o m),       h = o * tanh(m)
Given dh = dL/dh and dm_next = dL/dm (what step t + 1 sends back into this step's cell), return
the gradients of the step's inputs and parameters:
    ds_o = dh * tanh(m) * o (1 - o)
    dm   = dm_next + dh * o * (1 - tanh(m)^2) + ds_o * p_o
    ds_f = dm * m_prev * f (1 - f);   ds_i = dm * g * i (1 - i);   ds_g = dm * i * (1 - g^2)
    dm_prev = dm * f + ds_f * p_f + ds_i * p_i;   dh_prev = ds U^T;   dx = ds W^T
    dW = x^T ds;   dU = h_prev^T ds;   db = sum over the batch of ds
    dp_f = sum over the batch of ds_f * m_prev;   dp_i = ... ds_i * m_prev;   dp_o = ... ds_o * m

Signature and shapes (B rows, D inputs, H cells):
    lstm_step_backward(cell, dstate, cache) -> (dx, dstate_prev, grads)
    cell: an LSTMCell; cell.params["W"] (D, 4H), ["U"] (H, 4H), ["b"] (4H,), and with
        peepholes ["p_f"], ["p_i"], ["p_o"] (H,); gate_slice("f", H) gives the columns of a gate.
    dstate: LSTMState(h=dh (B, H), m=dm_next (B, H))
    cache: (x, h_prev, m_prev, f, i, o, g, m, tanh_m), as step_forward returns it; x (B, D),
        the rest (B, H).
    dx (B, D); dstate_prev: LSTMState(dh_prev (B, H), dm_prev (B, H));
    grads: {"W": (D, 4H), "U": (H, 4H), "b": (4H,)} and, with peepholes, "p_f", "p_i", "p_o" (H,)
It mirrors the method LSTMCell.step_backward(self, dstate, cache), with the cell for self. The
checker's first cases have no peepholes, the last ones have.

Solution: `hrl_from_scratch.rnn.lstm.LSTMCell.step_backward`.

Typical mistakes:
- a missing transpose: dW = ds^T x, or dx = ds W (the shapes say which);
- the gate columns in another order than f, i, o, g (PyTorch's is i, f, g, o);
- a forgotten gate derivative: ds_f without f (1 - f), ds_g without 1 - g^2;
- dm_next not added into dm, so the cell-state gradient from step t + 1 is dropped;
- dm_prev = dm_next * f (or dm_prev missing): the cell-state gradient not carried to the
  previous step;
- the peephole terms: ds_o p_o missing from dm, or ds_f p_f + ds_i p_i from dm_prev;
- db as the batch mean instead of the sum.
"""

import functools

import numpy as np

from hrl_from_scratch.core.gradcheck import randomize_params, rel_error
from hrl_from_scratch.exercises.report import (
    BACKWARD_WRITES_HINT,
    BACKWARD_WRITES_PROBLEM,
    TOL,
    Case,
    central_differences,
    join_hints,
    permuted_blocks,
    run,
)
from hrl_from_scratch.rnn.lstm import GATES, LSTMCell, LSTMState, gate_slice

EXERCISE = "lstm_step_backward"
SOLUTION = (LSTMCell.step_backward,)   # shown after the exercise
NAMES = ("grads['b']", "grads['W']", "grads['U']", "dx", "dstate_prev.h", "dstate_prev.m")


def stub(cell, dstate, cache):
    """(LSTMState(dh, dm_next), cache) -> (dx, LSTMState(dh_prev, dm_prev), grads): grads
    {"W", "U", "b"}, and "p_f", "p_i", "p_o" when cell.peepholes."""
    raise NotImplementedError("write lstm_step_backward")


def _setup(seed, B, D, H, upstream, peepholes):
    rng = np.random.default_rng(seed)
    cell = randomize_params(LSTMCell(D, H, rng, peepholes=peepholes), rng)
    x, h_prev, m_prev = rng.normal(size=(B, D)), rng.normal(size=(B, H)), rng.normal(size=(B, H))
    _, cache = cell.step_forward(x, LSTMState(h_prev, m_prev))
    dh = rng.normal(size=(B, H)) * (upstream != "dm_next only")
    dm = rng.normal(size=(B, H)) * (upstream != "dh only")
    return cell, LSTMState(dh, dm), cache


PEEPHOLES = ("p_f", "p_i", "p_o")


def names(peepholes):
    return NAMES[:3] + (tuple(f"grads['{k}']" for k in PEEPHOLES) if peepholes else ()) + NAMES[3:]


def flatten_result(dx, dstate_prev, grads):
    """The student's (or library's) outputs under the names the report uses."""
    out = {f"grads['{k}']": grads.get(k) for k in ("b", "W", "U") + PEEPHOLES}
    return out | {"dx": dx, "dstate_prev.h": dstate_prev[0], "dstate_prev.m": dstate_prev[1]}


def _numeric(cell, dstate, cache):
    x, h_prev, m_prev = (a.copy() for a in cache[:3])

    def loss():
        st, _ = cell.step_forward(x, LSTMState(h_prev, m_prev))
        return float(np.sum(st.h * dstate.h) + np.sum(st.m * dstate.m))

    arrays = {f"grads['{k}']": a for k, a in cell.params.items()}
    return central_differences(loss, arrays | {"dx": x, "dstate_prev.h": h_prev,
                                               "dstate_prev.m": m_prev})


PROBE_HINTS = {
    "dh only": "Here dm_next = 0, so every gradient comes through h = o tanh(m): "
               "ds_o = dh tanh(m) o (1 - o), and dm = dh o (1 - tanh(m)^2) (+ ds_o p_o).",
    "dm_next only": "Here dh = 0 and only the cell gradient dm_next arrives from step t + 1: "
                    "dm must start from dm_next, and dm_prev = dm * f carries it on.",
    "both": "",
}


@functools.cache   # the same cases every call: built once
def cases():
    specs = [(1, 1, 1, "dh only", False), (2, 3, 2, "dm_next only", False),
             (3, 2, 3, "both", False), (3, 2, 2, "both", True), (1, 3, 1, "dh only", True),
             (1, 4, 1, "both", False), (4, 1, 2, "both", True)]
    out = []
    for n, (B, D, H, upstream, peep) in enumerate(specs):
        def make(seed=200 + n, B=B, D=D, H=H, upstream=upstream, peep=peep):
            return _setup(seed, B, D, H, upstream, peep)

        cell, dstate, cache = make()
        expected = flatten_result(*cell.step_backward(dstate, cache))
        numeric = _numeric(cell, dstate, cache) if n < 5 else {}
        label = f"B={B}, D={D}, H={H}, upstream {upstream}" + (", peepholes" if peep else "")
        out.append(Case(label, make, ("cell", "dstate", "cache"),
                        {k: expected[k] for k in names(peep)}, numeric, PROBE_HINTS[upstream]))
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
    "grads['p_f']": "dp_f = (ds_f * m_prev).sum(axis=0): f peeps at m_prev, shape (H,).",
    "grads['p_i']": "dp_i = (ds_i * m_prev).sum(axis=0): i peeps at m_prev, shape (H,).",
    "grads['p_o']": "dp_o = (ds_o * m).sum(axis=0): o peeps at the new cell m, shape (H,).",
    "dx": "dx = ds W^T, shape (B, D).",
    "dstate_prev.h": "dh_prev = ds U^T, shape (B, H).",
    "dstate_prev.m": "dm_prev = dm * f (+ ds_f * p_f + ds_i * p_i with peepholes), with dm = "
                     "dm_next + dh * o * (1 - tanh(m)^2) (+ ds_o * p_o): the cell-state gradient "
                     "is carried to the previous step through the forget gate.",
}
PEEPHOLE_MISTAKES = [   # (the peepholes whose terms are left out, the hint)
    (("p_o",), "With peepholes, o = sigm(s_o + p_o m) reads the new cell m, so dm also gets "
               "the term ds_o * p_o (compute ds_o first)."),
    (("p_f", "p_i"), "With peepholes, f and i read m_prev, so dm_prev = dm * f + ds_f * p_f + "
                     "ds_i * p_i."),
]


def _without(cell, dstate, cache, peepholes):
    """The library's backward with the terms of these peepholes left out of dm / dm_prev (their
    weights set to 0 in a copy: backward reads them only there)."""
    copy = LSTMCell.__new__(LSTMCell)
    copy.__dict__.update(cell.__dict__)
    copy.params = {k: np.zeros_like(v) if k in peepholes else v for k, v in cell.params.items()}
    return flatten_result(*copy.step_backward(dstate, cache))


def _matches(got, want, names):
    return all(got.get(k) is not None and np.shape(got[k]) == np.shape(want[k])
               and np.allclose(got[k], want[k], rtol=1e-9, atol=1e-12) for k in names)


def gate_of(name, index, H):
    """The gate whose column holds the worst entry of a (.., 4H) gradient, or None."""
    if index is None or not name.startswith("grads") or name.startswith("grads['p_"):
        return None
    return GATES[index[-1] // H]


def diagnose(case, mismatch, got, args):
    cell, dstate, cache = case.make()
    H, B = cell.hidden_size, cache[0].shape[0]
    if mismatch.got is None or mismatch.index is None:   # missing or a shape: the output's rule
        return OUTPUT_HINTS.get(mismatch.name, "")
    four_h = mismatch.name in ("grads['b']", "grads['W']", "grads['U']")
    order = permuted_blocks(mismatch.got, mismatch.want, GATES, H) if four_h else None
    if order is not None:
        torch = " (PyTorch's order)" if order == ["i", "f", "g", "o"] else ""
        return (f"Your columns hold the right gate slices in the order {', '.join(order)}{torch}; "
                "this library's order is f, i, o, g (Eq. (9)): put each slice of ds in the "
                "columns gate_slice(name, H) gives.")
    if cell.peepholes and any(got.get(f"grads['{k}']") is None for k in PEEPHOLES):
        return ("This case's cell has peepholes (cell.peepholes is True): dm gets ds_o * p_o, "
                "dm_prev gets ds_f * p_f + ds_i * p_i, and grads holds p_f, p_i and p_o too.")
    if (mismatch.name == "grads['b']" and B > 1
            and np.allclose(mismatch.got * B, mismatch.want, rtol=1e-9, atol=1e-12)):
        return "db is the sum of ds over the batch rows, not their mean."
    if cell.peepholes:
        for left_out, hint in PEEPHOLE_MISTAKES:
            if _matches(got, _without(cell, dstate, cache, left_out), case.expected):
                return hint
    gate = gate_of(mismatch.name, mismatch.index, H)
    if gate is not None and mismatch.name != "grads['b']":
        return OUTPUT_HINTS[mismatch.name] + " (db is right, so ds is right.)"
    if gate is not None:                                  # db: which slices of ds are wrong
        wrong = [k for k in GATES if rel_error(mismatch.got[gate_slice(k, H)],
                                               mismatch.want[gate_slice(k, H)]).max() > TOL]
        if set(wrong) == {"f", "i", "g"}:
            peep = " + ds_o * p_o" if cell.peepholes else ""
            return join_hints("The slices f, i, g of ds are wrong and o is right: the three "
                              "share dm, so dm itself is wrong, before any gate: dm = dm_next + "
                              f"dh * o * (1 - tanh(m)^2){peep}.", case.hint)
        if len(wrong) == 1:
            cols = f"{GATES.index(gate) * H}:{(GATES.index(gate) + 1) * H}"
            return f"Only the {gate} slice of ds (columns {cols}) is wrong. " + GATE_HINTS[gate]
        return f"The slices {', '.join(wrong)} of ds are wrong."
    if mismatch.name.startswith("grads['p_"):
        return OUTPUT_HINTS[mismatch.name]
    return OUTPUT_HINTS.get(mismatch.name, "")


def check_lstm_step_backward(fn):
    """Check lstm_step_backward(cell, dstate, cache) against LSTMCell.step_backward."""
    return run(EXERCISE, fn, cases(), unpack, diagnose,
               "LSTMCell.step_backward (and central differences in the first five)",
               coverage="batch 1 and width 1 included, with and without peepholes",
               writes_problem=BACKWARD_WRITES_PROBLEM, writes_hint=BACKWARD_WRITES_HINT)
