"""What every exercise checker shares: the cases, the comparison and the one-paragraph report.

A checker runs the student's function on a list of Cases (small random inputs, odd shapes
included) and compares every output with the library's own answer by the relative error of
core/gradcheck.py,
    |a - n| / max(1e-8, |a| + |n|),
and, where the output is a gradient, also with central differences. It stops at the first case
that goes wrong and says which output is wrong, where (the worst entry's index) and by how
much; a hint follows only when the checker recognises the mistake (it recomputes the typical
ones and compares), because a wrong cause is worse than none. A function that raises
NotImplementedError (the stub) is "not attempted yet"; any other exception is reported in one
sentence, at the line of the student's own code where it happened, never as a traceback.
"""

import inspect
import os
import sysconfig
import traceback
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from hrl_from_scratch.core.gradcheck import numerical_grad, rel_error
from hrl_from_scratch.core.threads import limit_threads

TOL = 1e-6   # against the library: the same formulas in another order agree to about 1e-14


@dataclass
class Case:
    """One call of the student's function.

    make() returns fresh positional arguments (the same ones every time it is called: it builds
    them from a fixed seed), so the checker can tell whether the student wrote into them.
    expected maps each output's name to the library's answer, in the order they are reported;
    numeric maps some of those names to central differences.
    """

    label: str
    make: Callable[[], tuple]
    arg_names: tuple
    expected: dict
    numeric: dict = field(default_factory=dict)
    hint: str = ""
    numeric_label: str = "central differences"
    info: dict = field(default_factory=dict)   # what unpack and diagnose need to know


@dataclass
class Mismatch:
    """One output that disagrees with the library."""

    name: str
    problem: str                 # one sentence: what is wrong with it
    max_rel_error: float | None = None
    index: tuple | None = None
    got: np.ndarray | None = None
    want: np.ndarray | None = None
    kind: str = "value"          # "missing", "type" (not an array), "shape", "nonfinite", "value"


@dataclass
class Report:
    """The outcome of one checker; prints as one paragraph (and as Markdown in a notebook)."""

    exercise: str
    status: str
    text: str = ""               # everything after the status, as plain text
    case: str | None = None      # the label of the case that failed
    wrong: str | None = None     # the name of the first wrong output (or input written into)
    also_wrong: tuple = ()
    max_rel_error: float | None = None
    index: tuple | None = None
    hint: str = ""
    numeric_error: float | None = None   # worst relative error against central differences

    @property
    def passed(self):
        return self.status == "passed"

    @property
    def attempted(self):
        return self.status != "not attempted"

    def __str__(self):
        status = {"passed": "passed", "failed": "FAILED",
                  "not attempted": "not attempted yet"}[self.status]
        return f"{self.exercise}: {status}. {self.text}".strip()

    __repr__ = __str__

    def _repr_markdown_(self):
        status = {"passed": "passed", "failed": "failed",
                  "not attempted": "not attempted yet"}[self.status]
        text = self.text
        for char, escaped in (("*", "\\*"), ("_", "\\_"), ("<", "&lt;"), (">", "&gt;")):
            text = text.replace(char, escaped)   # the hints' formulas are not Markdown
        return f"**`{self.exercise}`: {status}.** {text}".strip()


def not_attempted(exercise):
    return Report(exercise, "not attempted",
                  "The stub still raises NotImplementedError: write the function body, then run "
                  "this cell again.")


def passed(exercise, n_cases, reference, worst, worst_numeric=None,
           numeric_label="central differences", coverage="batch 1 and width 1 included"):
    text = (f"All {n_cases} cases ({coverage}) agree with {reference}: "
            f"worst relative error {worst:.1e}")
    if worst_numeric is not None:
        text += f"; against {numeric_label} {worst_numeric:.1e}"
    return Report(exercise, "passed", text + ".", max_rel_error=worst,
                  numeric_error=worst_numeric)


def failed(exercise, case, wrong, problem, hint, also_wrong=(), max_rel_error=None, index=None):
    text = f"In the case {case.label}, {wrong} is wrong: {problem}"
    if also_wrong:
        text += f" Also wrong: {', '.join(also_wrong)}."
    if hint:
        text += f" Hint: {hint}"
    return Report(exercise, "failed", text, case.label, wrong, tuple(also_wrong), max_rel_error,
                  index, hint)


def fmt_index(index):
    return "(" + ", ".join(str(int(k)) for k in index) + ("," if len(index) == 1 else "") + ")"


def compare(name, got, want, tol=TOL, numeric=None, numeric_label="central differences"):
    """None if `got` matches `want` within tol, else a Mismatch naming the worst entry."""
    want = np.asarray(want, dtype=np.float64)
    if got is None:
        return Mismatch(name, "it is missing from what your function returned.", kind="missing")
    container = type(got).__name__ if isinstance(got, (list, tuple)) else None
    try:
        got = np.asarray(got, dtype=np.float64)
    except (TypeError, ValueError):
        return Mismatch(name, f"expected an array of shape {want.shape}, got "
                              f"{type(got).__name__}.", kind="type")
    if got.shape != want.shape:
        if container is not None:
            return Mismatch(name, f"it is a {container}, which makes an array of shape "
                                  f"{got.shape}; expected an array of shape {want.shape}.",
                            got=got, want=want, kind="type")
        problem = f"it has shape {got.shape}, expected {want.shape}."
        if got.ndim >= 2 and got.shape == want.shape[::-1]:
            problem += " That is the transposed shape: a transpose is missing or extra."
        return Mismatch(name, problem, got=got, want=want, kind="shape")
    if not np.all(np.isfinite(got)):
        index = np.unravel_index(np.argmax(~np.isfinite(got)), got.shape)
        return Mismatch(name, f"it holds NaN or inf, first at index {fmt_index(index)}.",
                        np.inf, index, got, want, kind="nonfinite")
    err = rel_error(got, want)
    k = np.unravel_index(np.argmax(err), err.shape) if err.size else ()
    if err.size == 0 or err[k] <= tol:
        return None
    problem = (f"worst relative error {err[k]:.1e} at index {fmt_index(k)} (yours {got[k]:.6g}, "
               f"the library's {want[k]:.6g}")
    if numeric is not None and name in numeric:
        problem += f", {numeric_label} {numeric[name][k]:.6g}"
    problem += ")."
    c = scale_of(got, want)
    if not np.any(got):
        problem += " Yours is zero everywhere."
    elif c is not None:
        problem += f" Yours is {c:.4g} times the expected value everywhere."
    return Mismatch(name, problem, float(err[k]), tuple(int(i) for i in k), got, want)


def scale_of(got, want, rtol=1e-6, min_size=2):
    """c when got = c * want (c not 1) for every entry, else None (also for fewer than min_size
    entries, where any two numbers are a multiple of each other)."""
    ww = float(np.sum(want * want))
    if ww == 0.0 or want.size < min_size:
        return None
    c = float(np.sum(got * want)) / ww
    if abs(c - 1.0) < 1e-3 or np.max(rel_error(got, c * want)) > rtol:
        return None
    return c


def near(c, value):
    return c is not None and abs(c - value) <= 1e-6 * max(1.0, abs(value))


def leaves(obj, path):
    """(path, array) for every array reachable in obj: tuples, lists, dicts, a Module's params."""
    if isinstance(obj, np.ndarray):
        return [(path, obj)]
    if isinstance(obj, (tuple, list)):
        fields = getattr(obj, "_fields", None)
        out = []
        for k, item in enumerate(obj):
            out += leaves(item, f"{path}.{fields[k]}" if fields else f"{path}[{k}]")
        return out
    if isinstance(obj, dict):
        return [leaf for key, item in obj.items() for leaf in leaves(item, f"{path}[{key!r}]")]
    if isinstance(getattr(obj, "params", None), dict):
        return leaves(obj.params, f"{path}.params")
    return []


def written_into(args, pristine, names):
    """The path of the first input array the call changed, or None."""
    for arg, clean, name in zip(args, pristine, names):
        for (path, a), (_, b) in zip(leaves(arg, name), leaves(clean, name)):
            if a.shape != b.shape or not np.array_equal(a, b, equal_nan=True):
                return path
    return None


PYTHON_ERRORS = (NameError, AttributeError, TypeError, KeyError, IndexError, SyntaxError,
                 ZeroDivisionError, RecursionError)   # UnboundLocalError is a NameError
SHAPE_WORDS = ("matmul", "not aligned", "broadcast")
_NOT_YOURS = tuple(os.path.normcase(os.path.abspath(d)) + os.sep for d in (
    os.path.dirname(os.path.dirname(os.path.abspath(__file__))),      # this package
    os.path.dirname(os.path.abspath(np.__file__)),                     # numpy
    sysconfig.get_paths()["stdlib"], sysconfig.get_paths()["purelib"],
    sysconfig.get_paths()["platlib"]))


def _is_yours(frame):
    name = frame.filename
    if name.startswith("<"):                 # <string>, <ipython-input-..>: code run by exec
        return not name.startswith("<frozen")
    return not os.path.normcase(os.path.abspath(name)).startswith(_NOT_YOURS)


def _frame_name(frame):
    module = inspect.getmodulename(frame.filename) or ""
    path = os.path.normcase(os.path.abspath(frame.filename))
    if path.startswith(_NOT_YOURS[0]):      # name the library's function as a reader imports it
        rel = os.path.relpath(path, os.path.dirname(_NOT_YOURS[0].rstrip(os.sep)))
        module = os.path.splitext(rel)[0].replace(os.sep, ".")
    return f"{module}.{frame.name}" if module else frame.name


def describe_exception(e):
    """'TypeError: message (line 12 of your_function: `code`)', at the last frame of the
    student's own code; when the error came from inside a call into the library or numpy, that
    function is named too."""
    frames = traceback.extract_tb(e.__traceback__)[1:]      # [0] is run's own call of fn
    message = f"{type(e).__name__}: {e}".rstrip(": ")
    yours = [n for n, frame in enumerate(frames) if _is_yours(frame)]
    if not frames:
        return message
    n = yours[-1] if yours else len(frames) - 1
    frame = frames[n]
    where = f"line {frame.lineno} of {frame.name}"
    if frame.line:
        where += f": `{frame.line.strip()}`"
    if n < len(frames) - 1:
        where += f", inside the call of {_frame_name(frames[n + 1])}"
        if n + 1 < len(frames) - 1:
            where += f" (raised in {_frame_name(frames[-1])})"
    return f"{message} ({where})"


def exception_report(exercise, case, e):
    """The report of an exception: where it happened and, for two shapes that do not fit, the
    usual reason; a plain Python error (a name, an attribute, a type) is named as one."""
    text = f"In the case {case.label}, your function raised {describe_exception(e)}."
    hint = ""
    if isinstance(e, PYTHON_ERRORS) and not any(w in str(e) for w in SHAPE_WORDS):
        text += " That is an error of Python in your code, before any result could be checked."
    elif any(w in str(e) for w in SHAPE_WORDS):
        hint = ("Two shapes do not fit: a transpose is missing or extra, or a sum over the batch "
                "is missing.")
    return Report(exercise, "failed", text + (f" Hint: {hint}" if hint else ""), case.label,
                  "the call", hint=hint)


RETURN_TYPE_HINT = "Return each output as a NumPy array, in the structure the signature gives."
WRITES_PROBLEM = ("a function's inputs belong to its caller, which may read them again after "
                  "the call.")
WRITES_HINT = "compute into new arrays (a = b * c, not b *= c) and leave the inputs as they were."
BACKWARD_WRITES_PROBLEM = "a backward pass reads its inputs and never writes into them."
BACKWARD_WRITES_HINT = "allocate new arrays instead of writing into the inputs."


@limit_threads
def run(exercise, fn, cases, unpack, diagnose, reference, tol=TOL,
        coverage="batch 1 and width 1 included", writes_problem=WRITES_PROBLEM,
        writes_hint=WRITES_HINT):
    """Call fn on every case; the first failure becomes the report.

    unpack(result, case) -> {name: array}, raising ValueError with a sentence if the result has the
    wrong structure. diagnose(case, mismatch, got, args) -> the hint for that mismatch ("" when
    no mistake is recognised); args are the arguments fn was called with.
    """
    worst, worst_num = 0.0, None
    for case in cases:
        args, pristine = case.make(), case.make()
        try:
            result = fn(*args)
        except NotImplementedError:
            return not_attempted(exercise)
        except Exception as e:   # a student's bug: report it in one sentence, no traceback
            return exception_report(exercise, case, e)
        path = written_into(args, pristine, case.arg_names)
        if path is not None:
            return Report(exercise, "failed", f"In the case {case.label}, your function changed "
                          f"its input {path}: {writes_problem} Hint: {writes_hint}", case.label,
                          path, hint=writes_hint)
        try:
            got = unpack(result, case)
        except Exception as e:   # ValueError from unpack's own checks, or a structure it trips on
            problem = str(e) if isinstance(e, ValueError) else f"it has the wrong structure ({e})."
            return failed(exercise, case, "the return value", problem, "")
        bad = [m for name, want in case.expected.items()
               if (m := compare(name, got.get(name), want, tol, case.numeric,
                                case.numeric_label)) is not None]
        if bad:
            first = bad[0]
            hint = (RETURN_TYPE_HINT if first.kind == "type"
                    else diagnose(case, first, got, args))
            return failed(exercise, case, first.name, first.problem, hint,
                          [m.name for m in bad[1:]], first.max_rel_error, first.index)
        for name, want in case.expected.items():
            worst = max(worst, float(rel_error(got[name], want).max()))
            if name in case.numeric:
                e = float(rel_error(got[name], case.numeric[name]).max())
                worst_num = e if worst_num is None else max(worst_num, e)
    return passed(exercise, len(cases), reference, worst, worst_num, cases[-1].numeric_label,
                  coverage)


def permuted_blocks(got, want, names, width, tol=TOL):
    """The order of `names` in which got's column blocks (each `width` wide, last axis) hold
    want's, when got is want with its blocks permuted (and not the identity); else None."""
    n = len(names)
    if got.shape != want.shape or got.shape[-1] != n * width:
        return None
    blocks = [want[..., k * width:(k + 1) * width] for k in range(n)]
    order = []
    for j in range(n):
        mine = got[..., j * width:(j + 1) * width]
        match = [k for k in range(n) if k not in order and rel_error(mine, blocks[k]).max() <= tol]
        if not match:
            return None
        order.append(match[0] if j not in match else j)   # keep a block in place when it fits
    if order == list(range(n)):
        return None
    return [names[k] for k in order]


def join_hints(*hints):
    return " ".join(h for h in hints if h)


def central_differences(loss, arrays, eps=1e-6):
    """{name: d loss / d array} by core.gradcheck.numerical_grad, for arrays that loss() reads."""
    return {name: numerical_grad(loss, a, eps) for name, a in arrays.items()}

