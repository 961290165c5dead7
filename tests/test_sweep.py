"""Seed sweeps in separate processes (hrl_from_scratch.sweep) give the sequential run's results,
seed by seed and in seed order: the per-seed table and the RBM target tool at --jobs 2."""

import pytest
from tool_module import load_tool

from hrl_from_scratch.sweep import run_seeds


def without_time(rows):
    return [{k: v for k, v in r.items() if k != "train_seconds"} for r in rows]


def test_seed_table_jobs_2_equals_jobs_1(capsys):
    tool = load_tool("seed_table")
    args = ["--seeds", "3", "0", "1", "--schedule", "6:200", "--episodes", "64",
            "--eval-episodes", "16"]
    seq = tool.main(args)
    par = tool.main(args + ["--jobs", "2"])
    assert [r["seed"] for r in par] == [3, 0, 1]
    assert without_time(par) == without_time(seq)
    assert len({r["mean_steps"] for r in seq} | {str(r["indicators"]) for r in seq}) > 2, \
        "the seeds should differ, or the comparison shows nothing"
    assert capsys.readouterr().out.count("\n") == 6


def test_rbm_seeds_jobs_2_equals_jobs_1():
    tool = load_tool("rbm_targets")
    seeds = [4, 1, 0]
    assert list(run_seeds(tool.bas_seed, seeds, jobs=2)) == [tool.bas_seed(s) for s in seeds]


@pytest.mark.parametrize("bad", [0, -1])
def test_jobs_must_be_positive(bad):
    with pytest.raises(ValueError, match="jobs"):
        list(run_seeds(abs, [1, 2], jobs=bad))
