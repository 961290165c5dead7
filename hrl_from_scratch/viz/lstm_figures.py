"""Figures of the LSTM lesson: how much gradient reaches the first input, and the learning
curves of delayed recall. Each function returns a new Figure (viz/style.py)."""

import numpy as np

from hrl_from_scratch.core.validate import check_array, check_float
from hrl_from_scratch.viz.style import finish_axes, integer_ticks, new_figure


def plot_gradient_reach(delays, ratios):
    """|dL/dx_1| / |dL/dx_T| over the number of steps between input and loss (log scale);
    ratios maps a network's name to one ratio per delay."""
    delays = check_array("delays", np.asarray(delays), ndim=1, dtype_kind="i")
    fig, ax = new_figure(figsize=(6.0, 3.6))
    for (name, ratio), marker in zip(ratios.items(), ("o-", "s-", "^-")):
        ratio = check_array(name, np.asarray(ratio, dtype=float), shape=(len(delays),))
        ax.semilogy(delays, ratio, marker, ms=4, label=name)
    integer_ticks(ax, "x")
    finish_axes(ax, title="Gradient reaching the first input, at initialisation",
                xlabel="steps between input and loss",
                ylabel=r"$\|\partial L/\partial x_1\| \,/\, \|\partial L/\partial x_T\|$")
    return fig


def plot_recall_curves(histories, delay, chance):
    """Training loss and validation accuracy over updates, one line per network; histories maps
    a name to train_recall's history ("step", "loss", "eval_step", "eval")."""
    chance = check_float("chance", chance, low=0.0, high=1.0)
    fig, (ax_loss, ax_acc) = new_figure(1, 2, figsize=(9.0, 3.4))
    for name, h in histories.items():
        ax_loss.plot(h["step"], h["loss"], label=name, alpha=0.8)
        ax_acc.plot(h["eval_step"], h["eval"], "o-", ms=3, label=name)
    ax_acc.axhline(chance, color="gray", ls=":", label="chance")
    for ax in (ax_loss, ax_acc):
        integer_ticks(ax, "x")
    finish_axes(ax_loss, title="Training loss", xlabel="update", ylabel="cross-entropy (nats)")
    finish_axes(ax_acc, title="Validation accuracy", xlabel="update",
                ylabel="recalled at the cue")
    fig.suptitle(f"Delayed recall over {delay} steps")
    return fig
