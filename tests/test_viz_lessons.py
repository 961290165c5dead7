"""The figures of lessons 00-04 (viz/gradcheck_figures, rbm_figures, lstm_figures,
mdlstm_figures) and viz/source.show_source."""

import numpy as np
import pytest
from matplotlib.figure import Figure

from hrl_from_scratch.core.gradcheck import numerical_grad
from hrl_from_scratch.rnn.lstm import LSTMCell
from hrl_from_scratch.tasks.modulo_counter import counter_batch, counter_model
from hrl_from_scratch.viz import gradcheck_figures, lstm_figures, mdlstm_figures, rbm_figures
from hrl_from_scratch.viz.source import show_source, source_text


def _titled_axes(fig):
    """The axes that carry data (colour-bar axes excluded)."""
    return [ax for ax in fig.axes if ax.get_label() != "<colorbar>" and ax.axison]


def _check_finished(fig):
    assert isinstance(fig, Figure)
    for ax in _titled_axes(fig):
        assert ax.get_title(), "every panel has a title"
    fig.canvas.draw()   # renders without error


def test_show_source_prints_the_library_code_outside_ipython(capsys):
    assert show_source(numerical_grad) is None
    out = capsys.readouterr().out
    assert out.startswith("hrl_from_scratch.core.gradcheck.numerical_grad\n")
    assert "def numerical_grad(f, x, eps=EPS):" in out
    assert source_text(LSTMCell.step_backward).startswith("def step_backward(self, dstate, cache)")


def test_show_source_refuses_what_has_no_source():
    with pytest.raises(ValueError, match="obj: expected a function"):
        source_text(3)


def test_step_size_figure():
    eps = np.logspace(-8, -2, 4)
    fig = gradcheck_figures.plot_step_size_error(eps, {"float64": [1e-8, 1e-10, 1e-9, 1e-6]})
    _check_finished(fig)
    ax = fig.axes[0]
    assert ax.get_xscale() == "log" and ax.get_yscale() == "log"
    assert ax.get_legend() is not None
    with pytest.raises(ValueError, match="float64"):
        gradcheck_figures.plot_step_size_error(eps, {"float64": [1.0, 2.0]})


@pytest.mark.parametrize("shape,n_hidden", [((3, 3), 16), ((8, 8), 5), ((2, 3), 1)])
def test_rbm_filters_are_tiles_of_the_visible_layout(shape, n_hidden):
    W = np.random.default_rng(0).normal(size=(shape[0] * shape[1], n_hidden))
    fig = rbm_figures.plot_rbm_filters(W, shape, ncols=8)
    tiles = [ax for ax in _titled_axes(fig) if ax.images]
    assert len(tiles) == n_hidden
    for j, ax in enumerate(tiles):
        assert ax.images[0].get_array().shape == shape
        np.testing.assert_allclose(ax.images[0].get_array(), W[:, j].reshape(shape))
        assert ax.get_title() == f"$h_{{{j + 1}}}$"
    assert any(ax.get_label() == "<colorbar>" for ax in fig.axes)
    _check_finished(fig)


def test_rbm_filters_refuse_a_layout_of_the_wrong_size():
    with pytest.raises(ValueError, match="shape: expected rows x cols = 9"):
        rbm_figures.plot_rbm_filters(np.zeros((9, 4)), (2, 4))


def test_cd_bias_and_training_curve():
    fig = rbm_figures.plot_cd_bias([1, 2, 5], [0.1, 0.05, 0.01])
    assert list(fig.axes[0].get_xticks()) == [1, 2, 5]
    _check_finished(fig)
    history = [{"epoch": e, "free_energy": -e / 10.0} for e in range(0, 50, 5)]
    fig = rbm_figures.plot_training_curve(history, log_likelihood=-2.7, optimum=-2.64)
    assert "-2.700" in fig.axes[0].get_legend().get_texts()[0].get_text()
    assert "Free energy" in fig.axes[0].get_title()
    _check_finished(fig)
    # with the exact log-likelihood recorded, that is the curve, the optimum a line beside it
    history = [{**r, "log_likelihood": -5 + r["epoch"] / 20} for r in history]
    fig = rbm_figures.plot_training_curve(history, log_likelihood=-2.8, optimum=-2.64)
    ax = fig.axes[0]
    np.testing.assert_allclose(ax.lines[0].get_ydata(), [r["log_likelihood"] for r in history])
    assert list(ax.lines[1].get_ydata()) == [-2.64, -2.64] and "log-likelihood" in ax.get_title()
    _check_finished(fig)


def test_crbm_activations_name_the_units():
    rng = np.random.default_rng(1)
    T = 7
    names = (("left", "right", "pick", "drop"), ("a", "b", "c", "d"), ("r", "l"))
    fig = rbm_figures.plot_crbm_activations(rng.random((T, 4)), rng.random((T, 4)),
                                            rng.random((T, 2)), *names)
    panels = _titled_axes(fig)
    assert len(panels) == 3
    for ax, unit_names in zip(panels, names):
        assert [t.get_text() for t in ax.get_yticklabels()] == list(unit_names)
    fig.canvas.draw()
    ticks = panels[-1].get_xticks()
    assert np.allclose(ticks, np.round(ticks)), "steps are whole numbers"
    with pytest.raises(ValueError, match="level-2 policy: expected 2 units"):
        rbm_figures.plot_crbm_activations(rng.random((T, 4)), rng.random((T, 4)),
                                          rng.random((T, 3)), *names)


def test_stack_training_has_one_panel_per_level():
    fig = rbm_figures.plot_stack_training({"level 1": np.arange(5.0), "level 2": np.ones(3)})
    assert [ax.get_title() for ax in _titled_axes(fig)] == ["level 1", "level 2"]
    _check_finished(fig)


def test_lstm_figures():
    fig = lstm_figures.plot_gradient_reach([1, 10], {"RNN": [0.5, 1e-3], "LSTM": [0.6, 0.1]})
    assert len(fig.axes[0].get_lines()) == 2
    _check_finished(fig)
    h = {"step": [0, 1, 2], "loss": [1.4, 1.3, 1.0], "eval_step": [2], "eval": [0.3]}
    fig = lstm_figures.plot_recall_curves({"LSTM": h}, delay=5, chance=0.25)
    assert fig.get_suptitle() == "Delayed recall over 5 steps"
    _check_finished(fig)


def test_sweep_steps_count_from_each_corner():
    assert mdlstm_figures.sweep_steps(2, 3, "tl").tolist() == [[0, 1, 2], [1, 2, 3]]
    assert mdlstm_figures.sweep_steps(2, 3, "br").tolist() == [[3, 2, 1], [2, 1, 0]]
    _check_finished(mdlstm_figures.plot_sweep_order(3, 4))


def test_counter_activation_figure_has_colour_bars():
    rng = np.random.default_rng(2)
    K = 4
    model = counter_model(K, "literal", rng)
    x, targets, _, _ = counter_batch(rng, 1, K)
    probs, grids = mdlstm_figures.counter_activations(model, x[:6])
    assert probs.shape == (6, K) and grids.shape == (6, 4, 4, 4)
    np.testing.assert_allclose(probs.sum(axis=1), 1.0)
    fig = mdlstm_figures.plot_counter_activations(probs, grids, x[:6, 0], targets[:6, 0],
                                                  "counter", "output", "input")
    n_bars = sum(ax.get_label() == "<colorbar>" for ax in fig.axes)
    assert n_bars == 3   # output, the four sublayers (one shared bar), input
    _check_finished(fig)
    with pytest.raises(ValueError, match="x: expected one sequence"):
        mdlstm_figures.counter_activations(model, x[:, [0, 0]])


def test_counter_learning_marks_the_curriculum():
    h = {"step": np.arange(12), "loss": np.linspace(2, 0.1, 12), "eval_step": np.array([4, 9]),
         "eval": np.array([0.5, 1.0]), "stage_start": np.array([0, 5, 8]),
         "lengths": np.array([8, 16, 16])}
    fig = mdlstm_figures.plot_counter_learning({"memory": h})
    assert [t.get_text() for t in fig.axes[1].texts] == ["$T=16$", "anneal"]
    assert fig.axes[0].get_title().startswith("memory")
    _check_finished(fig)
    # two counters: a row each, so the short run has its own axis and is not drawn over
    short = {**h, "step": np.arange(3), "loss": np.ones(3), "eval_step": np.array([2]),
             "eval": np.array([1.0]), "stage_start": np.array([0]), "lengths": np.array([8])}
    fig = mdlstm_figures.plot_counter_learning({"literal": short, "memory": h})
    assert len(fig.axes) == 4 and fig.axes[2].get_title().startswith("memory")
    assert fig.axes[0].get_xlim()[1] < 3 < fig.axes[2].get_xlim()[1]
    _check_finished(fig)
