"""viz.source.show_solution (the code of an exercise's solution, folded in a notebook) and the
LSTM step's computational graph of lesson 03 (viz.lstm_graph)."""

import pytest
from matplotlib.figure import Figure

from hrl_from_scratch.exercises import SOLUTIONS
from hrl_from_scratch.viz.lstm_graph import EDGES, NODES, OUTPUTS, plot_lstm_step_graph
from hrl_from_scratch.viz.source import Solution, show_solution, source_text


def test_show_solution_prints_every_solving_function_outside_ipython(capsys):
    show_solution("mdlstm_step_backward")
    out = capsys.readouterr().out
    for obj in SOLUTIONS["mdlstm_step_backward"]:
        assert source_text(obj) in out
    assert "# hrl_from_scratch.rnn.mdlstm_cell.MDLSTMCell.step_backward" in out


def test_in_a_notebook_the_solution_is_folded_until_opened():
    html = Solution("lstm_step_backward", SOLUTIONS["lstm_step_backward"])._repr_html_()
    assert html.startswith("<details><summary>") and html.endswith("</details>")
    assert "<details open" not in html and "LSTMCell.step_backward" in html
    assert "ds_o" in html and "peepholes" in html


def test_show_solution_refuses_an_unknown_exercise():
    with pytest.raises(ValueError, match="name: expected one of"):
        show_solution("lstm_step_forward")


def test_every_exercise_has_a_solution_with_source():
    assert len(SOLUTIONS) == 8
    for name, objects in SOLUTIONS.items():
        assert objects and all(source_text(obj) for obj in objects), name


def test_the_lstm_graph_draws_every_value_and_every_peephole_edge():
    fig = plot_lstm_step_graph()
    assert isinstance(fig, Figure)
    ax = fig.axes[0]
    assert "computational graph" in ax.get_title()
    texts = {t.get_text() for t in ax.texts}
    assert {text for _, _, text in NODES.values()} <= texts
    assert {label for _, _, label, _ in EDGES} <= texts
    peepholes = {(a, b) for a, b, _, peep in EDGES if peep}
    assert peepholes == {("m_prev", "f"), ("m_prev", "i"), ("m", "o")}
    assert ax.get_legend() is not None
    # m_{t-1} and m_t are each used three times: three terms in their gradients
    assert {b for a, b, _, _ in EDGES if a == "m_prev"} == {"f", "i", "m"}
    assert {b for a, b, _, _ in EDGES if a == "m"} == {"o", "tanh"}
    assert {node for node, _, _ in OUTPUTS} == {"h", "m"}   # the gradients from outside
