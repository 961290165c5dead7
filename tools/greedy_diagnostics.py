"""What a trained taxi agent does greedily, for explaining a run that does not learn.

    python tools/greedy_diagnostics.py CHECKPOINT [--episodes 300] [--length 10] [--seed 12345]

Prints one JSON object: the share of each action over the greedy episodes, the share of
episodes that reach the packet's cell, pick it up and deliver it, the share of moves that undo
the move before (left after right or right after left: cycling), the share of the track's cells
visited, and the training success over five stretches of the run (first 10%, 10-30%, 30-60%,
60-90%, last 10% of its episodes with a packet).
"""

import argparse
import json

import numpy as np

from hrl_from_scratch.agents.evaluate import evaluation_layouts, greedy_traces
from hrl_from_scratch.agents.trainer import Trainer
from hrl_from_scratch.envs.taxi_rules import LEFT, RIGHT

STRETCHES = ((0.0, 0.1), (0.1, 0.3), (0.3, 0.6), (0.6, 0.9), (0.9, 1.0))


def reversal_share(actions):
    moves = [a for a in actions if a in (LEFT, RIGHT)]
    back = sum(1 for a, b in zip(moves[:-1], moves[1:]) if a != b)
    return back / max(1, len(moves) - 1)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("checkpoint")
    p.add_argument("--episodes", type=int, default=300)
    p.add_argument("--length", type=int, default=10)
    p.add_argument("--seed", type=int, default=12345)
    args = p.parse_args(argv)
    tr = Trainer.load(args.checkpoint)
    layouts = evaluation_layouts(args.length, args.episodes, args.seed)
    traces, _ = greedy_traces(tr.agent, tr.predictor, tr.config, layouts)
    acts = np.concatenate([t.actions for t in traces])
    success = np.array(tr.history["success"], float)
    n = len(success)
    out = {
        "action_share_left_right_pick_drop": np.round(np.bincount(acts, minlength=4)
                                                      / len(acts), 3).tolist(),
        "reached_packet": float(np.mean([np.any(t.positions == t.layout.packet)
                                         for t in traces])),
        "picked": float(np.mean([t.has_packet.any() or t.success for t in traces])),
        "delivered": float(np.mean([t.success for t in traces])),
        "move_reversal_share": round(float(np.mean([reversal_share(t.actions)
                                                    for t in traces])), 3),
        "cells_visited_share": round(float(np.mean([len(np.unique(t.positions))
                                                    / t.layout.length for t in traces])), 3),
        "training_success_by_stretch": [round(float(success[int(n * a):int(n * b)].mean()), 3)
                                        for a, b in STRETCHES] if n else None,
    }
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
