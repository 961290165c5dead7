"""Table 5 on every empty track: does the greedy agent patrol when there is no packet?

Table 5 (Sec. 3.4.5) shows the agent on Table 4's packet-free layout walking to one edge,
turning, walking to the other and turning again, "drop not triggered". A layout here patrols
when, in its whole capped episode (max_steps_factor x length steps), the greedy agent presses
neither pick nor drop and turns at both edges.

    rows = patrol_rows(agent, predictor, config, packet_free_layouts(range(6, 16)))
    summary = patrol_summary(rows)
    print(patrol_table(rows))
"""

import numpy as np

from hrl_from_scratch.agents.evaluate import greedy_traces
from hrl_from_scratch.core.validate import check_choice
from hrl_from_scratch.envs.taxi_rules import DROP, LEFT, PICK, RIGHT, Layout, start_cells

LAYOUT_SETS = ("start", "all")


def packet_free_layouts(lengths, which="all"):
    """Every packet-free layout of the given lengths: which="all" puts base and cart on every
    pair of cells (Table 4's base 7, cart 1 among them); which="start" only on the cells
    training draws them from (taxi_rules.start_cells, either start)."""
    check_choice("which", which, LAYOUT_SETS)
    out = []
    for L in lengths:
        cells = range(L) if which == "all" else start_cells(L)
        out += [Layout(L, base, cart, None) for base in cells for cart in cells]
    return out


def patrol_counts(trace):
    """Drops and picks (and how many of them on the base, the drops on an edge cell that is not
    the base), turns at the left and right edges, turns elsewhere, presses into an edge (a move
    that leaves the cart on its edge cell) and the longest stay on one cell of one trace, plus
    whether it patrols."""
    a, pos, L = trace.actions, trace.positions, trace.layout.length
    turns = trace.turn_steps
    at = pos[turns]
    left, right = int(np.sum(at == 0)), int(np.sum(at == L - 1))
    presses = int(np.sum(((a == LEFT) & (pos == 0)) | ((a == RIGHT) & (pos == L - 1))))
    drops, picks = int(np.sum(a == DROP)), int(np.sum(a == PICK))
    on_edge = (pos == 0) | (pos == L - 1)
    on_base = pos == trace.layout.base
    return {"drops": drops, "picks": picks,
            "drops_on_base": int(np.sum((a == DROP) & on_base)),
            "drops_on_edge": int(np.sum((a == DROP) & on_edge & ~on_base)),
            "picks_on_base": int(np.sum((a == PICK) & on_base)),
            "left_turns": left, "right_turns": right,
            "inner_turns": int(len(turns)) - left - right, "edge_presses": presses,
            "longest_stay": longest_run(pos), "steps": trace.T,
            "patrols": drops == 0 and picks == 0 and left > 0 and right > 0}


def longest_run(positions):
    """The most consecutive steps the cart spent on one cell (1 when it moves every step)."""
    best = run = 1
    for prev, cur in zip(positions[:-1], positions[1:]):
        run = run + 1 if cur == prev else 1
        best = max(best, run)
    return best


def patrol_rows(agent, predictor, config, layouts):
    """patrol_counts of the greedy episode on each layout, with the layout's fields."""
    traces, _ = greedy_traces(agent, predictor, config, layouts)
    return [dict(length=t.layout.length, base=t.layout.base, cart=t.layout.cart,
                 **patrol_counts(t)) for t in traces]


def patrol_summary(rows):
    """Totals over rows: layouts, how many patrol, press drop, press pick, miss an edge, stay
    on one cell for 3 or more steps in a row."""
    n = len(rows)
    return {"layouts": n,
            "patrol": sum(r["patrols"] for r in rows),
            "with_drop": sum(r["drops"] > 0 for r in rows),
            "with_pick": sum(r["picks"] > 0 for r in rows),
            "no_left_turn": sum(r["left_turns"] == 0 for r in rows),
            "no_right_turn": sum(r["right_turns"] == 0 for r in rows),
            "stays_3": sum(r["longest_stay"] >= 3 for r in rows),
            "drops": sum(r["drops"] for r in rows),
            "drops_on_base": sum(r["drops_on_base"] for r in rows),
            "drops_on_edge": sum(r["drops_on_edge"] for r in rows),
            "picks_on_base": sum(r["picks_on_base"] for r in rows),
            "picks": sum(r["picks"] for r in rows)}


def patrol_table(rows):
    """A markdown table of patrol_summary per track length and over all rows."""
    lines = ["| length | layouts | patrol | with drop | with pick | no left turn | no right turn "
             "| stays 3+ steps |", "|---|---|---|---|---|---|---|---|"]
    groups = [(L, [r for r in rows if r["length"] == L])
              for L in sorted({r["length"] for r in rows})]
    for name, group in groups + [("all", rows)]:
        s = patrol_summary(group)
        lines.append(f"| {name} | {s['layouts']} | {s['patrol']} | {s['with_drop']} | "
                     f"{s['with_pick']} | {s['no_left_turn']} | {s['no_right_turn']} | "
                     f"{s['stays_3']} |")
    return "\n".join(lines)
