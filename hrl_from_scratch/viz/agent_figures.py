"""Figs. 26-29: what the agent's networks compute along one greedy episode (a Trace).

Each function returns a new matplotlib Figure built with viz/style.py and never calls
plt.show(); show one in a notebook by leaving it as a cell's last expression (after
`style.show_figures_inline()`), or write it with `fig.savefig(path)`.
"""

import numpy as np

from hrl_from_scratch.envs.taxi_rules import ACTION_NAMES
from hrl_from_scratch.viz.style import LEGEND_FONTSIZE, finish_axes, integer_ticks, new_figure

STEP_LABEL = r"step $t$"


def layer_label(layer):
    """The legend label of layer `layer`'s indicator (0-based): '$z^1_t$ (layer 1)'."""
    return rf"$z^{{{layer + 1}}}_t$ (layer {layer + 1})"


def plot_q_values(trace):
    """Fig. 26: the critic's Q value of each of the 4 actions over the steps of the episode.

    Lines: one per action, then a dotted vertical line at the pickup step if there is one; open
    circles (a scatter, not a line) mark the action the agent took.
    """
    fig, ax = new_figure()
    steps = np.arange(trace.T)
    for a, name in enumerate(ACTION_NAMES):
        ax.plot(steps, trace.Q[:, a], marker=".", label=rf"$Q(s_t, \mathrm{{{name}}})$")
    _mark_pickup(ax, trace)
    ax.scatter(steps, trace.Q[steps, trace.actions], s=60, facecolors="none",
               edgecolors="black", zorder=3, label="action taken")
    integer_ticks(ax)
    finish_axes(ax, "Fig. 26: the critic's Q value of each action", STEP_LABEL,
                r"$Q(s_t, a)$", legend=False)
    _legend_outside(ax)
    return fig


def plot_indicators(trace, title=None):
    """Fig. 27: each layer's indicator z over the steps, with events marked by vertical lines.

    Lines: one per layer, then the pickup (red dotted), each turn (grey dashed) and each base pass
    (green dotted).
    """
    fig, ax = new_figure()
    steps = np.arange(trace.T)
    for layer in range(_n_layers(trace)):
        ax.plot(steps, trace.z[:, layer], marker=".", label=layer_label(layer))
    _mark_pickup(ax, trace)
    _mark_steps(ax, trace.turn_steps, "turn", color="0.5", linestyle="--")
    _mark_steps(ax, trace.base_pass_steps, "base pass", color="tab:green", linestyle=":")
    ax.set_ylim(-0.05, 1.05)
    integer_ticks(ax)
    finish_axes(ax, title or "Fig. 27: indicators that signal a change of subpolicy",
                STEP_LABEL, r"indicator $z^l_t$", legend=False)
    _legend_outside(ax)
    return fig


def plot_predictor(trace):
    """Fig. 28: the predictor's probability of seeing the packet at the next step (top, with the
    packet bit actually seen next as dots) and its reward prediction against the reward (bottom).
    """
    if trace.p_next_obs is None or trace.p_reward is None:
        raise ValueError("trace: expected predictor outputs p_next_obs and p_reward, got None")
    fig, (top, bottom) = new_figure(2, 1, figsize=(7, 5), sharex=True)
    steps = np.arange(trace.T)
    top.plot(steps, trace.p_next_obs[:, 1], marker=".", label="predicted p(packet seen next)")
    top.plot(steps[:-1], trace.observations[1:, 1], "o", mfc="none", label="packet seen next")
    top.set_ylim(-0.05, 1.05)
    finish_axes(top, "Fig. 28: the predictor's expectation of seeing the packet",
                ylabel="probability", legend=False)
    _legend_outside(top)
    bottom.plot(steps, trace.p_reward, marker=".", label=r"predicted reward $\hat r_t$")
    bottom.plot(steps, trace.rewards, "x", label=r"reward $r_t$")
    integer_ticks(bottom)
    finish_axes(bottom, "its reward prediction", STEP_LABEL, "reward", legend=False)
    _legend_outside(bottom)
    return fig


def plot_discrete_indicators(trace):
    """Fig. 29: each layer's indicator as a step function, one axes per layer, so the two phases
    (before and after the pickup) of a discrete gate read as levels. Lines per axes: z, then the
    pickup if there is one."""
    L = _n_layers(trace)
    fig, axes = new_figure(L, 1, figsize=(7, 1.6 * L + 1), sharex=True, squeeze=False)
    axes = axes[:, 0]
    steps = np.arange(trace.T)
    for layer, ax in enumerate(axes):
        ax.step(steps, trace.z[:, layer], where="post", label=layer_label(layer))
        _mark_pickup(ax, trace)
        ax.set_ylim(-0.05, 1.05)
        finish_axes(ax, ylabel=rf"$z^{{{layer + 1}}}_t$", legend=False)
        _legend_outside(ax)
    axes[0].set_title("Fig. 29: the indicators as levels, one layer per panel")
    axes[-1].set_xlabel(STEP_LABEL)
    integer_ticks(axes[-1])
    return fig


def _n_layers(trace):
    if trace.z is None:
        raise ValueError("trace: expected indicator values z, got None")
    return trace.n_layers


def _legend_outside(ax):
    """The legend to the right of the axes, so that it never covers a curve."""
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=LEGEND_FONTSIZE, loc="upper left", bbox_to_anchor=(1.01, 1.0))


def _mark_pickup(ax, trace):
    if trace.pickup_step is not None:
        ax.axvline(trace.pickup_step, color="tab:red", linestyle=":", label="pickup")


def _mark_steps(ax, steps, label, **style):
    for i, t in enumerate(steps):
        ax.axvline(t, label=label if i == 0 else None, linewidth=0.8, **style)
