"""Properties every network of the package must have, at random shapes that include 1 everywhere.

For every public class with forward and backward (found by walking the package, so a new class
without a builder in tests/property_builders.py fails `test_every_class_has_a_builder`), at
seeded random shapes where each of B (batch), T (time), D (input width), H (hidden width),
L (layers), the grid sides R x C, the action or class count A and the CRBM order K is drawn
from {1, 2, 3} (draw 0 sets all of them to 1), in float64 and float32:

    1. forward and backward never write into the parameters, the inputs or dout (bit for bit);
    2. two identical forward calls give bit-identical outputs, and two backward calls from the
       same cache give bit-identical gradients;
    3. (float64) the analytic gradients pass the library's own central-difference checker,
       `core.gradcheck.check_module`, at its BPTT threshold TOL_BPTT = 1e-5 for every class.
       The registered cases use points chosen to be well conditioned and hold single steps to
       1e-7; at random points the worst entry of a one-step cell reaches a few 1e-7 and moves
       with eps (rounding on tiny entries: MDLSTMCell 4.9e-7 at eps 1e-5, 2.6e-7 at 1e-4,
       5.5e-6 at 1e-6), while a wrong backward is off by 1e-2 or more at any eps. A row that
       fails is accepted only if each failing entry differs from its central difference by
       less than that difference's own error, eps^2 + 1e-15 |L| / eps: at random points some
       entries are 1e-11 to 1e-6 (or exactly 0, as the advantage of a single action), below what
       a difference resolves (measured over 25 draws: 8 such rows, |a - n| <= 7.4e-9);
       (float32) they agree with the float64 gradients of the same point to 1e-3 of the
       largest entry (central differences in float32 would measure rounding, not the backward).

Every registered gradient-check case is also run once with its checker swapped for one that
checks properties 1-2 on the module (or loss function) and inputs the case built, so the
adapters the cases use (z frozen, the straight-through surrogate, the agent's losses) are covered
at their own shapes.

The draws are seeded; the default is 3 shapes per class (151 tests, about 25 s on 2 busy cores).
A longer sweep: `HRL_PROPERTY_DRAWS=50 python -m pytest tests/test_properties.py`.
"""

import copy
import importlib
import inspect
import os
import pkgutil

import numpy as np
import pytest
from property_builders import ABSTRACT, BUILDERS

import hrl_from_scratch
from hrl_from_scratch.cases import case_modules, load_all_cases
from hrl_from_scratch.core.gradcheck import (
    TOL_BPTT,
    check_module,
    flatten,
    numerical_grad,
    projection_loss,
    rel_error,
    run_case,
    unflatten_like,
)

DRAWS = int(os.environ.get("HRL_PROPERTY_DRAWS", "3"))
DIMS = ("B", "T", "D", "H", "L", "R", "C", "A", "K")
SEED = 20261217


def draw_dims(k):
    """Draw k of the shape sizes: all 1 for k = 0, else each uniform on {1, 2, 3}."""
    if k == 0:
        return dict.fromkeys(DIMS, 1)
    rng = np.random.default_rng([SEED, k])
    return {d: int(rng.integers(1, 4)) for d in DIMS}


# ------------------------------------------------------------------------- the classes
def public_classes():
    """'module.Class' of every public class defined in the package with forward and backward
    (the gradient-check cases modules' adapters are covered by test_case_module_properties)."""
    found = set()
    for info in pkgutil.walk_packages(hrl_from_scratch.__path__, "hrl_from_scratch."):
        name = info.name
        if name.endswith(("__main__", "cases")) or name == "hrl_from_scratch.envs.gym_taxi":
            continue
        module = importlib.import_module(name)
        for attr, obj in vars(module).items():
            if (inspect.isclass(obj) and obj.__module__ == name and not attr.startswith("_")
                    and callable(getattr(obj, "forward", None))
                    and callable(getattr(obj, "backward", None))):
                found.add(f"{name}.{attr}")
    return sorted(found - ABSTRACT)


def test_every_class_has_a_builder():
    missing = [c for c in public_classes() if c not in BUILDERS]
    assert not missing, f"add a builder to tests/property_builders.py for {missing}"


# ------------------------------------------------------------------------- the checks
def copies(tree):
    """Bit-exact copies of every array leaf of a nested tuple (None and non-arrays kept)."""
    return [None if a is None else np.array(a, copy=True) for a in flatten(tree)]


def assert_same_bits(before, tree, what):
    after = flatten(tree)
    assert len(before) == len(after), f"{what}: the structure changed"
    for k, (a, b) in enumerate(zip(before, after)):
        if a is None or not isinstance(a, np.ndarray):
            continue
        b = np.asarray(b)
        assert a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes(), \
            f"{what}: leaf {k} changed (max |diff| {np.max(np.abs(a - b)):.3g})"


def assert_params_unchanged(saved, module, what):
    assert set(saved) == set(module.params), f"{what}: the params keys changed"
    for k, v in saved.items():
        assert v.tobytes() == np.asarray(module.params[k]).tobytes(), \
            f"{what} wrote into params[{k!r}]"


def random_dout(out, rng, dtype):
    return unflatten_like(out, [None if o is None else rng.normal(size=np.shape(o)).astype(dtype)
                                for o in flatten(out)])


def cast_tree(tree, dtype):
    return unflatten_like(tree, [a.astype(dtype) if isinstance(a, np.ndarray)
                                 and a.dtype.kind == "f" else a for a in flatten(tree)])


def forward_backward_properties(module, inputs, rng, dtype, label, forward_kwargs=None):
    """Properties 1 and 2 for one module and its inputs; returns the grads and dinputs."""
    kwargs = forward_kwargs or {}
    saved = {k: np.array(v, copy=True) for k, v in module.params.items()}
    saved_in = copies(inputs)
    out1, cache = module.forward(*inputs, **kwargs)
    assert_params_unchanged(saved, module, f"{label}: forward")
    assert_same_bits(saved_in, inputs, f"{label}: forward wrote into its inputs")
    out2, _ = module.forward(*inputs, **kwargs)
    assert_same_bits(copies(out1), out2, f"{label}: a second identical forward differs")
    dout = random_dout(out1, rng, dtype)
    saved_dout, saved_out = copies(dout), copies(out1)
    d1 = module.backward(dout, cache)
    assert_params_unchanged(saved, module, f"{label}: backward")
    assert_same_bits(saved_in, inputs, f"{label}: backward wrote into the forward's inputs")
    assert_same_bits(saved_dout, dout, f"{label}: backward wrote into dout")
    assert_same_bits(saved_out, out1, f"{label}: backward wrote into the forward's output")
    d2 = module.backward(dout, cache)
    assert_same_bits(copies(d1[0]) + copies(list(d1[1].values())),
                     (d2[0], list(d2[1].values())),
                     f"{label}: a second backward from the same cache differs")
    return d1


def _well_conditioned(module, inputs):
    """False when an M3LSTM indicator sits within 1e-3 of the hard sigmoid's kinks, where a
    central difference straddles the kink and measures nothing about the backward."""
    if "M3LSTM" not in type(module).__name__:
        return True
    from hrl_from_scratch.rnn.m3lstm_cases import kink_distance

    cache = module.forward(*inputs)[1]
    a_s = [np.abs(s.slope * s.s_z) for steps in cache["steps"] for s in steps
           if s.s_z is not None]
    return not a_s or kink_distance(module, cache) >= 1e-3 or \
        not any((v < 1.0).any() for v in a_s)


def build(cls_name, k, dtype):
    """The module of draw k (parameters randomised; a new parameter draw at a kink)."""
    d = draw_dims(k)
    for attempt in range(20):
        rng = np.random.default_rng([SEED, k, attempt])
        module, inputs, eps = BUILDERS[cls_name](d, rng)
        for v in module.params.values():   # in place: the Predictor's parts share them
            v[...] = rng.normal(0.0, 0.5, size=v.shape)
        if _well_conditioned(module, inputs):
            break
    if dtype != np.float64:
        if hasattr(module, "astype"):
            module = module.astype(dtype)
        else:                                    # a plain params holder (the critic)
            module.params = {n: v.astype(dtype) for n, v in module.params.items()}
        inputs = cast_tree(inputs, dtype)
    return module, inputs, eps, rng, d


CLASS_DRAWS = [(c, k) for c in sorted(BUILDERS) for k in range(DRAWS)]


def _id(param):
    cls_name, k = param
    d = draw_dims(k)
    return f"{cls_name.rsplit('.', 1)[-1]}-" + "".join(f"{n}{d[n]}" for n in DIMS)


def _checked_array(module, inputs, name):
    """The array a CheckResult row names: a parameter, 'input[k]' or 'input[k][j]'."""
    if name in module.params:
        return module.params[name]
    k, _, j = name[len("input["):-1].partition("][")
    leaves = flatten(inputs[int(k)])
    return leaves[int(j) if j else 0]


def analytic(module, inputs, seed):
    """The projection R and the analytic gradients exactly as check_module draws them."""
    out, cache = module.forward(*inputs)
    rng = np.random.default_rng(seed)
    R = unflatten_like(out, [None if o is None else rng.normal(size=np.shape(o))
                             for o in flatten(out)])
    dinputs, grads = module.backward(R, cache)
    return R, dinputs, grads


def at_difference_floor(module, inputs, row, eps, R, dinputs, grads):
    """True when every entry of the row's array that fails the relative test differs from its
    central difference by less than the difference's own error, eps^2 (truncation) +
    1e-15 |L| / eps (rounding): such entries are too small for the difference to resolve.
    R, dinputs, grads: from `analytic`, computed before check_module ran."""

    def loss():
        return projection_loss(module.forward(*inputs)[0], R)

    x = _checked_array(module, inputs, row.name)
    if row.name in grads:
        a = grads[row.name]
    else:
        k, _, j = row.name[len("input["):-1].partition("][")
        a = flatten(dinputs[int(k)])[int(j) if j else 0]
    n = numerical_grad(loss, x, eps)
    floor = eps ** 2 + 1e-15 * max(1.0, abs(loss())) / eps
    bad = rel_error(a, n) > row.tol
    return bool(np.all(np.abs(a - n)[bad] <= floor))


@pytest.mark.parametrize("cls_draw", CLASS_DRAWS, ids=_id)
def test_float64_no_writes_deterministic_and_gradients_check(cls_draw):
    cls_name, k = cls_draw
    module, inputs, eps, rng, d = build(cls_name, k, np.float64)
    label = _id(cls_draw)
    forward_backward_properties(module, inputs, np.random.default_rng(k), np.float64, label)
    R, dinputs, grads = analytic(module, inputs, k)
    results = check_module(label, module, inputs, TOL_BPTT, np.random.default_rng(k), eps=eps)
    failed = [(r.name, f"{r.max_rel_error:.2e}") for r in results if not r.passed
              and not at_difference_floor(module, inputs, r, eps, R, dinputs, grads)]
    assert not failed, f"{label}: gradients fail the central-difference check {failed}"


@pytest.mark.parametrize("cls_draw", CLASS_DRAWS, ids=_id)
def test_float32_no_writes_deterministic_and_close_to_float64(cls_draw):
    cls_name, k = cls_draw
    label = _id(cls_draw) + "-float32"
    m64, in64, _, _, _ = build(cls_name, k, np.float64)
    (dx64, g64) = forward_backward_properties(m64, in64, np.random.default_rng(k), np.float64,
                                              label)
    m32, in32, _, _, _ = build(cls_name, k, np.float32)
    (dx32, g32) = forward_backward_properties(m32, in32, np.random.default_rng(k), np.float32,
                                              label)
    pairs = [(f"params[{n}]", g32[n], g64[n]) for n in g64]
    pairs += [(f"dinput leaf {j}", a, b) for j, (a, b)
              in enumerate(zip(flatten(dx32), flatten(dx64))) if b is not None]
    for what, a, b in pairs:
        scale = float(np.max(np.abs(b))) + 1e-3
        err = float(np.max(np.abs(np.asarray(a, np.float64) - b))) / scale
        assert err <= 1e-3, f"{label}: {what} in float32 is {err:.1e} (of its largest entry) " \
                            f"from float64"


# ------------------------------------------------------------------------- registered cases
class CaseRecorder:
    """Stands in for check_module / check_function inside a cases module: checks properties
    1-2 on what the case built and returns no rows."""

    def __init__(self):
        self.calls = 0

    def check_module(self, case, module, inputs, tol, rng=None, forward_kwargs=None, wrt=None,
                     eps=None):
        self.calls += 1
        dtype = flatten(inputs)[0].dtype
        forward_backward_properties(module, inputs, np.random.default_rng(0), dtype, case,
                                    forward_kwargs)
        return []

    def check_function(self, case, f, arrays, analytic, tol, eps=None):
        self.calls += 1
        saved = {k: np.array(v, copy=True) for k, v in arrays.items()}
        saved_g = {k: np.array(v, copy=True) for k, v in analytic.items()}
        first, second = f(), f()
        assert np.asarray(first).tobytes() == np.asarray(second).tobytes(), \
            f"{case}: two identical calls of the loss differ ({first!r}, {second!r})"
        for k, v in saved.items():
            assert v.tobytes() == arrays[k].tobytes(), f"{case}: the loss wrote into {k!r}"
        for k, v in saved_g.items():
            assert v.tobytes() == analytic[k].tobytes(), \
                f"{case}: computing the loss changed the analytic gradient {k!r}"
        return []


@pytest.mark.parametrize("name", load_all_cases())
def test_case_module_properties(name, monkeypatch):
    recorder = CaseRecorder()
    for mod_name in case_modules():
        mod = importlib.import_module(mod_name)
        for attr in ("check_module", "check_function"):
            if hasattr(mod, attr):
                monkeypatch.setattr(mod, attr, getattr(recorder, attr))
    run_case(name)
    assert recorder.calls, f"{name}: the case called neither check_module nor check_function"


def test_draw_zero_is_all_ones_and_draws_are_seeded():
    assert set(draw_dims(0).values()) == {1}
    assert draw_dims(1) == draw_dims(1)
    assert copy.deepcopy(CLASS_DRAWS) == CLASS_DRAWS
