"""Figs. 32-35: curves logged during training, from a history dict of 1-D arrays of equal length.

History keys: "episodes" (cumulative episode count over all agents, the x axis of every figure,
as the dissertation counts iterations "additive per all agents"), and
  - for Figs. 32-33: "q_error_targets" (critic error against the reverse targets of Algorithm 1
    lines 13-14) and/or "q_error_qstar" (against Q* of the oracle MDP from value iteration);
  - for Figs. 34-35: "steps" (each episode's length) and "oracle_steps" (the shortest length).
Each function returns a new matplotlib Figure built with viz/style.py (not registered with
pyplot; no plt.show()).
"""

import numpy as np

from hrl_from_scratch.agents.metrics import length_ratio
from hrl_from_scratch.core.validate import check_array, check_int
from hrl_from_scratch.viz.style import LEGEND_FONTSIZE, finish_axes, new_figure

CRITIC_CURVES = {
    "q_error_targets": r"$|Q(s_t, a_t) - q^*_t|$, against the reverse targets (Fig. 32)",
    "q_error_qstar": r"$|Q(s_t, a_t) - Q^*(s_t, a_t)|$, against value iteration (Fig. 33)",
}
EPISODES_LABEL = "episodes (all agents)"


def plot_critic_error(history, title=None):
    """Figs. 32-33: the critic's Q error over training, one line per error key present (the
    mean over the steps of one update's episodes, logged after every update)."""
    keys = [k for k in CRITIC_CURVES if k in history]
    if not keys:
        raise ValueError(f"history: expected a key among {list(CRITIC_CURVES)}, got "
                         f"{sorted(history)}")
    x, *curves = _columns(history, ["episodes"] + keys)
    fig, ax = new_figure()
    for key, y in zip(keys, curves):
        ax.plot(x, y, label=CRITIC_CURVES[key])
    finish_axes(ax, title or "Figs. 32-33: the critic's error over training", EPISODES_LABEL,
                "mean absolute error per step")
    return fig


def running_mean(x, window):
    """Trailing mean over the last `window` points (fewer at the start)."""
    window = check_int("window", window, low=1)
    c = np.concatenate([[0.0], np.cumsum(x)])
    t = np.arange(1, len(x) + 1)
    start = np.maximum(0, t - window)
    return (c[t] - c[start]) / (t - start)


def plot_length_ratio(history, title, compare=None, labels=("transferred", "from scratch"),
                      window=100, clip=2.0):
    """Figs. 34-35: episode length over oracle length during training, clipped at `clip`.

    Lines: for `history` (and `compare`, e.g. from scratch beside transferred), the raw ratios as
    faint dots (one per episode) and their running mean; then the optimum, a horizontal line
    at 1. The oracle length is the shortest delivery knowing where the packet is.
    """
    fig, ax = new_figure()
    runs = [history] if compare is None else [history, compare]
    for run, label, color in zip(runs, labels, ("tab:blue", "tab:orange")):
        x, steps, oracle = _columns(run, ["episodes", "steps", "oracle_steps"])
        ratio = length_ratio(steps, oracle, clip)
        ax.plot(x, ratio, ".", color=color, alpha=0.25, markersize=3)
        ax.plot(x, running_mean(ratio, window), color=color,
                label=f"{label}\n(mean of the last {window})")
    ax.axhline(1.0, color="k", linewidth=0.8, linestyle="--", label="optimal")
    finish_axes(ax, title, EPISODES_LABEL, f"episode length / oracle length\n(clipped at {clip:g})",
                legend=False)
    # beside the axes: the faint dots fill the whole plot area
    ax.legend(fontsize=LEGEND_FONTSIZE, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    return fig


def _columns(history, keys):
    """The arrays history[k] for k in keys, checked to be finite, 1-D and of one length."""
    missing = [k for k in keys if k not in history]
    if missing:
        raise ValueError(f"history: missing keys {missing}, got {sorted(history)}")
    n = len(history[keys[0]])
    return [check_array(f"history[{k!r}]", np.asarray(history[k]), shape=(n,), dtype_kind=None)
            for k in keys]
