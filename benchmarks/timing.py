"""Wall-clock timing for the bench: the median of repeated runs, and the thread count.

    t = median_time(fn, repeats=5, warmup=1)      seconds per call, median over `repeats`

The median (not the mean, not the minimum) is reported because the machine is shared: a single
slow run caused by another process moves the mean but not the median.

Threads: both libraries must run on the same number of threads. PyTorch is pinned at run time with
torch.set_num_threads(n). NumPy's BLAS (OpenBLAS or MKL) reads its thread count once, from the
environment, when NumPy is first imported; without an extra dependency it cannot be changed
afterwards. So the bench sets OMP_NUM_THREADS, OPENBLAS_NUM_THREADS and MKL_NUM_THREADS itself
when NumPy is not yet imported (the `hrl-from-scratch bench` command does this first thing), and
otherwise reports what the environment says, so that the table always states the thread count it
ran with.
"""

import os
import statistics
import sys
import time

THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


def pin_numpy_threads(n):
    """Set the BLAS thread variables to n if NumPy is not imported yet; return True if it worked."""
    if "numpy" in sys.modules:
        return False
    for var in THREAD_VARS:
        os.environ[var] = str(n)
    return True


def numpy_threads():
    """The BLAS thread count NumPy was started with, from the environment ("unset" if none)."""
    values = {os.environ.get(var) for var in THREAD_VARS} - {None}
    if not values:
        return "unset (BLAS default: all cores)"
    return ",".join(sorted(values))


def import_torch():
    """torch, or None when it is not installed (the torch columns then say "not installed")."""
    try:
        import torch
    except ImportError:
        return None
    return torch


def pin_torch_threads(torch, n):
    """torch.set_num_threads(n): torch's intra-op thread pool; returns the count torch reports."""
    torch.set_num_threads(n)
    return torch.get_num_threads()


def median_time(fn, repeats=5, warmup=1, budget=None):
    """Median wall time of fn() in seconds over up to `repeats` calls, after `warmup` untimed calls.

    budget (seconds, optional): fewer timed calls (at least one) when the warm-up shows that
    `repeats` of them would take longer than this. Returns (median seconds, timed calls).
    """
    t0 = time.perf_counter()
    for _ in range(warmup):
        fn()
    if budget is not None and warmup > 0:
        per_call = (time.perf_counter() - t0) / warmup
        repeats = max(1, min(repeats, int(budget / max(per_call, 1e-9))))
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), repeats


def median_times_interleaved(fns, repeats=5, warmup=1, budget=None, clock=time.perf_counter):
    """Like median_time for several callables, timed in turns (a, b, a, b, ...).

    On a shared machine the load drifts; alternating the calls exposes every callable to the
    same drift, so their ratio is fairer than from two separate blocks of runs. clock: wall
    time by default; time.process_time counts this process's CPU seconds instead (what a busy
    machine leaves least disturbed). The budget is always wall time.
    Returns ([median seconds of each], timed calls of each).
    """
    t0 = time.perf_counter()
    for _ in range(warmup):
        for fn in fns:
            fn()
    if budget is not None and warmup > 0:
        per_round = (time.perf_counter() - t0) / warmup
        repeats = max(1, min(repeats, int(len(fns) * budget / max(per_round, 1e-9))))
    times = [[] for _ in fns]
    for _ in range(repeats):
        for fn, ts in zip(fns, times):
            t0 = clock()
            fn()
            ts.append(clock() - t0)
    return [statistics.median(ts) for ts in times], repeats
