"""Figures of the MDLSTM lesson: the sweep order of the four sublayers (Figs. 9, 10), the
activations while counting (Fig. 14) and the learning curve (Fig. 15). Each plotting function
returns a new Figure (viz/style.py)."""

import numpy as np

from hrl_from_scratch.core.functional import softmax
from hrl_from_scratch.core.validate import check_array, check_int
from hrl_from_scratch.rnn.mdlstm import DIRECTIONS, anti_diagonals, flip
from hrl_from_scratch.viz.style import colorbar, finish_axes, integer_ticks, new_figure

SUBLAYER_NAMES = {"tl": "from top-left", "tr": "from top-right", "bl": "from bottom-left",
                  "br": "from bottom-right"}


def sweep_steps(R, C, direction):
    """(R, C) ints: the vectorised step (anti-diagonal) at which `direction`'s sweep computes
    each cell, in the grid's own orientation."""
    step = np.zeros((check_int("R", R, low=1), check_int("C", C, low=1)), int)
    for k, (rs, cs) in enumerate(anti_diagonals(R, C)):
        step[rs, cs] = k
    return flip(step, direction, 0, 1)   # back from the sweep's (0, 0) start


def plot_sweep_order(R=4, C=4):
    """One panel per sublayer: the step at which each cell is computed, with arrows from the two
    neighbours it reads."""
    fig, axes = new_figure(1, len(DIRECTIONS), figsize=(11.0, 3.3))
    for ax, name in zip(axes, DIRECTIONS):
        step = sweep_steps(R, C, name)
        image = ax.imshow(step, cmap="viridis", alpha=0.6, vmin=0, vmax=R + C - 2)
        dr = 1 if DIRECTIONS[name][0] else -1
        dc = 1 if DIRECTIONS[name][1] else -1
        for r in range(R):
            for c in range(C):
                ax.text(c, r, str(step[r, c]), ha="center", va="center", fontsize=11)
                for pr, pc in ((r + dr, c), (r, c + dc)):
                    if 0 <= pr < R and 0 <= pc < C:
                        ax.annotate("", xy=(c, r), xytext=(pc, pr),
                                    arrowprops={"arrowstyle": "->", "color": "k",
                                                "shrinkA": 8, "shrinkB": 8})
        ax.set_xticks(range(C)), ax.set_yticks(range(R))
        finish_axes(ax, title=f"sublayer {SUBLAYER_NAMES[name]}", xlabel="column $c$",
                    ylabel="row $r$" if name == "tl" else None, legend=False)
    colorbar(fig, image, axes, "sweep step $r + c$ (from its corner)")
    fig.suptitle("Sweep order of the four directional sublayers (Figs. 9, 10)")
    return fig


def counter_activations(model, x):
    """Run a counter (SequenceClassifier over an MDLSTMSequence) on x (T, 1, D): returns the
    predicted distribution (T, K) and every sublayer's grid of first hidden units at the end of
    each step's sweep (T, n_dir, R, C), before the sublayers are summed."""
    x = check_array("x", x, ndim=3)
    if x.shape[1] != 1:
        raise ValueError(f"x: expected one sequence (T, 1, D), got batch {x.shape[1]}")
    logits, _ = model.forward(x)          # (this also points the sublayers at the trained weights)
    _, cache = model.layers["rnn"].forward(x, return_states=True)
    grids = np.stack([s.h[:, 0, :, :, 0] for s in cache[3]])
    return softmax(logits[:, 0], axis=-1), grids


def plot_counter_activations(probs, grids, inputs, targets, title, output_label, input_label,
                             directions=tuple(DIRECTIONS)):
    """Fig. 14: columns are input steps. Top: the predicted distribution (dots: the target).
    Middle: each sublayer's R x C grid of first hidden units per step. Bottom: the input."""
    probs = check_array("probs", probs, ndim=2)
    T, K = probs.shape
    grids = check_array("grids", grids, shape=(T, len(directions), None, None))
    inputs = check_array("inputs", inputs, shape=(T, None))
    R, C = grids.shape[2:]
    ratios = [2.0] + [1.0] * len(directions) + [max(0.6, 0.25 * inputs.shape[1])]
    fig, axes = new_figure(len(ratios), 1, figsize=(10.0, 9.0), sharex=True,
                           height_ratios=ratios)
    steps = (-0.5, T - 0.5)
    out = axes[0].imshow(probs.T, aspect="auto", cmap="magma", origin="lower", vmin=0, vmax=1,
                         extent=steps + (-0.5, K - 0.5), interpolation="nearest")
    axes[0].plot(np.arange(T), targets, "c.", ms=6)
    axes[0].set_yticks(range(K))
    finish_axes(axes[0], title=f"{output_label} (dots: the target)", ylabel="number",
                legend=False)
    colorbar(fig, out, axes[0], "probability")
    gap = np.full((R, 1), np.nan)   # one blank column between consecutive steps' grids
    for ax, d, name in zip(axes[1:], range(len(directions)), directions):
        strip = np.concatenate([np.concatenate([grids[t, d], gap], axis=1) for t in range(T)],
                               axis=1)
        img = ax.imshow(strip, cmap="coolwarm", vmin=-1, vmax=1, aspect="auto",
                        extent=steps + (R - 0.5, -0.5), interpolation="nearest")
        ax.set_yticks([])
        finish_axes(ax, title=f"sublayer {SUBLAYER_NAMES[name]}: {R} x {C} grid per step",
                    ylabel="rows", legend=False)
    colorbar(fig, img, list(axes[1:-1]), "$h$ of each cell (its first unit)")
    inp = axes[-1].imshow(inputs.T, aspect="auto", cmap="Greys", origin="lower", vmin=0, vmax=1,
                          extent=steps + (-0.5, inputs.shape[1] - 0.5), interpolation="nearest")
    axes[-1].set_yticks(range(inputs.shape[1]))
    finish_axes(axes[-1], title=input_label, xlabel="input step $t$", ylabel="unit",
                legend=False)
    colorbar(fig, inp, axes[-1], "input")
    integer_ticks(axes[-1], "x")
    fig.suptitle(title)
    return fig


def plot_counter_learning(histories):
    """Fig. 15: training cross-entropy and validation error per update, one row of two panels
    per counter (each on its own update axis, so a short run is not hidden under a long one);
    dotted lines where a curriculum moves to longer sequences (history "stage_start",
    "lengths")."""
    n = len(histories)
    fig, axes = new_figure(n, 2, figsize=(10.0, 2.6 * n + 0.6), squeeze=False)
    for row, ((name, h), (ax_loss, ax_err)) in enumerate(zip(histories.items(), axes)):
        color = f"C{row}"
        ax_loss.semilogy(h["step"], h["loss"], color=color, alpha=0.9)
        ax_err.plot(h["eval_step"], 1.0 - np.asarray(h["eval"]), "o-", ms=3, color=color)
        lengths = [int(L) for L in h["lengths"]]
        for k, (start, L) in enumerate(zip(list(h["stage_start"])[1:], lengths[1:])):
            for ax in (ax_loss, ax_err):
                ax.axvline(start, color=color, ls=":", lw=1)
            text = "anneal" if L == lengths[k] else f"$T={L}$"   # same length: a lower rate
            right = start > 0.8 * max(h["step"])    # near the right edge: write to the left
            ax_err.annotate(text, (start, 1.0), xycoords=("data", "axes fraction"),
                            xytext=(-2 if right else 2, -10 - 9 * k), textcoords="offset points",
                            ha="right" if right else "left", fontsize=7,
                            color=color)   # staggered: stages can start close by
        for ax in (ax_loss, ax_err):
            integer_ticks(ax, "x")
        finish_axes(ax_loss, title=f"{name}: training cross-entropy", xlabel="update",
                    ylabel="nats per step", legend=False)
        finish_axes(ax_err, title=f"{name}: validation error (dotted: a new stage)",
                    xlabel="update", ylabel="error rate per step", legend=False)
    fig.suptitle("Training error over updates (Fig. 15)")
    return fig
