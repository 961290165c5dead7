import re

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


# ---------------------------------------------------------------- the LaTeX the site renders

# the commands the index's LaTeX may use: standard TeX/AMS ones that MathJax's TeX input knows
KNOWN_TEX = {"frac", "prod", "sum", "mid", "theta", "Delta", "propto", "langle", "rangle", "text",
             "qquad", "quad", "log", "mathcal", "left", "right", "begin", "end", "odot", "tanh",
             "sigma", "operatorname", "mathrm", "max", "Big", "big", "gamma", "alpha",
             "leftarrow", "eta", "textbf", "in", "dots", "lor", "phi", "arg", "cdot", "nabla",
             "mathbf", "rho"}


def _tex_problems(tex):
    problems = []
    depth = 0
    for ch in re.sub(r"\\[{}]", "", tex):
        depth += {"{": 1, "}": -1}.get(ch, 0)
        if depth < 0:
            problems.append("a } closes nothing")
            break
    if depth > 0:
        problems.append(f"{depth} {{ left open")
    for word in re.findall(r"\\([A-Za-z]+)", tex):
        if word not in KNOWN_TEX:
            problems.append(f"unknown command \\{word}")
    if re.findall(r"\\begin\{(\w+)\}", tex) != re.findall(r"\\end\{(\w+)\}", tex):
        problems.append("\\begin and \\end do not pair")
    if len(re.findall(r"\\left(?![a-z])", tex)) != len(re.findall(r"\\right(?![a-z])", tex)):
        problems.append("\\left and \\right do not pair")
    if "$" in tex:
        problems.append("math delimiters inside the math")
    return problems


def test_every_entry_has_latex_that_parses():
    from hrl_from_scratch.core.equations import ALGORITHM_1

    for entry in list(EQUATIONS) + list(ALGORITHM_1):
        assert entry.latex.strip(), entry
        assert not _tex_problems(entry.latex), (entry, _tex_problems(entry.latex))


def test_tex_problems_finds_each_defect():
    assert _tex_problems(r"\frac{a}{b}") == []
    assert "1 { left open" in _tex_problems(r"\frac{a}{b")
    assert "a } closes nothing" in _tex_problems(r"a}")
    assert r"unknown command \fracc" in _tex_problems(r"\fracc{a}{b}")
    assert "\\left and \\right do not pair" in _tex_problems(r"\left( a")
    assert "\\begin and \\end do not pair" in _tex_problems(r"\begin{cases} a")


def test_latex_says_what_the_statement_says():
    # the symbols of each plain statement appear in its LaTeX, so the two cannot drift apart
    checks = {1: [r"\prod_k", r"\sum_{d'}"], 2: [r"\langle v_i h_j \rangle_0"],
              3: [r"\sum_{a'}"], 5: [r"\log \sum_h", "E(v, h)"], 7: ["UPDATE", "COPY", "FLUSH"],
              8: ["COPY", r"\tanh(m_t)"], 9: [r"\operatorname{hard\,sigm}", r"s_{\mathrm{td}}"],
              10: [r"U_{\mathrm{td}}^l h_{t-1}^{l+1}", r"W^l h_t^{l-1}"],
              12: ["V(s) + A(s, a)"], 13: [r"\sum_l V^s_l"]}
    for eq in EQUATIONS:
        for piece in checks.get(eq.number, []):
            assert piece in eq.latex, (eq.number, piece)
