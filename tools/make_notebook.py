"""Build a notebook from a plain-text source: cells separated by lines '# %% [markdown]' / '# %%'.

    python tools/make_notebook.py notebooks/src/00_gradient_checking.py \
        notebooks/00_gradient_checking.ipynb

The .py sources under notebooks/src/ are what a reviewer diffs; the .ipynb is written without
outputs, as the tests expect.
"""

import sys

import nbformat


def build(src_text):
    cells, kind, lines = [], None, []

    def flush():
        text = "\n".join(lines).strip("\n")
        if kind == "markdown":
            text = "\n".join(line[2:] if line.startswith("# ") else line.lstrip("#")
                             for line in text.splitlines())
            cells.append(nbformat.v4.new_markdown_cell(text))
        elif kind == "code" and text:
            cells.append(nbformat.v4.new_code_cell(text))

    for line in src_text.splitlines():
        if line.startswith("# %%"):
            flush()
            kind, lines = ("markdown" if "[markdown]" in line else "code"), []
        else:
            lines.append(line)
    flush()
    for i, cell in enumerate(cells):
        cell["id"] = f"cell-{i:03d}"   # fixed ids, so a rebuild changes only the edited cells
    nb = nbformat.v4.new_notebook(cells=cells)
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3",
                                 "language": "python"}
    return nb


if __name__ == "__main__":
    src, dst = sys.argv[1], sys.argv[2]
    with open(src) as f:
        nbformat.write(build(f.read()), dst)
