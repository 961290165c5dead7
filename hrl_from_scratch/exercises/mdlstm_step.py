"""Exercise (notebook 04): the backward pass of one MDLSTM direction's cell step.

Task. One directional sublayer of the MDLSTM (rnn/mdlstm_cell.py) runs the averaged-forget cell
at every grid position. With one forget gate per incoming dimension k (the neighbour "up", the
neighbour "left", and "time" when the grid is also recurrent in time) and N the number of
predecessors, the forward step is
    s = x W + sum_k h_k U_k + b,   slices f_k (one per dimension) | i | o | g
    m = i * g + inv_n * sum_k f_k * m_k,   inv_n = 1 / N;   h = o * tanh(m)
Given dh = dL/dh and dm_in = dL/dm (from the cells that read this one), return
    dm    = dm_in + dh * o * (1 - tanh(m)^2)
    ds_o  = dh * tanh(m) * o (1 - o);  ds_i = dm * g * i (1 - i);  ds_g = dm * i * (1 - g^2)
    ds_fk = dm * inv_n * m_k * f_k (1 - f_k)
    dm_k  = dm * inv_n * f_k;   dh_k = ds U_k^T;   dx = ds W^T
    dW = x^T ds;   dU_k = h_k^T ds;   db = sum over rows of ds

Signature and shapes (one direction, so a leading direction axis of size 1; M rows = batch x
cells; D inputs, H cells, G = (number of dims + 3) H pre-activation columns):
    mdlstm_step_backward(cell, dstate, cache) -> (dx, dpreds, grads)
    cell: an MDLSTMCell with n_directions=1; cell.dims names the dimensions; cell.params["W"]
        (1, D, G), ["U_<dim>"] (1, H, G), ["b"] (1, G); cell.gate_slice("f_up") gives a gate's
        columns.
    dstate: LSTMState(h=dh (1, M, H), m=dm_in (1, M, H))
    cache: (x, (preds, inv_n, f, i, o, g, tanh_m)) as step_forward returns it: x (1, M, D);
        preds {dim: LSTMState(h_k, m_k)}, each (1, M, H); inv_n (M, 1); f {dim: f_k (1, M, H)};
        i, o, g, tanh_m (1, M, H).
    dx (1, M, D); dpreds {dim: LSTMState(dh_k, dm_k)}, each (1, M, H);
    grads: {"W": (1, D, G), "U_<dim>": (1, H, G) for every dim, "b": (1, G)}
Transpose only the last two axes of a stack of matrices, np.swapaxes(a, -1, -2); `@` then
multiplies direction by direction. It mirrors MDLSTMCell.step_backward(self, dstate, cache).

Solution: `hrl_from_scratch.rnn.mdlstm_cell.MDLSTMCell.step_backward` (which calls
`recurrent_step_backward` for everything but W, b and dx).

Typical mistakes:
- inv_n left out of dm_k or ds_fk (Graves' plain sum instead of the average);
- one forget gate used for every predecessor, or "up" and "left" hard-coded (a grid recurrent
  in time has a third dimension);
- a missing gate derivative, as in the LSTM;
- the gate columns in another order than the cell's (forget gates first, then i, o, g);
- a.T on a stack of matrices: it reverses all three axes;
- dm_in not added into dm, so the gradient from the cells that read this one is lost.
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
    scale_of,
)
from hrl_from_scratch.rnn.lstm import LSTMState
from hrl_from_scratch.rnn.mdlstm_cell import MDLSTMCell

EXERCISE = "mdlstm_step_backward"
SOLUTION = (MDLSTMCell.step_backward, MDLSTMCell.recurrent_step_backward)


def stub(cell, dstate, cache):
    """(LSTMState(dh, dm_in), cache) -> (dx, {dim: LSTMState(dh_k, dm_k)}, grads)."""
    raise NotImplementedError("write mdlstm_step_backward")


def _setup(seed, dims, M, D, H, inv_n, upstream):
    rng = np.random.default_rng(seed)
    cell = randomize_params(MDLSTMCell(D, H, rng, dims, n_directions=1), rng)
    x = rng.normal(size=(1, M, D))
    preds = {k: LSTMState(rng.normal(size=(1, M, H)), rng.normal(size=(1, M, H))) for k in dims}
    _, cache = cell.step_forward(x, preds, np.array(inv_n, dtype=float).reshape(M, 1))
    dh = rng.normal(size=(1, M, H)) * (upstream != "dm_in only")
    dm = rng.normal(size=(1, M, H)) * (upstream != "dh only")
    return cell, LSTMState(dh, dm), cache


def names(dims):
    return (["grads['b']", "grads['W']"] + [f"grads['U_{k}']" for k in dims] + ["dx"]
            + [f"dpreds['{k}'].{a}" for k in dims for a in ("h", "m")])


def flatten_result(dims, dx, dpreds, grads):
    out = {"grads['b']": grads.get("b"), "grads['W']": grads.get("W"), "dx": dx}
    for k in dims:
        out[f"grads['U_{k}']"] = grads.get(f"U_{k}")
        pair = dpreds.get(k) if isinstance(dpreds, dict) else None
        out[f"dpreds['{k}'].h"] = None if pair is None else pair[0]
        out[f"dpreds['{k}'].m"] = None if pair is None else pair[1]
    return out


def _numeric(cell, dstate, cache):
    x, (preds, inv_n, *_) = cache
    x = x.copy()
    preds = {k: LSTMState(p.h.copy(), p.m.copy()) for k, p in preds.items()}

    def loss():
        st, _ = cell.step_forward(x, preds, inv_n)
        return float(np.sum(st.h * dstate.h) + np.sum(st.m * dstate.m))

    arrays = {"grads['b']": cell.params["b"], "grads['W']": cell.params["W"], "dx": x}
    for k in cell.dims:
        arrays[f"grads['U_{k}']"] = cell.params[f"U_{k}"]
        arrays[f"dpreds['{k}'].h"], arrays[f"dpreds['{k}'].m"] = preds[k].h, preds[k].m
    return central_differences(loss, arrays)


PROBE_HINTS = {
    "dh only": "Here dm_in = 0, so every gradient comes through h = o tanh(m).",
    "dm_in only": "Here dh = 0 and only dm_in arrives: dm must start from dm_in.",
    "both": "",
}
UP_LEFT, WITH_TIME = ("up", "left"), ("up", "left", "time")


@functools.cache   # the same cases every call: built once
def cases():
    specs = [(UP_LEFT, 1, 1, 1, [0.5], "dh only"),
             (UP_LEFT, 3, 2, 2, [1.0, 0.5, 0.5], "dm_in only"),
             (WITH_TIME, 2, 3, 1, [1 / 3, 0.5], "both"),
             (UP_LEFT, 4, 1, 3, [1.0, 0.5, 0.5, 0.5], "both")]
    out = []
    for n, (dims, M, D, H, inv_n, upstream) in enumerate(specs):
        def make(seed=300 + n, dims=dims, M=M, D=D, H=H, inv_n=inv_n, upstream=upstream):
            return _setup(seed, dims, M, D, H, inv_n, upstream)

        cell, dstate, cache = make()
        expected = flatten_result(dims, *cell.step_backward(dstate, cache))
        hint = PROBE_HINTS[upstream]
        if dims == WITH_TIME:
            hint = join_hints("This grid is recurrent in time: three dimensions, up, left and "
                              "time. Loop over cell.dims instead of naming up and left.", hint)
        out.append(Case(f"dims {'/'.join(dims)}, M={M}, D={D}, H={H}, upstream {upstream}", make,
                        ("cell", "dstate", "cache"), {k: expected[k] for k in names(dims)},
                        _numeric(cell, dstate, cache) if n < 3 else {}, hint,
                        info={"dims": dims}))
    return out


def unpack(result, case):
    if not (isinstance(result, tuple) and len(result) == 3):
        raise ValueError(f"expected the tuple (dx, dpreds, grads), got {type(result).__name__}.")
    dx, dpreds, grads = result
    if not isinstance(dpreds, dict) or not isinstance(grads, dict):
        raise ValueError("expected dpreds and grads as dicts (dpreds keyed by dimension, grads "
                         "by parameter name).")
    return flatten_result(case.info["dims"], dx, dpreds, grads)


OUTPUT_HINTS = {
    "grads['W']": "dW = x^T ds with the last two axes transposed: np.swapaxes(x, -1, -2) @ ds.",
    "dx": "dx = ds W^T: ds @ np.swapaxes(W, -1, -2).",
    "grads['b']": "db sums ds over the M rows: ds.sum(axis=1), shape (1, G).",
}


def output_hint(name):
    if name in OUTPUT_HINTS:
        return OUTPUT_HINTS[name]
    if name.startswith("grads['U_"):
        return "dU_k = h_k^T ds, with h_k the predecessor's h along that dimension."
    if name.endswith(".h"):
        return "dh_k = ds U_k^T: each predecessor's h reaches s through its own U_k."
    return ("dm_k = dm * inv_n * f_k: the averaged forget sum gives predecessor k the share "
            "inv_n * f_k of dm.")


GATE_HINTS = {
    "i": "ds_i = dm * g * i * (1 - i).",
    "o": "ds_o = dh * tanh(m) * o * (1 - o): the output gate sees dh, not dm.",
    "g": "ds_g = dm * i * (1 - g^2).",
}


def _gate_hint(gate):
    if gate.startswith("f_"):
        k = gate[2:]
        return (f"ds_{gate} = dm * inv_n * m_{k} * f_{k} * (1 - f_{k}): each forget gate scales "
                "its own predecessor's cell, and the sum is averaged by inv_n.")
    return GATE_HINTS[gate]


def diagnose(case, mismatch, got, args):
    cell, _, cache = case.make()
    inv_n, H = cache[1][1], cell.hidden_size
    if mismatch.got is None or mismatch.index is None:
        return join_hints(output_hint(mismatch.name),
                          "Transpose stacks with np.swapaxes(a, -1, -2); a.T reverses every axis.")
    if mismatch.name.startswith("grads"):
        order = permuted_blocks(mismatch.got, mismatch.want, cell.gates, H)
        if order is not None:
            return (f"Your columns hold the right gate slices in the order {', '.join(order)}; "
                    f"this cell's order is {', '.join(cell.gates)} (the forget gates first, one "
                    "per dimension, then i, o, g): put each slice of ds in the columns "
                    "cell.gate_slice(name) gives.")
    if mismatch.name.endswith(".m") and np.allclose(mismatch.got * inv_n, mismatch.want,
                                                    rtol=1e-9, atol=1e-12):
        return "dm_k is missing the factor inv_n = 1/N of the averaged forget sum."
    if mismatch.name.startswith("grads") and mismatch.name != "grads['b']":
        return output_hint(mismatch.name) + " (db is right, so ds is right.)"
    if mismatch.name == "grads['b']":
        wrong = [g for g in cell.gates if rel_error(
            mismatch.got[..., cell.gate_slice(g)],
            mismatch.want[..., cell.gate_slice(g)]).max() > TOL]
        if {"i", "g"} <= set(wrong) and "o" not in wrong and not (
                set(cell.gates) - {"o"} - set(wrong)):
            return join_hints(f"The slices {', '.join(wrong)} of ds are wrong and o is right: "
                              "they share dm, so dm is wrong before any gate: dm = dm_in + "
                              "dh * o * (1 - tanh(m)^2).", case.hint)
        forget = [g for g in wrong if g.startswith("f_")]
        if len(wrong) == 1 or (wrong and len(forget) == len(wrong)):
            gate = wrong[0]
            sl = cell.gate_slice(gate)
            c = scale_of(mismatch.got[..., sl], mismatch.want[..., sl], min_size=1)
            scaled = ("" if c is None else f"Your {gate} slice is zero. " if c == 0 else
                      f"Your {gate} slice is {c:.4g} times the library's. ")
            which = (f"Only the {gate} slice of ds is wrong. " if len(wrong) == 1 else
                     f"The forget slices {', '.join(wrong)} of ds are wrong. ")
            hint = which + scaled + _gate_hint(gate)
            missing = [g for g in cell.gates if g.startswith("f_") and g in wrong
                       and not np.any(mismatch.got[..., cell.gate_slice(g)])]
            if missing:
                hint = join_hints(hint, case.hint)
            return hint
        return f"The slices {', '.join(wrong)} of ds are wrong."
    return output_hint(mismatch.name)


def check_mdlstm_direction_backward(fn):
    """Check mdlstm_step_backward(cell, dstate, cache) against MDLSTMCell.step_backward."""
    return run(EXERCISE, fn, cases(), unpack, diagnose,
               "MDLSTMCell.step_backward (and central differences in the first three)",
               coverage="one row and width 1 included, a grid recurrent in time too",
               writes_problem=BACKWARD_WRITES_PROBLEM, writes_hint=BACKWARD_WRITES_HINT)
