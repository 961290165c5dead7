"""Trainer: resume gives exactly the uninterrupted weights; a NaN loss stops training naming the
update and leaves the last checkpoint loadable; a seeded length-6 run learns the task."""

import numpy as np
import pytest

from hrl_from_scratch.agents import actor_critic
from hrl_from_scratch.agents.config import Config
from hrl_from_scratch.agents.curriculum import Schedule
from hrl_from_scratch.agents.evaluate import evaluate_agent
from hrl_from_scratch.agents.trainer import Trainer, checkpoint_path
from hrl_from_scratch.core.io import load_checkpoint

SMALL = dict(hidden_sizes=(4, 4), num_agents=4, checkpoint_every=3, replay_start=0.3,
             target_every=2, intrinsic_c=0.1)
# the default recipe up to the 28,000-episode demo (docs/experiments/removed_config_fields.md)
DUELING = dict(critic="dueling", eps_end=0.0, eps_decay_episodes=40_000, lr_end=0.0,
               replay_start=0.0, z_bias=0.0, slope_end=0.0, peepholes=False, z_penalty=0.0,
               p_no_packet=0.0, start="on_base", noop_penalty=0.0)


def same_state(a, b):
    for k in a.params:
        np.testing.assert_array_equal(a.params[k], b.params[k], err_msg=k)
    for k in a.pred_params:
        np.testing.assert_array_equal(a.pred_params[k], b.pred_params[k], err_msg=k)
    assert a.opt.t == b.opt.t and a.episodes == b.episodes
    assert a.rng.bit_generator.state == b.rng.bit_generator.state


@pytest.mark.parametrize("arch", ["m3lstm", "lstm"])
def test_resume_equals_uninterrupted(tmp_path, arch):
    over = {**SMALL, "arch": arch, **({"hidden_sizes": (5,)} if arch == "lstm" else {})}
    cfg = Config.preset("default", **over)
    sched = Schedule.parse("6:16,6-8")
    full = Trainer(cfg, sched, seed=3).train(40, progress=False)
    part = Trainer(cfg, sched, seed=3).train(24, out=tmp_path, progress=False)
    resumed = Trainer.load(checkpoint_path(tmp_path)).train(40, progress=False)
    same_state(full, resumed)
    assert part.updates == 6 and resumed.updates == full.updates == 10
    assert resumed.history["steps"] == full.history["steps"]


def test_learning_rate_decays_linearly_between_the_given_episodes():
    cfg = Config.preset("default", num_agents=4, lr=1e-2, lr_end=1e-3, lr_decay_start=8,
                        lr_decay_episodes=8)
    tr = Trainer(cfg, Schedule.fixed(6), seed=0)
    seen = []
    for _ in range(5):
        seen.append(tr.learning_rate())
        tr.update()
        assert tr.opt.lr == seen[-1]
    np.testing.assert_allclose(seen, [1e-2, 1e-2, 1e-2, 5.5e-3, 1e-3])
    assert tr.learning_rate() == pytest.approx(1e-3)
    assert Trainer(Config.preset("default", lr=2e-3), seed=0).learning_rate() == 2e-3
    sub = Trainer(Config(num_agents=2, lr_decay_start=36_000, lr_decay_episodes=54_000), seed=0)
    sub.update()
    assert sub.opt.lr == 3e-3 and sub.config.critic == "compositional"


def test_nan_loss_names_the_update_and_keeps_the_checkpoint(tmp_path, monkeypatch):
    cfg = Config.preset("default", **SMALL)
    tr = Trainer(cfg, Schedule.fixed(6), seed=0)
    real = actor_critic.critic_loss
    calls = {"n": 0}

    def poisoned(*args):
        calls["n"] += 1
        loss, dQ = real(*args)
        return (float("nan"), dQ) if calls["n"] == 5 else (loss, dQ)

    monkeypatch.setattr(actor_critic, "critic_loss", poisoned)
    with pytest.raises(FloatingPointError, match="update 4"):
        tr.train(100, out=tmp_path, progress=False)
    ck = load_checkpoint(checkpoint_path(tmp_path))
    assert int(ck.extra["updates"]) == 3
    assert all(np.isfinite(v).all() for v in ck.params.values())
    assert Trainer.load(checkpoint_path(tmp_path)).updates == 3


@pytest.mark.slow
def test_seeded_length_6_run_learns():
    """A fast variant of the DUELING configuration (16 agents, lr 1e-2) reaches >= 90% greedy
    success on fresh length-6 episodes after 6,144 episodes (about a minute on the loaded 2-core
    machine).
    This is the configuration the test always ran (the default before the default took the
    compositional critic); the default's own fast variant sits at 62.5% on length 6 from 6,144
    to 12,288 episodes at lr 1e-2, and reaches 89.5% only after 16,384 episodes at its lr 3e-3."""
    cfg = Config(**{**DUELING, "num_agents": 16, "lr": 1e-2})
    assert cfg.critic == "dueling" and cfg.p_no_packet == 0.0
    tr = Trainer(cfg, Schedule.fixed(6), seed=0).train(6144, progress=False)
    report = evaluate_agent(tr.agent, tr.predictor, cfg, 6, 200, seed=11)
    assert report["success_rate"] >= 0.9, report["success_rate"]


def test_slope_anneals_linearly_in_every_network_and_survives_resume(tmp_path):
    cfg = Config(**SMALL, gating="discrete", slope_end=3.0,
                        slope_anneal_episodes=8)
    tr = Trainer(cfg, Schedule.fixed(6), seed=0)
    seen = []
    for _ in range(4):
        seen.append(tr.slope())
        tr.update()
        nets = (tr.agent, tr.predictor, tr.target)
        assert all(net.base.net.slope == seen[-1] for net in nets)
    np.testing.assert_allclose(seen, [1.0, 2.0, 3.0, 3.0])
    assert Trainer(Config.preset("default"), seed=0).slope() == 1.0
    part = Trainer(cfg, Schedule.fixed(6), seed=0).train(4, out=tmp_path, progress=False)
    assert part.slope() == 2.0
    resumed = Trainer.load(checkpoint_path(tmp_path))
    assert resumed.agent.base.net.slope == 2.0
    resumed.train(16, progress=False)
    same_state(tr, resumed)
