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
"""

import base64
import re
from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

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
