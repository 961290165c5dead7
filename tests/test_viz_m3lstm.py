"""Tests of viz/m3lstm_figures.py: the operations read from the indicators, and the figures of
notebook 05 (titled, labelled, with a legend or colour bar)."""

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

from hrl_from_scratch.rnn.m3lstm import M3LSTM  # noqa: E402
from hrl_from_scratch.viz.m3lstm_figures import (  # noqa: E402
    operations,
    plot_indicator_vs_ends,
    plot_operations,
    plot_soft_update,
    plot_straight_through,
    plot_switch_off,
)


def _z(*columns):
    return tuple(np.array(c, float)[:, None, None] for c in columns)


def test_operations_by_hand():
    """Layer 1 always hears from below (z^0 = 1): UPDATE, or FLUSH after its own firing; layer 2
    updates where layer 1 fired, copies where it did not, flushes after its own firing."""
    ops = operations(_z([1, 0, 0, 1, 0], [0, 1, 0, 0, 0]))
    assert ops[:, 0].tolist() == ["UPDATE", "FLUSH", "UPDATE", "UPDATE", "FLUSH"]
    assert ops[:, 1].tolist() == ["UPDATE", "COPY", "FLUSH", "UPDATE", "COPY"]


@pytest.mark.parametrize("top_indicator", [True, False])
def test_operations_agree_with_the_cells_selectors(top_indicator):
    """The operations read from z are the product-form selectors the cell used (its cache)."""
    rng = np.random.default_rng(0)
    model = M3LSTM(3, (4, 4, 3), rng, gating="discrete", top_indicator=top_indicator)
    out, cache = model.forward(rng.normal(size=(12, 1, 3)))
    steps = cache["steps"]  # steps[t][k]: layer k+1's selectors zF, zU, zC at step t
    want = np.array([["FLUSH" if c.zF[0, 0] else "UPDATE" if c.zU[0, 0] else "COPY"
                      for c in step] for step in steps])
    assert np.array_equal(operations(out.z), want)


def test_figures_are_titled_and_labelled(tmp_path):
    ops = operations(_z([1, 0, 1, 0], [0, 0, 1, 0]))
    grid = np.linspace(0, 1, 5)
    view = {(0, 2): (1.0, 0.5, 0.01, 0.004), (2, 0): (0.5, 0.4, -0.09, 0.005)}
    figs = [plot_operations(ops, _z([1, 0, 1, 0], [0, 0, 1, 0]), ends=[1]),
            plot_operations(ops, xticklabels=[0, 1, 2, 3], arrows=False),
            plot_soft_update(grid, np.outer(grid, grid)),
            plot_straight_through(np.linspace(-2, 2, 21), (1.0, 5.0)),
            plot_indicator_vs_ends(np.array([0, 1, 0, 1.0]), np.array([0, 1, 0, 1], bool),
                                   np.array([0, 1, 2, 3])),
            plot_switch_off(view, {(0, 2)}, {(0, 2): "A end", (2, 0): "B first"})]
    for k, fig in enumerate(figs):
        main = fig.axes[0]
        assert main.get_title() and main.get_xlabel(), k
        assert main.get_legend() is not None or len(fig.axes) > 1, k  # legend or colour bar
        fig.savefig(tmp_path / f"{k}.png")
    labels = [t.get_text() for t in figs[-1].axes[0].get_xticklabels()]
    assert labels == ["A end *", "B first"]
