"""The `hrl-from-scratch` command line (also `python -m hrl_from_scratch`).

    hrl-from-scratch gradcheck [--case NAME] [--verbose] [--list]
                                               every registered gradient check, one line a case
    hrl-from-scratch equations                 the index of Eqs. (1)-(13) and Algorithm 1
    hrl-from-scratch demo [--fast] [--out DIR] the main job: train the taxi agent with the
                                               curriculum, print Tables 3 and 5, write figures
    hrl-from-scratch train --length 6 [--max-length 15] --agents 8 --episodes N --seed S
                           --out DIR [--arch m3lstm|lstm] [--preset default] [--max-memory 4G]
    hrl-from-scratch train --out DIR --resume --episodes N     continue a run (nothing else)
    hrl-from-scratch evaluate CHECKPOINT|NAME --length N --episodes M --seed S [--no-packet]
                           [--json]                a checkpoint, or a shipped model by name
    hrl-from-scratch pretrained                    the shipped models and their stated numbers
    hrl-from-scratch bench [--quick] [--out FILE.md] [--threads N]
                                               timings beside PyTorch, as markdown tables
                                               (from a checkout: the repository's benchmarks/)

demo, train and evaluate run with N BLAS threads: --threads N, else $HRL_THREADS, else 1
(core/threads.py).

Every argument is checked before any work starts (cli_checks.py, and agents/config.py for the
values that become config fields): a bad one prints one line naming the flag, the value and
what is expected, and exits 2 (argparse's convention), and so does a run whose estimated memory
exceeds the limit (agents/memory.py). A failed gradient check, or a checkpoint that cannot be
written, exits 1. `train` locks its folder for the whole run (core/lock.py): a second run on
the same folder exits 2 at once. Ctrl-C during `train` saves a checkpoint at the end of the
current update, prints how to resume and exits 130; a closed stdout (`| head`) ends quietly.
"""

import argparse
import contextlib
import json
import os
import signal
import sys
import time

from hrl_from_scratch.cli_checks import (
    MAX_EPISODES,
    MAX_EVAL_EPISODES,
    ArgumentError,
    check_checkpoint_file,
    check_length,
    check_memory,
    check_out_folder,
    check_range,
    check_run_state,
    int_flag,
    parse_hidden,
    parse_memory,
    parse_schedule,
    parse_set,
    whole_batches,
)
from hrl_from_scratch.cli_tables import case_rows, case_summary, evaluation_text, format_table
from hrl_from_scratch.core.threads import DEFAULT_THREADS, ENV_VAR, blas_threads, thread_count

SEED_MAX = 2**63 - 1
DEFAULT_LENGTH = 6
DEFAULT_SEED = 0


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
        close = closest_cases(args.case) or _by_prefix(args.case, names)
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


def _by_prefix(name, names, n=5):
    """The names sharing the longest prefix (at least 3 characters) with `name`."""
    for k in range(len(name) - 1, 2, -1):
        found = [c for c in names if c.startswith(name[:k].lower())]
        if found:
            return found[:n]
    return []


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
    """Print the one-line message (a value holding a line break stays on the line) and return
    exit code 2."""
    print("error: " + " ".join(str(message).splitlines()), file=sys.stderr)
    return 2


def _check_common(args):
    """The ranges shared by train and evaluate; ArgumentError naming the flag."""
    check_length("--length", getattr(args, "length", None))
    if getattr(args, "max_length", None) is not None:
        check_length("--max-length", args.max_length)
        if args.max_length < (args.length or DEFAULT_LENGTH):
            raise ArgumentError(f"--max-length: expected >= --length "
                                f"{args.length or DEFAULT_LENGTH}, got {args.max_length}")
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


# flags a resumed run takes from its checkpoint; given with --resume they are refused
RESUME_FIXED = (("length", "--length"), ("max_length", "--max-length"),
                ("first_episodes", "--first-episodes"), ("schedule", "--schedule"),
                ("agents", "--agents"), ("seed", "--seed"), ("arch", "--arch"),
                ("preset", "--preset"), ("hidden", "--hidden"), ("gating", "--gating"),
                ("set", "--set"))
# the flag each config field can come from (a ConfigError names the field)
FLAG_OF = {"num_agents": "--agents", "hidden_sizes": "--hidden", "arch": "--arch",
           "gating": "--gating", "preset": "--preset"}


def _memory_limit(args):
    """(limit in bytes or None, the flag to name): --max-memory, else the machine's default."""
    from hrl_from_scratch.agents.memory import default_limit

    if args.max_memory is not None:
        return parse_memory(args.max_memory), "--max-memory"
    return default_limit(), None


def _schedule(args):
    from hrl_from_scratch.agents.curriculum import Schedule

    length = DEFAULT_LENGTH if args.length is None else args.length
    if args.schedule is not None:
        return parse_schedule(args.schedule)
    if args.max_length is None:
        return Schedule.fixed(length)
    if args.first_episodes:
        return Schedule.curriculum(args.first_episodes, length, args.max_length)
    return Schedule.fixed(length, args.max_length)


def _config(args):
    """The run's Config from --preset, the flags and --set (which wins); a refused value is
    reported with the flag it came from (ConfigError names the field)."""
    from hrl_from_scratch.agents.config import Config, ConfigError

    flags = {"arch": args.arch, "num_agents": args.agents, "gating": args.gating,
             "hidden_sizes": None if args.hidden is None else parse_hidden(args.hidden)}
    given = {k: v for k, v in flags.items() if v is not None}
    sets = parse_set(args.set)
    try:
        return Config.preset(args.preset or "default", **{**given, **sets})
    except ConfigError as e:
        if e.field in sets:
            raise ArgumentError(f"--set {e.field}={json.dumps(sets[e.field])}: {e}") from None
        flag = FLAG_OF.get(e.field)
        raw = {"--hidden": args.hidden, "--agents": args.agents, "--arch": args.arch,
               "--gating": args.gating, "--preset": args.preset}.get(flag)
        where = f"{flag} {raw!r}" if flag else f"--preset {args.preset or 'default'}"
        raise ArgumentError(f"{where}: {e}") from None


def _train_checks(args):
    """Every check of `train` that needs no file: flags, config, schedule, memory. Returns
    (config or None when resuming, schedule or None, checkpoint path, limit)."""
    check_range("--episodes", args.episodes, 1, MAX_EPISODES)
    path = check_out_folder("--out", args.out)
    limit = _memory_limit(args)
    if args.resume:
        given = [flag for key, flag in RESUME_FIXED if getattr(args, key) not in (None, [])]
        if given:
            raise ArgumentError(f"--resume: the run's config, schedule and seed come from its "
                                f"checkpoint, so {', '.join(given)} cannot change them; "
                                f"expected only --episodes, --out, --max-memory and "
                                f"--no-progress with --resume")
        return None, None, path, limit
    _check_common(args)
    check_range("--first-episodes", args.first_episodes, 0, MAX_EPISODES)
    if args.first_episodes and args.max_length is None:
        raise ArgumentError(f"--first-episodes: only used with --max-length (episodes on "
                            f"--length before random lengths), got {args.first_episodes} "
                            f"without it")
    schedule, config = _schedule(args), _config(args)
    _check_train_memory(config, schedule, limit)
    return config, schedule, path, limit


def _check_train_memory(config, schedule, limit):
    from hrl_from_scratch.agents.memory import train_bytes

    longest = max(p.max_length for p in schedule.phases)
    check_memory(f"training ({config.num_agents} agents, layers {list(config.hidden_sizes)}, "
                 f"tracks up to {longest} cells)", train_bytes(config, longest), *limit)


def _open_run(args, config, schedule, path, limit):
    """With the folder locked: the Trainer, fresh or resumed (the trainer's modules are imported
    after the checks, so that a mistake is reported fast)."""
    from hrl_from_scratch.agents.trainer import Trainer
    from hrl_from_scratch.core.io import CheckpointError

    check_run_state("--out", args.out, path, args.resume)
    if not args.resume:
        return Trainer(config, schedule, DEFAULT_SEED if args.seed is None else args.seed)
    try:
        trainer = Trainer.load(path)
    except CheckpointError as e:
        raise ArgumentError(f"--resume: {e}") from None
    if args.episodes <= trainer.episodes:
        raise ArgumentError(f"--episodes: counted from the start of the run, and {path!r} "
                            f"has run {trainer.episodes}; expected more than that, got "
                            f"{args.episodes}")
    _check_train_memory(trainer.config, trainer.schedule, limit)
    return trainer


def cmd_train(args):
    from hrl_from_scratch.core.lock import RunLock, RunLockError

    try:
        config, schedule, path, limit = _train_checks(args)
    except ArgumentError as e:
        return _fail(str(e))
    folder = os.path.dirname(path)
    created = not os.path.exists(folder)
    lock = RunLock(folder)
    try:
        lock.acquire()
    except RunLockError as e:
        return _fail(f"--out: {e}")
    except OSError as e:
        return _fail(f"--out: cannot create or lock the folder {args.out!r}: {e.strerror}")
    try:
        return _locked_train(args, config, schedule, path, limit, lock)
    finally:
        lock.release()
        if created and not os.listdir(folder):
            os.rmdir(folder)     # a run refused before it wrote anything leaves no folder


def _locked_train(args, config, schedule, path, limit, lock):
    from hrl_from_scratch.core.io import SaveError, remove_stale_temporaries

    try:
        trainer = _open_run(args, config, schedule, path, limit)
    except ArgumentError as e:
        return _fail(str(e))
    if lock.took_over:
        print(f"note: {args.out!r} was locked by process {lock.took_over}, which is no longer "
              f"running; this run took the lock over")
    stale = remove_stale_temporaries(os.path.dirname(path))
    if stale:
        print(f"note: removed {len(stale)} temporary file(s) left by an interrupted write "
              f"({', '.join(stale[:3])}{', ...' if len(stale) > 3 else ''})")
    B, done = trainer.config.num_agents, trainer.episodes
    target = whole_batches(args.episodes, done, B)
    print(f"training {trainer.config.arch} {trainer.config.hidden_sizes} on {trainer.schedule} "
          f"with {B} agents, seed {trainer.seed}; checkpoint: {path}")
    if target != args.episodes:
        print(f"note: every update runs one episode on each of the {B} agents, so --episodes "
              f"{args.episodes} is rounded up to {target} ({(target - done) // B} updates"
              f"{f' after the {done} already run' if done else ''})")
    logged = len(trainer.history["success"])
    try:
        with _ctrl_c() as interrupted:
            trainer.train(target, out=args.out, progress=not args.no_progress,
                          should_stop=interrupted)
    except SaveError as e:
        print(f"error: {e}; training stopped, the previous checkpoint is unchanged",
              file=sys.stderr)
        return 1
    except FloatingPointError as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"interrupted again: stopped without saving; {path} holds the last regular "
              f"checkpoint (every {trainer.config.checkpoint_every} updates)", file=sys.stderr)
        return 130
    if interrupted():
        print(f"interrupted: saved {path} at {trainer.episodes} episodes; continue with "
              f"`hrl-from-scratch train --out {args.out} --resume --episodes {args.episodes}`")
        return 130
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


@contextlib.contextmanager
def _ctrl_c():
    """During training, a first Ctrl-C (SIGINT) only sets a flag that the trainer reads after
    each update, so it stops at an update boundary and writes its checkpoint; a second one
    raises KeyboardInterrupt. Yields the flag's reader."""
    asked = []

    def handler(signum, frame):
        if asked:
            raise KeyboardInterrupt
        asked.append(signum)

    try:
        previous = signal.signal(signal.SIGINT, handler)
    except ValueError:          # not the main thread: no handler, Ctrl-C stays as it was
        yield lambda: False
        return
    try:
        yield lambda: bool(asked)
    finally:
        signal.signal(signal.SIGINT, previous)


def _evaluation_model(arg):
    """The Trainer to evaluate: a training checkpoint, a shipped model's file or a shipped
    model's name; ArgumentError naming CHECKPOINT otherwise."""
    from hrl_from_scratch import pretrained
    from hrl_from_scratch.agents.trainer import Trainer
    from hrl_from_scratch.core.io import CheckpointError, load_checkpoint

    taxi = [n for n in pretrained.names() if pretrained.info(n).get("kind") == "taxi_trainer"]
    if not os.path.lexists(arg) and arg in pretrained.names():
        if arg not in taxi:
            raise ArgumentError(f"CHECKPOINT: {arg!r} is a shipped model but not a taxi agent; "
                                f"expected one of {', '.join(taxi)}")
        return pretrained.load(arg).model
    check_checkpoint_file("CHECKPOINT", arg, taxi)
    try:
        kind = load_checkpoint(arg).config.get("kind")
        if kind == "taxi_trainer":
            return pretrained.load_file(arg).model
        return Trainer.load(arg)
    except (CheckpointError, ValueError) as e:
        raise ArgumentError(f"CHECKPOINT: cannot read {arg!r}: {e}") from None


def cmd_evaluate(args):
    from hrl_from_scratch.agents.memory import evaluate_bytes

    try:
        _check_common(args)
        check_range("--episodes", args.episodes, 1, MAX_EVAL_EPISODES)
        limit = _memory_limit(args)
        tr = _evaluation_model(args.checkpoint)
        check_memory(f"evaluating {args.episodes} episodes of length {args.length}",
                     evaluate_bytes(tr.config, args.length, args.episodes), *limit)
    except ArgumentError as e:
        return _fail(str(e))
    from hrl_from_scratch.agents.evaluate import evaluate_agent

    report = evaluate_agent(tr.agent, tr.predictor, tr.config, args.length, args.episodes,
                            args.seed, no_packet=args.no_packet)
    if args.json:
        print(json.dumps(report))
        return 0
    print(evaluation_text(report, tr.config.max_steps_factor * args.length))
    return 0


def cmd_pretrained(args):
    from hrl_from_scratch import pretrained

    rows = []
    for name in pretrained.names():
        info = pretrained.info(name)
        stated = ", ".join(f"{k} {c[0]} {c[1]}" + (f" +- {c[2]}" if c[0] == "~" else "")
                           for k, c in sorted(info.get("stated", {}).items()))
        rows.append((name, info.get("kind", "?"), stated or "-"))
    print(format_table(("name", "kind", "stated numbers (tests/test_pretrained.py checks them)"),
                       rows))
    print("\nEvaluate a taxi agent with `hrl-from-scratch evaluate NAME`; load any with "
          "`hrl_from_scratch.pretrained.load(NAME)`, whose .info says how it was made.")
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
    p.add_argument("--length", type=int_flag, default=None, help="track length (default 6)")
    p.add_argument("--max-length", type=int_flag, default=None,
                   help="random lengths length..max-length (after --first-episodes on length)")
    p.add_argument("--first-episodes", type=int_flag, default=None,
                   help="curriculum: episodes on --length before random lengths")
    p.add_argument("--schedule", default=None,
                   help="phases 'L[-M][:EPISODES],...', e.g. '6:16000,6-15' (16,000 "
                        "episodes on length 6, then lengths 6-15); lengths 4 to 200; overrides "
                        "--length and --max-length")
    p.add_argument("--agents", type=int_flag, default=None,
                   help="parallel agents, 1 to 1024 (default: the preset's, 32 for 'default')")
    p.add_argument("--episodes", type=int_flag, default=20_000,
                   help="total episodes (all agents), counted from the start of the run; "
                        "rounded up to whole batches of --agents")
    p.add_argument("--seed", type=int_flag, default=None, help="training seed (default 0)")
    p.add_argument("--out", required=True, help="folder for checkpoint.npz (locked while the "
                                                "run lasts)")
    p.add_argument("--resume", action="store_true",
                   help="continue from DIR/checkpoint.npz up to --episodes; the config, "
                        "schedule and seed are the checkpoint's, so any flag that would change "
                        "them is refused")
    p.add_argument("--arch", choices=("m3lstm", "lstm"), default=None,
                   help="m3lstm (default) or lstm, the flat baseline (one layer of 16 units "
                        "unless --hidden)")
    p.add_argument("--preset", choices=tuple(PRESETS), default=None,
                   help="default (the default recipe) or dissertation (the literal reading)")
    p.add_argument("--hidden", default=None, help="hidden sizes, e.g. '8,8' or '16'")
    p.add_argument("--gating", choices=("soft", "discrete"), default=None)
    p.add_argument("--set", action="append", default=None, metavar="KEY=VALUE",
                   help="override any Config field: JSON for numbers, true/false and "
                        "lists, a bare word for strings (--set critic=dueling)")
    p.add_argument("--max-memory", default=None, metavar="SIZE",
                   help="refuse a run whose estimated peak memory exceeds SIZE (e.g. 4G; "
                        "default 80%% of the available memory)")
    p.add_argument("--no-progress", action="store_true")
    _threads_flag(p)
    p.set_defaults(func=cmd_train)
    p = sub.add_parser("evaluate", help="greedy evaluation of a checkpoint on fresh episodes")
    p.add_argument("checkpoint", metavar="CHECKPOINT",
                   help="a checkpoint.npz of `train`, a shipped model's file, or a shipped "
                        "model's name such as taxi_agent (`hrl-from-scratch pretrained`)")
    p.add_argument("--length", type=int_flag, default=10)
    p.add_argument("--episodes", type=int_flag, default=1000)
    p.add_argument("--seed", type=int_flag, default=1)
    p.add_argument("--no-packet", action="store_true", help="episodes without a packet")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--max-memory", default=None, metavar="SIZE",
                   help="refuse an evaluation whose estimated peak memory exceeds SIZE (e.g. "
                        "4G; default 80%% of the available memory)")
    _threads_flag(p)
    p.set_defaults(func=cmd_evaluate)
    p = sub.add_parser("pretrained", help="list the shipped models and their stated numbers")
    p.set_defaults(func=cmd_pretrained)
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
    else:
        threads = None
    try:
        with blas_threads(threads) if threads is not None else contextlib.nullcontext():
            code = args.func(args)
        sys.stdout.flush()
        return code
    except BrokenPipeError:
        return _closed_stdout()
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130


def _closed_stdout():
    """The reader of stdout went away (`| head`): stop quietly, with 141 (128 + SIGPIPE) as
    a process ended by the closed pipe would; later writes go to /dev/null."""
    with contextlib.suppress(OSError, ValueError, AttributeError):
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
    return 141


if __name__ == "__main__":
    raise SystemExit(main())
