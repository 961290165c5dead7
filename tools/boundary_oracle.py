"""Which firing pattern of z^1 does the boundary toy reward, and what does the straight-through
gradient say there? (docs/experiments/straight_through_oracle.md records its output)

1. Fixed patterns. The M3LSTM and readout of hrl_from_scratch.tasks.boundary_toy are trained
   with z^1 GIVEN (z_given of M3LSTM.forward: the indicator's weights play no part) by a fixed
   pattern of the true word ends: the ends themselves (shift 0), one step early (-1), one step
   late (+1), every step ("all") or never ("none"). The next-symbol loss each reaches on fresh
   sequences says which pattern the toy rewards, before any question of how the indicator
   would learn it. The firing cost is not in these losses: add z_penalty times the firing rate
   (about 0.29 for the ends and their shifts, 1 for "all") to compare with train's objective.
2. The straight-through view. At the end of the shift-0 training (and of the "all" one),
   dL/dz_t^1 (backward's gradient of z_given, times T B so that it reads against the per-step
   cost z_penalty) by the word's first symbol and the position in the word. A discrete
   indicator trained by the straight-through rule moves along -dL/dz (times the hard sigmoid's
   slope): where this is positive at an end, the estimator pushes the indicator off the end
   even though switching it off costs loss (compare the "none" row).

3. Switching firings off (--switch-off). A model trained by the estimator itself (ATTRACTOR:
   the fresh toy at a low firing cost, where every seed settles on the ends plus the words'
   first symbols), at its own z^1 pattern: for each (first symbol, position) class that fires,
   the true change of the loss when all its firings are switched off (z^1 given), against the
   straight-through first-order prediction of that change, -sum dL/dz over those steps, and
   the firing cost that switching them off would save (tasks/boundary_switch_off.py; notebook
   05 runs the same measurement on its own model).

Two designs: the toy's default (top-down term on, tanh readout of [h^1; h^2]) and the one with
U_td held at 0 and a linear readout (train's top_down=False, readout_hidden=0).

    OMP_NUM_THREADS=1 python tools/boundary_oracle.py            (seeds 10 11 12, both designs)
    OMP_NUM_THREADS=1 python tools/boundary_oracle.py --design no-top-down
    OMP_NUM_THREADS=1 python tools/boundary_oracle.py --seeds 10 --updates 300
    OMP_NUM_THREADS=1 python tools/boundary_oracle.py --design no-top-down --p-rule 1 --seeds 10 11
    OMP_NUM_THREADS=1 python tools/boundary_oracle.py --design no-top-down --rule fresh --p-rule 1 \
        --seeds 10 11
    OMP_NUM_THREADS=1 python tools/boundary_oracle.py --switch-off --seeds 10 12
"""

import argparse
import time

import numpy as np

from hrl_from_scratch.core.optim import Adam, clip_by_global_norm
from hrl_from_scratch.rnn.m3lstm import M3LSTM
from hrl_from_scratch.tasks import boundary_toy as bt
from hrl_from_scratch.tasks.boundary_switch_off import loss_and_backward, switch_off_view

PATTERNS = ("0", "-1", "+1", "all", "none")
DESIGNS = {"default": dict(top_down=True, readout_hidden=32),          # top-down, tanh readout
           "no-top-down": dict(top_down=False, readout_hidden=0)}     # U_td = 0, linear readout
ATTRACTOR = dict(rule="fresh", p_rule=1.0, top_down=False, readout_hidden=0, updates=6000,
                 lr=3e-3, z_penalty=0.03, penalty_start=500, updates_per_epoch=1000)


def pattern(ends, shift):
    """z^1 (T, B) from the true ends (T, B): the ends moved by int(shift) steps (-1: one step
    early, +1: one step late, cut at the sequence's edges), or "all" / "none"."""
    ends = np.asarray(ends, dtype=float)
    if shift in ("all", "none"):
        return np.full_like(ends, 1.0 if shift == "all" else 0.0)
    k, z = int(shift), np.zeros_like(ends)
    if k >= 0:
        z[k:] = ends[:len(ends) - k]
    else:
        z[:k] = ends[-k:]
    return z


def train_given(seed, shift, top_down=True, readout_hidden=32, updates=1500, batch=32, T=40,
                lr=1e-2, clip=1.0, p_rule=0.8, rule="sum"):
    """boundary_toy.train's model, readout and optimiser, trained with z^1 = pattern(ends)."""
    rng = np.random.default_rng(seed)
    V = bt.vocab_of(rule)
    model = M3LSTM(V, (3, 16), rng, gating="discrete", top_indicator=False)
    td_keys = [] if top_down else bt.without_top_down(model)
    head = bt.Readout(sum(model.hidden_sizes), V, rng, readout_hidden)
    opt = Adam({**model.params, **head.params}, lr=lr)
    for _ in range(updates):
        data = bt.make_batch(rng, batch, T, rule=rule, p_rule=p_rule)
        _, grads, _ = loss_and_backward(model, head, data, pattern(data.ends, shift))
        for k in td_keys:
            grads[k][...] = 0.0
        opt.step(clip_by_global_norm(grads, clip)[0])
    return model, head


def print_switch_off(seeds):
    """--switch-off: train ATTRACTOR per seed with boundary_toy.train, print switch_off_view."""
    toy = {k: ATTRACTOR[k] for k in ("rule", "p_rule")}
    data = bt.make_batch(np.random.default_rng(123), 64, 60, **toy)
    ends = {(w[0], len(w) - 1) for w in bt.words_of(toy["rule"])}
    for seed in seeds:
        t0 = time.perf_counter()
        model, head, _ = bt.train(seed, progress=False, **ATTRACTOR)
        print(f"seed {seed} ({time.perf_counter() - t0:.0f} s), switching a class of firings "
              "off: fired, true loss change, straight-through prediction, cost saved")
        for key, (fired, true, first, saved) in switch_off_view(
                model, head, data, ATTRACTOR["z_penalty"]).items():
            print(f"  {key}{'*' if key in ends else ' '} {fired:.2f}  {true:+.4f}  {first:+.4f}  "
                  f"{saved:.4f}", flush=True)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=(10, 11, 12))
    parser.add_argument("--updates", type=int, default=1500)
    parser.add_argument("--design", choices=tuple(DESIGNS), nargs="+", default=tuple(DESIGNS))
    parser.add_argument("--p-rule", type=float, default=0.8, help="probability the rule holds")
    parser.add_argument("--rule", default="sum", choices=bt.RULES)
    parser.add_argument("--switch-off", action="store_true",
                        help="part 3 only: switching firings off at a trained model's pattern")
    args = parser.parse_args(argv)
    if args.switch_off:
        return print_switch_off(args.seeds)
    toy = dict(rule=args.rule, p_rule=args.p_rule)
    data = bt.make_batch(np.random.default_rng(123), 64, 60, **toy)  # evaluate's sequences
    for name in args.design:
        design = DESIGNS[name]
        for shift in PATTERNS:
            t0, losses = time.perf_counter(), []
            for seed in args.seeds:
                model, head = train_given(seed, shift, updates=args.updates,
                                          **toy, **design)
                loss, _, dz = loss_and_backward(model, head, data, pattern(data.ends, shift))
                losses.append(loss)
                if shift in ("0", "all"):
                    view = bt.mean_by_position(dz * dz.size, data)
                    print(f"{name}, seed {seed}, z^1 = {shift}: dL/dz x T B by (first symbol, "
                          "position): " + ", ".join(f"{k} {v:+.3f}" for k, v in view.items()))
            print(f"{name}, z^1 = ends shifted {shift}: loss per seed {np.round(losses, 3)} "
                  f"({time.perf_counter() - t0:.0f} s)", flush=True)


if __name__ == "__main__":
    main()
