"""The `hrl-from-scratch` command line (also `python -m hrl_from_scratch`).

    hrl-from-scratch gradcheck [--case NAME]   every registered gradient check, as one table
    hrl-from-scratch equations                 the index of Eqs. (1)-(13) and where they live
    hrl-from-scratch demo [--fast] [--out DIR] the main job: train the taxi agent with the
                                               curriculum, print Tables 3 and 5, write figures
    hrl-from-scratch train --length 6 [--max-length 15] --agents 8 --episodes N --seed S
                           --out DIR [--resume] [--arch m3lstm|lstm] [--preset default]
    hrl-from-scratch evaluate CHECKPOINT --length N --episodes M --seed S [--no-packet] [--json]
    hrl-from-scratch bench [--quick] [--out FILE.md] [--threads N]
                                               timings beside PyTorch, as markdown tables

Bad arguments print one line and exit 2 (argparse's convention); a failed check exits 1.
"""

import argparse
import json
import os
import sys


def _format_table(header, rows):
    widths = [max(len(str(r[i])) for r in [header, *rows]) for i in range(len(header))]
    line = "  ".join("{:<%d}" % w for w in widths)
    out = [line.format(*header), line.format(*("-" * w for w in widths))]
    out.extend(line.format(*map(str, r)) for r in rows)
    return "\n".join(out)


def cmd_gradcheck(args):
    from hrl_from_scratch.cases import load_all_cases
    from hrl_from_scratch.core.gradcheck import run_case

    names = load_all_cases()
    if args.case is not None and args.case not in names:
        print(f"error: --case: expected one of {names}, got {args.case!r}", file=sys.stderr)
        return 2
    rows, failed = [], 0
    for name in [args.case] if args.case else names:
        for r in run_case(name):
            failed += not r.passed
            rows.append((r.case, r.name, f"{r.max_rel_error:.2e}", f"{r.tol:.0e}",
                         "pass" if r.passed else "FAIL"))
    print(_format_table(("case", "parameter or input", "max rel error", "tol", "result"), rows))
    print(f"\n{len(rows) - failed} passed, {failed} failed")
    return 1 if failed else 0


def cmd_equations(args):
    from hrl_from_scratch.core.equations import EQUATIONS

    rows = [(f"({e.number})", e.statement, e.target or "-", e.status) for e in EQUATIONS]
    print(_format_table(("eq.", "statement", "where it lives", "status"), rows))
    return 0


def _fail(message):
    print(f"error: {message}", file=sys.stderr)
    return 2


def _check_common(args):
    """One clear line for the argument errors shared by train and evaluate (None if fine)."""
    if getattr(args, "length", 4) < 4:
        return f"--length: expected an integer >= 4 (the shortest track), got {args.length}"
    if getattr(args, "max_length", None) is not None and args.max_length < args.length:
        return f"--max-length: expected >= --length {args.length}, got {args.max_length}"
    if getattr(args, "agents", None) is not None and args.agents < 1:
        return f"--agents: expected an integer >= 1, got {args.agents}"
    if getattr(args, "episodes", 1) < 1:
        return f"--episodes: expected an integer >= 1, got {args.episodes}"
    if getattr(args, "seed", 0) < 0:
        return f"--seed: expected an integer >= 0, got {args.seed}"
    return None


def cmd_demo(args):
    from hrl_from_scratch.demo import run_demo

    out = args.out or os.path.join("runs", "demo-fast" if args.fast else "demo")
    run_demo(out, fast=args.fast, seed=args.seed, progress=not args.no_progress)
    return 0


def cmd_train(args):
    from hrl_from_scratch.agents.config import Config
    from hrl_from_scratch.agents.curriculum import Schedule
    from hrl_from_scratch.agents.trainer import Trainer, checkpoint_path
    from hrl_from_scratch.core.io import CheckpointError

    problem = _check_common(args)
    if problem:
        return _fail(problem)
    path = checkpoint_path(args.out)
    try:
        if args.resume:
            if not os.path.exists(path):
                return _fail(f"--resume: no checkpoint at {path!r} to resume from")
            trainer = Trainer.load(path)
        else:
            if args.schedule:
                schedule = Schedule.parse(args.schedule)
            elif args.max_length is None:
                schedule = Schedule.fixed(args.length)
            elif args.first_episodes:
                schedule = Schedule.curriculum(args.first_episodes, args.length, args.max_length)
            else:
                schedule = Schedule.fixed(args.length, args.max_length)
            overrides = {"arch": args.arch}
            if args.agents is not None:
                overrides["num_agents"] = args.agents
            if args.hidden:
                overrides["hidden_sizes"] = tuple(int(h) for h in args.hidden.split(","))
            elif args.arch == "lstm":
                overrides["hidden_sizes"] = (16,)
            if args.gating:
                overrides["gating"] = args.gating
            if args.set:
                for item in args.set:
                    key, _, value = item.partition("=")
                    overrides[key] = json.loads(value)
            trainer = Trainer(Config.preset(args.preset, **overrides), schedule, args.seed)
    except (ValueError, CheckpointError) as e:
        return _fail(str(e))
    print(f"training {trainer.config.arch} {trainer.config.hidden_sizes} on {trainer.schedule} "
          f"with {trainer.config.num_agents} agents, seed {trainer.seed}; checkpoint: {path}")
    trainer.train(args.episodes, out=args.out, progress=not args.no_progress)
    s, r = trainer.recent()
    print(f"done: {trainer.episodes} episodes, {trainer.updates} updates; last 200 episodes: "
          f"success {s:.3f}, length/oracle {r:.3f}; checkpoint: {path}")
    return 0


def cmd_evaluate(args):
    from hrl_from_scratch.agents.evaluate import evaluate_agent
    from hrl_from_scratch.agents.trainer import Trainer
    from hrl_from_scratch.core.io import CheckpointError

    problem = _check_common(args)
    if problem:
        return _fail(problem)
    try:
        tr = Trainer.load(args.checkpoint)
    except (CheckpointError, KeyError, ValueError) as e:
        return _fail(f"CHECKPOINT: cannot read {args.checkpoint!r}: {e}")
    report = evaluate_agent(tr.agent, tr.predictor, tr.config, args.length, args.episodes,
                            args.seed, no_packet=args.no_packet)
    if args.json:
        print(json.dumps(report))
        return 0
    for k, v in report.items():
        print(f"{k}: {json.dumps(v)}")
    return 0


def _nonneg_int(text):
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None


class _Parser(argparse.ArgumentParser):
    """argparse with a one-line error message (still exit code 2)."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message}\n")


def cmd_bench(args):
    from hrl_from_scratch.bench.timing import pin_numpy_threads

    if args.threads < 1:
        print(f"error: --threads: expected an integer >= 1, got {args.threads}", file=sys.stderr)
        return 2
    folder = os.path.dirname(os.path.abspath(args.out)) if args.out is not None else None
    if folder is not None and not (os.path.isdir(folder) and os.access(folder, os.W_OK)):
        print(f"error: --out: expected a file in an existing, writable folder, got {args.out!r}",
              file=sys.stderr)
        return 2
    pin_numpy_threads(args.threads)   # only effective before NumPy's first import: done here
    from hrl_from_scratch.bench.run import run_bench

    text = run_bench(quick=args.quick, threads=args.threads,
                     log=lambda msg: print(f"bench: {msg}", file=sys.stderr, flush=True))
    print(text)
    if args.out is not None:
        with open(args.out, "w") as f:
            f.write(text + "\n")
    return 0


def build_parser():
    from hrl_from_scratch.agents.config import PRESETS

    parser = _Parser(
        prog="hrl-from-scratch",
        description="NumPy networks of the hierarchical-RL dissertation: checks, demos, training.",
    )
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    p = sub.add_parser("gradcheck", help="run the numerical gradient checks")
    p.add_argument("--case", default=None, help="run only this registered case")
    p.set_defaults(func=cmd_gradcheck)
    p = sub.add_parser("equations", help="print the equation index")
    p.set_defaults(func=cmd_equations)
    p = sub.add_parser("demo", help="the main job: train the taxi agent, print Tables 3 and 5")
    p.add_argument("--fast", action="store_true", help="a short run (for tests)")
    p.add_argument("--out", default=None, help="output folder (default runs/demo)")
    p.add_argument("--seed", type=_nonneg_int, default=0)
    p.add_argument("--no-progress", action="store_true")
    p.set_defaults(func=cmd_demo)
    p = sub.add_parser("train", help="train a taxi actor-critic (Algorithm 1)")
    p.add_argument("--length", type=_nonneg_int, default=6)
    p.add_argument("--max-length", type=_nonneg_int, default=None,
                   help="random lengths length..max-length (after --first-episodes on length)")
    p.add_argument("--first-episodes", type=_nonneg_int, default=0,
                   help="curriculum: episodes on --length before random lengths")
    p.add_argument("--schedule", default=None, help="e.g. '6:16000,6-15' (overrides lengths)")
    p.add_argument("--agents", type=_nonneg_int, default=None,
                   help="parallel agents (default: the preset's, 32 for 'default')")
    p.add_argument("--episodes", type=_nonneg_int, default=20_000,
                   help="total episodes (all agents), counted from the start of the run")
    p.add_argument("--seed", type=_nonneg_int, default=0)
    p.add_argument("--out", required=True, help="folder for checkpoint.npz")
    p.add_argument("--resume", action="store_true", help="continue from DIR/checkpoint.npz")
    p.add_argument("--arch", choices=("m3lstm", "lstm"), default="m3lstm")
    p.add_argument("--preset", choices=tuple(PRESETS), default="default")
    p.add_argument("--hidden", default=None, help="hidden sizes, e.g. '8,8' or '16'")
    p.add_argument("--gating", choices=("soft", "discrete"), default=None)
    p.add_argument("--set", action="append", default=None, metavar="KEY=JSON",
                   help="override any Config field, e.g. --set entropy_coef=0.02")
    p.add_argument("--no-progress", action="store_true")
    p.set_defaults(func=cmd_train)
    p = sub.add_parser("evaluate", help="greedy evaluation of a checkpoint on fresh episodes")
    p.add_argument("checkpoint")
    p.add_argument("--length", type=_nonneg_int, default=10)
    p.add_argument("--episodes", type=_nonneg_int, default=1000)
    p.add_argument("--seed", type=_nonneg_int, default=1)
    p.add_argument("--no-packet", action="store_true", help="episodes without a packet")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_evaluate)
    p = sub.add_parser("bench", help="time forward+backward passes beside PyTorch (markdown)")
    p.add_argument("--quick", action="store_true", help="fewer repeats (under two minutes)")
    p.add_argument("--out", default=None, metavar="FILE.md", help="also write the tables here")
    p.add_argument("--threads", type=int, default=1, help="threads for NumPy and torch (1)")
    p.set_defaults(func=cmd_bench)
    return parser


def main(argv=None):
    args = build_parser().parse_args(argv)
    return args.func(args)


if __name__ == "__main__":
    raise SystemExit(main())
