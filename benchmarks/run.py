"""`hrl-from-scratch bench`: run every bench row and format the results as markdown tables.

    text = run_bench(quick=False, threads=1)      # the markdown the command prints

Table 1: forward + backward time per call (one batch of B sequences), median of repeats, ours and
torch, in float64 and float32, and the ratio ours / torch (below 1: ours is faster).
Table 2: throughput of the RBM, the environment and the actor-critic update.
Table 3: against what a user would pick instead (benchmarks/against.py): the actor-critic
update beside its PyTorch twin (benchmarks/torch_agent.py), episodes per second, and the RBM fit
beside scikit-learn's BernoulliRBM, time and held-out pseudo-likelihood.
The header states the machine, the library versions and both thread counts, because timings
mean little without them.
"""

import argparse
import os
import platform
import sys
import time

import numpy as np

from benchmarks import against, recurrent, throughput
from benchmarks.timing import (
    import_torch,
    median_time,
    median_times_interleaved,
    numpy_threads,
    pin_torch_threads,
)

DTYPES = (np.float64, np.float32)
NOT_INSTALLED = "not installed"


def _repeats(quick):
    """(timed runs, warm-up runs, time budget per row and library in seconds)."""
    return (3, 1, 2.0) if quick else (7, 2, 30.0)


def _ms(seconds):
    return f"{1e3 * seconds:.2f}" if seconds >= 1e-3 else f"{1e3 * seconds:.3f}"


def _cpu_name():
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def header(torch, threads, quick):
    """The lines that say where and how the numbers were measured."""
    tv = torch.__version__ if torch is not None else NOT_INSTALLED
    tt = threads if torch is not None else "-"
    repeats, warmup, budget = _repeats(quick)
    return [
        f"Machine: {_cpu_name()}, {os.cpu_count()} logical cores, {platform.system()}; "
        f"Python {platform.python_version()}, NumPy {np.__version__}, torch {tv}.",
        f"Threads: NumPy BLAS {numpy_threads()} (OMP/OPENBLAS/MKL_NUM_THREADS), "
        f"torch.set_num_threads({tt}).",
        f"Mode: {'quick' if quick else 'full'}; median of up to {repeats} timed runs after "
        f"{warmup} warm-up, ours and torch in turns (fewer runs when they would exceed "
        f"{budget:.0f} s per library; the 'runs' column says how many); measured "
        f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}.",
    ]


def recurrent_rows(torch, quick, log):
    repeats, warmup, budget = _repeats(quick)
    rows = []
    for name, family, make, counterpart in recurrent.CASES:
        for size in recurrent.SIZES[family]:
            for dtype in DTYPES:
                log(f"{name} {size.name} {np.dtype(dtype).name}")
                ours_fn, theirs_fn = make(size, dtype, torch)
                if theirs_fn is None:
                    ours, runs = median_time(ours_fn, repeats, warmup, budget)
                    theirs, ratio = NOT_INSTALLED, NOT_INSTALLED
                else:
                    (ours, t), runs = median_times_interleaved((ours_fn, theirs_fn), repeats,
                                                               warmup, budget)
                    theirs, ratio = _ms(t), f"{ours / t:.2f}"
                rows.append((name, size.label(), np.dtype(dtype).name, _ms(ours), theirs,
                             ratio, runs, counterpart if torch is not None else NOT_INSTALLED))
    return rows


def throughput_rows(quick, log):
    repeats, warmup, budget = _repeats(quick)
    rows = []
    for label, D, H, batch in throughput.RBM_SIZES:
        for dtype in DTYPES:
            log(f"RBM {label} {np.dtype(dtype).name}")
            t, _ = median_time(throughput.rbm_update(D, H, batch, dtype), repeats, warmup, budget)
            rows.append(("RBM CD-1 update", f"{label} (D={D}, H={H}), batch {batch}",
                         np.dtype(dtype).name, f"{1.0 / t:,.0f} updates/s", _ms(t)))
    for B in throughput.TAXI_BATCHES:
        log(f"VectorTaxi B={B}")
        n = throughput.TAXI_STEPS_PER_CALL
        t = median_time(throughput.taxi_steps(B), repeats, warmup, budget)[0] / n
        rows.append(("VectorTaxi step", f"B={B}, length 10, auto_reset", "-",
                     f"{1.0 / t:,.0f} calls/s = {B / t:,.0f} track-steps/s", _ms(t)))
    for preset, label in throughput.AC_PRESETS:
        update = throughput.actor_critic_update(preset, throughput.AC_LENGTH)
        if update is None:
            rows.append(("actor-critic update", "-", "-", "not built", "-"))
            break
        log(f"actor-critic update ({preset})")
        t, _ = median_time(update, repeats, warmup, budget)
        rows.append(("actor-critic update", f"preset {preset!r} ({label}), length "
                     f"{throughput.AC_LENGTH}", "float64", f"{1.0 / t:,.2f} updates/s", _ms(t)))
    return rows


def against_rows(torch, quick, log):
    """The actor-critic against its torch twin, the RBM fit against scikit-learn's."""
    repeats, warmup, budget = _repeats(quick)
    rows = []
    log(f"actor-critic update ({against.AC_PRESET}, length {against.AC_LENGTH}) vs torch twin")
    ours, theirs, B = against.actor_critic_pair(torch)
    what = (f"actor-critic update, preset {against.AC_PRESET!r}, length {against.AC_LENGTH}, "
            f"{B} agents")
    if theirs is None:
        t, runs = median_time(ours, repeats, warmup, budget)
        rows.append((what, f"{B / t:,.1f} episodes/s", NOT_INSTALLED, NOT_INSTALLED, runs,
                     "-", "torch not installed"))
    else:
        (t, t_torch), runs = median_times_interleaved((ours, theirs), repeats if quick else 15,
                                                      warmup, budget)
        rows.append((what, f"{B / t:,.1f} episodes/s", f"{B / t_torch:,.1f} episodes/s",
                     f"{(B / t) / (B / t_torch):.2f}x the episodes/s", runs, "-",
                     "benchmarks/torch_agent.py (torch autograd)"))
    log("RBM fit vs sklearn BernoulliRBM")
    ours, theirs, score = against.rbm_fit_pair()
    s = against.RBM_SETTINGS
    what = (f"RBM fit, digits 64-{s['n_hidden']}, PCD-1, lr {s['lr']}, batch "
            f"{s['batch_size']}, {s['epochs']} epochs")
    if theirs is None:
        rows.append((what, "-", NOT_INSTALLED, NOT_INSTALLED, 0, "-", "scikit-learn not installed"))
    else:
        (t, t_sk), runs = median_times_interleaved((ours, theirs), repeats, warmup, budget)
        pl, pl_sk = score(*ours()), score(*theirs())
        rows.append((what, f"{_ms(t)} ms", f"{_ms(t_sk)} ms", f"{t / t_sk:.2f} of the time",
                     runs, f"{pl:.2f} vs {pl_sk:.2f}", "sklearn.neural_network.BernoulliRBM"))
    return rows


def markdown_table(head, rows):
    lines = ["| " + " | ".join(head) + " |", "|" + "|".join("---" for _ in head) + "|"]
    lines.extend("| " + " | ".join(map(str, r)) + " |" for r in rows)
    return "\n".join(lines)


TABLES = ("recurrent", "throughput", "against")


def run_bench(quick=False, threads=1, log=None, tables=TABLES):
    """Run the rows of `tables` (all three by default); return the markdown text."""
    log = log or (lambda msg: None)
    torch = import_torch()
    if torch is not None:
        pin_torch_threads(torch, threads)
    parts = ["## hrl-from-scratch bench", "", *header(torch, threads, quick), ""]
    if "recurrent" in tables:
        parts += ["### Forward + backward per call (one batch of B sequences)", "",
                  markdown_table(("network", "size", "dtype", "ours (ms)", "torch (ms)",
                                  "ours / torch", "runs", "torch side"),
                                 recurrent_rows(torch, quick, log)), ""]
    if "throughput" in tables:
        parts += ["### Throughput", "",
                  markdown_table(("what", "size", "dtype", "rate", "per call (ms)"),
                                 throughput_rows(quick, log)), ""]
    if "against" in tables:
        parts += ["### Against what a user would pick instead", "",
                  markdown_table(("what", "ours", "theirs", "ours / theirs", "runs",
                                  "held-out pseudo-likelihood (ours vs theirs, nats)", "theirs"),
                                 against_rows(torch, quick, log)), ""]
    return "\n".join(parts)


def main(argv=None):
    """python -m benchmarks.run [--quick] [--only TABLE ...]: some of the tables of
    `hrl-from-scratch bench` (set OMP_NUM_THREADS before: NumPy is imported already)."""
    parser = argparse.ArgumentParser(description=main.__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--only", nargs="+", choices=TABLES, default=TABLES)
    args = parser.parse_args(argv)
    print(run_bench(args.quick, 1, lambda msg: print(f"bench: {msg}", file=sys.stderr,
                                                     flush=True), args.only))


if __name__ == "__main__":
    main()
