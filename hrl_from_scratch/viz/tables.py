"""Tables 3 and 5: one greedy episode as rows of position, observation, action, indicators and
has-packet, one column per action taken, in the dissertation's layout.

Departure: Table 3 prints a 15th column after the drop (the packet lying on the base, 0110);
a Trace ends with the action that terminated the episode, so the table has one column per
action taken (14 for Table 3's layout).
"""

from hrl_from_scratch.core.validate import check_int
from hrl_from_scratch.envs.taxi_rules import ACTION_NAMES
from hrl_from_scratch.viz.style import new_figure

KEY = ("Observation bits: left edge, packet here, base here, right edge. "
       "Indicator l: $z^l_t$ of layer l. Has packet: 1 while carrying.")


def trace_rows(trace, action_names=False):
    """The rows of Table 3 / Table 5 as (label, cells) pairs of strings.

    Observation bits are printed edge, packet, base, edge; indicators with 2 decimals; actions
    as the dissertation prints them (0 left, 1 right, 2 pick, 3 drop), or by name with
    action_names=True.
    """
    actions = [ACTION_NAMES[int(a)] if action_names else str(int(a)) for a in trace.actions]
    rows = [
        ("Position", [str(int(p)) for p in trace.positions]),
        ("Observation", ["".join(str(int(b)) for b in o) for o in trace.observations]),
        ("Action", actions),
    ]
    for layer in range(trace.n_layers):
        rows.append((f"Indicator {layer + 1}", [f"{v:.2f}" for v in trace.z[:, layer]]))
    rows.append(("Has packet", [str(int(h)) for h in trace.has_packet]))
    return rows


def trace_table(trace, action_names=False):
    """Table 3 / Table 5 as text: one line per row, label then right-aligned cells.

    Actions: 0 left, 1 right, 2 pick, 3 drop (the dissertation's digits), or their names with
    action_names=True.
    """
    rows = trace_rows(trace, action_names)
    label_width = max(len(label) for label, _ in rows)
    cell_width = max(len(c) for _, cells in rows for c in cells)
    return "\n".join(
        label.ljust(label_width) + " " + " ".join(c.rjust(cell_width) for c in cells)
        for label, cells in rows
    )


def trace_table_figure(trace, title=None, max_columns=15):
    """Table 3 / Table 5 drawn as matplotlib tables, actions by name, columns are the steps t,
    with a key to the rows underneath. A trace longer than `max_columns` steps is wrapped into
    blocks of at most that many steps, one under the other, so the figure stays about as wide
    as a notebook (one Figure, one axes per block, no plotting)."""
    max_columns = check_int("max_columns", max_columns, low=1)
    rows = trace_rows(trace, action_names=True)
    starts = list(range(0, trace.T, max_columns))
    width = min(trace.T, max_columns)
    fig, axes = new_figure(len(starts), 1, squeeze=False,
                           figsize=(max(6.0, 0.5 * width + 1.5),
                                    len(starts) * (0.25 * len(rows) + 0.5) + 0.5))
    for ax, start in zip(axes[:, 0], starts):
        stop = min(start + max_columns, trace.T)
        ax.axis("off")
        table = ax.table(cellText=[cells[start:stop] for _, cells in rows],
                         rowLabels=[r for r, _ in rows],
                         colLabels=[f"t={t}" for t in range(start, stop)], cellLoc="center",
                         bbox=[0.0, 0.0, (stop - start) / width, 1.0])
        table.auto_set_font_size(False)
        table.set_fontsize(8)
    axes[0, 0].set_title(title or "Greedy trace (Tables 3 and 5)")
    fig.supxlabel(KEY, fontsize=7)  # the key to the rows, under the table
    return fig
