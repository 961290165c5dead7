"""The taxi track as Figs. 24 and 30 draw it (oracle view): cells 0 .. L-1 between two edges,
the base, the packet on the ground, the cart (with the packet on it when carrying), and above
each cell the code of Table 2 and the 4 bits the cart would read standing there.

    fig, ax = plot_track(TABLE2_LAYOUT)            # Fig. 24
    fig, ax = plot_track(TABLE4_LAYOUT)            # Fig. 30
    fig, ax = plot_track(info)                     # a Taxi1D info dict (the current state)
    fig, ax = plot_track(vector_info, track=3)     # one track of a VectorTaxi info dict

Returns the Figure and Axes (built with viz/style.py, not registered with pyplot); the caller
shows or saves them.
"""

import numpy as np
from matplotlib.patches import Circle, Patch, Polygon, Rectangle

from hrl_from_scratch.envs.taxi_rules import NO_PACKET, check_layout, observation_code, observe
from hrl_from_scratch.viz.style import LEGEND_FONTSIZE, new_figure

BASE_COLOR, PACKET_COLOR, CART_COLOR = "tab:green", "tab:orange", "tab:blue"


def track_state(source, track=None):
    """(length, pos, carrying, packet, base) from a Layout or an info dict (of one Taxi1D, or of
    a VectorTaxi with `track` naming the row). packet is NO_PACKET when carried or absent."""
    if isinstance(source, tuple):
        length, base, cart, packet = check_layout("source", source)
        return length, cart, False, NO_PACKET if packet is None else packet, base
    if not isinstance(source, dict):
        raise ValueError(f"source: expected a Layout or an env info dict, "
                         f"got {type(source).__name__}")
    pick = (lambda v: v) if track is None else (lambda v: np.asarray(v)[track])
    keys = ("length", "pos", "carrying", "packet", "base")
    length, pos, carrying, packet, base = (pick(source[k]) for k in keys)
    return int(length), int(pos), bool(carrying), int(packet), int(base)


def plot_track(source, track=None, ax=None, title=None, show_codes=True):
    """Draw one track. source: a Layout or an info dict (see track_state)."""
    length, pos, carrying, packet, base = track_state(source, track)
    if ax is None:
        fig, ax = new_figure(figsize=(0.8 * length + 2.6, 2.2))
    else:
        fig = ax.figure
    for cell in range(length):
        ax.add_patch(Rectangle((cell, 0), 1, 1, facecolor="whitesmoke", edgecolor="grey"))
        ax.text(cell + 0.5, -0.25, str(cell), ha="center", va="center", fontsize=10)
    for x in (0, length):
        ax.add_patch(Rectangle((x - 0.08, -0.05), 0.16, 1.1, color="black"))
    _draw_base(ax, base)
    if packet != NO_PACKET:
        _draw_packet(ax, packet + 0.5, 0.22)
    _draw_cart(ax, pos, carrying)
    if show_codes:
        cells = np.arange(length)
        codes = observation_code(observe(cells, packet, base, length))
        for cell, code in zip(cells, codes, strict=True):
            bits = "".join(str(int(b)) for b in observe(cell, packet, base, length))
            ax.text(cell + 0.5, 1.2, f"{code}\n{bits}", ha="center", va="bottom", fontsize=10)
    ax.set_xlim(-0.4, length + 0.4)
    ax.set_ylim(-0.5, 1.95 if show_codes else 1.2)
    ax.set_aspect("equal")
    ax.axis("off")
    ax.set_title(title if title is not None else _default_title(pos, carrying, packet, base))
    _legend(ax, show_codes)
    return fig, ax


def _legend(ax, show_codes):
    handles = [Patch(facecolor=BASE_COLOR, alpha=0.35, label="base"),
               Patch(facecolor=PACKET_COLOR, edgecolor="black", label="packet"),
               Patch(facecolor=CART_COLOR, label="cart")]
    if show_codes:  # the two lines above each cell
        handles.append(Patch(facecolor="none", edgecolor="none",
                             label="above a cell: code\nand bits seen there"))
    ax.legend(handles=handles, fontsize=LEGEND_FONTSIZE + 1, loc="upper left",
              bbox_to_anchor=(1.0, 1.0), frameon=False)


def _default_title(pos, carrying, packet, base):
    where = "on the cart" if carrying else ("none" if packet == NO_PACKET else f"at {packet}")
    return f"cart at {pos}, base at {base}, packet {where}"


def _draw_base(ax, base):
    ax.add_patch(Rectangle((base + 0.1, 0.05), 0.8, 0.55, facecolor=BASE_COLOR, alpha=0.35))
    ax.add_patch(Polygon([(base + 0.05, 0.6), (base + 0.5, 0.92), (base + 0.95, 0.6)],
                         closed=True, facecolor=BASE_COLOR, alpha=0.35))
    ax.text(base + 0.5, 0.72, "base", ha="center", va="center", fontsize=8)


def _draw_packet(ax, x, y, size=0.22):
    ax.add_patch(Rectangle((x - size / 2, y - size / 2), size, size, facecolor=PACKET_COLOR,
                           edgecolor="black", zorder=4))


def _draw_cart(ax, pos, carrying):
    ax.add_patch(Rectangle((pos + 0.2, 0.25), 0.6, 0.25, facecolor=CART_COLOR, zorder=3))
    for dx in (0.32, 0.68):
        ax.add_patch(Circle((pos + dx, 0.2), 0.07, color="black", zorder=3))
    if carrying:
        _draw_packet(ax, pos + 0.5, 0.6, size=0.2)
