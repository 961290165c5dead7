"""Build the lessons' website: the README, the eight lessons executed, the equation index and the
API reference, as static HTML that renders everything (MathJax included) from its own files.

    python tools/build_site.py                # lessons executed in fast mode (HRL_FAST=1)
    python tools/build_site.py --full         # in full mode: every model trained (the README's
                                              # table gives each lesson's full running time)
    python tools/build_site.py --no-execute   # lessons without outputs, to work on the pages

Needs the docs extra (`pip install -e ".[docs]"`). Writes build/site/html/ (open
build/site/html/index.html, or serve the folder: `python -m http.server -d build/site/html`).
Executed notebooks are cached in build/site/cache-fast/ (cache-full/ for --full) by the source
of their code cells, so a second build executes only the lessons whose code changed; a change in
the library alone keeps the cache, so pass --fresh after one.

The build reads nothing from the network: the theme and MathJax come from installed packages,
and MathJax is copied into the site's _static/ folder.
"""

import argparse
import json
import os
import pkgutil
import re
import shutil
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SITE_CONF = ROOT / "docs" / "site"
LESSONS = sorted((ROOT / "notebooks").glob("[0-9][0-9]_*.ipynb"))
# the part of MathJax the pages load: the all-in-one TeX-to-SVG script and the pieces it fetches
MATHJAX_FILES = ["tex-svg-full.js", "a11y", "ui", "input/tex/extensions", "adaptors"]
MODULE_SKIP = re.compile(r"\.__main__$")
SOLUTION_SUMMARY = "Solution (click to show)"
# Jinja macro files the themes keep among their static files: templates, not pages of the site
THEME_TEMPLATES = ["webpack-macros.html", "sbt-webpack-macros.html"]


# ----------------------------------------------------------------------------- README and docs

def rewrite_links(text, renames):
    """Point the Markdown links `](old)` of a page at the site's names: renames maps a path as
    written in the page (e.g. "README.md", "../README.md") to its replacement."""
    def repl(m):
        target, anchor = m.group(1), m.group(2) or ""
        return f"]({renames.get(target, target)}{anchor})"
    return re.sub(r"\]\(([^)#\s]+)(#[^)\s]*)?\)", repl, text)


def toctree(entries, caption=None, hidden=True):
    """A MyST toctree block."""
    lines = ["", "```{toctree}"]
    if caption:
        lines.append(f":caption: {caption}")
    if hidden:
        lines.append(":hidden:")
    lines.append(":maxdepth: 1")
    lines.append("")
    lines += entries
    lines += ["```", ""]
    return "\n".join(lines)


def copy_pages(src):
    """README as the front page, CONTRIBUTING, docs/ and docs/experiments/, links kept working."""
    readme = rewrite_links((ROOT / "README.md").read_text(), {"README.md": "index.md"})
    lessons = [f"notebooks/{p.stem}" for p in LESSONS]
    reference = ["equations", "api/index", "docs/exercises", "docs/reproducing",
                 "docs/performance", "docs/experiments/README", "CONTRIBUTING"]
    readme += toctree(lessons, "Lessons") + toctree(reference, "Reference")
    (src / "index.md").write_text(readme)
    (src / "CONTRIBUTING.md").write_text(
        rewrite_links((ROOT / "CONTRIBUTING.md").read_text(), {"README.md": "index.md"}))
    for path in sorted((ROOT / "docs").rglob("*")):
        rel = path.relative_to(ROOT)
        if rel.parts[1] == "site" or path.is_dir():
            continue
        dst = src / rel
        dst.parent.mkdir(parents=True, exist_ok=True)
        if path.suffix == ".md":
            up = "../" * (len(rel.parts) - 1)
            text = rewrite_links(path.read_text(), {f"{up}README.md": f"{up}index.md"})
            if rel == Path("docs/experiments/README.md"):
                studies = sorted(p.stem for p in path.parent.glob("*.md") if p.name != "README.md")
                text += toctree(studies)
            dst.write_text(text)
        else:
            shutil.copy2(path, dst)


# ----------------------------------------------------------------------------- the lessons

def site_tags(cell):
    """The tags that hide a cell's solution on the site, from how the lesson marks it.

    A cell tagged "solution" is collapsed whole; JupyterLab's collapsed input or output
    (metadata jupyter.source_hidden / outputs_hidden) stays collapsed. A cell that calls
    show_solution(...) needs nothing: what it displays is already a closed <details> fold.
    """
    meta = cell.get("metadata", {})
    tags = set(meta.get("tags", []))
    jupyter = meta.get("jupyter", {})
    extra = set()
    if "solution" in tags:
        extra.add("hide-cell")
    if jupyter.get("source_hidden"):
        extra.add("hide-input")
    if jupyter.get("outputs_hidden"):
        extra.add("hide-output")
    return extra


def collapse_markdown(source):
    """A Markdown cell's text inside a closed <details> block."""
    return f"<details>\n<summary>{SOLUTION_SUMMARY}</summary>\n\n{source}\n\n</details>"


def prepare_notebook(nb):
    """The notebook (a dict as read from .ipynb JSON) with its solutions hidden for the site."""
    for cell in nb["cells"]:
        extra = site_tags(cell)
        if not extra:
            continue
        if cell["cell_type"] == "markdown":
            cell["source"] = collapse_markdown("".join(cell["source"]))
            continue
        meta = cell.setdefault("metadata", {})
        meta["tags"] = sorted(set(meta.get("tags", [])) | extra)
    return nb


def copy_lessons(src):
    (src / "notebooks").mkdir(parents=True, exist_ok=True)
    for path in LESSONS:
        nb = prepare_notebook(json.loads(path.read_text()))
        (src / "notebooks" / path.name).write_text(json.dumps(nb, indent=1))


# ----------------------------------------------------------------------------- equations

def defined_at(target):
    """(module, qualified name) of where 'pkg.mod:Obj.attr' is defined: an inherited method is
    documented, and its source shown, in the class that defines it (Adam.step -> Optimizer.step)."""
    from hrl_from_scratch.core.equations import resolve
    obj = resolve(target)
    module, _, attr = target.partition(":")
    return getattr(obj, "__module__", module), getattr(obj, "__qualname__", attr)


def python_name(target):
    """The name the API reference documents the target by: 'pkg.mod.Obj.attr'."""
    module, qualname = defined_at(target)
    return f"{module}.{qualname}"


def source_href(target, prefix=""):
    """The link to the target's lines in the site's highlighted source (Sphinx's viewcode)."""
    module, qualname = defined_at(target)
    return f"{prefix}_modules/{module.replace('.', '/')}.html#{qualname}"


def implemented_by(target):
    """'{py:obj}`name <name>` (its source)' for one dotted target."""
    name = python_name(target)
    return (f"{{py:obj}}`{name} <{name}>` "
            f'(<a class="source-link" href="{source_href(target)}">its source</a>)')


def equation_entry(title, anchor, latex, statement, targets, reading=None):
    """One entry of the index; `targets` holds the functions that implement it (none: not yet)."""
    lines = [f"({anchor})=", f"## {title}", "", "$$", latex, "$$", "",
             f"As the index states it: `{statement}`", ""]
    if reading:
        lines += [f"How the code reads it: {reading}.", ""]
    if not targets:
        lines += ["Not implemented yet.", ""]
    else:
        lines += ["Implemented by " + " and ".join(implemented_by(t) for t in targets) + ".", ""]
    return lines


def equations_page():
    """The equation index as a MyST page: every equation and every line of Algorithm 1."""
    from hrl_from_scratch.core.equations import ALGORITHM_1, EQUATIONS
    lines = ["# The equation index", "",
             "Each numbered equation of the dissertation and each line of its Algorithm 1, with "
             "the function that implements it and that function's source. "
             "`hrl-from-scratch equations` prints the same index in the terminal.", ""]
    for eq in EQUATIONS:
        lines += equation_entry(f"Eq. ({eq.number})", f"eq-{eq.number}", eq.latex, eq.statement,
                                (eq.target,) if eq.target else (), eq.reading)
    lines += ["(algorithm-1)=", "# Algorithm 1, line by line", "",
              "The training loop of Sec. 3.4.3 (the text's wording shortened).", ""]
    for a in ALGORITHM_1:
        lines += equation_entry(f"Line {a.line}", f"algorithm-1-line-{a.line}", a.latex,
                                a.statement, a.targets)
    return "\n".join(lines)


# ----------------------------------------------------------------------------- API reference

def library_modules():
    """Every module of the package, grouped by its subpackage ("" for the top level)."""
    import hrl_from_scratch
    groups = {"": ["hrl_from_scratch"]}
    for info in pkgutil.walk_packages(hrl_from_scratch.__path__, "hrl_from_scratch."):
        if MODULE_SKIP.search(info.name):
            continue
        parts = info.name.split(".")
        group = parts[1] if (info.ispkg or len(parts) > 2) else ""
        groups.setdefault(group, []).append(info.name)
    return {g: sorted(set(mods)) for g, mods in groups.items()}


def api_pages(src):
    api = src / "api"
    api.mkdir(parents=True, exist_ok=True)
    groups = library_modules()
    names = []
    for group, modules in sorted(groups.items()):
        page = group or "top_level"
        title = f"hrl_from_scratch.{group}" if group else "hrl_from_scratch (top level)"
        lines = [title, "=" * len(title), ""]
        for module in modules:
            lines += [module, "-" * len(module), "", f".. automodule:: {module}", ""]
        (api / f"{page}.rst").write_text("\n".join(lines))
        names.append(page)
    index = ["# API reference", "",
             "Every module of the library, from its docstrings. A docstring that opens by citing "
             "an equation of the dissertation shows that equation first, as the "
             "[equation index](../equations.md) states it; each entry links to its source "
             "(the `[source]` link beside its name).", "", toctree(names, hidden=False)]
    (api / "index.md").write_text("\n".join(index))


# ----------------------------------------------------------------------------- mathjax, build

def copy_mathjax(static):
    import mathjax
    es5 = Path(mathjax.__file__).resolve().parent / "static" / "mathjax" / "es5"
    dst = static / "mathjax"
    for rel in MATHJAX_FILES:
        s, d = es5 / rel, dst / rel
        d.parent.mkdir(parents=True, exist_ok=True)
        if s.is_dir():
            shutil.copytree(s, d, dirs_exist_ok=True)
        else:
            shutil.copy2(s, d)
    shutil.copy2(es5.parent / "LICENSE", dst / "LICENSE")


def assemble(src):
    if src.exists():
        shutil.rmtree(src)
    shutil.copytree(SITE_CONF, src, ignore=shutil.ignore_patterns("__pycache__"))
    copy_mathjax(src / "_static")
    copy_pages(src)
    copy_lessons(src)
    (src / "equations.md").write_text(equations_page())
    api_pages(src)


def parse_args(argv):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--full", action="store_true",
                   help="execute the lessons in full mode (without HRL_FAST)")
    p.add_argument("--no-execute", action="store_true",
                   help="do not execute the lessons: they show without outputs")
    p.add_argument("--fresh", action="store_true", help="empty the execution cache first")
    p.add_argument("--out", default=str(ROOT / "build" / "site"),
                   help="build folder (default build/site; the pages go to OUT/html)")
    return p.parse_args(argv)


def main(argv=None):
    args = parse_args(argv)
    out = Path(args.out).resolve()
    src, html = out / "src", out / "html"
    cache = out / ("cache-full" if args.full else "cache-fast")
    if args.fresh and cache.exists():
        shutil.rmtree(cache)
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    os.environ["MPLBACKEND"] = "Agg"
    if args.full:
        os.environ.pop("HRL_FAST", None)
    else:
        os.environ["HRL_FAST"] = "1"
    os.environ["HRL_SITE_CACHE"] = str(cache)
    os.environ["HRL_SITE_EXECUTION"] = "cache"
    if args.no_execute:
        os.environ["HRL_SITE_EXECUTION"] = "off"
    start = time.perf_counter()
    assemble(src)
    from sphinx.cmd.build import build_main
    if html.exists():
        shutil.rmtree(html)
    code = build_main(["-b", "html", "-W", "--keep-going", "-q", "-d", str(out / "doctrees"),
                       str(src), str(html)])
    for name in THEME_TEMPLATES:
        (html / "_static" / name).unlink(missing_ok=True)
    took = time.perf_counter() - start
    mode = "full" if args.full else "fast"
    if code == 0:
        print(f"site built in {took:.0f} s ({mode} mode): {html / 'index.html'}")
    else:
        print(f"site build failed after {took:.0f} s ({mode} mode)", file=sys.stderr)
    return code


if __name__ == "__main__":
    sys.exit(main())
