"""Where a taxi agent's greedy steps exceed the scripted policy's: its first move after the pick.

    python tools/after_pickup.py CHECKPOINT|pretrained:taxi_agent [--episodes 1000] [--length 10]
        [--seed 12345] [--json FILE]

On the held-out evaluation episodes (the cart starts on the base), the step after the pick is the
one decision that sends the cart back to the base. The tool prints, for the episodes whose base
lies right of the pickup (the packet lay behind the base, found on the sweep back), the actor's
probability of moving right there, per base and packet cell; how well a linear read-out of the
network's features at that step tells "the base lies right" (balanced accuracy of a least-squares
classifier fitted on one half of the episodes and scored on the other, packets on the edge cell
left out because the edge bit alone tells it); and, when the checkpoint holds a replay store, the
shortest trajectory it recorded for each of those layouts. Last, the same episodes once more
with one move forced: right at the step after the pick, the greedy actor acting before and after,
to tell whether one exploratory move is enough to find the shorter way. A few seconds on one core.
"""

import argparse
import json
import sys
from collections import defaultdict

import numpy as np

from hrl_from_scratch.agents.evaluate import evaluation_layouts
from hrl_from_scratch.agents.rollout import collect
from hrl_from_scratch.agents.trainer import Trainer
from hrl_from_scratch.envs.taxi_rules import ACTION_NAMES, RIGHT, Layout


def load_trainer(spec):
    if spec.startswith("pretrained:"):
        from hrl_from_scratch.pretrained import load

        return load(spec.split(":", 1)[1]).model
    return Trainer.load(spec)


def greedy_rollout(trainer, layouts, follow=None):
    return collect(trainer.agent, trainer.config, layouts, np.random.default_rng(0),
                   greedy=True, follow=follow, record_q=True)


def after_pick_steps(trainer, layouts):
    """Per episode with a pick: (layout, index of the step after the pick, pi at that step,
    features there, cart cell there, greedy actions up to it, steps). Greedy actions, as in the
    evaluation."""
    ro, _, pi = greedy_rollout(trainer, layouts)
    rows = []
    for b, lay in enumerate(layouts):
        T = int(ro.steps[b])
        carrying = ro.oracle["carrying"][:T, b]
        if carrying.any():
            k = int(np.argmax(carrying))
            rows.append((lay, k, pi[k, b], ro.feats[k, b], int(ro.oracle["pos"][k, b]),
                         ro.actions[:k, b].astype(int), T))
    return rows


def forced_right(trainer, rows):
    """The greedy episodes again with the move after the pick forced to right: (mean steps
    greedy, mean steps forced, share of the forced episodes that deliver)."""
    if not rows:
        return None
    follow = [np.append(acts, RIGHT) for *_, acts, _ in rows]
    ro, _, _ = greedy_rollout(trainer, [r[0] for r in rows], follow)
    return (float(np.mean([r[-1] for r in rows])), float(np.mean(ro.steps)),
            float(np.mean(ro.delivered)))


def probe_accuracy(X, y):
    """Balanced accuracy on the second half of a least-squares linear classifier fitted on the
    first half (targets +-1, a bias column, a small ridge)."""
    half = len(y) // 2
    A = np.hstack([X, np.ones((len(X), 1))])
    t = np.where(y, 1.0, -1.0)
    w = np.linalg.solve(A[:half].T @ A[:half] + 1e-6 * np.eye(A.shape[1]), A[:half].T @ t[:half])
    guess, truth = A[half:] @ w > 0, y[half:]
    return float(np.mean([np.mean(guess[truth == c] == c) for c in (True, False)]))


def report(trainer, length, episodes, seed):
    rows = after_pick_steps(trainer, evaluation_layouts(length, episodes, seed))
    behind = defaultdict(list)
    for lay, _, pi, _, pos, _, _ in rows:
        if lay.base > pos:
            behind[(lay.base, lay.packet)].append(float(pi[RIGHT]))
    inner = [(f, lay.base > pos) for lay, _, _, f, pos, _, _ in rows if lay.packet != 0]
    y = np.array([b for _, b in inner])
    probe = (probe_accuracy(np.array([f for f, _ in inner]), y)
             if y.any() and not y.all() and len(y) >= 20 else None)
    store = {}
    for base, packet in sorted(behind):
        actions = trainer.store.get(Layout(length, base, base, packet))
        if actions is not None:
            store[f"{base},{packet}"] = "".join(ACTION_NAMES[a][0].upper() for a in actions)
    wrong = [r for r in rows if r[0].base > r[4] and r[2][RIGHT] < 0.5]
    forced = forced_right(trainer, wrong)
    return {
        "forced_right": None if forced is None else {
            "episodes": len(wrong), "greedy_steps": forced[0], "forced_steps": forced[1],
            "forced_delivered": forced[2]},
        "behind_base": [{"base": b, "packet": p, "episodes": len(v),
                         "pi_right": round(float(np.mean(v)), 4)}
                        for (b, p), v in sorted(behind.items())],
        "probe_episodes": len(y), "probe_base_right": int(y.sum()),
        "probe_balanced_accuracy": probe, "store": store,
    }


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("checkpoint")
    p.add_argument("--episodes", type=int, default=1000)
    p.add_argument("--length", type=int, default=10)
    p.add_argument("--seed", type=int, default=12345)
    p.add_argument("--json")
    args = p.parse_args(argv)
    out = report(load_trainer(args.checkpoint), args.length, args.episodes, args.seed)
    print("episodes whose base lies right of the pickup: pi(right) at the step after the pick")
    print("| base | packet | episodes | pi(right) |\n|---|---|---|---|")
    for r in out["behind_base"]:
        print(f"| {r['base']} | {r['packet']} | {r['episodes']} | {r['pi_right']:.3f} |")
    acc = out["probe_balanced_accuracy"]
    print(f"\nlinear read-out of 'base lies right' from the features after the pick: balanced "
          f"accuracy {'n/a' if acc is None else f'{acc:.3f}'} "
          f"({out['probe_base_right']} of {out['probe_episodes']} episodes with the base right)")
    if out["store"]:
        print("\nthe replay store's shortest trajectory for those layouts (cart on the base):")
        for k, v in out["store"].items():
            print(f"  base,packet {k}: {v} ({len(v)} actions)")
    fr = out["forced_right"]
    if fr:
        print(f"\nthe {fr['episodes']} of them where the actor moves left: "
              f"{fr['greedy_steps']:.2f} steps greedy, {fr['forced_steps']:.2f} with one forced "
              f"move right after the pick "
              f"(delivered: {fr['forced_delivered']:.3f})")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(out, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
