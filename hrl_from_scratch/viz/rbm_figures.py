"""Figures of the RBM lessons: CD's bias, the training curve, the filters, and the CRBM stack's
activations while it acts (Sec. 3.2.1). Each function returns a new Figure (viz/style.py)."""

import math

import numpy as np

from hrl_from_scratch.core.validate import check_array, check_int
from hrl_from_scratch.viz.style import colorbar, finish_axes, integer_ticks, new_figure


def plot_cd_bias(ks, errors):
    """The relative error of the CD-k gradient against the exact one, over k (log scale)."""
    ks = check_array("ks", np.asarray(ks), ndim=1, dtype_kind="i")
    errors = check_array("errors", np.asarray(errors, dtype=float), shape=(len(ks),))
    fig, ax = new_figure(figsize=(5.0, 3.2))
    ax.semilogy(ks, errors, "o-", label="CD-$k$ estimate, many chains")
    ax.set_xticks(ks)
    finish_axes(ax, title="CD-$k$ against the exact gradient",
                xlabel="Gibbs steps $k$",
                ylabel=r"$\|\hat g_{CD} - g\| \, / \, \|g\|$")
    return fig


def plot_training_curve(history, log_likelihood=None, optimum=None):
    """The learning curve of train_rbm's per-epoch records. With records that hold the exact
    "log_likelihood" (train_rbm's monitor, for a model small enough to enumerate) the curve is
    that mean log-likelihood per epoch, with `optimum` as a dashed line; otherwise the mean
    free energy of the data, which is not a probability (it leaves out log Z) and says only
    that the data's unnormalised probability grows. `log_likelihood`: the final exact value,
    named in the legend."""
    if not history:
        raise ValueError("history: expected train_rbm's per-epoch records, got none")
    epochs = np.array([r["epoch"] for r in history])
    exact = all("log_likelihood" in r for r in history)
    fig, ax = new_figure(figsize=(5.0, 3.2))
    if exact:
        y = np.array([r["log_likelihood"] for r in history])
        label, ylabel = "exact mean log-likelihood", r"$\langle \log P(v) \rangle_{data}$ (nats)"
        title = "Exact log-likelihood of the training data"
    else:
        y = np.array([r["free_energy"] for r in history])
        label, ylabel = r"mean $F(v)$ of the data", r"$\langle F(v) \rangle_{data}$ (nats)"
        title = "Free energy of the training data"
    if log_likelihood is not None:
        label += f"\n(final {log_likelihood:.3f})" if exact else \
            f"\n(final log-likelihood {log_likelihood:.3f})"
    ax.plot(epochs, y, label=label)
    if optimum is not None:
        if exact:
            ax.axhline(optimum, color="k", linestyle="--", linewidth=0.8,
                       label=f"optimum {optimum:.3f}")
        else:
            ax.plot([], [], " ", label=f"optimum log-likelihood {optimum:.3f}")
    integer_ticks(ax, "x")
    finish_axes(ax, title=title, xlabel="epoch", ylabel=ylabel)
    return fig


def plot_rbm_filters(W, shape, title="RBM filters", ncols=8):
    """Each hidden unit's weights W[:, j] drawn as an image of the visible layout `shape`
    (3 x 3 for bars-and-stripes, 8 x 8 for digits), one tile per unit, one shared colour scale."""
    W = check_array("W", np.asarray(W, dtype=float), ndim=2)
    rows, cols = (check_int("shape", s, low=1) for s in shape)
    if rows * cols != W.shape[0]:
        raise ValueError(f"shape: expected rows x cols = {W.shape[0]} visible units, got {shape}")
    n_hidden = W.shape[1]
    ncols = min(check_int("ncols", ncols, low=1), n_hidden)
    nrows = math.ceil(n_hidden / ncols)
    fig, axes = new_figure(nrows, ncols, figsize=(1.1 * ncols + 1.2, 1.25 * nrows + 0.6),
                           squeeze=False)
    vmax = float(np.abs(W).max()) or 1.0
    image = None
    for j, ax in enumerate(axes.ravel()):
        ax.set_xticks([]), ax.set_yticks([])
        if j >= n_hidden:
            ax.set_axis_off()
            continue
        image = ax.imshow(W[:, j].reshape(rows, cols), cmap="RdBu_r", vmin=-vmax, vmax=vmax)
        ax.set_title(f"$h_{{{j + 1}}}$", fontsize=9)
    fig.suptitle(title)
    colorbar(fig, image, axes, r"weight $W_{ij}$")
    return fig


def plot_crbm_activations(actions, label1, label2, action_names, label1_names, label2_names,
                          title="The stack acting with its top label pinned (Sec. 3.2.1)"):
    """Sec. 3.2.1's figure: over the steps of one episode, the brightness of every action unit
    and the activations of the level-1 and level-2 policy units (T x units arrays)."""
    panels = [("action", actions, action_names), ("level-1 policy", label1, label1_names),
              ("level-2 policy", label2, label2_names)]
    T = None
    for name, values, names in panels:
        values = check_array(name, np.asarray(values, dtype=float), ndim=2)
        if values.shape[1] != len(names):
            raise ValueError(f"{name}: expected {len(names)} units (one per name), "
                             f"got {values.shape[1]}")
        if T is not None and values.shape[0] != T:
            raise ValueError(f"{name}: expected {T} steps like the actions, got {values.shape[0]}")
        T = values.shape[0]
    fig, axes = new_figure(3, 1, figsize=(8.0, 5.0), sharex=True,
                           height_ratios=[len(p[2]) for p in panels])
    for ax, (name, values, names) in zip(axes, panels):
        image = ax.imshow(np.asarray(values, dtype=float).T, aspect="auto", cmap="gray",
                          vmin=0.0, vmax=1.0, interpolation="nearest")
        ax.set_yticks(range(len(names)), names, fontsize=8)
        finish_axes(ax, title=name, legend=False)
        colorbar(fig, image, ax, "probability")
    integer_ticks(axes[-1], "x")
    finish_axes(axes[-1], xlabel="step $t$", legend=False)
    fig.suptitle(title)
    return fig


def plot_stack_training(free_energy):
    """The mean free energy of each level's training frames per epoch, one panel per level;
    free_energy maps a level's name ("level 1") to one value per epoch."""
    if not free_energy:
        raise ValueError("free_energy: expected {level: per-epoch values}, got none")
    fig, axes = new_figure(1, len(free_energy), figsize=(3.3 * len(free_energy), 3.0),
                           squeeze=False)
    for ax, (name, values) in zip(axes[0], free_energy.items()):
        values = check_array(name, np.asarray(values, dtype=float), ndim=1)
        ax.plot(np.arange(1, len(values) + 1), values)
        integer_ticks(ax, "x")
        finish_axes(ax, title=name, xlabel="epoch",
                    ylabel=r"$\langle F(v|u) \rangle$ (nats)" if ax is axes[0, 0] else None,
                    legend=False)
    fig.suptitle("Greedy training of the stack: each level's free energy of its training frames")
    return fig
