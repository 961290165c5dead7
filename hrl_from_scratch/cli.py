"""The `hrl-from-scratch` command line (also `python -m hrl_from_scratch`).

    hrl-from-scratch gradcheck [--case NAME]   every registered gradient check, as one table
    hrl-from-scratch equations                 the index of Eqs. (1)-(13) and where they live
    hrl-from-scratch demo                      the main job (for now: the gradcheck table)
    hrl-from-scratch bench [--quick] [--out FILE.md] [--threads N]
                                               timings beside PyTorch, as markdown tables

Bad arguments print one line and exit 2 (argparse's convention); a failed check exits 1.
"""

import argparse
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


def cmd_demo(args):
    print("hrl_from_scratch demo: the taxi agent is not built yet, so the demo checks every "
          "hand-written gradient instead.\n")
    return cmd_gradcheck(argparse.Namespace(case=None))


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
    parser = argparse.ArgumentParser(
        prog="hrl-from-scratch",
        description="NumPy networks of the hierarchical-RL dissertation: checks, demos, training.",
    )
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("gradcheck", help="run the numerical gradient checks")
    p.add_argument("--case", default=None, help="run only this registered case")
    p.set_defaults(func=cmd_gradcheck)
    p = sub.add_parser("equations", help="print the equation index")
    p.set_defaults(func=cmd_equations)
    p = sub.add_parser("demo", help="the main job")
    p.set_defaults(func=cmd_demo)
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
