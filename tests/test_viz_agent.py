import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from agentviz_examples import table3_trace, table5_trace  # noqa: E402

from hrl_from_scratch.agents.trace import Trace  # noqa: E402
from hrl_from_scratch.viz.agent_figures import (  # noqa: E402
    plot_discrete_indicators,
    plot_indicators,
    plot_predictor,
    plot_q_values,
)
from hrl_from_scratch.viz.tables import trace_rows, trace_table, trace_table_figure  # noqa: E402
from hrl_from_scratch.viz.training_figures import (  # noqa: E402
    plot_critic_error,
    plot_length_ratio,
    plot_success_to_target,
    running_mean,
    scripted_ratio,
)

# Table 3 of the dissertation, typed by hand, without its 15th (post-drop) column.
TABLE3_TEXT = """\
Position       1    2    3    4    5    6    7    7    6    5    4    3    2    1
Observation 0000 0000 0000 0000 0000 0000 0100 0000 0000 0000 0000 0000 0000 0010
Action         1    1    1    1    1    1    2    0    0    0    0    0    0    3
Indicator 1 0.36 0.47 0.50 0.50 0.50 0.50 0.50 0.86 0.50 0.52 0.49 0.48 0.49 0.49
Indicator 2 0.51 0.51 0.51 0.51 0.51 0.51 0.51 0.47 0.55 0.54 0.52 0.51 0.51 0.50
Has packet     0    0    0    0    0    0    0    1    1    1    1    1    1    1"""


def test_trace_table_reproduces_table3_row_by_row():
    lines = trace_table(table3_trace()).splitlines()
    expected = TABLE3_TEXT.splitlines()
    assert len(lines) == len(expected)
    for got, want in zip(lines, expected):
        assert got == want


def test_trace_table_of_table5_reads_the_patrol():
    rows = {line[:11].strip(): line[11:].split() for line in
            trace_table(table5_trace()).splitlines()}
    assert rows["Observation"][8] == "0001" and rows["Observation"][17] == "1000"
    assert rows["Action"] == ["1"] * 8 + ["0"] * 9 + ["1"]
    assert "3" not in rows["Action"]  # never drops
    assert rows["Indicator 2"][9] == "0.57" and set(rows["Has packet"]) == {"0"}


def test_trace_table_figure_holds_every_cell(tmp_path):
    tr = table3_trace()
    fig = trace_table_figure(tr)
    (ax,) = fig.axes
    (table,) = ax.tables
    cells = table.get_celld()
    assert cells[(4, 7)].get_text().get_text() == "0.86"  # Indicator 1 after the pickup
    assert cells[(2, 6)].get_text().get_text() == "0100"  # the packet seen at step 6
    fig.savefig(tmp_path / "table.png")


def test_a_long_trace_wraps_into_blocks_as_wide_as_a_notebook(tmp_path):
    tr = table5_trace()
    fig = trace_table_figure(tr, max_columns=6)
    blocks = [ax.tables[0] for ax in fig.axes]
    assert len(blocks) == -(-tr.T // 6) and fig.get_size_inches()[0] <= 6.0 + 1e-9
    heads = [[c.get_text().get_text() for (r, _), c in sorted(b.get_celld().items()) if r == 0]
             for b in blocks]
    assert [h for block in heads for h in block] == [f"t={t}" for t in range(tr.T)]
    rows = dict(trace_rows(tr, action_names=True))
    assert blocks[1].get_celld()[(3, 0)].get_text().get_text() == rows["Action"][6]
    fig.savefig(tmp_path / "table5.png")
    with pytest.raises(ValueError, match="max_columns"):
        trace_table_figure(tr, max_columns=0)


@pytest.mark.parametrize("make, n_events", [(table3_trace, 1), (table5_trace, 0)])
def test_q_values_one_line_per_action_plus_pickup(make, n_events, tmp_path):
    tr = make()
    fig = plot_q_values(tr)
    (ax,) = fig.axes
    assert len(ax.lines) == 4 + n_events
    for a in range(4):
        np.testing.assert_array_equal(ax.lines[a].get_ydata(), tr.Q[:, a])
    fig.savefig(tmp_path / "q.png")


@pytest.mark.parametrize("make, n_marks", [(table3_trace, 1 + 1 + 0), (table5_trace, 0 + 2 + 2)])
def test_indicators_one_line_per_layer_plus_events(make, n_marks, tmp_path):
    tr = make()
    fig = plot_indicators(tr)
    (ax,) = fig.axes
    assert len(ax.lines) == 2 + n_marks
    np.testing.assert_array_equal(ax.lines[0].get_ydata(), tr.z[:, 0])
    marked = sorted(line.get_xdata()[0] for line in ax.lines[2:])
    events = list(tr.turn_steps) + list(tr.base_pass_steps)
    events += [] if tr.pickup_step is None else [tr.pickup_step]
    assert marked == sorted(events)
    fig.savefig(tmp_path / "z.png")


def test_predictor_two_axes_packet_expectation_and_reward(tmp_path):
    tr = table3_trace()
    fig = plot_predictor(tr)
    top, bottom = fig.axes
    assert len(top.lines) == 2 and len(bottom.lines) == 2
    np.testing.assert_array_equal(top.lines[0].get_ydata(), tr.p_next_obs[:, 1])
    np.testing.assert_array_equal(top.lines[1].get_ydata(), tr.observations[1:, 1])
    np.testing.assert_array_equal(bottom.lines[0].get_ydata(), tr.p_reward)
    fig.savefig(tmp_path / "pred.png")
    d = tr.to_dict()
    del d["p_reward"]
    with pytest.raises(ValueError, match="predictor outputs"):
        plot_predictor(Trace.from_dict(d))


def test_discrete_indicators_one_axes_per_layer(tmp_path):
    tr = table3_trace()
    tr.z[:] = (np.arange(tr.T) > tr.pickup_step)[:, None]  # two phases, as in Fig. 29
    fig = plot_discrete_indicators(tr)
    assert len(fig.axes) == 2
    for layer, ax in enumerate(fig.axes):
        assert len(ax.lines) == 2  # the step line and the pickup
        np.testing.assert_array_equal(ax.lines[0].get_ydata(), tr.z[:, layer])
    fig.savefig(tmp_path / "zd.png")


def _history(n, seed):
    rng = np.random.default_rng(seed)
    oracle = rng.integers(2, 20, size=n)
    return {"episodes": np.arange(1, n + 1) * 8, "steps": oracle * rng.uniform(1, 4, size=n),
            "oracle_steps": oracle, "q_error_targets": rng.uniform(size=n),
            "q_error_qstar": rng.uniform(size=n)}


def test_critic_error_two_curves(tmp_path):
    h = _history(50, 0)
    fig = plot_critic_error(h)
    (ax,) = fig.axes
    assert len(ax.lines) == 2
    np.testing.assert_array_equal(ax.lines[1].get_ydata(), h["q_error_qstar"])
    fig.savefig(tmp_path / "critic.png")
    del h["q_error_qstar"]
    assert len(plot_critic_error(h).axes[0].lines) == 1
    del h["q_error_targets"]
    with pytest.raises(ValueError, match="history: expected a key among"):
        plot_critic_error(h)
    with pytest.raises(ValueError, match="history\\['q_error_targets'\\]: expected shape"):
        plot_critic_error({"episodes": np.arange(3), "q_error_targets": np.ones(2)})


def test_running_mean_by_hand():
    np.testing.assert_allclose(running_mean(np.array([1.0, 2, 3, 4]), 2), [1, 1.5, 2.5, 3.5])
    np.testing.assert_allclose(running_mean(np.array([1.0, 2, 3]), 10), [1, 1.5, 2])


def test_length_ratio_raw_points_running_mean_and_comparison(tmp_path):
    a, b = _history(200, 1), _history(150, 2)
    fig = plot_length_ratio(a, "Fig. 34", window=20, reference=("scripted", 1.3))
    (ax,) = fig.axes
    assert len(ax.lines) == 4  # raw, running mean, the scripted reference, the oracle at 1
    raw = ax.lines[0].get_ydata()
    assert raw.max() == 2.0 and raw.min() >= 1.0  # clipped at 2
    # the running mean starts once a whole window is in: no jump from a mean of 1 episode
    np.testing.assert_allclose(ax.lines[1].get_ydata(), running_mean(raw, 20)[19:])
    np.testing.assert_allclose(ax.lines[1].get_xdata(), a["episodes"][19:])
    assert list(ax.lines[2].get_ydata()) == [1.3, 1.3] and list(ax.lines[3].get_ydata()) == [1, 1]
    assert "scripted" in ax.get_legend().get_texts()[1].get_text()
    assert ax.get_title() == "Fig. 34"
    fig = plot_length_ratio(a, "Figs. 34-35", compare=b)
    assert len(fig.axes[0].lines) == 5
    assert len(fig.axes[0].lines[2].get_ydata()) == 150
    fig.savefig(tmp_path / "ratio.png")


def test_scripted_ratio_is_the_floor_table_and_stays_above_one():
    # tools/taxi_floors.py: the scripted policy's exact mean ratio is 1.450 on length 6 and
    # 1.605 on length 10 (unclipped)
    assert abs(scripted_ratio([6], clip=None) - 1.450) < 5e-4
    assert abs(scripted_ratio([10], clip=None) - 1.605) < 5e-4
    assert 1.0 < scripted_ratio(range(6, 16)) < scripted_ratio([6], clip=None)
    with pytest.raises(ValueError, match="lengths"):
        scripted_ratio([1])


def test_success_to_target_draws_the_stopping_rule(tmp_path):
    ep = np.arange(1, 1001)
    run = {"episodes": ep, "success": ep > 500}
    fig = plot_success_to_target({"a": (run, 600), "b": (run, None)}, "t", window=100)
    ax = fig.axes[0]
    curve = ax.lines[0]
    assert curve.get_xdata()[0] == 100 and curve.get_ydata()[0] == 0.0
    # the dot sits where the count ends, on the curve: 95 of the last 100 at episode 595..600
    assert ax.lines[1].get_xdata()[0] == 600 and ax.lines[1].get_ydata()[0] == 1.0
    assert len(ax.lines) == 4 and list(ax.lines[-1].get_ydata()) == [0.95, 0.95]
    assert "600" in ax.get_legend().get_texts()[0].get_text()
    fig.savefig(tmp_path / "success.png")


def test_figures_are_not_left_open_in_pyplot():
    plt.close("all")
    tr = table3_trace()
    for plot in (plot_q_values, plot_indicators, plot_predictor, plot_discrete_indicators,
                 trace_table_figure):
        plot(tr)
    plot_critic_error(_history(5, 0))
    plot_length_ratio(_history(5, 0), "t")
    assert plt.get_fignums() == []


def test_trace_table_with_action_names():
    rows = dict(trace_rows(table3_trace(), action_names=True))
    assert rows["Action"][:7] == ["right"] * 6 + ["pick"] and rows["Action"][-1] == "drop"
    lines = trace_table(table3_trace(), action_names=True).splitlines()
    assert lines[2].split()[1:] == rows["Action"]


def test_trace_table_figure_names_the_actions_and_keys_the_rows():
    fig = trace_table_figure(table3_trace())
    cells = fig.axes[0].tables[0].get_celld()
    assert cells[(3, 6)].get_text().get_text() == "pick"
    assert cells[(0, 0)].get_text().get_text() == "t=0"
    assert "Observation bits" in fig.get_supxlabel()


@pytest.mark.parametrize("plot", [plot_q_values, plot_indicators, plot_predictor,
                                  plot_discrete_indicators])
def test_trace_figures_are_titled_labelled_and_have_a_legend(plot):
    fig = plot(table3_trace())
    assert fig.axes[0].get_title()
    assert fig.axes[-1].get_xlabel() == r"step $t$"
    for ax in fig.axes:
        assert ax.get_ylabel() and ax.get_legend() is not None
        labels = [t.get_text() for t in ax.get_legend().get_texts()]
        assert plot is plot_predictor or "pickup" in labels


def test_q_values_legend_names_the_actions():
    labels = [t.get_text() for t in plot_q_values(table3_trace()).axes[0].get_legend().get_texts()]
    assert labels[:4] == [rf"$Q(s_t, \mathrm{{{a}}})$" for a in ("left", "right", "pick", "drop")]


def test_training_figures_are_titled_labelled_and_have_a_legend():
    for fig in (plot_critic_error(_history(20, 0)), plot_length_ratio(_history(20, 0), "Fig. 34")):
        (ax,) = fig.axes
        assert ax.get_title() and ax.get_xlabel() == "episodes (all agents)" and ax.get_ylabel()
        assert ax.get_legend() is not None
