"""The memory estimate is close to what a run allocates (tracemalloc's traced peak), and the CLI
refuses a run above the limit at once, naming the estimate."""

import time
import tracemalloc

import pytest

from hrl_from_scratch.agents import memory
from hrl_from_scratch.agents.config import Config
from hrl_from_scratch.agents.curriculum import Schedule
from hrl_from_scratch.agents.evaluate import evaluate_agent
from hrl_from_scratch.agents.trainer import Trainer
from hrl_from_scratch.cli import main


def _traced(fn):
    tracemalloc.start()
    try:
        base = tracemalloc.get_traced_memory()[0]
        fn()
        return tracemalloc.get_traced_memory()[1] - base
    finally:
        tracemalloc.stop()


@pytest.mark.parametrize("changes, length", [
    ({}, 12), (dict(hidden_sizes=(24, 16, 8), num_agents=8), 20),
    (dict(arch="lstm", hidden_sizes=(24,), num_agents=8), 16),
    (dict(Config.preset("dissertation").to_dict(), num_agents=16), 10)])
def test_estimate_is_within_a_small_factor_of_the_traced_peak(changes, length):
    config = Config(**changes)
    tr = Trainer(config, Schedule.fixed(length), seed=0)
    peak = _traced(lambda: (tr.update(), tr.update()))
    est = memory.train_bytes(config, length) - memory.BASE_BYTES
    assert 0.9 <= est / peak <= 2.5, (est, peak)
    peak = _traced(lambda: evaluate_agent(tr.agent, tr.predictor, config, length, 260, 1))
    est = memory.evaluate_bytes(config, length, 260) - memory.BASE_BYTES
    assert 0.9 <= est / peak <= 2.5, (est, peak)


@pytest.mark.parametrize("argv", [
    ["--hidden", "512,512", "--agents", "1024", "--length", "200"],
    ["--set", "num_agents=1000", "--set", "hidden_sizes=[512,512]", "--length", "200"],
    ["--hidden", "2,2", "--agents", "4", "--max-memory", "1M"]])
def test_train_above_the_limit_exits_2_at_once_with_the_estimate(argv, tmp_path, capsys,
                                                                 monkeypatch):
    monkeypatch.setattr(Trainer, "train", lambda *a, **k: pytest.fail("training started"))
    t0 = time.perf_counter()
    assert main(["train", "--out", str(tmp_path / "run"), *argv]) == 2
    assert time.perf_counter() - t0 < 1.0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "memory" in err[0] and "iB" in err[0], err
    assert not (tmp_path / "run").exists()


def test_evaluate_above_the_limit_exits_2(capsys, monkeypatch):
    monkeypatch.setattr("hrl_from_scratch.agents.evaluate.evaluate_agent",
                        lambda *a, **k: pytest.fail("evaluation started"))
    assert main(["evaluate", "taxi_agent", "--episodes", "100000", "--length", "200",
                 "--max-memory", "1G"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "evaluating 100000 episodes" in err[0], err


def test_max_memory_is_checked(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(Trainer, "train", lambda *a, **k: pytest.fail("training started"))
    for bad in ("lots", "0", "-5G", "nan", "10Q"):
        assert main(["train", "--out", str(tmp_path), f"--max-memory={bad}"]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "--max-memory" in err[0] and repr(bad) in err[0]
