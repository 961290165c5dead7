"""Figs. 17-19 and the lesson of notebook 05: what an M3LSTM's indicators do, drawn.

    ops = operations(out.z)                       # (T, L) "UPDATE" / "COPY" / "FLUSH"
    plot_operations(ops, out.z)                   # Figs. 17-19: one circle per layer and step
    plot_soft_update(grid, M)                     # m_t of the product form over soft indicators
    plot_straight_through(s, (1.0, 2.5, 5.0))     # the hard sigmoid and the estimator's gradient
    plot_indicator_vs_ends(z1, ends, symbols)     # z^1 against the true word ends
    plot_switch_off(view, ends)                   # true loss change against the estimator's

Every function returns a new Figure built with viz/style.py.
"""

import numpy as np

from hrl_from_scratch.core.functional import hard_sigmoid
from hrl_from_scratch.rnn.slope import binarize, straight_through_backward
from hrl_from_scratch.viz.style import (
    LEGEND_FONTSIZE,
    colorbar,
    finish_axes,
    integer_ticks,
    new_figure,
)

OP_COLOURS = {"UPDATE": "tab:blue", "COPY": "lightgrey", "FLUSH": "tab:orange"}


def operations(z):
    """Eq. (7)'s operation of every layer at every step of one sequence (batch row 0), from the
    indicators z (a tuple over layers of (T, B, 1), as M3Output.z): FLUSH if z^l_{t-1} = 1, else
    UPDATE if z^{l-1}_t = 1 (z^0 = 1), else COPY; z^l_{-1} = 0. Returns a (T, L) array of str."""
    fired = np.stack([np.asarray(zl)[:, 0, 0] > 0.5 for zl in z], axis=1)  # (T, L)
    T, L = fired.shape
    prev = np.vstack([np.zeros((1, L), bool), fired[:-1]])
    below = np.hstack([np.ones((T, 1), bool), fired[:, :-1]])
    return np.where(prev, "FLUSH", np.where(below, "UPDATE", "COPY"))


def plot_operations(ops, z=None, xticklabels=None, ends=None, title=None, arrows=True):
    """Figs. 17-19: one circle per (step, layer), coloured by its operation. With arrows, black
    arrows are the recurrent path (always on, Fig. 17), red arrows the gated connections of
    Fig. 18: bottom-up where the layer below fired (needs z), dashed top-down into a layer that
    flushes. ends: optional steps drawn as dotted lines (true word ends)."""
    T, L = ops.shape
    fig, ax = new_figure(figsize=(max(7.0, 0.22 * T + 2.5), 0.9 * L + 1.4))
    for k in range(L):
        ax.scatter(np.arange(T), np.full(T, k + 1), s=120 if T > 20 else 260,
                   c=[OP_COLOURS[op] for op in ops[:, k]], edgecolors="k", zorder=3)
    if arrows:
        _draw_arrows(ax, ops, z)
    for i, t in enumerate([] if ends is None else ends):
        ax.axvline(t, color="k", linestyle=":", linewidth=1,
                   label="true word end" if i == 0 else None)
    for name, colour in OP_COLOURS.items():
        ax.scatter([], [], c=colour, edgecolors="k", label=name)
    ax.set_yticks(np.arange(1, L + 1), [f"layer {k + 1}" for k in range(L)])
    ax.set_ylim(0.5, L + 0.5)
    if xticklabels is not None:
        ax.set_xticks(np.arange(T), [str(s) for s in xticklabels])
    else:
        integer_ticks(ax)
    finish_axes(ax, title or "The operation of every layer at every step (Figs. 17-19)",
                "input symbol" if xticklabels is not None else r"step $t$", legend=False)
    ax.legend(fontsize=LEGEND_FONTSIZE, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    return fig


def _draw_arrows(ax, ops, z):
    T, L = ops.shape
    for t in range(1, T):
        for k in range(L):
            ax.annotate("", (t - 0.2, k + 1), (t - 0.8, k + 1), arrowprops={"arrowstyle": "->"})
            if k > 0 and z is not None and np.asarray(z[k - 1])[t, 0, 0] > 0.5:
                ax.annotate("", (t, k + 0.8), (t, k + 0.2),
                            arrowprops={"arrowstyle": "->", "color": "tab:red"})
            if k + 1 < L and ops[t, k] == "FLUSH":
                ax.annotate("", (t - 0.1, k + 1.1), (t - 0.9, k + 1.9),
                            arrowprops={"arrowstyle": "->", "color": "tab:red", "ls": "--"})


def plot_soft_update(grid, M):
    """m_t of the product form over soft indicators: M[i, j] at z^l_{t-1} = grid[i] (own,
    previous step; vertical) and z^{l-1}_t = grid[j] (the layer below, now; horizontal). The
    corners are Eq. (7)'s three cases, labelled inside the axes."""
    fig, ax = new_figure(figsize=(5.5, 4.2))
    image = ax.imshow(M, origin="lower", extent=(grid[0], grid[-1], grid[0], grid[-1]),
                      cmap="coolwarm", aspect="auto")
    colorbar(fig, image, ax, r"$m_t$")
    box = {"boxstyle": "round", "facecolor": "white", "alpha": 0.8}
    ax.text(0.04, 0.04, "COPY\n" r"$m_t = m_{t-1}$", ha="left", va="bottom", bbox=box,
            fontsize=9)
    ax.text(0.96, 0.04, "UPDATE\n" r"$m_t = f m_{t-1} + i g$", ha="right", va="bottom",
            bbox=box, fontsize=9)
    ax.text(0.5, 0.96, "FLUSH (whole top edge)  " r"$m_t = i g$", ha="center", va="top",
            bbox=box, fontsize=9)
    finish_axes(ax, r"$m_t$ of the product form over soft indicators",
                r"$z^{l-1}_t$ (the layer below, now)", r"$z^l_{t-1}$ (own, previous step)")
    return fig


def plot_straight_through(s, slopes):
    """Left: the hard sigmoid for each slope a and the step the discrete forward uses. Right:
    the straight-through dL/ds_z for dL/dz = 1: a/2 inside |s_z| < 1/a, else 0."""
    fig, (fwd, bwd) = new_figure(1, 2, figsize=(9, 3.2))
    for a in slopes:
        fwd.plot(s, hard_sigmoid(s, a), label=rf"$\mathrm{{hard\_sigm}}_a$, $a = {a:g}$")
        bwd.plot(s, straight_through_backward(np.ones_like(s), s, a), label=rf"$a = {a:g}$")
    fwd.plot(s, binarize(hard_sigmoid(s, 1.0)), "k--", label=r"step $1[s_z > 0]$ (forward)")
    finish_axes(fwd, "forward: what z is", r"$s_z$", r"$z$")
    finish_axes(bwd, r"backward: $\partial L/\partial s_z$ for $\partial L/\partial z = 1$",
                r"$s_z$", r"$\partial L/\partial s_z$")
    return fig


def plot_indicator_vs_ends(z1, ends, symbols, title=None):
    """One sequence: z^1 as steps against the true word ends (dotted), the input symbols as the
    x ticks. z1, ends: (T,) arrays; symbols: (T,) ints."""
    T = len(z1)
    fig, ax = new_figure(figsize=(max(7.0, 0.25 * T + 2.0), 2.6))
    ax.step(np.arange(T), z1, where="mid", label=r"$z^1_t$")
    for i, t in enumerate(np.flatnonzero(ends)):
        ax.axvline(t, color="k", linestyle=":", linewidth=1,
                   label="true word end" if i == 0 else None)
    ax.set_xticks(np.arange(T), [str(int(v)) for v in symbols])
    ax.set_yticks([0, 1])
    ax.set_ylim(-0.1, 1.1)
    finish_axes(ax, title or r"Where $z^1$ fires, against the true word ends",
                r"input symbol $x_t$", r"$z^1_t$", legend=False)
    ax.legend(fontsize=LEGEND_FONTSIZE, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    return fig


def plot_switch_off(view, ends=(), class_names=None):
    """Grouped bars per class of firings (switch_off_view's keys): the true change of the loss
    when the class is switched off, the straight-through estimator's first-order prediction of
    it, and the firing cost it would save. ends: the classes that are word ends (marked *)."""
    keys = list(view)
    names = class_names or {}
    labels = [names.get(k, str(k)) + (" *" if k in ends else "") for k in keys]
    values = np.array([view[k][1:] for k in keys])  # true, predicted, saved
    x, width = np.arange(len(keys)), 0.27
    fig, ax = new_figure(figsize=(7.5, 3.6))
    for j, (label, colour) in enumerate((("true change (two forward passes)", "tab:blue"),
                                         ("straight-through prediction", "tab:orange"),
                                         ("firing cost saved", "tab:grey"))):
        ax.bar(x + (j - 1) * width, values[:, j], width, label=label, color=colour)
    ax.axhline(0.0, color="k", linewidth=0.8)
    ax.set_xticks(x, labels)
    finish_axes(ax, "Switching a class of firings off: the loss change and its estimate",
                "class of steps that fire (* a word end)",
                r"$\Delta L$ (nats per symbol)", legend=False)
    ax.legend(fontsize=LEGEND_FONTSIZE, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    return fig
