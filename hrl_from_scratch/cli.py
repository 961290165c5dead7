"""The `hrl-from-scratch` command line (also `python -m hrl_from_scratch`).

    hrl-from-scratch gradcheck [--case NAME] [--verbose] [--list]
                                               every registered gradient check, one line a case
    hrl-from-scratch equations                 the index of Eqs. (1)-(13) and Algorithm 1
    hrl-from-scratch demo [--fast] [--out DIR] the main job: train the taxi agent with the
                                               curriculum, print Tables 3 and 5, write figures
    hrl-from-scratch train --length 6 [--max-length 15] --agents 8 --episodes N --seed S
                           --out DIR [--resume] [--arch m3lstm|lstm] [--preset default]
    hrl-from-scratch evaluate CHECKPOINT --length N --episodes M --seed S [--no-packet] [--json]
    hrl-from-scratch bench [--quick] [--out FILE.md] [--threads N]
                                               timings beside PyTorch, as markdown tables
                                               (from a checkout: the repository's benchmarks/)

demo, train and evaluate run with N BLAS threads: --threads N, else $HRL_THREADS, else 1
(core/threads.py).

Every argument is checked before any work starts (cli_checks.py): a bad one prints one line
naming the flag, the value and what is expected, and exits 2 (argparse's convention); a failed
gradient check exits 1.
"""

import argparse
import json
import os
import sys
import time

from hrl_from_scratch.cli_checks import (
    MAX_AGENTS,
    MAX_EPISODES,
    MAX_EVAL_EPISODES,
    ArgumentError,
    check_checkpoint_file,
    check_length,
    check_out_folder,
    check_range,
    int_flag,
    parse_hidden,
    parse_schedule,
    parse_set,
    whole_batches,
)
from hrl_from_scratch.cli_tables import case_rows, case_summary, evaluation_text, format_table
from hrl_from_scratch.core.threads import DEFAULT_THREADS, ENV_VAR, blas_threads, thread_count

SEED_MAX = 2**63 - 1


def cmd_gradcheck(args):
    from hrl_from_scratch.cases import load_all_cases
    from hrl_from_scratch.core.gradcheck import (
        TOL_BPTT,
        TOL_STEP,
        case_module,
        closest_cases,
        run_case,
    )

    names = load_all_cases()
    if args.list:
        print(format_table(("case", "module"), [(n, case_module(n).rsplit(".", 1)[-1])
                                                for n in names]))
        return 0
    if args.case is not None and args.case not in names:
        close = closest_cases(args.case)
        hint = f"the closest are {', '.join(close)}" if close else "no name is close"
        return _fail(f"--case: no case named {args.case!r}; {hint} (--list shows all "
                     f"{len(names)})")
    todo = [args.case] if args.case else names
    width = max(len(n) for n in todo)
    failed_cases, rows = 0, 0
    for k, name in enumerate(todo, 1):
        print(f"[{k:>{len(str(len(todo)))}}/{len(todo)}] {name:<{width}}  ", end="", flush=True)
        t0 = time.perf_counter()
        results = run_case(name)
        bad = any(not r.passed for r in results)
        failed_cases += bad
        rows += len(results)
        print(f"{case_summary(results)}  ({time.perf_counter() - t0:.1f} s)", flush=True)
        if args.verbose or bad:
            print("    " + case_rows(results).replace("\n", "\n    "), flush=True)
    print(f"\n{len(todo)} cases, {rows} checks: {len(todo) - failed_cases} cases passed, "
          f"{failed_cases} failed.\nEach check compares the analytic gradient of one parameter "
          f"or input with central differences; its number is the worst entry's relative error "
          f"|a - n| / (|a| + |n|),\nheld to {TOL_STEP:.0e} for one step and {TOL_BPTT:.0e} "
          f"through time or stacked layers.")
    return 1 if failed_cases else 0


def cmd_equations(args):
    from hrl_from_scratch.core.equations import ALGORITHM_1, EQUATIONS

    rows = [(f"({e.number})", e.statement, e.target or "-", e.status) for e in EQUATIONS]
    print(format_table(("eq.", "statement", "where it lives", "status"), rows))
    for e in EQUATIONS:
        if e.reading:
            print(f"\n({e.number}) read as: {e.reading}")
    print("\nAlgorithm 1 (the taxi actor-critic), line by line")
    print(format_table(("line", "statement", "where it lives"),
                       [(a.line, a.statement, a.target) for a in ALGORITHM_1]))
    return 0


def _fail(message):
    print(f"error: {message}", file=sys.stderr)
    return 2


def _check_common(args):
    """The ranges shared by train and evaluate; ArgumentError naming the flag."""
    check_length("--length", getattr(args, "length", None))
    if getattr(args, "max_length", None) is not None:
        check_length("--max-length", args.max_length)
        if args.max_length < args.length:
            raise ArgumentError(f"--max-length: expected >= --length {args.length}, got "
                                f"{args.max_length}")
    check_range("--agents", getattr(args, "agents", None), 1, MAX_AGENTS)
    check_range("--seed", getattr(args, "seed", None), 0, SEED_MAX)


def cmd_demo(args):
    from hrl_from_scratch.demo import run_demo

    out = args.out or os.path.join("runs", "demo-fast" if args.fast else "demo")
    try:
        check_range("--seed", args.seed, 0, SEED_MAX)
        if os.path.exists(out) and not os.path.isdir(out):
            raise ArgumentError(f"--out: expected a folder, got {out!r}, which is a file")
    except ArgumentError as e:
        return _fail(str(e))
    run_demo(out, fast=args.fast, seed=args.seed, progress=not args.no_progress)
    return 0


def _train_setup(args):
    """Every check of `train`, then the Trainer (fresh or resumed) and the episode target.
    The trainer's modules are imported after the checks, so that a mistake is reported fast."""
    _check_common(args)
    check_range("--episodes", args.episodes, 1, MAX_EPISODES)
    check_range("--first-episodes", args.first_episodes, 0, MAX_EPISODES)
    if args.first_episodes and args.max_length is None:
        raise ArgumentError(f"--first-episodes: only used with --max-length (episodes on "
                            f"--length before random lengths), got {args.first_episodes} "
                            f"without it")
    path = check_out_folder("--out", args.out, args.resume)
    if args.resume:
        from hrl_from_scratch.agents.trainer import Trainer
        from hrl_from_scratch.core.io import CheckpointError

        try:
            trainer = Trainer.load(path)
        except CheckpointError as e:
            raise ArgumentError(f"--resume: {e}") from None
        if args.episodes <= trainer.episodes:
            raise ArgumentError(f"--episodes: counted from the start of the run, and {path!r} "
                                f"has run {trainer.episodes}; expected more than that, got "
                                f"{args.episodes}")
        return trainer, path
    from hrl_from_scratch.agents.config import Config
    from hrl_from_scratch.agents.curriculum import Schedule

    if args.schedule:
        schedule = parse_schedule(args.schedule)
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
        overrides["hidden_sizes"] = parse_hidden(args.hidden, args.arch)
    elif args.arch == "lstm":
        overrides["hidden_sizes"] = (16,)
    if args.gating:
        overrides["gating"] = args.gating
    sets = parse_set(args.set)
    overrides.update(sets)
    try:
        config = Config.preset(args.preset, **overrides)
    except ValueError as e:    # a value out of its range: name the flag it came from
        key = str(e).split(":", 1)[0]
        flag = {"hidden_sizes": "--hidden", "num_agents": "--agents", "arch": "--arch"}.get(key)
        flag = "--set" if key in sets else (flag or "--set")
        raise ArgumentError(f"{flag}: {e}") from None
    from hrl_from_scratch.agents.trainer import Trainer

    return Trainer(config, schedule, args.seed), path


def cmd_train(args):
    try:
        trainer, path = _train_setup(args)
    except ArgumentError as e:
        return _fail(str(e))
    B, done = trainer.config.num_agents, trainer.episodes
    target = whole_batches(args.episodes, done, B)
    print(f"training {trainer.config.arch} {trainer.config.hidden_sizes} on {trainer.schedule} "
          f"with {B} agents, seed {trainer.seed}; checkpoint: {path}")
    if target != args.episodes:
        print(f"note: every update runs one episode on each of the {B} agents, so --episodes "
              f"{args.episodes} is rounded up to {target} ({(target - done) // B} updates"
              f"{f' after the {done} already run' if done else ''})")
    logged = len(trainer.history["success"])
    trainer.train(target, out=args.out, progress=not args.no_progress)
    ran = trainer.episodes - done
    n = min(200, len(trainer.history["success"]) - logged)
    if n:
        s, r = trainer.recent(n)
        result = (f"last {n} episodes with a packet: success {s:.3f}, steps/oracle {r:.3f} "
                  f"(each capped at 2)")
    else:
        result = "no episode with a packet in this run"
    print(f"done: {ran} episodes in this run ({trainer.episodes} in total), {trainer.updates} "
          f"updates; {result}; checkpoint: {path}")
    return 0


def cmd_evaluate(args):
    try:
        _check_common(args)
        check_range("--episodes", args.episodes, 1, MAX_EVAL_EPISODES)
        check_checkpoint_file("CHECKPOINT", args.checkpoint)
        from hrl_from_scratch.agents.evaluate import evaluate_agent
        from hrl_from_scratch.agents.trainer import Trainer
        from hrl_from_scratch.core.io import CheckpointError

        try:
            tr = Trainer.load(args.checkpoint)
        except CheckpointError as e:
            raise ArgumentError(f"CHECKPOINT: cannot read {args.checkpoint!r}: {e}") from None
    except ArgumentError as e:
        return _fail(str(e))
    report = evaluate_agent(tr.agent, tr.predictor, tr.config, args.length, args.episodes,
                            args.seed, no_packet=args.no_packet)
    if args.json:
        print(json.dumps(report))
        return 0
    print(evaluation_text(report, tr.config.max_steps_factor * args.length))
    return 0


class _Parser(argparse.ArgumentParser):
    """argparse with a one-line error message (still exit code 2)."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message}\n")


BENCH_ELSEWHERE = ("the benchmarks are not part of the installed package; they live in "
                   "the repository's benchmarks/ folder: run this command from a git checkout "
                   "(pip install -e \".[bench]\")")


def _benchmarks_folder():
    """The repository's benchmarks/ folder (beside the package in a checkout, or in the current
    folder), put on sys.path so that `import benchmarks` finds it; None if there is none."""
    here = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    for root in (here, os.getcwd()):
        if os.path.isfile(os.path.join(root, "benchmarks", "run.py")):
            if root not in sys.path:
                sys.path.insert(0, root)
            return os.path.join(root, "benchmarks")
    return None


def cmd_bench(args):
    if not 1 <= args.threads <= 256:
        return _fail(f"--threads: expected an integer from 1 to 256, got {args.threads}")
    folder = os.path.dirname(os.path.abspath(args.out)) if args.out is not None else None
    if folder is not None and not (os.path.isdir(folder) and os.access(folder, os.W_OK)):
        return _fail(f"--out: expected a file in an existing, writable folder, got {args.out!r}")
    if _benchmarks_folder() is None:
        return _fail(BENCH_ELSEWHERE)
    from benchmarks.run import run_bench

    text = run_bench(quick=args.quick, threads=args.threads,
                     log=lambda msg: print(f"bench: {msg}", file=sys.stderr, flush=True))
    print(text)
    if args.out is not None:
        with open(args.out, "w") as f:
            f.write(text + "\n")
    return 0


def _threads_flag(p):
    p.add_argument("--threads", type=int_flag, default=None,
                   help=f"BLAS threads (default: ${ENV_VAR}, else {DEFAULT_THREADS})")


def _threads(args):
    """--threads, else $HRL_THREADS, else 1 (core/threads.py); ArgumentError for a bad one."""
    if args.threads is not None:
        check_range("--threads", args.threads, 1, 256)
    try:
        return thread_count(args.threads)
    except ValueError as e:
        raise ArgumentError(str(e)) from None


def build_parser():
    from hrl_from_scratch.agents.config import PRESETS

    parser = _Parser(
        prog="hrl-from-scratch",
        description="NumPy networks of the hierarchical-RL dissertation: checks, demos, training.",
    )
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    p = sub.add_parser("gradcheck", help="run the numerical gradient checks")
    p.add_argument("--case", default=None, help="run only this registered case")
    p.add_argument("--verbose", action="store_true", help="every row of every case")
    p.add_argument("--list", action="store_true", help="list the cases in the order they run")
    p.set_defaults(func=cmd_gradcheck)
    p = sub.add_parser("equations", help="print the equation index")
    p.set_defaults(func=cmd_equations)
    p = sub.add_parser("demo", help="the main job: train the taxi agent, print Tables 3 and 5")
    p.add_argument("--fast", action="store_true", help="a short run (for tests)")
    p.add_argument("--out", default=None, help="output folder (default runs/demo)")
    p.add_argument("--seed", type=int_flag, default=0)
    p.add_argument("--no-progress", action="store_true")
    _threads_flag(p)
    p.set_defaults(func=cmd_demo)
    p = sub.add_parser("train", help="train a taxi actor-critic (Algorithm 1)")
    p.add_argument("--length", type=int_flag, default=6)
    p.add_argument("--max-length", type=int_flag, default=None,
                   help="random lengths length..max-length (after --first-episodes on length)")
    p.add_argument("--first-episodes", type=int_flag, default=0,
                   help="curriculum: episodes on --length before random lengths")
    p.add_argument("--schedule", default=None,
                   help="phases 'L[-M][:EPISODES],...', e.g. '6:16000,6-15' (16,000 "
                        "episodes on length 6, then lengths 6-15); lengths 4 to 200; overrides "
                        "--length and --max-length")
    p.add_argument("--agents", type=int_flag, default=None,
                   help="parallel agents (default: the preset's, 32 for 'default')")
    p.add_argument("--episodes", type=int_flag, default=20_000,
                   help="total episodes (all agents), counted from the start of the run; "
                        "rounded up to whole batches of --agents")
    p.add_argument("--seed", type=int_flag, default=0)
    p.add_argument("--out", required=True, help="folder for checkpoint.npz")
    p.add_argument("--resume", action="store_true", help="continue from DIR/checkpoint.npz")
    p.add_argument("--arch", choices=("m3lstm", "lstm"), default="m3lstm")
    p.add_argument("--preset", choices=tuple(PRESETS), default="default")
    p.add_argument("--hidden", default=None, help="hidden sizes, e.g. '8,8' or '16'")
    p.add_argument("--gating", choices=("soft", "discrete"), default=None)
    p.add_argument("--set", action="append", default=None, metavar="KEY=VALUE",
                   help="override any Config field: JSON for numbers, true/false and "
                        "lists, a bare word for strings (--set critic=dueling)")
    p.add_argument("--no-progress", action="store_true")
    _threads_flag(p)
    p.set_defaults(func=cmd_train)
    p = sub.add_parser("evaluate", help="greedy evaluation of a checkpoint on fresh episodes")
    p.add_argument("checkpoint")
    p.add_argument("--length", type=int_flag, default=10)
    p.add_argument("--episodes", type=int_flag, default=1000)
    p.add_argument("--seed", type=int_flag, default=1)
    p.add_argument("--no-packet", action="store_true", help="episodes without a packet")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    _threads_flag(p)
    p.set_defaults(func=cmd_evaluate)
    p = sub.add_parser("bench", help="time forward+backward passes beside PyTorch (markdown)")
    p.add_argument("--quick", action="store_true", help="fewer repeats (under two minutes)")
    p.add_argument("--out", default=None, metavar="FILE.md", help="also write the tables here")
    p.add_argument("--threads", type=int_flag, default=1, help="threads for NumPy and torch (1)")
    p.set_defaults(func=cmd_bench)
    return parser


def _pin_bench_threads(argv):
    """`bench --threads N`: set the BLAS thread count now, because building the parser imports
    NumPy (through the presets) and BLAS reads the count once, at NumPy's first import."""
    if _benchmarks_folder() is None:
        return
    from benchmarks.timing import pin_numpy_threads

    peek = argparse.ArgumentParser(add_help=False)
    peek.add_argument("--threads", default="1")
    threads = peek.parse_known_args(argv[1:])[0].threads
    if threads.isdigit() and 1 <= int(threads) <= 256:   # else the real parser reports it
        pin_numpy_threads(int(threads))


def main(argv=None):
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv[:1] == ["bench"]:
        _pin_bench_threads(argv)
    args = build_parser().parse_args(argv)
    if args.command in ("demo", "train", "evaluate"):
        try:
            threads = _threads(args)
        except ArgumentError as e:
            return _fail(str(e))
        with blas_threads(threads):
            return args.func(args)
    return args.func(args)


if __name__ == "__main__":
    raise SystemExit(main())
