import numpy as np
import pytest
from agentviz_examples import TABLE5, from_table, table5_trace

from hrl_from_scratch.agents.config import Config
from hrl_from_scratch.agents.networks import ActorCritic, Predictor
from hrl_from_scratch.agents.patrol import (
    longest_run,
    packet_free_layouts,
    patrol_counts,
    patrol_rows,
    patrol_summary,
)
from hrl_from_scratch.envs.taxi_rules import TABLE4_LAYOUT, start_cells


def test_the_dissertations_table5_patrols():
    c = patrol_counts(table5_trace())
    assert c == {"drops": 0, "picks": 0, "drops_on_base": 0, "drops_on_edge": 0,
                 "picks_on_base": 0, "left_turns": 1, "right_turns": 1, "inner_turns": 0,
                 "edge_presses": 0, "longest_stay": 1, "steps": 18, "patrols": True}


def test_a_drop_or_a_missing_edge_turn_is_not_a_patrol():
    dropped = dict(TABLE5, actions=TABLE5["actions"][:-1] + "3")   # drop at the left edge
    c = patrol_counts(from_table(dropped, terminated=False))
    assert c["drops"] == 1 and c["left_turns"] == 0 and not c["patrols"]
    assert c["drops_on_edge"] == 1 and c["drops_on_base"] == 0
    pressed = dict(TABLE5, actions=TABLE5["actions"][:-1] + "0")   # presses into the edge
    c = patrol_counts(from_table(pressed, terminated=False))
    assert c["edge_presses"] == 1 and c["left_turns"] == 0 and not c["patrols"]
    assert c["longest_stay"] == 1      # the press is the last action: no row after it


def test_longest_stay():
    assert longest_run(np.array([1, 2, 2, 2, 3, 3])) == 3
    assert longest_run(np.array([4])) == 1


def test_layout_sets():
    every = packet_free_layouts(range(6, 16))
    assert len(every) == sum(L * L for L in range(6, 16)) and TABLE4_LAYOUT in every
    start = packet_free_layouts(range(6, 16), "start")
    assert len(start) == sum(len(start_cells(L)) ** 2 for L in range(6, 16))
    assert set(start) < set(every) and TABLE4_LAYOUT not in start
    assert all(lay.packet is None for lay in every)
    with pytest.raises(ValueError, match="which"):
        packet_free_layouts([6], "some")


def test_rows_and_summary_of_an_untrained_agent():
    config = Config.preset("default")
    rng = np.random.default_rng(0)
    agent, predictor = ActorCritic(config, rng), Predictor(config, rng)
    layouts = packet_free_layouts([6, 7], "start")
    rows = patrol_rows(agent, predictor, config, layouts)
    assert [(r["length"], r["base"], r["cart"]) for r in rows] == [lay[:3] for lay in layouts]
    assert all(r["steps"] == config.max_steps_factor * r["length"] for r in rows)
    s = patrol_summary(rows)
    assert s["layouts"] == len(layouts)
    assert s["patrol"] == sum(r["patrols"] for r in rows)
    assert s["drops"] == sum(r["drops"] for r in rows)
