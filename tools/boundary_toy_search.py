"""Seeds and options of the boundary toy (hrl_from_scratch/tasks/boundary_toy.py) from the shell:
train each seed, print where z^1 fires, precision, recall and F1 against the word ends, the loss.

    OMP_NUM_THREADS=1 python tools/boundary_toy_search.py --seeds 3
    OMP_NUM_THREADS=1 python tools/boundary_toy_search.py --seeds 3 --hidden 3   (a lone layer 1)
    OMP_NUM_THREADS=1 python tools/boundary_toy_search.py --recipe ends --seeds 3

--recipe ends starts from boundary_toy.ENDS_RECIPE; a flag given on the command line wins.
docs/experiments/boundary_toy_searches.md records the searches run with it.
"""

import argparse
import time

import numpy as np

from hrl_from_scratch.tasks import boundary_toy
from hrl_from_scratch.tasks.boundary_toy import ENDS_RECIPE, RULES, evaluate, firing_by_position


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--recipe", choices=("default", "ends"), default="default",
                        help="ends: ENDS_RECIPE's values as the defaults of the flags below")
    parser.add_argument("--seeds", type=int, default=3, help="how many seeds")
    parser.add_argument("--first-seed", type=int, default=0, help="seeds first..first+seeds-1")
    parser.add_argument("--updates", type=int, default=1500)
    parser.add_argument("--gating", default="discrete", choices=("soft", "discrete"))
    parser.add_argument("--updates-per-epoch", type=float, default=300,
                        help="updates per slope-schedule epoch")
    parser.add_argument("--z-penalty", type=float, default=0.05)
    parser.add_argument("--hidden", type=int, nargs="+", default=(3, 16),
                        help="layer sizes; one size: a lone LSTM layer (no indicator)")
    parser.add_argument("--readout-hidden", type=int, default=32,
                        help="tanh units of the readout (0: linear)")
    parser.add_argument("--penalty-warmup", type=int, default=0,
                        help="updates over which the firing cost ramps up linearly")
    parser.add_argument("--rule", default="sum", choices=RULES)
    parser.add_argument("--p-rule", type=float, default=0.8, help="probability the rule holds")
    parser.add_argument("--penalty-start", type=int, default=0,
                        help="no firing cost before this update")
    parser.add_argument("--no-top-down", action="store_true",
                        help="hold U_td at 0: layer 1 never hears layer 2")
    parser.add_argument("--lr", type=float, default=1e-2, help="Adam's learning rate")
    parser.add_argument("--lr-final", type=float, default=None,
                        help="decay the learning rate linearly to this over the run")
    if parser.parse_known_args(argv)[0].recipe == "ends":
        recipe = {k: v for k, v in ENDS_RECIPE.items() if k != "top_down"}
        parser.set_defaults(no_top_down=not ENDS_RECIPE["top_down"], **recipe)
    args = parser.parse_args(argv)
    toy = dict(rule=args.rule, p_rule=args.p_rule)
    f1s, losses, start = [], [], time.perf_counter()
    for seed in range(args.first_seed, args.first_seed + args.seeds):
        t0 = time.perf_counter()
        model, head, hist = boundary_toy.train(seed, args.updates, gating=args.gating,
                                  z_penalty=args.z_penalty, hidden_sizes=tuple(args.hidden),
                                  readout_hidden=args.readout_hidden,
                                  updates_per_epoch=args.updates_per_epoch,
                                  penalty_warmup=args.penalty_warmup,
                                  penalty_start=args.penalty_start,
                                  top_down=not args.no_top_down, lr=args.lr,
                                  lr_final=args.lr_final, progress=False, **toy)
        p, r, f1, loss = evaluate(model, head, hist["slope"], **toy)
        f1s.append(f1)
        losses.append(loss)
        if model.has_z(1):
            where = firing_by_position(model, hist["slope"], **toy)
            print(f"seed {seed}: z^1 fires at (first symbol, position): "
                  + ", ".join(f"{k} {v:.2f}" for k, v in where.items()))
        print(f"seed {seed}: eval loss {loss:.3f}  precision {p:.3f}  recall {r:.3f}  "
              f"F1 {f1:.3f}  firing rate {hist['rate'][-1]:.3f}  "
              f"({time.perf_counter() - t0:.0f} s)", flush=True)
    print(f"median over {args.seeds} seeds: F1 {np.median(f1s):.3f}, eval loss "
          f"{np.median(losses):.3f}; wall time {time.perf_counter() - start:.1f} s")
    return f1s




if __name__ == "__main__":
    main()
