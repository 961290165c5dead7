"""The figure of the gradient-checking lesson: a central difference's error against its step."""

import numpy as np

from hrl_from_scratch.core.validate import check_array
from hrl_from_scratch.viz.style import finish_axes, new_figure

MARKERS = ("o-", "s-", "^-", "d-")


def plot_step_size_error(epsilons, errors):
    """Max relative error of the central difference over the step epsilon (log-log), one line
    per precision; errors maps a name ("float64") to one error per epsilon."""
    epsilons = check_array("epsilons", np.asarray(epsilons, dtype=float), ndim=1)
    if not errors:
        raise ValueError("errors: expected at least one {name: errors} entry, got none")
    fig, ax = new_figure(figsize=(6.0, 3.6))
    for (name, err), marker in zip(errors.items(), MARKERS):
        err = check_array(name, np.asarray(err, dtype=float), shape=(len(epsilons),))
        ax.loglog(epsilons, err, marker, ms=4, label=name)
    finish_axes(ax, title="Central differences: truncation falls, rounding grows",
                xlabel=r"step $\epsilon$", ylabel="max relative error")
    return fig
