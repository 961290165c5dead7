"""The bench machinery on tiny sizes: timing helpers, both torch paths, the markdown it prints.

Speed is never asserted (CONTRIBUTING.md); these tests check that every row is produced, that the
table says "not installed" without torch, and that the torch twins the bench times compute the
same function as our networks.
"""

import numpy as np
import pytest

from benchmarks import against, recurrent, run, throughput, timing
from benchmarks.recurrent import Size
from hrl_from_scratch.cli import main

TINY = {"lstm": (Size("tiny", 3, 2, 4),), "m3lstm": (Size("tiny", 3, 2, 4),),
        "mdlstm": (Size("tiny", 2, 2, 2, (2, 3)),)}


@pytest.fixture
def tiny(monkeypatch):
    monkeypatch.setattr(recurrent, "SIZES", TINY)
    monkeypatch.setattr(throughput, "RBM_SIZES", (("tiny", 4, 3, 5),))
    monkeypatch.setattr(throughput, "TAXI_STEPS_PER_CALL", 3)
    monkeypatch.setattr(throughput, "AC_PRESETS", (("dissertation", "2x5 M3LSTM, 8 agents"),))
    monkeypatch.setattr(against, "AC_LENGTH", 6)
    monkeypatch.setattr(against, "RBM_SETTINGS", {**against.RBM_SETTINGS, "epochs": 1})


def _no_sklearn(*args):
    raise ImportError("sklearn")


def test_median_time_is_the_median_and_respects_the_budget():
    calls = []
    seconds, n = timing.median_time(lambda: calls.append(1), repeats=5, warmup=2)
    assert n == 5 and len(calls) == 7 and seconds >= 0.0
    import time
    _, n = timing.median_time(lambda: time.sleep(0.02), repeats=50, warmup=1, budget=0.05)
    assert 1 <= n <= 3


def test_interleaved_timing_runs_each_callable_in_turn():
    order = []
    (ta, tb), n = timing.median_times_interleaved(
        (lambda: order.append("a"), lambda: order.append("b")), repeats=3, warmup=1)
    assert n == 3 and order == ["a", "b"] * 4 and ta >= 0 and tb >= 0


def test_interleaved_timing_reads_the_clock_it_is_given():
    ticks = iter(range(100))
    (ta, tb), n = timing.median_times_interleaved((lambda: next(ticks), lambda: None), repeats=3,
                                                  warmup=0, clock=lambda: next(ticks))
    assert n == 3 and (ta, tb) == (2, 1)     # a's call reads one tick between its two readings


def test_table_without_torch_says_not_installed(tiny, monkeypatch):
    monkeypatch.setattr(run, "import_torch", lambda: None)
    monkeypatch.setattr(throughput, "actor_critic_update", lambda *args: None)
    monkeypatch.setattr(against, "digits", _no_sklearn)
    text = run.run_bench(quick=True)
    rows = [line for line in text.splitlines() if line.startswith("| ") and "tiny" in line]
    assert len(rows) == 4 * 2 + 2            # 4 networks x 2 dtypes, RBM x 2 dtypes
    for line in rows[:8]:
        assert line.count("not installed") == 3
    assert "torch not installed" in text and "not built" in text
    assert "scikit-learn not installed" in text
    assert text.count("VectorTaxi step") == len(throughput.TAXI_BATCHES)


def test_table_with_torch_has_ratios(tiny):
    pytest.importorskip("torch")
    text = run.run_bench(quick=True, threads=1)
    rows = [line.split(" | ") for line in text.splitlines() if line.startswith("| ")
            and "tiny" in line and ("LSTM" in line)]
    assert len(rows) == 8
    for cells in rows:
        ours, theirs, ratio = float(cells[3]), float(cells[4]), float(cells[5])
        assert ratio == pytest.approx(ours / theirs, rel=0.02, abs=0.01)
    assert "torch.set_num_threads(1)" in text
    assert "| actor-critic update | preset 'dissertation'" in text and "updates/s" in text
    vs = {line.split(" | ")[0]: line.split(" | ") for line in text.splitlines()
          if line.startswith("| actor-critic update, preset") or line.startswith("| RBM fit")}
    assert len(vs) == 2 and all("x the episodes/s" in c[3] or "of the time" in c[3]
                                for c in vs.values())


@pytest.mark.parametrize("name", ["M3LSTM soft", "M3LSTM discrete", "MDLSTM sweep"])
def test_bench_pairs_time_the_same_function(name):
    """The torch side of a row computes our network's output: same weights, same loss."""
    torch = pytest.importorskip("torch")
    _, family, make, _ = next(c for c in recurrent.CASES if c[0] == name)
    ours, theirs = make(TINY[family][0], np.float64, torch)
    (dx_ours, _), _ = ours()
    np.testing.assert_allclose(dx_ours, theirs().numpy(), rtol=1e-9, atol=1e-11)


def test_cli_bench_writes_the_table(tiny, tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(run, "import_torch", lambda: None)
    out = tmp_path / "bench.md"
    assert main(["bench", "--quick", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert out.read_text().strip() == printed.strip()
    assert "| network | size | dtype |" in printed


def test_cli_bench_threads_reach_blas_before_numpy_is_imported():
    """`bench --threads 3` must set the BLAS variables before anything imports NumPy."""
    import os
    import subprocess
    import sys

    code = ("import os, sys\n"
            "from hrl_from_scratch.cli import main\n"
            "main(['bench', '--threads', '3', '--out', '/no/such/folder/x.md'])\n"
            "print(os.environ.get('OMP_NUM_THREADS'))\n")
    env = {k: v for k, v in os.environ.items() if k not in timing.THREAD_VARS}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "3"


def test_cli_bench_outside_a_checkout_says_where_the_benchmarks_are(monkeypatch, capsys):
    """Installed without the repository (no benchmarks/ beside the package or in the current
    folder), `bench` prints one line naming the folder and exits 2."""
    from hrl_from_scratch import cli

    monkeypatch.setattr(cli, "_benchmarks_folder", lambda: None)
    assert main(["bench", "--quick"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "benchmarks/" in err


def test_the_benchmarks_folder_is_found_beside_the_package():
    from pathlib import Path

    from hrl_from_scratch import cli

    assert Path(cli._benchmarks_folder()) == Path(run.__file__).parent
