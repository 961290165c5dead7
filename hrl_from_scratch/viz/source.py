"""Show the library's own source beside the equation it implements.

A lesson states an equation, then shows the function that computes it: not a re-implementation
in the notebook, but `inspect.getsource` of the code the tests and the training actually run.
In a notebook the source shows as a highlighted Python block; elsewhere (a script, a terminal)
it is printed as plain text. The code that solves an exercise is shown only after it, by
show_solution, folded until the reader opens it.
"""

import html
import inspect
import textwrap


def source_text(obj):
    """The source of a function, method or class, dedented; ValueError if it has none."""
    if not (inspect.isfunction(obj) or inspect.ismethod(obj) or inspect.isclass(obj)):
        raise ValueError(f"obj: expected a function, method or class, got {type(obj).__name__}")
    return textwrap.dedent(inspect.getsource(obj)).rstrip("\n")


def qualified_name(obj):
    """`module.Class.method` of a function or class, as a reader would import it."""
    return f"{obj.__module__}.{obj.__qualname__}"


def show_source(obj, title=None):
    """Display the source of `obj` under a one-line heading (default: its dotted name).

    In IPython / Jupyter: a Markdown block with Python highlighting. Elsewhere: printed.
    Returns None, so a call as a cell's last line adds no extra output.
    """
    code = source_text(obj)
    heading = title or f"`{qualified_name(obj)}`"
    shell = _ipython_shell()
    if shell is None:
        print(f"{heading.strip('`')}\n{code}")
        return None
    from IPython.display import Markdown, display
    display(Markdown(f"{heading}\n\n```python\n{code}\n```"))
    return None


class Solution:
    """The library's code that solves one exercise: folded HTML in a notebook, text elsewhere."""

    def __init__(self, name, objects):
        self.name, self.objects = name, tuple(objects)
        self.sources = [(qualified_name(obj), source_text(obj)) for obj in self.objects]

    def __repr__(self):
        return "\n\n".join(f"# {where}\n{code}" for where, code in self.sources)

    def _repr_html_(self):
        names = ", ".join(f"<code>{html.escape(where)}</code>" for where, _ in self.sources)
        blocks = "".join(f"<p><code>{html.escape(where)}</code></p>{_highlight(code)}"
                         for where, code in self.sources)
        return (f"<details><summary><b>Solution of <code>{html.escape(self.name)}</code></b> "
                f"(click to open): {names}</summary>{blocks}</details>")


def show_solution(name):
    """Display the library's code that solves exercise `name` (exercises.SOLUTIONS), folded in a
    notebook so that it opens only on a click; printed elsewhere. Returns None."""
    from hrl_from_scratch.exercises import SOLUTIONS

    if name not in SOLUTIONS:
        raise ValueError(f"name: expected one of {sorted(SOLUTIONS)}, got {name!r}")
    solution = Solution(name, SOLUTIONS[name])
    if _ipython_shell() is None:
        print(repr(solution))
        return None
    from IPython.display import display
    display(solution)
    return None


def _highlight(code):
    try:
        from pygments import highlight
        from pygments.formatters import HtmlFormatter
        from pygments.lexers import PythonLexer
    except ImportError:   # pygments comes with IPython; without it, plain preformatted text
        return f"<pre>{html.escape(code)}</pre>"
    return highlight(code, PythonLexer(), HtmlFormatter(noclasses=True))


def _ipython_shell():
    try:
        from IPython import get_ipython
    except ImportError:
        return None
    return get_ipython()
