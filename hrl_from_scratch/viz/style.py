"""One style for every figure of the lessons and of `demo`.

Every plotting function in viz/ builds its figure with `new_figure`, finishes each axes with
`finish_axes` (title, axis labels, legend when there is something to label), uses
`integer_ticks` on discrete axes (steps, labels, actions) and `colorbar` beside every image.
Symbols in labels are written in mathtext, for example r"$z^1_t$".

Figures are plain `matplotlib.figure.Figure` objects, not registered with pyplot, so a long
training run never accumulates open figures. In a notebook, call `show_figures_inline()` once;
then any Figure left as a cell's last expression (or passed to `display`) shows as an image,
in JupyterLab and under nbclient / nbconvert alike.
"""

from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

FIGSIZE = (7.0, 3.5)
LEGEND_FONTSIZE = 8


def new_figure(nrows=1, ncols=1, figsize=FIGSIZE, **subplots_kw):
    """A new constrained-layout Figure and its axes (one Axes, or an array as `subplots` gives)."""
    fig = Figure(figsize=figsize, layout="constrained")
    return fig, fig.subplots(nrows, ncols, **subplots_kw)


def finish_axes(ax, title=None, xlabel=None, ylabel=None, legend=True, legend_loc="best"):
    """Set the title and axis labels; add a legend if any artist carries a label."""
    ax.set(title=title or ax.get_title(), xlabel=xlabel or ax.get_xlabel(),
           ylabel=ylabel or ax.get_ylabel())
    handles, _ = ax.get_legend_handles_labels()
    if legend and handles:
        ax.legend(fontsize=LEGEND_FONTSIZE, loc=legend_loc)
    return ax


def integer_ticks(ax, axis="x"):
    """Ticks at whole numbers only on a discrete axis (steps, labels, actions): x, y or both."""
    if axis not in ("x", "y", "both"):
        raise ValueError(f"axis: expected 'x', 'y' or 'both', got {axis!r}")
    for name in ("x", "y") if axis == "both" else (axis,):
        getattr(ax, f"{name}axis").set_major_locator(MaxNLocator(integer=True))
    return ax


def colorbar(fig, mappable, ax, label):
    """A labelled colour bar beside `ax` for an image or mesh `mappable`."""
    bar = fig.colorbar(mappable, ax=ax, shrink=0.9)
    bar.set_label(label)
    return bar


def show_figures_inline():
    """In IPython / Jupyter, display Figure objects as PNG images (what `%matplotlib inline`
    does); outside IPython this does nothing. Returns None, so a cell ending with the call
    shows no output."""
    try:
        from IPython import get_ipython
    except ImportError:
        return None
    shell = get_ipython()
    if shell is not None:
        shell.run_line_magic("matplotlib", "inline")
    return None
