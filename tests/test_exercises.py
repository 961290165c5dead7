"""The exercise checkers: each passes the library's own function, reports "not attempted" on its
stub, and fails the typical mistakes with a report that names the wrong output and says why."""

import numpy as np
import pytest

from hrl_from_scratch.agents.targets import lambda_returns
from hrl_from_scratch.core.gradcheck import numerical_grad
from hrl_from_scratch.exercises import (
    cd_gradient,
    cell_update,
    dueling_head,
    gae,
    lstm_step,
    mdlstm_step,
    numerical_gradient,
    straight_through,
)
from hrl_from_scratch.rbm.cd import cd_gradient as library_cd_gradient
from hrl_from_scratch.rnn.lstm import LSTMState
from hrl_from_scratch.rnn.m3lstm_step import cell_update as library_cell_update
from hrl_from_scratch.rnn.slope import straight_through_backward

CHECKERS = {
    "numerical_grad": (numerical_gradient.check_numerical_gradient, numerical_grad),
    "cd_gradient": (cd_gradient.check_cd_gradient, library_cd_gradient),
    "lstm_step_backward": (lstm_step.check_lstm_step_backward,
                           lambda cell, dstate, cache: cell.step_backward(dstate, cache)),
    "mdlstm_step_backward": (mdlstm_step.check_mdlstm_direction_backward,
                             lambda cell, dstate, cache: cell.step_backward(dstate, cache)),
    "straight_through_backward": (straight_through.check_straight_through_backward,
                                  straight_through_backward),
    "cell_update": (cell_update.check_cell_update, library_cell_update),
    "dueling_head_backward": (dueling_head.check_dueling_head_backward,
                              lambda head, dQ, cache: head.backward(dQ, cache)),
    "lambda_returns": (gae.check_gae, lambda_returns),
}
STUBS = {"numerical_grad": numerical_gradient.stub, "cd_gradient": cd_gradient.stub,
         "lstm_step_backward": lstm_step.stub, "mdlstm_step_backward": mdlstm_step.stub,
         "straight_through_backward": straight_through.stub, "cell_update": cell_update.stub,
         "dueling_head_backward": dueling_head.stub, "lambda_returns": gae.stub}


@pytest.mark.parametrize("name", CHECKERS)
def test_the_library_passes_its_own_checker(name):
    check, solution = CHECKERS[name]
    report = check(solution)
    assert report.passed, str(report)
    assert report.max_rel_error < 1e-12
    if report.numeric_error is not None:      # the reference itself agrees with the definition
        assert report.numeric_error < 1e-5
    assert str(report).startswith(f"{name}: passed.") and "\n" not in str(report)


@pytest.mark.parametrize("name", CHECKERS)
def test_the_stub_is_not_attempted_yet(name):
    report = CHECKERS[name][0](STUBS[name])
    assert report.status == "not attempted" and not report.attempted
    assert str(report).startswith(f"{name}: not attempted yet.")
    assert report._repr_markdown_().startswith(f"**`{name}`: not attempted yet.**")


def expect_failure(report, wrong, *words):
    """The report failed, names `wrong` as the wrong part, and its hint says each of `words`."""
    text = str(report)
    assert report.status == "failed", text
    assert report.wrong == wrong, text
    assert f"{wrong} is wrong" in text or f"input {wrong}" in text or wrong == "the call", text
    for w in words:
        assert w in report.hint, text
    assert "\n" not in text and "Traceback" not in text


# ---------------------------------------------------------------- 00: central differences

def _central(f, x, eps, *, one_sided=False, divisor=2.0, restore=True, rows=False):
    g = np.zeros_like(x)
    flat, gflat = (x, g) if rows else (x.reshape(-1), g.reshape(-1))
    base = f()
    for k in range(len(flat)):
        old = flat[k].copy() if rows else flat[k]
        flat[k] = old + eps
        up = f()
        flat[k] = old - eps
        down = base if one_sided else f()
        if restore:
            flat[k] = old
        gflat[k] = (up - (base if one_sided else down)) / (eps if one_sided else divisor * eps)
    return g


def test_numerical_grad_mistakes():
    check = numerical_gradient.check_numerical_gradient
    expect_failure(check(lambda f, x, eps=1e-6: _central(f, x, eps, one_sided=True)), "grad",
                   "one-sided")
    expect_failure(check(lambda f, x, eps=1e-6: _central(f, x, eps, divisor=1.0)), "grad",
                   "2 eps")
    expect_failure(check(lambda f, x, eps=1e-6: _central(f, x, eps, restore=False)), "x",
                   "x[k] = old")
    expect_failure(check(lambda f, x, eps=1e-6: _central(f, x, eps, rows=True)), "grad",
                   "whole row")
    expect_failure(check(lambda f, x, eps=1e-6: -numerical_grad(f, x, eps)), "grad", "sign")


def _precedence(f, x, eps=1e-6):
    g, flat = np.zeros_like(x), x.reshape(-1)
    for k in range(flat.size):
        old = flat[k]
        flat[k] = old + eps
        fp = f()
        flat[k] = old - eps
        fm = f()
        flat[k] = old
        g.reshape(-1)[k] = (fp - fm) / 2 * eps
    return g


def test_numerical_grad_that_ignores_eps_or_misplaces_a_bracket():
    check = numerical_gradient.check_numerical_gradient
    report = check(lambda f, x, eps=1e-6: numerical_grad(f, x, 1e-6))   # its own fixed step
    expect_failure(report, "grad", "does not use its eps argument")
    assert "eps = 0.03" in str(report)
    report = check(_precedence)
    expect_failure(report, "grad", "Operator precedence", "(2 * eps)")
    assert "put back" not in str(report)


# ---------------------------------------------------------------- 01: CD-k

def _cd(variant):
    def fn(rbm, v0, k, rng):
        B, v, p_last = v0.shape[0], v0, None
        steps = k + (variant == "k+1")
        for _ in range(steps):
            if variant == "own draws":
                h = rng.binomial(1, rbm.p_h_given_v(v)).astype(float)
                v_new = rng.binomial(1, rbm.p_v_given_h(h)).astype(float)
            else:
                h, p_last = rbm.sample_h(v, rng)
                v_new = (rbm.p_v_given_h(h) if variant == "p(v|h)"
                         else rbm.sample_v(h, rng))
            v = v if variant == "chain still" else v_new
        p0 = rbm.p_h_given_v(v0)
        pk = {"samples": lambda: rbm.sample_h(v, rng)[0],
              "p(h|v_k-1)": lambda: p_last}.get(variant, lambda: rbm.p_h_given_v(v))()
        sign = -1.0 if variant == "sign" else 1.0
        n = 1.0 if variant == "sum" else B
        if variant == "means":
            return {"W": np.outer(v0.mean(0), p0.mean(0)) - np.outer(v.mean(0), pk.mean(0)),
                    "a": (v0 - v).mean(0), "b": (p0 - pk).mean(0)}
        return {"W": sign * (v0.T @ p0 - v.T @ pk) / n, "a": sign * (v0 - v).sum(0) / n,
                "b": sign * (p0 - pk).sum(0) / n}
    return fn


def test_cd_gradient_mistakes():
    check = cd_gradient.check_cd_gradient
    assert check(_cd("right")).passed
    expect_failure(check(_cd("sign")), "grads['W']", "wrong sign")
    expect_failure(check(_cd("sum")), "grads['W']", "Average over the batch")
    expect_failure(check(_cd("k+1")), "grads['W']", "3 Gibbs steps instead of k = 2")
    expect_failure(check(_cd("chain still")), "grads['W']", "never moved")
    expect_failure(check(_cd("samples")), "grads['W']", "probabilities", "sampled h")


def test_each_cd_mistake_gets_its_own_hint():
    check = cd_gradient.check_cd_gradient
    hints = {}
    for variant, words in [("means", ("outer product of the means",)),
                           ("p(v|h)", ("wants the sampled v_k", "rbm.sample_v")),
                           ("p(h|v_k-1)", ("p(h | v_{k-1})", "p(h | v_k)")),
                           ("own draws", ("rng.binomial", "rbm.sample_h"))]:
        report = check(_cd(variant))
        expect_failure(report, "grads['W']", *words)
        hints[variant] = report.hint
    assert len(set(hints.values())) == 4


def test_draws_of_ones_own_that_are_the_librarys_are_not_blamed():
    """rng.random(p.shape) < p is exactly rbm.sample_h's draw: with the means mistake on top,
    the hint names the means, not the draws."""
    def fn(rbm, v0, k, rng):
        v = v0
        for _ in range(k):
            h = (rng.random((v.shape[0], rbm.n_hidden)) < rbm.p_h_given_v(v)).astype(float)
            v = rbm.sample_v(h, rng)
        p0, pk = rbm.p_h_given_v(v0), rbm.p_h_given_v(v)
        return {"W": np.outer(v0.mean(0), p0.mean(0)) - np.outer(v.mean(0), pk.mean(0)),
                "a": (v0 - v).mean(0), "b": (p0 - pk).mean(0)}

    report = cd_gradient.check_cd_gradient(fn)
    expect_failure(report, "grads['W']", "outer product of the means")
    assert "rng.random" not in report.hint


# ---------------------------------------------------------------- 03: LSTM step

def _lstm(variant):
    def fn(cell, dstate, cache):
        p = cell.params
        x, h_prev, m_prev, f, i, o, g, m, tanh_m = cache
        dh, dm_next = dstate
        peep = cell.peepholes and variant != "ignores peepholes"
        ds_o = dh * tanh_m * o * (1 - o)
        dm = (0.0 if variant == "dm_next dropped" else dm_next) + dh * o * (1 - tanh_m ** 2)
        if peep and variant != "no ds_o p_o":
            dm = dm + ds_o * p["p_o"]
        ds_f = dm * m_prev * (1.0 if variant == "no f'" else f * (1 - f))
        ds_i = dm * g * i * (1 - i)
        ds_g = dm * i * (1.0 if variant == "no g'" else 1 - g * g)
        dm_prev = dm_next * f if variant == "dm_prev from dm_next" else dm * f
        if peep and variant != "no ds_f p_f + ds_i p_i":
            dm_prev = dm_prev + ds_f * p["p_f"] + ds_i * p["p_i"]
        slices = (ds_i, ds_f, ds_g, ds_o) if variant == "torch order" else (ds_f, ds_i, ds_o, ds_g)
        ds = np.concatenate(slices, axis=1)
        dW = ds.T @ x if variant == "transpose" else x.T @ ds
        grads = {"W": dW, "U": h_prev.T @ ds, "b": ds.sum(0)}
        if peep:
            grads.update(p_f=(ds_f * m_prev).sum(0), p_i=(ds_i * m_prev).sum(0),
                         p_o=(ds_o * m).sum(0))
        return ds @ p["W"].T, LSTMState(ds @ p["U"].T, dm_prev), grads
    return fn


def test_lstm_step_backward_mistakes():
    check = lstm_step.check_lstm_step_backward
    assert check(_lstm("right")).passed
    expect_failure(check(_lstm("transpose")), "grads['W']", "dW = x^T ds")
    assert "transposed shape" in str(check(_lstm("transpose")))
    expect_failure(check(_lstm("no f'")), "grads['b']", "f slice", "f * (1 - f)")
    expect_failure(check(_lstm("no g'")), "grads['b']", "g slice", "1 - g^2")
    expect_failure(check(_lstm("dm_next dropped")), "grads['b']", "dm itself is wrong",
                   "dm must start from dm_next")
    expect_failure(check(_lstm("dm_prev from dm_next")), "dstate_prev.m", "carried to the "
                   "previous step")


def test_lstm_gate_order_and_peephole_terms():
    check = lstm_step.check_lstm_step_backward
    report = check(_lstm("torch order"))
    expect_failure(report, "grads['b']", "order i, f, g, o (PyTorch's order)", "f, i, o, g")
    assert "dm itself" not in str(report)
    expect_failure(check(_lstm("no ds_o p_o")), "grads['b']", "ds_o * p_o")
    expect_failure(check(_lstm("no ds_f p_f + ds_i p_i")), "dstate_prev.m",
                   "ds_f * p_f + ds_i * p_i")
    report = check(_lstm("ignores peepholes"))
    expect_failure(report, "grads['b']", "cell.peepholes is True")
    assert "peepholes" in report.case


def test_a_backward_that_writes_into_its_cache_is_caught():
    def writes(cell, dstate, cache):
        out = cell.step_backward(dstate, cache)
        cache[3][...] = 0.0
        return out

    expect_failure(lstm_step.check_lstm_step_backward(writes), "cache[3]", "new arrays")
    assert "a backward pass reads its inputs" in str(lstm_step.check_lstm_step_backward(writes))


def test_writing_into_an_input_of_a_forward_function_gets_the_generic_message():
    def writes(f, i, g, m_prev, zF, zU, zC):
        out = library_cell_update(f, i, g, m_prev, zF, zU, zC)
        m_prev *= 0.0
        return out

    report = cell_update.check_cell_update(writes)
    expect_failure(report, "m_prev", "new arrays")
    assert "backward" not in str(report) and "belong to its caller" in str(report)

    def writes_r(r, V, term, end, mask, gamma, lam):
        out = lambda_returns(r, V, term, end, mask, gamma, lam)
        r[...] = 0.0
        return out

    report = gae.check_gae(writes_r)
    expect_failure(report, "r", "new arrays")
    assert "backward" not in str(report)


def _calls_the_library_badly(cell, dstate, cache):
    x = cache[0]
    out = cell.forward(x[None], dstate)       # the student's line: x given an extra axis
    return out


def test_an_exception_inside_a_library_call_is_reported_at_the_students_line():
    import inspect

    report = lstm_step.check_lstm_step_backward(_calls_the_library_badly)
    line = inspect.getsourcelines(_calls_the_library_badly)[1] + 2
    text = str(report)
    assert report.status == "failed" and report.wrong == "the call", text
    assert f"line {line} of _calls_the_library_badly" in text, text
    assert "`out = cell.forward(x[None], dstate)" in text
    assert "inside the call of hrl_from_scratch.rnn.sequence.forward (raised in " \
           "hrl_from_scratch.core.validate.check_array)" in text, text
    assert "check_array" not in text.split("(line")[0]


def test_plain_python_errors_are_named_as_such_without_a_domain_hint():
    def typo(dz, s_z, slope):
        return dz * slop          # noqa: F821  (the typo under test)

    report = straight_through.check_straight_through_backward(typo)
    expect_failure(report, "the call")
    assert "NameError" in str(report) and "error of Python" in str(report)
    assert report.hint == "" and "Hint" not in str(report)

    def wrong_type(head, dQ, cache):
        return (None + dQ,), {}

    report = dueling_head.check_dueling_head_backward(wrong_type)
    assert "TypeError" in str(report) and report.hint == "" and "stream" not in str(report)


def test_a_list_where_a_tuple_is_expected_gets_a_return_type_message():
    def as_list(head, dQ, cache):
        (dh,), grads = head.backward(dQ, cache)
        return [dh], grads

    report = dueling_head.check_dueling_head_backward(as_list)
    expect_failure(report, "the return value")
    assert "(dh,)" in str(report) and "list" in str(report) and "dV w_V" not in str(report)

    def grad_as_list(f, x, eps=1e-6):
        return [numerical_grad(f, x, eps)]

    report = numerical_gradient.check_numerical_gradient(grad_as_list)
    expect_failure(report, "grad", "NumPy array")
    assert "it is a list" in str(report)


def test_an_unrecognised_mistake_gets_where_and_how_much_but_no_cause():
    def off(cell, dstate, cache):
        dx, dstate_prev, grads = cell.step_backward(dstate, cache)
        grads["b"] = grads["b"] + np.linspace(0.01, 0.04, grads["b"].size)
        return dx, dstate_prev, grads

    report = lstm_step.check_lstm_step_backward(off)
    expect_failure(report, "grads['b']")
    assert "worst relative error" in str(report) and "at index" in str(report)
    assert report.hint.startswith("The slices") and "Hint: The slices" in str(report)
    assert "dm" not in report.hint

    def noisy_cd(rbm, v0, k, rng):
        grads = library_cd_gradient(rbm, v0, k, rng).grads
        return {**grads, "W": grads["W"] + 0.01 * np.cos(np.arange(grads["W"].size)).reshape(
            grads["W"].shape)}

    report = cd_gradient.check_cd_gradient(noisy_cd)
    expect_failure(report, "grads['W']")
    assert report.hint == "" and "Hint" not in str(report)

    def noisy_grad(f, x, eps=1e-6):
        return numerical_grad(f, x, eps) + 1e-3 * np.cos(np.arange(x.size)).reshape(x.shape)

    report = numerical_gradient.check_numerical_gradient(noisy_grad)
    assert report.status == "failed" and report.hint == "" and "put back" not in str(report)


def test_an_exception_or_a_wrong_structure_is_one_sentence():
    report = lstm_step.check_lstm_step_backward(
        lambda cell, dstate, cache: cell.params["W"] @ cache[0])
    assert report.status == "failed" and "raised ValueError" in str(report)
    assert "transpose" in report.hint and "Traceback" not in str(report)
    report = lstm_step.check_lstm_step_backward(lambda cell, dstate, cache: None)
    assert report.status == "failed" and report.wrong == "the return value"
    assert "(dx, dstate_prev, grads)" in str(report)


# ---------------------------------------------------------------- 04: one MDLSTM direction

def _T(a):
    return np.swapaxes(a, -1, -2)


def _mdlstm(variant):
    def fn(cell, dstate, cache):
        p = cell.params
        x, (preds, inv_n, f, i, o, g, tanh_m) = cache
        dh, dm_in = dstate
        dm = dm_in + dh * o * (1 - tanh_m ** 2)
        share = 1.0 if variant == "no inv_n" else inv_n
        dims = ("up", "left") if variant == "up and left only" else cell.dims
        ds = {f"f_{k}": dm * share * preds[k].m * f[k] * (1 - f[k]) if k in dims else 0 * dm
              for k in cell.dims}
        ds.update(i=dm * g * i * (1 - i), o=dh * tanh_m * o * (1 - o), g=dm * i * (1 - g * g))
        order = (cell.gates[len(cell.dims):] + cell.gates[:len(cell.dims)]
                 if variant == "forget gates last" else cell.gates)
        ds = np.concatenate([ds[k] for k in order], axis=-1)
        grads = {"W": x.T @ ds if variant == ".T" else _T(x) @ ds, "b": ds.sum(axis=1)}
        dpreds = {}
        for k in cell.dims:
            grads[f"U_{k}"] = _T(preds[k].h) @ ds
            dpreds[k] = LSTMState(ds @ _T(p[f"U_{k}"]), dm * share * f[k] if k in dims
                                  else 0 * dm)
        return ds @ _T(p["W"]), dpreds, grads
    return fn


def test_mdlstm_direction_backward_mistakes():
    check = mdlstm_step.check_mdlstm_direction_backward
    assert check(_mdlstm("right")).passed
    expect_failure(check(_mdlstm("no inv_n")), "grads['b']", "f_up slice", "2 times", "inv_n")
    report = check(_mdlstm("up and left only"))
    expect_failure(report, "grads['b']", "f_time", "cell.dims")
    report = check(_mdlstm(".T"))
    expect_failure(report, "the call", "transpose")
    report = check(_mdlstm("forget gates last"))
    expect_failure(report, "grads['b']", "order i, o, g, f_up, f_left", "f_up, f_left, i, o, g")
    assert "dm is wrong" not in str(report)


# ---------------------------------------------------------------- 05: straight-through, cell

def test_straight_through_backward_mistakes():
    check = straight_through.check_straight_through_backward
    expect_failure(check(lambda dz, s_z, a: dz), "ds_z", "plain identity")
    expect_failure(check(lambda dz, s_z, a: dz * a / 2), "ds_z", "window is ignored")
    expect_failure(check(lambda dz, s_z, a: dz * (np.abs(s_z) < 1 / a)), "ds_z", "a/2 is missing")
    expect_failure(check(lambda dz, s_z, a: dz * a / 2 * (np.abs(s_z) < 1)), "ds_z",
                   "not |s_z| < 1")


def test_cell_update_mistakes():
    check = cell_update.check_cell_update
    expect_failure(check(lambda f, i, g, m, zF, zU, zC: (zF + zU) * (f * m + i * g) + zC * m),
                   "m", "FLUSH row", "m_t = i * g")
    expect_failure(check(lambda f, i, g, m, zF, zU, zC: zF * i * g + zU * (f * m + i * g)), "m",
                   "COPY row")
    expect_failure(check(lambda f, i, g, m, zF, zU, zC: (zF + zU) * i * g + zC * m), "m",
                   "UPDATE row", "f * m_{t-1} + i * g")

    def thresholded(f, i, g, m, zF, zU, zC):
        return np.where(zF > 0.5, i * g, np.where(zU > 0.5, f * m + i * g, m))

    expect_failure(check(thresholded), "m", "soft z")


# ---------------------------------------------------------------- 06: dueling head, GAE

def _dueling(variant):
    def fn(head, dQ, h):
        p = head.params
        dV = dQ.mean(1, keepdims=True) if variant == "mean V" else dQ.sum(1, keepdims=True)
        dA = dQ if variant == "no mean" else dQ - dQ.mean(1, keepdims=True)
        grads = {"w_V": h.T @ dV, "b_V": dV.sum(0),
                 "W_A": dA.T @ h if variant == "transpose" else h.T @ dA, "b_A": dA.sum(0)}
        dh = dV @ p["w_V"].T + (0.0 if variant == "one stream" else dA @ p["W_A"].T)
        return (dh,), grads
    return fn


def test_dueling_head_backward_mistakes():
    check = dueling_head.check_dueling_head_backward
    assert check(_dueling("right")).passed
    expect_failure(check(_dueling("no mean")), "grads['b_A']", "mean subtraction")
    expect_failure(check(_dueling("mean V")), "grads['b_V']", "not the mean")
    expect_failure(check(_dueling("transpose")), "grads['W_A']", "h^T dA")
    expect_failure(check(_dueling("one stream")), "dh", "both streams")


def _gae(variant):
    def fn(r, V, term, end, mask, gamma, lam):
        T = r.shape[0]
        A = np.zeros((T + 1,) + r.shape[1:])
        for t in range(T) if variant == "forward loop" else reversed(range(T)):
            term_t = 0.0 if variant == "no term" else term[t]
            end_t = term[t] if variant == "no end" else end[t]
            delta = r[t] + gamma * (1 - term_t) * V[t + 1] - V[t]
            A[t] = np.where(mask[t], delta + gamma * lam * (1 - end_t) * A[t + 1], 0.0)
        A = A[:T]
        return A, (A if variant == "y = A" else np.where(mask, A + V[:T], 0.0))
    return fn


def test_gae_mistakes():
    check = gae.check_gae
    assert check(_gae("right")).passed
    expect_failure(check(_gae("forward loop")), "A", "Loop backwards")
    expect_failure(check(_gae("no term")), "A", "(1 - term_t)")
    expect_failure(check(_gae("no end")), "A", "(1 - end_t)")
    expect_failure(check(_gae("y = A")), "y", "A_t + V_t")


def test_every_checker_is_exported_and_named_in_the_docs_page():
    import pathlib

    import hrl_from_scratch.exercises as ex

    page = (pathlib.Path(__file__).resolve().parent.parent / "docs" / "exercises.md").read_text()
    for name in ex.__all__:
        if name.startswith("check_"):
            assert callable(getattr(ex, name)) and name in page


NOTEBOOK_STUBS = {"00": ["numerical_grad"], "01": ["cd_gradient"], "03": ["lstm_step_backward"],
                  "04": ["mdlstm_step_backward"],
                  "05": ["straight_through_backward", "cell_update"],
                  "06": ["dueling_head_backward", "lambda_returns"]}


@pytest.mark.parametrize("number", NOTEBOOK_STUBS)
def test_each_notebook_ends_with_its_exercises_stub_and_checker(number):
    """The notebook's stub is the module's (same arguments, same docstring) and the notebook
    calls the checker on it."""
    import ast
    import inspect
    import pathlib

    src = next((pathlib.Path(__file__).resolve().parent.parent / "notebooks" / "src")
               .glob(f"{number}_*.py")).read_text()
    tree = ast.parse(src)
    defs = {node.name: node for node in tree.body if isinstance(node, ast.FunctionDef)}
    for name in NOTEBOOK_STUBS[number]:
        mine = defs[f"my_{name}"]
        stub = ast.parse(inspect.getsource(STUBS[name])).body[0]
        assert [a.arg for a in mine.args.args] == [a.arg for a in stub.args.args]
        assert ast.get_docstring(mine) == ast.get_docstring(stub)
        check = CHECKERS[name][0].__name__
        assert f"{check}(my_{name})" in src
