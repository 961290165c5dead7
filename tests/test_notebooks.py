"""Execute every notebook in notebooks/ top to bottom, with HRL_FAST=1 shrinking the training, and
check that every figure it builds is shown as an image.

A figure can silently turn into text: a matplotlib Figure that nothing displays inline shows as
"<Figure size 700x350 with 1 Axes>". So after executing a notebook the test asks, cell by cell:
  - no output anywhere shows a Figure's text repr in place of an image;
  - every code cell whose source builds a figure (calls a `plot_*` function, `new_figure`, a
    pyplot plotting call or `Figure(`) produced at least one image/png output, and every
    image/png output is a PNG.
`figure_problems` is that check; the tests at the bottom show it failing on a notebook whose
figure is not displayed, and passing once `show_figures_inline()` runs.

The same run checks that the fast mode supports its own conclusions and that the lesson reads:
  - every claim of a "What we found" (viz/findings.py: a conclusion with the thresholds behind
    it, in the output's metadata) holds on the fast-mode numbers (`unsupported_claims`), and
    every notebook shows such findings;
  - no Markdown cell runs over about 300 words (`long_markdown_cells`), no displayed source
    block over 40 lines (`long_source_displays`);
  - no output is a raw repr: a stray True/False, a dict or a tuple of floats (`raw_reprs`).
"""

import base64
import re
from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

from hrl_from_scratch.viz.findings import METADATA_KEY

NOTEBOOKS = sorted((Path(__file__).resolve().parent.parent / "notebooks").glob("*.ipynb"))

FIGURE_REPR = re.compile(r"<(matplotlib\.figure\.)?Figure size \d+(\.\d+)?x\d+(\.\d+)?")
# calls that build a figure: a viz `plot_*` function (not its definition), the style's
# `new_figure`, pyplot's figure-making calls, or a Figure constructed directly
FIGURE_CALL = re.compile(
    r"(?<!def )\bplot_\w+\s*\("
    r"|\bnew_figure\s*\("
    r"|\bplt\.(figure|subplots|subplot|plot|semilogy|semilogx|loglog|imshow|bar|hist|scatter)\s*\("
    r"|\bFigure\s*\(")
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def _code_only(source):
    """The source without comments and string-only lines, so a mention is not a call."""
    return "\n".join(line.split("#", 1)[0] for line in source.splitlines())


def builds_figure(source):
    """True when a code cell's source calls something that makes a figure."""
    return bool(FIGURE_CALL.search(_code_only(source)))


def _texts(output):
    """Every piece of text an output shows: a stream, a plain-text repr, an error."""
    if output.get("output_type") == "stream":
        yield output.get("text", "")
    elif output.get("output_type") == "error":
        yield "\n".join(output.get("traceback", []))
    else:
        data = output.get("data", {})
        # an image's bundle carries the Figure's repr as its text/plain fallback: the image shows
        for mime in ("text/markdown", "text/html") if "image/png" in data else (
                "text/plain", "text/markdown", "text/html"):
            if mime in data:
                yield data[mime] if isinstance(data[mime], str) else "".join(data[mime])


def _pngs(cell):
    return [o["data"]["image/png"] for o in cell.get("outputs", [])
            if "image/png" in o.get("data", {})]


def figure_problems(nb):
    """The list of figure defects of an executed notebook (empty when every figure shows)."""
    problems = []
    for n, cell in enumerate(nb.cells):
        if cell.cell_type != "code":
            continue
        first = cell.source.strip().splitlines()[0] if cell.source.strip() else ""
        where = f"cell {n} ({first[:60]!r})"
        for output in cell.get("outputs", []):
            for text in _texts(output):
                if FIGURE_REPR.search(text):
                    problems.append(f"{where}: a figure shows as text, "
                                    f"{FIGURE_REPR.search(text).group(0)!r}...")
        pngs = _pngs(cell)
        if builds_figure(cell.source) and not pngs:
            problems.append(f"{where}: builds a figure but has no image/png output")
        for png in pngs:
            if not base64.b64decode(png).startswith(PNG_MAGIC):
                problems.append(f"{where}: an image/png output is not a PNG")
    return problems


MAX_WORDS = 300          # a Markdown cell longer than this is a wall of text
MAX_SOURCE_LINES = 40    # show the function an equation maps to, not a whole class
# a dict's repr ({'a': ...}, {1: ...}) or a tuple of floats ((0.5, 1.2)) printed as it is
RAW_REPR = re.compile(r"\{'|\{\d+: |\(-?\d+\.\d+, -?\d+\.\d+")


def findings_claims(nb):
    """Every claim of every findings display (viz/findings.Findings.show) in an executed
    notebook, as (cell index, claim record)."""
    return [(n, claim) for n, cell in enumerate(nb.cells) if cell.cell_type == "code"
            for output in cell.get("outputs", [])
            for claim in output.get("metadata", {}).get(METADATA_KEY, {}).get("claims", [])]


def unsupported_claims(nb):
    """The claims whose thresholds fail on the executed notebook's numbers, readable."""
    return [f"cell {n}: {claim['text']!r} fails " + "; ".join(
        f"{c['name']} = {c['value']} {c['op']} {c['threshold']}"
        for c in claim["checks"] if not c["holds"])
        for n, claim in findings_claims(nb) if not claim["holds"]]


def shows_findings(nb):
    return any(METADATA_KEY in output.get("metadata", {}) for cell in nb.cells
               if cell.cell_type == "code" for output in cell.get("outputs", []))


def long_markdown_cells(nb, limit=MAX_WORDS):
    return [f"markdown cell {n}: {len(c.source.split())} words (at most {limit})"
            for n, c in enumerate(nb.cells)
            if c.cell_type == "markdown" and len(c.source.split()) > limit]


def long_source_displays(nb, limit=MAX_SOURCE_LINES):
    """Displayed ```python blocks (viz/source.show_source) longer than `limit` lines."""
    problems = []
    for n, cell in enumerate(nb.cells):
        for output in cell.get("outputs", []) if cell.cell_type == "code" else []:
            md = output.get("data", {}).get("text/markdown", "")
            md = md if isinstance(md, str) else "".join(md)
            for block in re.findall(r"```python\n(.*?)```", md, flags=re.S):
                if len(block.splitlines()) > limit:
                    problems.append(f"cell {n}: a source display of "
                                    f"{len(block.splitlines())} lines (at most {limit})")
    return problems


def raw_reprs(nb):
    """Outputs that show a Python repr instead of a sentence: a bare True/False result, a dict
    or a tuple of floats in printed text."""
    problems = []
    for n, cell in enumerate(nb.cells):
        for output in cell.get("outputs", []) if cell.cell_type == "code" else []:
            data = output.get("data", {})
            if output.get("output_type") == "execute_result" and \
                    str(data.get("text/plain", "")).strip() in ("True", "False"):
                problems.append(f"cell {n}: a stray {data['text/plain'].strip()}")
            text = output.get("text", "") if output.get("output_type") == "stream" else ""
            for line in text.splitlines():
                if RAW_REPR.search(line):
                    problems.append(f"cell {n}: a raw repr in {line[:80]!r}")
    return problems


def execute(nb, tmp_path, timeout=600):
    # run inside a scratch folder so that files a notebook writes do not land in the repo
    client = NotebookClient(nb, timeout=timeout, kernel_name="python3",
                            resources={"metadata": {"path": str(tmp_path)}})
    client.execute()
    return nb


def test_there_are_notebooks():
    assert NOTEBOOKS, "notebooks/ holds no .ipynb"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_notebook_runs_top_to_bottom(path, monkeypatch, tmp_path):
    monkeypatch.setenv("HRL_FAST", "1")
    monkeypatch.setenv("MPLBACKEND", "Agg")   # the inline display must not depend on it
    nb = nbformat.read(path, as_version=4)
    assert not any(c.get("outputs") for c in nb.cells if c.cell_type == "code"), \
        f"{path.name} is committed with outputs: strip them"
    execute(nb, tmp_path)
    problems = figure_problems(nb)
    assert not problems, f"{path.name}:\n" + "\n".join(problems)
    n_figures = sum(builds_figure(c.source) for c in nb.cells if c.cell_type == "code")
    n_images = sum(len(_pngs(c)) for c in nb.cells if c.cell_type == "code")
    assert n_images >= n_figures
    assert shows_findings(nb), f"{path.name}: no 'What we found' built from the run's numbers"
    bad = unsupported_claims(nb)
    assert not bad, f"{path.name}: fast mode states conclusions its numbers do not support:\n" \
        + "\n".join(bad)
    reading = long_markdown_cells(nb) + long_source_displays(nb) + raw_reprs(nb)
    assert not reading, f"{path.name}:\n" + "\n".join(reading)


# ---------------------------------------------------------------- the check itself can fail

FIGURE_CELL = ("from hrl_from_scratch.viz.style import new_figure\n"
               "fig, ax = new_figure()\nax.plot([0, 1], [1, 0])\nfig")


def test_builds_figure_sees_calls_not_mentions():
    assert builds_figure("fig = plot_rbm_filters(W, (3, 3))")
    assert builds_figure("fig, ax = new_figure(1, 2)")
    assert builds_figure("plt.semilogy(x, y)")
    assert not builds_figure("from hrl_from_scratch.viz.rbm_figures import plot_rbm_filters")
    assert not builds_figure("def plot_thing(x):\n    return x")
    assert not builds_figure("x = 1  # plot_later(x) would draw it")


def test_figure_problems_catches_a_figure_shown_as_text(monkeypatch, tmp_path):
    monkeypatch.setenv("MPLBACKEND", "Agg")
    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell(FIGURE_CELL)])
    problems = figure_problems(execute(nb, tmp_path, timeout=120))
    assert any("shows as text" in p for p in problems), problems
    assert any("no image/png" in p for p in problems), problems


def test_figure_problems_passes_once_figures_show_inline(monkeypatch, tmp_path):
    monkeypatch.setenv("MPLBACKEND", "Agg")
    nb = nbformat.v4.new_notebook(cells=[
        nbformat.v4.new_code_cell("from hrl_from_scratch.viz.style import show_figures_inline\n"
                                  "show_figures_inline()"),
        nbformat.v4.new_code_cell(FIGURE_CELL)])
    execute(nb, tmp_path, timeout=120)
    assert figure_problems(nb) == []
    assert len(_pngs(nb.cells[1])) == 1


def test_figure_problems_reads_stream_and_plain_text():
    cell = nbformat.v4.new_code_cell("print(fig)")
    cell.outputs = [nbformat.v4.new_output("stream", name="stdout",
                                           text="<Figure size 700x350 with 1 Axes>\n")]
    nb = nbformat.v4.new_notebook(cells=[cell])
    assert len(figure_problems(nb)) == 1


# ---------------------------------------------------------------- the reading checks can fail

FINDINGS_CELL = ("from hrl_from_scratch.viz.findings import Findings\n"
                 "f = Findings('a test')\n"
                 "f.claim('it learns', {'accuracy': (0.30, '>=', 0.99)}, otherwise='it did not')\n"
                 "f.claim('it runs', {'steps': (5, '>', 0)}, otherwise='it did not run')\n"
                 "f.show()")


def test_unsupported_claims_catches_a_conclusion_the_numbers_do_not_support(tmp_path):
    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell(FINDINGS_CELL)])
    execute(nb, tmp_path, timeout=120)
    assert shows_findings(nb)
    assert [c["text"] for _, c in findings_claims(nb)] == ["it learns", "it runs"]
    bad = unsupported_claims(nb)
    assert len(bad) == 1 and "accuracy = 0.3 >= 0.99" in bad[0], bad
    shown = nb.cells[0].outputs[0]["data"]["text/markdown"]
    assert "it did not (accuracy 0.3, not >= 0.99)" in shown and "it learns" not in shown


def test_reading_checks_catch_walls_long_sources_and_raw_reprs():
    wall = nbformat.v4.new_markdown_cell("word " * 301)
    short = nbformat.v4.new_markdown_cell("word " * 300)
    code = nbformat.v4.new_code_cell("x")
    code.outputs = [
        nbformat.v4.new_output("display_data", data={
            "text/markdown": "`f`\n\n```python\n" + "x = 1\n" * 41 + "```"}),
        nbformat.v4.new_output("execute_result", data={"text/plain": "True"},
                               execution_count=1),
        nbformat.v4.new_output("stream", name="stdout", text="{'W': '1e-9'}\n"),
        nbformat.v4.new_output("stream", name="stdout", text="last 200: (1.0, 1.04)\n"),
        nbformat.v4.new_output("stream", name="stdout", text="shapes (3, 5), F1 0.834\n")]
    nb = nbformat.v4.new_notebook(cells=[wall, short, code])
    assert long_markdown_cells(nb) == ["markdown cell 0: 301 words (at most 300)"]
    assert long_source_displays(nb) == ["cell 2: a source display of 41 lines (at most 40)"]
    raw = raw_reprs(nb)
    assert len(raw) == 3 and "stray True" in raw[0] and "{'W'" in raw[1] and "(1.0" in raw[2]
