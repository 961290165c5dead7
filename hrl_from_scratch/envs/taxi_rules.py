"""The rules of the sparse 1-D taxi world of Sec. 3.4.5, written once for a batch of tracks.

Taxi1D (one track) and VectorTaxi (B tracks in lockstep) both call `observe` and `transition`
below, so one rule book drives both; single tracks are batches of one.

A track has `length` cells 0 .. length-1. The oracle's state of a track is
    pos       the cart's cell
    carrying  whether the packet is on the cart
    packet    the packet's cell while it lies on the ground, NO_PACKET (-1) when carried or absent
    base      the base's cell
The cart observes only its own cell, as 4 bits (Fig. 25):
    [left edge here, packet on the ground here, base here, right edge here]
read as the code 1*edge + 2*packet + 4*base + 8*other edge of Table 2 by `observation_code`.
Actions (Table 3): 0 left, 1 right, 2 pick, 3 drop.
Departure: some bit strings printed in Tables 2-4 disagree with their own codes (the edge cell
"1 (0000)", Table 4's base "4 (0100)", Table 3's first observation 0000 with the cart on the
base); the bits here follow Fig. 25 and Table 5, which agree with the codes.
"""

from typing import NamedTuple

import numpy as np

from hrl_from_scratch.core.validate import check_choice, check_int

LEFT, RIGHT, PICK, DROP = 0, 1, 2, 3
ACTION_NAMES = ("left", "right", "pick", "drop")
NO_PACKET = -1
MIN_LENGTH = 4
STARTS = ("on_base", "random")
BIT_NAMES = ("left edge", "packet", "base", "right edge")
CODE_WEIGHTS = np.array([1, 2, 4, 8])


class Layout(NamedTuple):
    """The initial world of one episode: track length, base cell, cart cell, packet cell or None."""

    length: int
    base: int
    cart: int
    packet: int | None


TABLE2_LAYOUT = Layout(length=10, base=1, cart=1, packet=7)
TABLE4_LAYOUT = Layout(length=10, base=7, cart=1, packet=None)


def start_cells(length):
    """Cells 1 .. max(1, length // 3): where base (and cart) start, "towards the beginning"."""
    return range(1, max(1, length // 3) + 1)


def check_layout(name, layout, length=None):
    """Return `layout` as a Layout of plain ints after checking it fits its track."""
    if not isinstance(layout, tuple) or len(layout) != 4:
        raise ValueError(f"{name}: expected a Layout(length, base, cart, packet), got {layout!r}")
    L = check_int(f"{name}.length", layout[0], low=MIN_LENGTH)
    if length is not None and L != length:
        raise ValueError(f"{name}.length: expected {length} (the env's track), got {L}")
    base = check_int(f"{name}.base", layout[1], low=0, high=L - 1)
    cart = check_int(f"{name}.cart", layout[2], low=0, high=L - 1)
    packet = layout[3]
    if packet is not None:
        packet = check_int(f"{name}.packet", packet, low=0, high=L - 1)
        if packet == base:
            raise ValueError(f"{name}.packet: expected a cell other than the base {base}, "
                             f"got {packet}")
    return Layout(L, base, cart, packet)


def sample_layout(rng, length, start="on_base", p_no_packet=0.0):
    """Draw an initial world (Algorithm 1 line 4): base uniform over `start_cells(length)`; the
    cart on the base (start="on_base") or independently uniform over the same cells
    (start="random"); the packet uniform over every cell but the base, or absent with
    probability p_no_packet. Always four draws in this order, so the stream does not depend on
    the arguments' values."""
    cells = start_cells(length)
    base = cells[int(rng.integers(len(cells)))]
    cart_draw = cells[int(rng.integers(len(cells)))]
    cart = base if start == "on_base" else cart_draw
    absent = rng.random() < p_no_packet
    k = int(rng.integers(length - 1))
    packet = None if absent else (k if k < base else k + 1)
    return Layout(length, base, cart, packet)


def all_layouts(length, start="on_base"):
    """Every layout with a packet that `sample_layout` can draw, each once. Under the default
    start each is equally likely; under start="random" too (cart and base are independent)."""
    check_choice("start", start, STARTS)
    out = []
    for base in start_cells(length):
        carts = [base] if start == "on_base" else list(start_cells(length))
        for cart in carts:
            out += [Layout(length, base, cart, p) for p in range(length) if p != base]
    return out


def observe(pos, packet, base, length):
    """The 4 bits each cart sees, shape (..., 4) float64: [pos == 0, packet == pos, base == pos,
    pos == length - 1]. A carried packet (packet == NO_PACKET) is never seen."""
    bits = (pos == 0, packet == pos, base == pos, pos == length - 1)
    return np.stack(bits, axis=-1).astype(np.float64)


def observation_code(obs):
    """Table 2's code of an observation: 1 edge + 2 packet + 4 base + 8 other edge, as int."""
    return (np.asarray(obs) @ CODE_WEIGHTS).astype(np.int64)


def transition(pos, carrying, packet, base, length, action):
    """Apply one action per track; returns (pos, carrying, packet, delivered) as new arrays.

    Moving into an edge leaves the cart where it is. Pick takes the packet only where it lies;
    drop while carrying puts it on the current cell, which at the base is the delivery.
    Pick elsewhere and drop while empty change nothing.
    """
    pick = (action == PICK) & ~carrying & (packet == pos)
    drop = (action == DROP) & carrying
    moved = np.where(action == LEFT, pos - 1, np.where(action == RIGHT, pos + 1, pos))
    new_pos = np.clip(moved, 0, length - 1)
    new_carrying = (carrying | pick) & ~drop
    new_packet = np.where(pick, NO_PACKET, np.where(drop, pos, packet))
    delivered = drop & (pos == base)
    return new_pos, new_carrying, new_packet, delivered


def no_effect(pos, carrying, packet, length, action):
    """True where the action leaves the world as it was: pick where no packet lies (or while
    carrying), drop with nothing carried, a move into an edge."""
    into_edge = ((action == LEFT) & (pos == 0)) | ((action == RIGHT) & (pos == length - 1))
    idle_pick = (action == PICK) & (carrying | (packet != pos))
    idle_drop = (action == DROP) & ~carrying
    return into_edge | idle_pick | idle_drop


def render_line(pos, carrying, packet, base, length):
    """The one-line picture of Table 2: '|' for the edges, one token per cell, B base,
    P packet on the ground, C the cart (C+ when carrying), '.' an empty cell.
    Table 2's layout reads `| . BC . . . . . P . . |`."""
    tokens = []
    for cell in range(length):
        tok = ("B" if cell == base else "") + ("P" if cell == packet else "")
        if cell == pos:
            tok += "C+" if carrying else "C"
        tokens.append(tok or ".")
    return "| " + " ".join(tokens) + " |"
