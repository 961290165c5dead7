"""Exercise first, solution after: no cell a student reads before an exercise (in its own lesson
or an earlier one) displays the code that solves it, or code that differs from it by a few lines.

What a cell displays: a Markdown cell its text, a code cell its own code and the source of every
object it passes to show_source; show_solution("name") displays the solution of "name".
"""

import ast
import functools
import pathlib
import re

import nbformat
import pytest

from hrl_from_scratch.exercises import CHECKERS, SOLUTIONS
from hrl_from_scratch.viz.source import qualified_name, source_text

NOTEBOOKS = sorted((pathlib.Path(__file__).resolve().parent.parent / "notebooks").glob("*.ipynb"))
SHARE = 0.5   # a display holding half of a solution's lines shows the solution


def code_lines(text):
    """The lines of code that carry content: stripped, without comments, docstrings, blank
    lines or lines too short to tell one function from another (`return out`, `p = self.params`)."""
    try:
        tree = ast.parse(text)
        docs = {node.body[0].value.lineno for node in ast.walk(tree)
                if isinstance(node, (ast.FunctionDef, ast.ClassDef, ast.Module))
                and node.body and isinstance(node.body[0], ast.Expr)
                and isinstance(node.body[0].value, ast.Constant)}
        spans = set()
        for node in ast.walk(tree):
            if isinstance(node, ast.Expr) and node.value.lineno in docs:
                spans |= set(range(node.value.lineno, node.value.end_lineno + 1))
    except SyntaxError:
        spans = set()
    out = set()
    for n, line in enumerate(text.splitlines(), start=1):
        line = line.split("#")[0].strip() if not line.strip().startswith("#") else ""
        line = re.sub(r"\s+", " ", line)
        if n not in spans and len(line) >= 16:
            out.add(line)
    return out


def solution_lines(name):
    return set().union(*(code_lines(source_text(obj)) for obj in SOLUTIONS[name]))


@functools.cache
def all_cells():
    """(notebook, index, cell) for every cell of every lesson, in the order a student reads."""
    return [(path.name, n, cell) for path in NOTEBOOKS
            for n, cell in enumerate(nbformat.read(path, as_version=4).cells)]


@functools.cache
def namespace_of(path_name):
    """The notebook's imports, run: the names its show_source calls refer to."""
    path = next(p for p in NOTEBOOKS if p.name == path_name)
    ns = {}
    for cell in nbformat.read(path, as_version=4).cells:
        if cell.cell_type != "code":
            continue
        for node in ast.parse(cell.source).body:
            if isinstance(node, (ast.Import, ast.ImportFrom)):
                exec(compile(ast.Module([node], []), path_name, "exec"), ns)
    return ns


def displayed(path_name, cell, namespaces):
    """(label, text, objects, solutions shown) of what one cell displays."""
    if cell.cell_type != "code":
        return [(f"{path_name} markdown", cell.source, (), ())]
    shown, solutions = [(f"{path_name} code", cell.source, (), ())], []
    ns = namespaces.setdefault(path_name, namespace_of(path_name))
    for node in ast.walk(ast.parse(cell.source)):
        if not (isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.args):
            continue
        if node.func.id == "show_solution":
            solutions.append(ast.literal_eval(node.args[0]))
        elif node.func.id == "show_source":
            expr = ast.unparse(node.args[0])
            try:
                obj = eval(expr, dict(ns))
            except Exception as e:   # every display must be resolvable, or it goes unchecked
                raise AssertionError(f"{path_name}: cannot resolve show_source({expr}): "
                                     f"{e}") from e
            shown.append((f"{path_name} show_source({expr})", source_text(obj), (obj,), ()))
    return shown + [(f"{path_name} show_solution", "", (), tuple(solutions))]


def exercises():
    """(position in all_cells, notebook, exercise name) of every exercise's checker call."""
    out = []
    for k, (path_name, _, cell) in enumerate(all_cells()):
        for name, check in CHECKERS.items():
            if cell.cell_type == "code" and re.search(rf"\b{check}\(my_{name}\)", cell.source):
                out.append((k, path_name, name))
    return out


def test_every_exercise_is_found_once():
    assert sorted(name for _, _, name in exercises()) == sorted(SOLUTIONS)


@pytest.mark.parametrize("name", sorted(SOLUTIONS))
def test_no_cell_before_an_exercise_displays_its_solution(name):
    position, where, _ = next(e for e in exercises() if e[2] == name)
    solution = solution_lines(name)
    objects = {qualified_name(obj) for obj in SOLUTIONS[name]}
    namespaces, problems = {}, []
    for path_name, n, cell in all_cells()[:position]:
        for label, text, objs, solutions in displayed(path_name, cell, namespaces):
            if name in solutions:
                problems.append(f"{label} cell {n}: show_solution({name!r})")
            if any(qualified_name(obj) in objects for obj in objs):
                problems.append(f"{label} cell {n}: the solving function itself")
            common = solution & code_lines(text)
            if len(common) >= SHARE * len(solution):
                problems.append(f"{label} cell {n}: {len(common)} of the solution's "
                                f"{len(solution)} lines")
    assert not problems, f"the exercise {name} ({where}) is solved above it: {problems}"


@pytest.mark.parametrize("name", sorted(SOLUTIONS))
def test_the_solution_is_shown_after_its_checker(name):
    position, where, _ = next(e for e in exercises() if e[2] == name)
    after = [cell for path_name, _, cell in all_cells()[position + 1:] if path_name == where]
    calls = [c for c in after if c.cell_type == "code" and f'show_solution("{name}")' in c.source]
    assert calls, f"{where}: no show_solution({name!r}) after the exercise"


def test_the_check_recognises_a_displayed_solution():
    """The test itself can fail: a cell that shows the solving function or a near copy of it."""
    from hrl_from_scratch.rnn.lstm import LSTMCell

    text = source_text(LSTMCell.step_backward)
    near_copy = "\n".join(line for line in text.splitlines() if "peepholes" not in line)
    solution = solution_lines("lstm_step_backward")
    assert len(solution & code_lines(text)) == len(solution)
    assert len(solution & code_lines(near_copy)) >= SHARE * len(solution)
    assert len(solution & code_lines(source_text(LSTMCell.step_forward))) < SHARE * len(solution)
