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


def scripted_ratio(lengths, start="on_base", clip=2.0):
    """The Bayes-optimal scripted policy's mean length ratio (clipped like Figs. 34-35) when
    each length of `lengths` is equally likely and, within a length, each layout (exact: every
    layout once). The best a policy that cannot see the packet can do on average; it stays
    above 1 because it has to search."""
    from hrl_from_scratch.agents.baselines import oracle_steps, scripted_steps
    from hrl_from_scratch.envs import all_layouts
    per_length = []
    for L in lengths:
        layouts = all_layouts(check_int("lengths[i]", L, low=2), start)
        per_length.append(length_ratio(scripted_steps(layouts),
                                       [oracle_steps(lay) for lay in layouts], clip).mean())
    return float(np.mean(per_length))


def plot_length_ratio(history, title, compare=None, labels=("transferred", "from scratch"),
                      window=100, clip=2.0, reference=None):
    """Figs. 34-35: episode length over oracle length during training, clipped at `clip`.

    Lines: for `history` (and `compare`, e.g. from scratch beside transferred), the raw ratios as
    faint dots (one per episode) and their running mean over the last `window` episodes, drawn
    from the `window`-th episode on (before it the mean of a few episodes would jump about);
    then `reference`, (label, ratio), a dashed line at the best achievable ratio, e.g. the
    scripted policy's (`scripted_ratio`). The oracle length is the shortest delivery knowing
    where the packet is, so no policy that has to search reaches 1.
    """
    fig, ax = new_figure()
    runs = [history] if compare is None else [history, compare]
    for run, label, color in zip(runs, labels, ("tab:blue", "tab:orange")):
        x, steps, oracle = _columns(run, ["episodes", "steps", "oracle_steps"])
        ratio = length_ratio(steps, oracle, clip)
        ax.plot(x, ratio, ".", color=color, alpha=0.25, markersize=3)
        ax.plot(x[window - 1:], running_mean(ratio, window)[window - 1:], color=color,
                label=f"{label}\n(mean of the last {window})")
    if reference is not None:
        name, value = reference
        ax.axhline(value, color="k", linewidth=1.0, linestyle="--",
                   label=f"{name}\n({value:.3f})")
    ax.axhline(1.0, color="0.6", linewidth=0.8, linestyle=":", label="the oracle (1)")
    finish_axes(ax, title, EPISODES_LABEL, f"episode length / oracle length\n(clipped at {clip:g})",
                legend=False)
    # beside the axes: the faint dots fill the whole plot area
    ax.legend(fontsize=LEGEND_FONTSIZE, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    return fig


def plot_success_to_target(runs, title, window=400, target=0.95):
    """The curve behind "episodes to target": for each run {label: (history, reached)}, the
    success rate of the last `window` training episodes with a packet (history "episodes" and
    "success"), from the `window`-th such episode on, the target as a dashed line, and a dot
    where the run's count of episodes to target (`reached`, None if never) ends."""
    fig, ax = new_figure()
    for (label, (run, reached)), color in zip(runs.items(), ("tab:blue", "tab:orange")):
        x, ok = _columns(run, ["episodes", "success"])
        rate = running_mean(np.asarray(ok, float), window)
        ax.plot(x[window - 1:], rate[window - 1:], color=color,
                label=label + ("" if reached is None else f"\n(target after {reached:,})"))
        if reached is not None:
            k = min(np.searchsorted(x, reached, side="right"), len(x)) - 1
            ax.plot([reached], [rate[k]], "o", color=color, markersize=6)
    ax.axhline(target, color="k", linewidth=0.8, linestyle="--", label=f"target {target:g}")
    finish_axes(ax, title, EPISODES_LABEL,
                f"training success\n(last {window} episodes)", legend=False)
    ax.set_ylim(-0.02, 1.02)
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
