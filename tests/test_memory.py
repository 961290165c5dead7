"""The memory estimate is close to what a run allocates (tracemalloc's traced peak); the CLI's
refusals are in test_cli_reliability.py."""

import tracemalloc

import pytest

from hrl_from_scratch.agents import memory
from hrl_from_scratch.agents.config import Config
from hrl_from_scratch.agents.curriculum import Schedule
from hrl_from_scratch.agents.evaluate import evaluate_agent
from hrl_from_scratch.agents.trainer import Trainer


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
