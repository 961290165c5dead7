"""Sphinx extension: show each docstring as the plain text it is, under its equations rendered.

The library's docstrings are plain text written to be read in a terminal (`help()`, an editor),
with the equations in plain-text math ("Eq. (7): m_t = f*m_{t-1} + i*g ..."); read as
reStructuredText, their `*`, `|` and `_` would turn into markup. So every docstring is shown
verbatim as a text block, and a docstring that opens by citing equations of the dissertation
("Eq. (7):", "Eqs. (6)-(10) over x", "Line 15:", "Algorithm 1 line 2's") gets those equations
first, rendered as mathematics from the equation index (core/equations.py).
"""

import re

from hrl_from_scratch.core.equations import ALGORITHM_1_LATEX, LATEX

EQ_RANGE = re.compile(r"\((\d+)\)\s*-\s*\((\d+)\)")
EQ_ONE = re.compile(r"\((\d+)\)")
EQ_CITE = re.compile(r"^Eqs?\.\s*\(\d+\)")
LINE_CITE = re.compile(r"^(?:Algorithm 1,?\s+)?[Ll]ines?\s+(\d+)(?:\s*-\s*(\d+))?")


def _lead(first_line):
    """The part of a docstring's first line that cites: up to its first colon."""
    return first_line.split(":", 1)[0]


def cited_equations(first_line):
    """The equation numbers a docstring's first line opens by citing, in order, ranges expanded.

    "Eq. (13) then Eq. (12): ..." -> [13, 12]; "Eqs. (6)-(10) over x" -> [6, 7, 8, 9, 10];
    a line that does not start with "Eq." or "Eqs." -> [].
    """
    if not EQ_CITE.match(first_line):
        return []
    lead = _lead(first_line)
    numbers = []
    for m in EQ_RANGE.finditer(lead):
        numbers += range(int(m.group(1)), int(m.group(2)) + 1)
    for m in EQ_ONE.finditer(EQ_RANGE.sub("", lead)):
        numbers.append(int(m.group(1)))
    seen = []
    for n in numbers:
        if n in LATEX and n not in seen:
            seen.append(n)
    return seen


def cited_lines(first_line):
    """The Algorithm 1 lines a docstring's first line opens by citing ("Line 15:" -> ["15"])."""
    m = LINE_CITE.match(first_line)
    if not m:
        return []
    lo = int(m.group(1))
    hi = int(m.group(2) or lo)
    return [str(k) for k in range(lo, hi + 1) if str(k) in ALGORITHM_1_LATEX]


def rendered_lines(doc_lines):
    """The reStructuredText that shows `doc_lines`: cited equations as math, then the text."""
    text = [line.rstrip() for line in doc_lines]
    while text and not text[-1]:
        text.pop()
    if not any(text):
        return []
    first = next(line for line in text if line.strip()).strip()
    out = []
    for n in cited_equations(first):
        out += [f".. rubric:: Eq. ({n})", "", ".. math::", "", f"   {LATEX[n]}", ""]
    for line in cited_lines(first):
        out += [f".. rubric:: Algorithm 1, line {line}", "", ".. math::", "",
                f"   {ALGORITHM_1_LATEX[line]}", ""]
    out += [".. code-block:: text", ""]
    out += [f"   {line}" if line else "" for line in text]
    out.append("")
    return out


def _process(app, what, name, obj, options, lines):
    lines[:] = rendered_lines(lines)


def setup(app):
    app.connect("autodoc-process-docstring", _process)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
