"""Figs. 26-29: what the agent's networks compute along one greedy episode (a Trace).

Each function returns a new matplotlib Figure and never calls plt.show(); the figures are not
registered with pyplot, so show one in a notebook by leaving it as a cell's last expression
(or `display(fig)`), and write one with `fig.savefig(path)`.
"""

import numpy as np
from matplotlib.figure import Figure

from hrl_from_scratch.envs.taxi_rules import ACTION_NAMES


def plot_q_values(trace):
    """Fig. 26: the critic's Q value of each of the 4 actions over the steps of the episode.

    Lines: one per action, then a dotted vertical line at the pickup step if there is one.
    """
    fig = Figure(figsize=(7, 3.5), layout="constrained")
    ax = fig.subplots()
    steps = np.arange(trace.T)
    for a, name in enumerate(ACTION_NAMES):
        ax.plot(steps, trace.Q[:, a], marker=".", label=f"Q({name})")
    _mark_pickup(ax, trace)
    ax.set(xlabel="step", ylabel="Q", title="Q values per action (Fig. 26)")
    ax.legend(fontsize=8)
    return fig


def plot_indicators(trace):
    """Fig. 27: each layer's indicator z over the steps, with events marked by vertical lines.

    Lines: one per layer, then the pickup (red dotted), each turn (grey dashed) and each base pass
    (green dotted).
    """
    fig = Figure(figsize=(7, 3.5), layout="constrained")
    ax = fig.subplots()
    steps = np.arange(trace.T)
    for layer in range(_n_layers(trace)):
        ax.plot(steps, trace.z[:, layer], marker=".", label=f"z layer {layer + 1}")
    _mark_pickup(ax, trace)
    _mark_steps(ax, trace.turn_steps, "turn", color="0.5", linestyle="--")
    _mark_steps(ax, trace.base_pass_steps, "base pass", color="tab:green", linestyle=":")
    ax.set(xlabel="step", ylabel="z", ylim=(-0.05, 1.05),
           title="Indicators that signal a change of subpolicy (Fig. 27)")
    ax.legend(fontsize=8)
    return fig


def plot_predictor(trace):
    """Fig. 28: the predictor's probability of seeing the packet at the next step (top, with the
    packet bit actually seen next as dots) and its reward prediction against the reward (bottom).
    """
    if trace.p_next_obs is None or trace.p_reward is None:
        raise ValueError("trace: expected predictor outputs p_next_obs and p_reward, got None")
    fig = Figure(figsize=(7, 5), layout="constrained")
    top, bottom = fig.subplots(2, 1, sharex=True)
    steps = np.arange(trace.T)
    top.plot(steps, trace.p_next_obs[:, 1], marker=".", label="p(packet next)")
    top.plot(steps[:-1], trace.observations[1:, 1], "o", mfc="none", label="packet seen next")
    top.set(ylabel="probability", ylim=(-0.05, 1.05),
            title="Predictor: expectation of seeing the packet (Fig. 28)")
    top.legend(fontsize=8)
    bottom.plot(steps, trace.p_reward, marker=".", label="predicted reward")
    bottom.plot(steps, trace.rewards, "x", label="reward")
    bottom.set(xlabel="step", ylabel="reward")
    bottom.legend(fontsize=8)
    return fig


def plot_discrete_indicators(trace):
    """Fig. 29: each layer's indicator as a step function, one axes per layer, so the two phases
    (before and after the pickup) of a discrete gate read as levels. Lines per axes: z, then the
    pickup if there is one."""
    L = _n_layers(trace)
    fig = Figure(figsize=(7, 1.6 * L + 1), layout="constrained")
    axes = np.atleast_1d(fig.subplots(L, 1, sharex=True, squeeze=False)[:, 0])
    steps = np.arange(trace.T)
    for layer, ax in enumerate(axes):
        ax.step(steps, trace.z[:, layer], where="post", label=f"z layer {layer + 1}")
        _mark_pickup(ax, trace)
        ax.set(ylabel="z", ylim=(-0.05, 1.05))
        ax.legend(fontsize=8, loc="upper left")
    axes[0].set_title("Indicators with discrete gates (Fig. 29)")
    axes[-1].set_xlabel("step")
    return fig


def _n_layers(trace):
    if trace.z is None:
        raise ValueError("trace: expected indicator values z, got None")
    return trace.n_layers


def _mark_pickup(ax, trace):
    if trace.pickup_step is not None:
        ax.axvline(trace.pickup_step, color="tab:red", linestyle=":", label="pickup")


def _mark_steps(ax, steps, label, **style):
    for i, t in enumerate(steps):
        ax.axvline(t, label=label if i == 0 else None, linewidth=0.8, **style)
