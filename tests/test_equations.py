import pytest

from hrl_from_scratch.core.equations import EQUATIONS, resolve


def test_numbers_are_one_to_thirteen():
    assert [e.number for e in EQUATIONS] == list(range(1, 14))


@pytest.mark.parametrize("eq", [e for e in EQUATIONS if e.target], ids=lambda e: f"eq{e.number}")
def test_target_imports_and_cites_its_equation(eq):
    doc = resolve(eq.target).__doc__ or ""
    assert doc.lstrip().startswith(f"Eq. ({eq.number})"), f"{eq.target} docstring: {doc[:60]!r}"
