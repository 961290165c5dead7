"""Time each lesson notebook executed top to bottom: the kernel's wall and CPU seconds, per cell.

    python tools/time_lessons.py 02 04               # full mode, threads as the shell has them
    python tools/time_lessons.py --fast 02              # HRL_FAST=1
    python tools/time_lessons.py --threads 1 07         # OMP_NUM_THREADS=1 for the kernel
    python tools/time_lessons.py --threads default 07   # OMP_NUM_THREADS, HRL_THREADS unset
    python tools/time_lessons.py --cells 5 04           # also the 5 costliest cells
    python tools/time_lessons.py --save /tmp/run 04     # and keep the executed notebook

The notebook runs in a fresh kernel (nbclient) in a scratch folder, one notebook at a time. CPU
seconds are the kernel process's own user + system time (with its children), read inside the
kernel after the last cell; wall seconds run from the kernel's start to that point. Per cell,
the kernel's CPU time is read before and after each cell by an IPython event hook.
"""

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

import nbformat
from nbclient import NotebookClient

NOTEBOOKS = Path(__file__).resolve().parent.parent / "notebooks"
THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "HRL_THREADS")

HOOK = """\
import resource as _r, time as _t
def _cpu():
    s, c = _r.getrusage(_r.RUSAGE_SELF), _r.getrusage(_r.RUSAGE_CHILDREN)
    return s.ru_utime + s.ru_stime + c.ru_utime + c.ru_stime
_cell_cpu, _cell_t0 = [], [0.0]
def _pre(*a):
    _cell_t0[0] = _cpu()
def _post(*a):
    _cell_cpu.append(_cpu() - _cell_t0[0])
get_ipython().events.register("pre_run_cell", _pre)
get_ipython().events.register("post_run_cell", _post)
"""
REPORT = "import json as _j; print(_j.dumps({'cpu': _cpu(), 'cells': _cell_cpu[1:-1]}))"


def notebook(name):
    """The notebook whose file name starts with `name` (for example '02')."""
    found = sorted(NOTEBOOKS.glob(f"{name}*.ipynb"))
    if len(found) != 1:
        raise SystemExit(f"notebook: expected one notebook starting with {name!r} in "
                         f"{NOTEBOOKS}, found {[p.name for p in found]}")
    return found[0]


def time_notebook(path, timeout=1800, save=None):
    """Execute the notebook at `path` in a fresh kernel; return wall, CPU and per-cell CPU.
    save: a folder to write the executed notebook to (without the timing cells)."""
    nb = nbformat.read(path, as_version=4)
    code = [c for c in nb.cells if c.cell_type == "code"]
    nb.cells = ([nbformat.v4.new_code_cell(HOOK)] + nb.cells
                + [nbformat.v4.new_code_cell(REPORT)])
    with tempfile.TemporaryDirectory() as tmp:
        client = NotebookClient(nb, timeout=timeout, kernel_name="python3",
                                resources={"metadata": {"path": tmp}})
        start = time.perf_counter()
        client.execute()
        wall = time.perf_counter() - start
    out = json.loads(nb.cells[-1].outputs[0]["text"].strip().splitlines()[-1])
    if save is not None:
        executed = nbformat.from_dict(nb)
        executed.cells = nb.cells[1:-1]
        nbformat.write(executed, Path(save) / path.name)
    cells = [(nb.cells.index(c), cpu, c.source.strip().splitlines()[0] if c.source.strip()
              else "") for c, cpu in zip(code, out["cells"])]
    return {"wall": wall, "cpu": out["cpu"], "cells": cells}


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("names", nargs="+", help="notebook number prefixes, e.g. 02 07")
    p.add_argument("--fast", action="store_true", help="set HRL_FAST=1 (default: full mode)")
    p.add_argument("--threads", choices=("1", "default", "shell"), default="shell",
                   help="1: OMP_NUM_THREADS=1; default: the thread variables unset; "
                        "shell: as they are (default)")
    p.add_argument("--cells", type=int, default=0, help="print the N costliest cells")
    p.add_argument("--save", metavar="DIR", help="write the executed notebooks into DIR")
    args = p.parse_args(argv)
    paths = [notebook(n) for n in args.names]
    if args.threads != "shell":
        for var in THREAD_VARS:
            os.environ.pop(var, None)
        if args.threads == "1":
            os.environ["OMP_NUM_THREADS"] = "1"
    if args.fast:
        os.environ["HRL_FAST"] = "1"
    else:
        os.environ.pop("HRL_FAST", None)
    os.environ.setdefault("MPLBACKEND", "Agg")
    threads = {v: os.environ[v] for v in THREAD_VARS if v in os.environ} or "none set"
    print(f"mode {'fast' if args.fast else 'full'}; thread variables: {threads}")
    for path in paths:
        t = time_notebook(path, save=args.save)
        print(f"{path.stem}: wall {t['wall']:.1f} s, kernel CPU {t['cpu']:.1f} s", flush=True)
        for n, cpu, first in sorted(t["cells"], key=lambda c: -c[1])[:args.cells]:
            print(f"    cell {n - 1:3d}  {cpu:7.1f} s  {first[:60]}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
