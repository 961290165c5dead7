"""benchmarks/recurrent_ppo.py: RecurrentPPO sees the default agent's inputs on the same taxi, the
scores are the evaluation's, and a tiny run of both produces the table."""

import numpy as np
import pytest

from benchmarks import recurrent_ppo as rp
from hrl_from_scratch.agents.baselines import scripted_steps
from hrl_from_scratch.agents.evaluate import evaluation_layouts
from hrl_from_scratch.agents.rollout import make_input
from hrl_from_scratch.envs.vector import VectorTaxi

TINY = dict(ppo_steps=1_280, ours_episodes=64, eval_every=640, eval_episodes=20)


def test_ppo_env_reads_the_default_recipes_inputs():
    """Step for step, the wrapped Gymnasium taxi gives make_input's [bits, a_{t-1}, r_{t-1}]
    of the VectorTaxi the library trains on, for the same layout and actions."""
    pytest.importorskip("gymnasium")
    config = rp.recipe()
    env = rp.ppo_env(7, config, seed=0)
    layout = evaluation_layouts(7, 1, seed=3)[0]
    x, _ = env.reset(options={"layout": layout})
    vec = VectorTaxi([7])
    obs, _ = vec.reset(seed=0, options={"layouts": [layout]})
    prev_a, prev_r = np.full(1, -1), np.zeros(1)
    for a in (1, 1, 0, 2, 3, 0, 0):
        want = make_input(config, obs, prev_a, prev_r)[0].astype(np.float32)  # sb3: float32
        np.testing.assert_array_equal(x, want)
        assert x.shape == (config.input_size,) and x.dtype == np.float32
        x, r, term, trunc, _ = env.step(a)
        obs, r_vec, term_vec, _, _ = vec.step(np.array([a]))
        assert r == r_vec[0] and term == term_vec[0]
        prev_a, prev_r = np.array([a]), r_vec
        if term or trunc:
            break


def test_score_is_success_and_the_mean_ratio_to_scripted():
    layouts = evaluation_layouts(10, 30, seed=1)
    scripted = scripted_steps(layouts, 40)
    assert rp.score(scripted, np.ones(30, bool), layouts) == (1.0, 1.0)
    s, r = rp.score(2 * scripted, np.arange(30) < 15, layouts)
    assert s == 0.5 and r == pytest.approx(2.0)


def test_progress_keeps_the_first_evaluation_that_meets_the_criterion():
    p = rp.Progress("x", log=lambda msg: None)
    p.record(10, 1.0, 1.0, 1.0, 1.02)      # ratio too high
    p.record(20, 2.0, 2.0, 0.98, 1.0)      # success too low
    p.record(30, 3.0, 3.0, 0.99, 1.01)
    p.record(40, 4.0, 4.0, 1.0, 1.0)
    assert p.first["steps"] == 30 and len(p.curve) == 4


def test_a_tiny_run_of_both_gives_the_table(capsys):
    pytest.importorskip("sb3_contrib")
    pytest.importorskip("torch")
    rows = []
    for run in (rp.run_ours, rp.run_ppo):
        progress, total, steps, final = run(TINY, log=lambda msg: None)
        assert steps >= TINY["ppo_steps"] // 2 and len(progress.curve) >= 1
        assert set(final) == set(rp.FINAL_LENGTHS)
        assert all(0.0 <= s <= 1.0 and r >= 0.9 for s, r in final.values())
        rows.append(rp.row("agent", progress, total, steps, final))
    table = rp.markdown(rows)
    assert table.count("\n") == 3 and all(len(r) == len(rp.HEAD) for r in rows)
