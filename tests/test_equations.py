import pytest

from hrl_from_scratch.core.equations import EQUATIONS, resolve


def test_numbers_are_one_to_thirteen():
    assert [e.number for e in EQUATIONS] == list(range(1, 14))


@pytest.mark.parametrize("eq", [e for e in EQUATIONS if e.target], ids=lambda e: f"eq{e.number}")
def test_target_imports_and_cites_its_equation(eq):
    doc = resolve(eq.target).__doc__ or ""
    assert doc.lstrip().startswith(f"Eq. ({eq.number})"), f"{eq.target} docstring: {doc[:60]!r}"


def test_algorithm_1_is_indexed_line_by_line_and_every_target_resolves():
    from hrl_from_scratch.core.equations import ALGORITHM_1

    assert [a.line for a in ALGORITHM_1] == [str(k) for k in range(1, 20)]
    for a in ALGORITHM_1:
        for target in a.targets:
            obj = resolve(target)
            assert callable(obj), f"line {a.line}: {target} is not a function, class or method"


def test_line_19_points_at_both_schedules():
    from hrl_from_scratch.core.equations import ALGORITHM_1

    assert ALGORITHM_1[18].targets == ("hrl_from_scratch.agents.trainer:Trainer.exploration",
                                       "hrl_from_scratch.agents.trainer:Trainer.update")


def test_eq13_entry_states_the_telescoping_reading():
    (eq13,) = [e for e in EQUATIONS if e.number == 13]
    assert "telescoping" in eq13.statement and "once" in eq13.statement
    assert "sum_options" not in eq13.statement
    assert "layer-(l-1) segment" in eq13.reading and "same return" in eq13.reading


def test_equations_command_prints_algorithm_1(capsys):
    from hrl_from_scratch.cli import main

    assert main(["equations"]) == 0
    out = capsys.readouterr().out
    assert "Algorithm 1" in out and "hrl_from_scratch.agents.losses:critic_loss" in out
