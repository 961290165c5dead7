"""Tables 3 and 5: one greedy episode as rows of position, observation, action, indicators and
has-packet, one column per action taken, in the dissertation's layout.

Departure: Table 3 prints a 15th column after the drop (the packet lying on the base, 0110);
a Trace ends with the action that terminated the episode, so the table has one column per
action taken (14 for Table 3's layout).
"""

from matplotlib.figure import Figure


def trace_rows(trace):
    """The rows of Table 3 / Table 5 as (label, cells) pairs of strings.

    Observation bits are printed edge, packet, base, edge; indicators with 2 decimals.
    """
    rows = [
        ("Position", [str(int(p)) for p in trace.positions]),
        ("Observation", ["".join(str(int(b)) for b in o) for o in trace.observations]),
        ("Action", [str(int(a)) for a in trace.actions]),
    ]
    for layer in range(trace.n_layers):
        rows.append((f"Indicator {layer + 1}", [f"{v:.2f}" for v in trace.z[:, layer]]))
    rows.append(("Has packet", [str(int(h)) for h in trace.has_packet]))
    return rows


def trace_table(trace):
    """Table 3 / Table 5 as text: one line per row, label then right-aligned cells.

    Actions: 0 left, 1 right, 2 pick, 3 drop.
    """
    rows = trace_rows(trace)
    label_width = max(len(label) for label, _ in rows)
    cell_width = max(len(c) for _, cells in rows for c in cells)
    return "\n".join(
        label.ljust(label_width) + " " + " ".join(c.rjust(cell_width) for c in cells)
        for label, cells in rows
    )


def trace_table_figure(trace, title=None):
    """Table 3 / Table 5 drawn as a matplotlib table (one Figure, one axes, no plotting)."""
    rows = trace_rows(trace)
    fig = Figure(figsize=(max(6.0, 0.45 * trace.T + 1.5), 0.4 * len(rows) + 0.8))
    ax = fig.subplots()
    ax.axis("off")
    table = ax.table(cellText=[cells for _, cells in rows], rowLabels=[r for r, _ in rows],
                     colLabels=[str(t) for t in range(trace.T)], loc="center", cellLoc="center")
    table.auto_set_font_size(False)
    table.set_fontsize(8)
    ax.set_title(title or "Greedy trace (Tables 3 and 5); columns are steps")
    return fig
