"""Table 5's patrol on every packet-free layout: drops, picks and edge turns of the greedy agent.

    python tools/table5_patrol.py CHECKPOINT|pretrained:taxi_agent [--lengths 6-15]
        [--which all|start] [--per-layout] [--json FILE]

Prints Table 4's layout (length 10, base 7, cart 1) first, then one row per length with how many
of its layouts patrol (no pick, no drop, a turn at both edges in the capped episode), and the
totals. --which all: base and cart on every pair of cells; start: on the cells training draws
them from. Runs the greedy episodes only (no training); a few seconds on one core.
"""

import argparse
import json
import sys

from hrl_from_scratch.agents.patrol import (
    LAYOUT_SETS,
    packet_free_layouts,
    patrol_rows,
    patrol_summary,
    patrol_table,
)
from hrl_from_scratch.agents.trainer import Trainer
from hrl_from_scratch.envs.taxi_rules import TABLE4_LAYOUT


def parse_lengths(text):
    lo, _, hi = text.partition("-")
    return range(int(lo), int(hi or lo) + 1)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("checkpoint")
    p.add_argument("--lengths", default="6-15")
    p.add_argument("--which", choices=LAYOUT_SETS, default="all")
    p.add_argument("--per-layout", action="store_true", help="print every layout's row")
    p.add_argument("--json", default=None, help="also write the rows and totals here")
    args = p.parse_args(argv)
    if args.checkpoint.startswith("pretrained:"):
        from hrl_from_scratch.pretrained import load

        tr = load(args.checkpoint.split(":", 1)[1]).model
    else:
        tr = Trainer.load(args.checkpoint)
    lengths = parse_lengths(args.lengths)
    table4 = patrol_rows(tr.agent, tr.predictor, tr.config, [TABLE4_LAYOUT])[0]
    rows = patrol_rows(tr.agent, tr.predictor, tr.config, packet_free_layouts(lengths, args.which))
    keys = ("drops", "picks", "left_turns", "right_turns", "inner_turns", "edge_presses",
            "longest_stay", "steps")
    print("Table 4's layout (length 10, base 7, cart 1): "
          + ", ".join(f"{k} {table4[k]}" for k in keys) + f", patrols {table4['patrols']}")
    print(f"\n{args.which} packet-free layouts: per length")
    print(patrol_table(rows))
    total = patrol_summary(rows)
    print(f"drops pressed in all: {total['drops']} ({total['drops_on_base']} on the base, "
          f"{total['drops_on_edge']} on an edge), picks: {total['picks']} "
          f"({total['picks_on_base']} on the base)")
    if args.per_layout:
        print("\n| length | base | cart | " + " | ".join(keys) + " | patrols |")
        print("|" + "---|" * (len(keys) + 4))
        for r in rows:
            print(f"| {r['length']} | {r['base']} | {r['cart']} | "
                  + " | ".join(str(r[k]) for k in keys) + f" | {r['patrols']} |")
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"table4": table4, "rows": rows, "total": total}, f)
    return 0


if __name__ == "__main__":
    sys.exit(main())
