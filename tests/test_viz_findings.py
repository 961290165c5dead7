"""viz/findings.py: a claim is shown only when its thresholds hold; otherwise its alternative,
with the failing numbers; bad arguments are ValueErrors naming the argument."""

import numpy as np
import pytest

from hrl_from_scratch.viz.findings import Findings, holds


def test_holds_reads_every_operator_and_never_holds_for_missing_values():
    assert holds(1.0, ">=", 1.0) and holds(0.5, "<=", 1) and holds(2, ">", 1)
    assert holds(0, "<", 1) and holds(3, "==", 3) and not holds(0.99, ">=", 1.0)
    assert not holds(None, ">=", 0) and not holds(float("nan"), "<=", 1.0)
    with pytest.raises(ValueError, match="op"):
        holds(1, "=>", 0)


def test_a_claim_that_fails_shows_its_alternative_and_the_failing_number():
    f = Findings("this run")
    f.note("a measured statement")
    f.claim("it solves the taxi", {"success": (np.float64(0.0), ">=", 0.95),
                                   "steps": (np.int64(14), "<=", 20)},
            otherwise="it does not solve the taxi in this run")
    f.claim("the check passes", {"error": (1e-9, "<", 1e-7)}, otherwise="the check fails")
    md = f.markdown()
    assert md.startswith("*this run*\n\n- a measured statement\n")
    assert "- it does not solve the taxi in this run (success 0, not >= 0.95)" in md
    assert "it solves the taxi" not in md and "- the check passes" in md
    first, second = f.claims
    assert not first["holds"] and second["holds"]
    assert [c["holds"] for c in first["checks"]] == [False, True]
    assert type(first["checks"][1]["value"]) is int      # numpy scalars become plain numbers


def test_show_prints_outside_ipython(capsys):
    Findings().note("one line").show()
    assert capsys.readouterr().out == "- one line\n"


@pytest.mark.parametrize("args, name", [
    (("", {"a": (1, ">=", 0)}, "no"), "text"),
    (("yes", {"a": (1, ">=", 0)}, None), "otherwise"),
    (("yes", {}, "no"), "checks"),
    (("yes", {"a": (1, ">=")}, "no"), "checks"),
])
def test_bad_claims_are_value_errors_naming_the_argument(args, name):
    with pytest.raises(ValueError, match=name):
        Findings().claim(*args)
    with pytest.raises(ValueError, match="intro"):
        Findings(3)
