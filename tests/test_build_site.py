"""The pieces of tools/build_site.py and of the site's docstring extension that need no Sphinx:
links kept working, solutions hidden, the equation page's entries, equations found in docstrings.
The built site itself is tested in a browser by tests/test_site.py."""

import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tools"))
sys.path.insert(0, str(ROOT / "docs" / "site" / "_ext"))
import build_site  # noqa: E402
import hrl_docstrings  # noqa: E402

sys.path.remove(str(ROOT / "tools"))
sys.path.remove(str(ROOT / "docs" / "site" / "_ext"))

from hrl_from_scratch.core.equations import ALGORITHM_1, EQUATIONS, LATEX  # noqa: E402


def test_rewrite_links_renames_targets_and_keeps_anchors():
    text = "see [the README](../README.md#results) and [perf](performance.md), not README.md"
    out = build_site.rewrite_links(text, {"../README.md": "../index.md"})
    assert out == "see [the README](../index.md#results) and [perf](performance.md), not README.md"


def _cell(kind="code", source="x = 1", **metadata):
    return {"cell_type": kind, "source": source, "metadata": metadata, "outputs": []}


@pytest.mark.parametrize("cell, tags", [
    (_cell(), set()),
    (_cell(tags=["solution"]), {"hide-cell"}),
    (_cell(jupyter={"source_hidden": True}), {"hide-input"}),
    (_cell(jupyter={"outputs_hidden": True}), {"hide-output"}),
    (_cell(source='show_solution("lstm_step_backward")'), set()),   # its output is folded
    (_cell(source="show_source(numerical_grad)"), set()),
])
def test_site_tags_hide_what_the_lesson_hides(cell, tags):
    assert build_site.site_tags(cell) == tags


def test_prepare_notebook_collapses_a_solution():
    nb = {"cells": [_cell(tags=["solution"]),
                    _cell("markdown", "**Solution.** f", tags=["solution"]),
                    _cell(tags=["keep"])]}
    out = build_site.prepare_notebook(nb)
    assert out["cells"][0]["metadata"]["tags"] == ["hide-cell", "solution"]
    md = out["cells"][1]["source"]
    assert md.startswith("<details>") and "**Solution.** f" in md and md.endswith("</details>")
    assert out["cells"][2]["metadata"]["tags"] == ["keep"]


def test_every_lesson_is_on_the_site():
    assert [p.stem[:2] for p in build_site.LESSONS] == [f"{k:02d}" for k in range(8)]


def test_the_equation_page_has_every_entry_as_math_with_its_links():
    page = build_site.equations_page()
    for eq in EQUATIONS:
        assert f"(eq-{eq.number})=" in page
        assert f"$$\n{eq.latex}\n$$" in page
        assert build_site.source_href(eq.target) in page
        assert f"{{py:obj}}`{build_site.python_name(eq.target)} " in page
    for a in ALGORITHM_1:
        assert f"(algorithm-1-line-{a.line})=" in page and f"$$\n{a.latex}\n$$" in page
        for target in a.targets:   # a line that lives in two functions links to both
            assert build_site.source_href(target) in page


def test_source_href_and_python_name():
    target = "hrl_from_scratch.rbm.rbm:RBM.free_energy"
    assert build_site.python_name(target) == "hrl_from_scratch.rbm.rbm.RBM.free_energy"
    assert build_site.source_href(target) == \
        "_modules/hrl_from_scratch/rbm/rbm.html#RBM.free_energy"
    # an inherited method is shown where it is defined
    assert build_site.python_name("hrl_from_scratch.core.optim:Adam.step") == \
        "hrl_from_scratch.core.optim.Optimizer.step"


def test_library_modules_cover_the_package():
    groups = build_site.library_modules()
    every = [m for mods in groups.values() for m in mods]
    assert "hrl_from_scratch.core.equations" in groups["core"]
    assert "hrl_from_scratch.cli" in groups[""]
    assert not any(m.endswith("__main__") for m in every)
    files = [p for p in (ROOT / "hrl_from_scratch").rglob("*.py") if p.name != "__main__.py"]
    assert len(every) == len(files)


@pytest.mark.parametrize("first_line, numbers", [
    ("Eq. (7): m_t = f*m_{t-1} + i*g", [7]),
    ("Eq. (13) then Eq. (12): Q = sum_l V_l + A - mean_a A.", [13, 12]),
    ("Eqs. (6)-(10) over x (T, B, D): the whole stack", [6, 7, 8, 9, 10]),
    ("Eq. (2) for the CRBM: Delta w", [2]),
    ("The cell of Eq. (7).", []),
    ("Returns (Q, V).", []),
])
def test_cited_equations(first_line, numbers):
    assert hrl_docstrings.cited_equations(first_line) == numbers


@pytest.mark.parametrize("first_line, lines", [
    ("Line 15: error(q, t) = q*(t) - Q(s, a, t)", ["15"]),
    ("Algorithm 1 lines 15-17: the errors", ["15", "16", "17"]),
    ("Algorithm 1 line 2's constant lr", ["2"]),
    ("Lines of text", []),
])
def test_cited_lines(first_line, lines):
    assert hrl_docstrings.cited_lines(first_line) == lines


def test_rendered_lines_put_the_equation_first_and_keep_the_text_verbatim():
    doc = ["Eq. (12): Q = V + (A - mean_a A).", "", "    a *starred* |piped| line"]
    out = hrl_docstrings.rendered_lines(doc)
    assert out[:5] == [".. rubric:: Eq. (12)", "", ".. math::", "", f"   {LATEX[12]}"]
    assert ".. code-block:: text" in out
    assert "       a *starred* |piped| line" in out
    assert hrl_docstrings.rendered_lines(["", ""]) == []
