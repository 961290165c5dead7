"""Fixtures shared by the command-line tests."""

import pytest


@pytest.fixture
def no_work(monkeypatch):
    """A mistake must be refused before any work starts: training, evaluating or the demo fail
    loudly if they are reached."""
    import hrl_from_scratch.demo  # noqa: F401  (imported first: it binds evaluate_agent)
    from hrl_from_scratch.agents import evaluate, trainer

    def refuse(*args, **kwargs):
        raise AssertionError("work started before the arguments were refused")

    monkeypatch.setattr(trainer.Trainer, "train", refuse)
    monkeypatch.setattr(evaluate, "evaluate_agent", refuse)
    monkeypatch.setattr("hrl_from_scratch.demo.run_demo", refuse)
