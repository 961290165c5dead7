"""core/threads.py: the BLAS thread limit the library's entry points run under."""

import pytest
from threadpoolctl import threadpool_info

from hrl_from_scratch.agents.config import Config
from hrl_from_scratch.agents.curriculum import Schedule
from hrl_from_scratch.agents.trainer import Trainer
from hrl_from_scratch.cli import main
from hrl_from_scratch.core.threads import ENV_VAR, blas_threads, limit_threads, thread_count


def blas_counts():
    return {lib["num_threads"] for lib in threadpool_info() if lib["user_api"] == "blas"}


def test_the_count_comes_from_the_argument_the_variable_or_one(monkeypatch):
    monkeypatch.delenv(ENV_VAR, raising=False)
    assert thread_count() == 1 and thread_count(3) == 3
    monkeypatch.setenv(ENV_VAR, "2")
    assert thread_count() == 2 and thread_count(4) == 4
    for bad in ("0", "two", "-1", "1.5"):
        monkeypatch.setenv(ENV_VAR, bad)
        with pytest.raises(ValueError, match=ENV_VAR):
            thread_count()
    for bad in (0, -2, 1.0, True, "2"):
        with pytest.raises(ValueError, match="threads"):
            thread_count(bad)


def test_a_block_limits_blas_and_a_nested_one_keeps_its_count(monkeypatch):
    monkeypatch.delenv(ENV_VAR, raising=False)
    with blas_threads(2):
        assert blas_counts() == {2}
        with blas_threads():           # an entry point called inside: keeps 2
            assert blas_counts() == {2}
        with blas_threads(1):
            assert blas_counts() == {1}
        assert blas_counts() == {2}
    with blas_threads():
        assert blas_counts() == {1}


def test_the_trainer_runs_under_the_limit(monkeypatch):
    """Trainer.train (the agents' entry point) sets the count for every update it runs."""
    seen = []
    monkeypatch.setattr(Trainer, "update", lambda self: seen.append(blas_counts()) or
                        setattr(self, "episodes", self.episodes + 8))
    trainer = Trainer(Config.preset("dissertation"), Schedule.fixed(6), seed=0)
    monkeypatch.setenv(ENV_VAR, "2")
    trainer.train(8, progress=False)
    monkeypatch.delenv(ENV_VAR)
    trainer.train(16, progress=False)
    assert seen == [{2}, {1}]


def test_decorated_function_is_unchanged_otherwise():
    @limit_threads
    def f(a, b=2):
        """doc"""
        return a + b, blas_counts()

    assert f(1, b=3) == (4, {1}) and f.__doc__ == "doc" and f.__name__ == "f"


@pytest.mark.parametrize("argv", [["train", "--out", "x", "--threads", "0"],
                                  ["evaluate", "missing.npz", "--threads", "300"],
                                  ["demo", "--threads", "-1"]])
def test_cli_refuses_a_bad_thread_count(argv, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "--threads" in err and len(err.strip().splitlines()) == 1


def test_cli_refuses_a_bad_variable(monkeypatch, capsys, tmp_path):
    monkeypatch.setenv(ENV_VAR, "many")
    assert main(["train", "--out", str(tmp_path), "--episodes", "8"]) == 2
    assert ENV_VAR in capsys.readouterr().err


def test_cli_train_runs_with_the_threads_asked_for(monkeypatch, tmp_path):
    seen = []
    real = Trainer.update

    def update(self):
        seen.append(blas_counts())
        return real(self)

    monkeypatch.setattr(Trainer, "update", update)
    assert main(["train", "--out", str(tmp_path), "--episodes", "4", "--agents", "4",
                 "--threads", "2", "--no-progress", "--preset", "dissertation"]) == 0
    assert seen and all(s == {2} for s in seen)
