"""A lesson's "What we found", written from the numbers of the run in front of the reader.

A lesson's conclusions must be the run's own: a full run and a fast run (or a run on another
CPU) each state what they measured. So the findings are not Markdown typed into the notebook
but built from its variables:

    found = Findings("this run: full mode, training seed 0")
    found.note(f"The check agrees to {err:.1e}.")                  # a measured statement
    found.claim(f"The LSTM bridges the delay ({acc:.1%} held out).",
                {"LSTM held-out accuracy": (acc, ">=", 0.99)},
                otherwise=f"The LSTM did not bridge the delay in this run ({acc:.1%}).")
    found.show()

A claim is a conclusion with the thresholds that support it. When a threshold fails, the
lesson prints `otherwise` (and which threshold failed) instead of the conclusion, so it never
states what its numbers do not support. `show` displays the findings as Markdown and attaches
every claim, with its numbers and whether it holds, to the output's metadata
(`METADATA_KEY`), where tests/test_notebooks.py reads them after executing the notebook.
"""

import math
import operator

METADATA_KEY = "hrl_findings"
_OPS = {">=": operator.ge, "<=": operator.le, ">": operator.gt, "<": operator.lt,
        "==": operator.eq}


def holds(value, op, threshold):
    """`value op threshold` for op in >=, <=, >, <, ==; a None or NaN value never holds."""
    if op not in _OPS:
        raise ValueError(f"op: expected one of {sorted(_OPS)}, got {op!r}")
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return False
    return bool(_OPS[op](value, threshold))


class Findings:
    """The bullet list of a lesson's "What we found", each line formatted from the run."""

    def __init__(self, intro=""):
        if not isinstance(intro, str):
            raise ValueError(f"intro: expected a str, got {type(intro).__name__}")
        self.intro = intro
        self.lines = []    # (text shown, claim record or None)

    def note(self, text):
        """A measured statement that draws no conclusion."""
        self.lines.append((_text(text, "text"), None))
        return self

    def claim(self, text, checks, otherwise):
        """A conclusion, shown only if every check {name: (value, op, threshold)} holds;
        otherwise `otherwise` is shown, followed by the failing checks' numbers."""
        text, otherwise = _text(text, "text"), _text(otherwise, "otherwise")
        if not isinstance(checks, dict) or not checks:
            raise ValueError(f"checks: expected a non-empty dict {{name: (value, op, "
                             f"threshold)}}, got {checks!r}")
        rows = []
        for name, check in checks.items():
            if not (isinstance(check, tuple) and len(check) == 3):
                raise ValueError(f"checks[{name!r}]: expected (value, op, threshold), got "
                                 f"{check!r}")
            value, op, threshold = check
            rows.append({"name": name, "value": _plain(value), "op": op,
                         "threshold": _plain(threshold), "holds": holds(value, op, threshold)})
        ok = all(r["holds"] for r in rows)
        shown = text if ok else otherwise + " (" + "; ".join(
            f"{r['name']} {_fmt(r['value'])}, not {r['op']} {_fmt(r['threshold'])}"
            for r in rows if not r["holds"]) + ")"
        self.lines.append((shown, {"text": text, "holds": ok, "checks": rows}))
        return self

    @property
    def claims(self):
        return [c for _, c in self.lines if c is not None]

    def markdown(self):
        head = f"*{self.intro}*\n\n" if self.intro else ""
        return head + "\n".join(f"- {text}" for text, _ in self.lines)

    def show(self):
        """Display as Markdown (in IPython), with the claims in the output's metadata; print
        the text elsewhere. Returns None."""
        try:
            from IPython import get_ipython
            from IPython.display import Markdown, display
        except ImportError:
            get_ipython = None
        if get_ipython is None or get_ipython() is None:
            print(self.markdown())
            return None
        display(Markdown(self.markdown()), metadata={METADATA_KEY: {"claims": self.claims}})
        return None


def _text(text, name):
    if not isinstance(text, str) or not text.strip():
        raise ValueError(f"{name}: expected a non-empty str, got {text!r}")
    return text


def _plain(x):
    """A JSON-friendly number (numpy scalars to Python)."""
    return x.item() if hasattr(x, "item") else x


def _fmt(x):
    return f"{x:.4g}" if isinstance(x, float) else str(x)
