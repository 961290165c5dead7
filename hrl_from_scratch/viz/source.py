"""Show the library's own source beside the equation it implements.

A lesson states an equation, then shows the function that computes it: not a re-implementation
in the notebook, but `inspect.getsource` of the code the tests and the training actually run.
In a notebook the source shows as a highlighted Python block; elsewhere (a script, a terminal)
it is printed as plain text.
"""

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


def _ipython_shell():
    try:
        from IPython import get_ipython
    except ImportError:
        return None
    return get_ipython()
