"""Seed sweeps: run one function per training seed, one after another or in separate processes.

    for row in run_seeds(train_and_evaluate, seeds=[0, 1, 2], jobs=2):   # joblib's loky
        print(row)                                   # in seed order, as soon as it is done

Every seed's work draws only from generators made from its own seed, so a seed gives the same
result whichever process runs it and whatever else runs beside it: the rows equal those of the
sequential loop, seed by seed, and come back in the order of `seeds`. jobs=1 is that plain loop
(no joblib). Any joblib backend works through `backend` ("loky", the default process pool;
"multiprocessing"; "threading"; or "dask" / "ray" once their joblib plugins are installed and
registered), so a sweep can move to a cluster without new code. fn must be picklable (a
module-level function, or functools.partial of one) for the process backends.
"""

import argparse

from hrl_from_scratch.core.validate import check_int


def run_seeds(fn, seeds, jobs=1, backend="loky"):
    """Yield fn(seed) for each seed, in the order of seeds; jobs > 1 runs up to `jobs` seeds at
    once through joblib.Parallel(backend=backend). A generator: a caller can print each row as
    soon as it and the rows before it are done."""
    seeds = [check_int("seeds", s, low=0) for s in seeds]
    jobs = check_int("jobs", jobs, low=1)
    if jobs == 1 or len(seeds) <= 1:
        for seed in seeds:
            yield fn(seed)
        return
    from joblib import Parallel, delayed  # only sweeps need it

    parallel = Parallel(n_jobs=min(jobs, len(seeds)), backend=backend, return_as="generator")
    yield from parallel(delayed(fn)(seed) for seed in seeds)


def add_sweep_arguments(parser):
    """--jobs N and --backend NAME, for the tools and commands that loop over seeds."""
    parser.add_argument("--jobs", type=_positive, default=1,
                        help="seeds run at once in separate processes (default 1: in turn)")
    parser.add_argument("--backend", default="loky",
                        help="joblib backend for --jobs > 1 (default loky: local processes; "
                             "dask or ray after installing and registering them)")
    return parser


def _positive(text):
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {value}")
    return value
