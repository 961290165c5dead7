from fractions import Fraction

import pytest

from hrl_from_scratch.agents.baselines import oracle_steps, scripted_steps
from hrl_from_scratch.agents.belief_search import optimal_mean_steps, optimal_total_steps
from hrl_from_scratch.envs import TABLE2_LAYOUT, TABLE4_LAYOUT, Layout, all_layouts


@pytest.mark.parametrize("length", range(4, 11))
def test_no_policy_seeing_the_four_bits_beats_the_scripted_policy(length):
    layouts = all_layouts(length)
    best = optimal_total_steps(layouts)
    assert best == int(scripted_steps(layouts).sum()) == (length + 2) * len(layouts)


@pytest.mark.parametrize("length", range(4, 10))
def test_the_scripted_policy_is_also_optimal_under_the_random_start(length):
    layouts = all_layouts(length, "random")
    assert optimal_total_steps(layouts) == int(scripted_steps(layouts).sum())


def test_one_known_layout_costs_the_oracle_path():
    for lay in all_layouts(7, "random"):
        assert optimal_total_steps([lay]) == oracle_steps(lay)


def test_truncation_counts_every_step_taken():
    assert optimal_total_steps(all_layouts(10), max_steps=1) == len(all_layouts(10))
    short = optimal_mean_steps(all_layouts(10), max_steps=12)
    assert short < 12 and short == Fraction(88, 9)
    assert optimal_total_steps([TABLE2_LAYOUT], max_steps=13) == 13


def test_bad_layout_sets_raise():
    with pytest.raises(ValueError, match="one track length"):
        optimal_total_steps([TABLE2_LAYOUT, Layout(6, 1, 1, 3)])
    with pytest.raises(ValueError, match="packet"):
        optimal_total_steps([TABLE4_LAYOUT])
