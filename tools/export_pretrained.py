"""Train and ship the pretrained checkpoints of hrl_from_scratch/pretrained/ (one command each).

    OMP_NUM_THREADS=1 python tools/export_pretrained.py NAME [NAME ...]    (or `all`, `--list`)
    python tools/export_pretrained.py taxi_agent --from-checkpoint runs/demo/checkpoint.npz
        (the agent of a finished `hrl-from-scratch demo --out runs/demo`, without training again)

Each NAME runs the training the README states for it, measures the stated numbers on the
trained model (pretrained/checks.py), and writes pretrained/data/NAME.npz and NAME.json only if
every statement holds (--force writes it anyway and says which fail). The statements below are
the README's numbers for each model, not something this run computes: a model that no longer
gives them is refused, and tests/test_pretrained.py re-checks the shipped files.

taxi_agent_length6 and taxi_transfer come from one run of the transferred arm of the transfer
experiment (agents/transfer.py, seed 0, the budgets of tools/transfer_experiment.py); exporting
either writes both. taxi_scratch is its from-scratch arm (an independent Trainer, so it runs on
its own). taxi_flat_lstm is notebook 07's flat baseline: the demo's training with one LSTM
layer of 15 units.
"""

import argparse
import os
import sys
import time

import numpy as np

from hrl_from_scratch.pretrained import checks, kinds, store

TRANSFER = ("taxi_agent_length6", "taxi_transfer")


def _timed(fn):
    wall, cpu = time.perf_counter(), time.process_time()
    out = fn()
    return out, {"wall_seconds": round(time.perf_counter() - wall, 1),
                 "cpu_seconds": round(time.process_time() - cpu, 1)}


# ------------------------------------------------------------------ the taxi agents
def _demo_recipe():
    from hrl_from_scratch.agents.config import Config
    from hrl_from_scratch.agents.curriculum import Schedule
    from hrl_from_scratch.demo import FULL
    return Config.preset("default"), Schedule.curriculum(FULL["first"], 6, 15), FULL


def taxi_agent(checkpoint=None):
    """The demo's run: `hrl-from-scratch demo` (Config.preset("default"), 16,000 episodes on
    length 6 then lengths 6-15 to 72,000, training seed 0). checkpoint: a finished demo's
    checkpoint.npz (runs/demo/checkpoint.npz) to export instead of training again; it must be
    that run (same config, schedule, seed and episodes)."""
    from hrl_from_scratch.agents.trainer import Trainer
    config, schedule, budget = _demo_recipe()
    if checkpoint is None:
        tr, t = _timed(lambda: Trainer(config, schedule, seed=0).train(budget["total"],
                                                                      progress=False))
        made = {"command": "hrl-from-scratch demo", **t}
    else:
        tr = Trainer.load(checkpoint)
        got = (tr.config.to_dict(), tr.schedule.to_text(), tr.seed, tr.episodes)
        want = (config.to_dict(), schedule.to_text(), 0, budget["total"])
        if got != want:
            raise ValueError(f"--from-checkpoint: {checkpoint!r} is not the demo's run (config, "
                             f"schedule, seed, episodes differ: got {got[1:]}, expected "
                             f"{want[1:]}, configs equal: {got[0] == want[0]})")
        made = {"command": "hrl-from-scratch demo", "wall_seconds": None,
                "from_checkpoint": os.path.basename(os.fspath(checkpoint))}
    info = {**made, "seed": 0, "eval_lengths": [10], "eval_episodes": 1000,
            "eval_seed": checks.EVAL_SEED, "first_episodes": budget["first"],
            "stated": {"success_L10": ["==", 1.0], "steps_ratio_L10": ["~", 1.0185, 0.0005],
                       "best_f1_L10": ["~", 1.0, 0.0005]}}
    return {"taxi_agent": (*kinds.pack_trainer(tr), tr.history, info)}


def taxi_flat_lstm():
    """Notebook 07's flat baseline: the demo's recipe and curriculum (seed 0, 72,000 episodes)
    with one LSTM layer of 15 units in place of the 2 x 8 M3LSTM."""
    from hrl_from_scratch.agents.trainer import Trainer
    config, schedule, budget = _demo_recipe()
    config = config.replace(arch="lstm", hidden_sizes=(15,))
    tr, t = _timed(lambda: Trainer(config, schedule, seed=0).train(budget["total"],
                                                                  progress=False))
    info = {"command": ("hrl-from-scratch train --arch lstm --hidden 15 --schedule "
                        "6:16000,6-15 --episodes 72000 --seed 0"), **t, "seed": 0,
            "eval_lengths": [10], "eval_episodes": 1000, "eval_seed": checks.EVAL_SEED,
            "first_episodes": budget["first"],
            "stated": {"success_L10": ["==", 1.0], "steps_ratio_L10": ["<=", 1.05]}}
    return {"taxi_flat_lstm": (*kinds.pack_trainer(tr), tr.history, info)}


def _transfer_common(first_budget, budget, seed):
    return {"command": (f"python tools/transfer_experiment.py --preset default --seeds {seed} "
                        f"--first-budget {first_budget} --budget {budget}"),
            "seed": seed, "eval_episodes": 1000, "eval_seed": checks.EVAL_SEED}


def taxi_transfer_run(first_budget=40_000, budget=60_000, seed=0):
    """The transferred arm of agents/transfer.transfer_experiment (the same calls in the same
    order), with the length-6 model kept at the switch."""
    from hrl_from_scratch.agents.config import Config
    from hrl_from_scratch.agents.curriculum import Schedule
    from hrl_from_scratch.agents.trainer import Trainer
    from hrl_from_scratch.agents.transfer import episodes_to_success
    wall = time.perf_counter()
    moved = Trainer(Config.preset("default"), Schedule.fixed(6), seed)
    first = episodes_to_success(moved, first_budget)
    switch = moved.episodes
    parts, cfg = kinds.pack_trainer(moved)
    parts = {p: {k: v.copy() for k, v in d.items()} for p, d in parts.items()}
    hist6 = {k: list(v) for k, v in moved.history.items()}
    t6 = round(time.perf_counter() - wall, 1)
    moved.schedule = Schedule.fixed(6, 15)
    transferred = episodes_to_success(moved, budget)
    common = {**_transfer_common(first_budget, budget, seed), "first_phase": first,
              "switch": switch, "transferred": transferred}
    # the transfer experiment's rule: 95% training success over the last 400 episodes
    reached = {"training_success_at_switch": [">=", 0.95]}
    return {
        "taxi_agent_length6": (parts, cfg, hist6, {
            **common, "wall_seconds": t6, "eval_lengths": [6],
            "stated": {**reached, "success_L6": [">=", 0.95]}}),
        "taxi_transfer": (*kinds.pack_trainer(moved), moved.history, {
            **common, "wall_seconds": round(time.perf_counter() - wall, 1),
            "eval_lengths": [10, 15], "reached_target": transferred is not None,
            "stated": {**reached, "training_success_at_end": [">=", 0.95],
                       "success_L10": [">=", 0.95], "success_L15": [">=", 0.95]}
            if transferred is not None else reached})}


def taxi_scratch(first_budget=40_000, budget=60_000, seed=0):
    """The from-scratch arm of the transfer experiment: lengths 6-15 from the start, until 95%
    training success or the budget. Its Trainer is independent of the transferred arm's (own
    generators), so running it apart gives the same run."""
    from hrl_from_scratch.agents.config import Config
    from hrl_from_scratch.agents.curriculum import Schedule
    from hrl_from_scratch.agents.trainer import Trainer
    from hrl_from_scratch.agents.transfer import episodes_to_success
    wall = time.perf_counter()
    scratch = Trainer(Config.preset("default"), Schedule.fixed(6, 15), seed)
    from_scratch = episodes_to_success(scratch, budget)
    reached = from_scratch is not None
    info = {**_transfer_common(first_budget, budget, seed), "scratch": from_scratch,
            "wall_seconds": round(time.perf_counter() - wall, 1), "eval_lengths": [10],
            "reached_target": reached,
            "stated": {"training_success_at_end": [">=", 0.95], "success_L10": [">=", 0.95]}
            if reached else {}}
    return {"taxi_scratch": (*kinds.pack_trainer(scratch), scratch.history, info)}


# ------------------------------------------------------------------ the CRBM stack
def crbm_stack():
    """tools/rbm_targets.py's stack: StackConfig(), 20 expert traces per length 4..10, seed 0."""
    from hrl_from_scratch.envs.cart_delivery import expert_traces
    from hrl_from_scratch.rbm.stack import CRBMStack, StackConfig

    def run():
        rng = np.random.default_rng(0)
        stack = CRBMStack(rng, StackConfig())
        return stack, stack.fit(expert_traces(range(4, 11), 20, rng), rng, progress=False)
    (stack, records), t = _timed(run)
    history = {f"level{l + 1}_free_energy": [r["free_energy"] for r in rec]
               for l, rec in enumerate(records)}
    info = {"command": "python tools/rbm_targets.py", "seed": 0, **t, "stated": {
        "closed_loop_train": ["==", 1.0], "closed_loop_L20": ["==", 1.0],
        "label2": ["==", 1.0], "label3": ["==", 1.0], "reward_auc": ["~", 1.0, 0.0005],
        "obs_bits": ["~", 0.918, 0.0005]}}
    return {"crbm_stack": (*kinds.pack_stack(stack), history, info)}


# ------------------------------------------------------------------ the modulo counters
def modulo_counter(variant, K=8):
    """tools/lstm_targets.py's counter: train_counter(variant, K, seed 0, target_settings)."""
    from hrl_from_scratch.tasks.modulo_counter import target_settings, train_counter
    cfg = target_settings(variant, K)
    model, hist, timing = train_counter(variant, K, seed=0, progress=False, **cfg)
    history = {k: hist[k] for k in ("step", "loss", "eval_step", "eval", "stage_start")}
    history["lengths"] = list(hist["lengths"])
    info = {"command": f"python tools/lstm_targets.py --only {variant}", "seed": 0,
            "wall_seconds": round(timing["wall"], 1), "cpu_seconds": round(timing["cpu"], 1),
            "K": K, "variant": variant, "updates": len(hist["step"]),
            "stated": {"accuracy": ["==", 1.0], "rollover_accuracy": ["==", 1.0]}}
    name = "modulo_counter" if variant == "literal" else "modulo_counter_memory"
    return {name: (*kinds.pack_counter(model, K, variant, cfg["hidden_size"]), history, info)}


# ------------------------------------------------------------------ the boundary toy
def boundary_toy(name):
    """Notebook 05's runs: the default recipe (discrete, soft, a lone 3-unit layer) on seed 0,
    and ENDS_RECIPE on seed 10."""
    from hrl_from_scratch.tasks import boundary_toy as toy_mod
    kw, toy, stated = {
        "boundary_toy": ({"seed": 0}, {}, {"f1": ["~", 0.554, 0.0005], "loss": ["<=", 0.28]}),
        "boundary_toy_soft": ({"seed": 0, "gating": "soft"}, {}, {"loss": ["<=", 0.28]}),
        # the README: the 2-layer models' next-symbol losses are 0.21-0.28 (seeds 0-2), the lone
        # 3-unit layer's above them
        "boundary_toy_lstm": ({"seed": 0, "hidden_sizes": (3,)}, {}, {"loss": [">=", 0.28]}),
        "boundary_toy_ends": ({"seed": 10, **toy_mod.ENDS_RECIPE},
                              {k: toy_mod.ENDS_RECIPE[k] for k in ("rule", "p_rule")},
                              {"f1": ["~", 0.816, 0.0005]}),
    }[name]
    (model, head, hist), t = _timed(lambda: toy_mod.train(progress=False, **kw))
    args = " ".join(f"{k}={v!r}" for k, v in kw.items())
    info = {"command": f"boundary_toy.train({args})", "seed": kw["seed"], **t, "toy": toy,
            "slope": float(hist["slope"]), "stated": stated,
            "train_kwargs": {k: list(v) if isinstance(v, tuple) else v for k, v in kw.items()}}
    if name == "boundary_toy":
        info["command"] = "python tools/m3lstm_targets.py 0"
    if name == "boundary_toy_ends":
        info["command"] = "python tools/m3lstm_targets.py --recipe ends 10"
    history = {"loss": hist["loss"], "rate": hist["rate"]}
    return {name: (*kinds.pack_boundary(model, head, hist["slope"]), history, info)}


RECIPES = {
    "taxi_agent": taxi_agent,
    **{n: taxi_transfer_run for n in TRANSFER},
    "taxi_scratch": taxi_scratch,
    "taxi_flat_lstm": taxi_flat_lstm,
    "crbm_stack": crbm_stack,
    "modulo_counter": lambda: modulo_counter("literal"),
    "modulo_counter_memory": lambda: modulo_counter("memory"),
    **{n: (lambda n=n: boundary_toy(n)) for n in ("boundary_toy", "boundary_toy_soft",
                                                  "boundary_toy_lstm", "boundary_toy_ends")},
}


def export(name, folder=None, force=False, checkpoint=None):
    """Run NAME's recipe, check its statements, write its files; returns the failures."""
    from hrl_from_scratch.pretrained import Pretrained
    bad_all = []
    made = RECIPES[name](checkpoint) if checkpoint is not None else RECIPES[name]()
    for out_name, (parts, config, history, info) in made.items():
        info = {"name": out_name, "kind": config["kind"], **info}
        # "command" makes this file; "training_command" is the README's command for the training
        info["training_command"] = info.pop("command")
        info["command"] = f"python tools/export_pretrained.py {out_name}"
        obj = kinds.UNPACK[config["kind"]](parts, config, _arrays(history))
        extra = {}
        if config["kind"] == "boundary_toy":
            obj, extra["head"] = obj
        pre = Pretrained(out_name, obj, _arrays(history), info, extra)
        measured = checks.measure(out_name, pre)
        info["measured_at_export"] = measured
        bad = checks.failures(measured, info["stated"])
        print(f"{out_name}: {info.get('wall_seconds')} s of training; measured {measured}")
        for line in bad:
            print(f"  statement fails: {line}")
        if bad and not force:
            print(f"  {out_name} not written (--force writes it anyway)")
        else:
            npz, _ = store.write(out_name, parts, config, history, info, folder)
            print(f"  wrote {npz} ({os.path.getsize(npz) / 1024:.0f} kB)")
        bad_all += [f"{out_name}: {b}" for b in bad]
    return bad_all


def _arrays(history):
    return {k: store.compact(v) for k, v in history.items()}


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("names", nargs="*", help=f"one or more of {sorted(RECIPES)}, or all")
    p.add_argument("--list", action="store_true", help="list the names and exit")
    p.add_argument("--force", action="store_true", help="write even if a statement fails")
    p.add_argument("--out", default=None, help="folder to write to (default: the package's)")
    p.add_argument("--from-checkpoint", default=None, metavar="PATH",
                   help="taxi_agent only: export a finished `hrl-from-scratch demo` run's "
                        "checkpoint.npz instead of training again")
    args = p.parse_args(argv)
    if args.from_checkpoint is not None and args.names != ["taxi_agent"]:
        p.error("--from-checkpoint: expected the single NAME taxi_agent, got "
                f"{' '.join(args.names) or 'none'}")
    if args.list or not args.names:
        print("\n".join(sorted(RECIPES)))
        return 0
    todo = []
    for n in args.names:
        group = sorted(RECIPES) if n == "all" else [n]
        for g in group:
            if g not in RECIPES:
                p.error(f"NAME: expected one of {sorted(RECIPES)} or all, got {g!r}")
            if g in TRANSFER and any(t in todo for t in TRANSFER):
                continue  # one transfer run writes all three
            if g not in todo:
                todo.append(g)
    bad = []
    for n in todo:
        bad += export(n, args.out, args.force, args.from_checkpoint)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
