"""Fuzzing the command line: argument vectors and `--set` values drawn from the documented
ranges and just beyond them. Every vector either reaches the work (training or evaluation,
replaced here by a stand-in that stops at once) or exits 2 with one line within a second; none
prints a traceback."""

import dataclasses
import json
import math
import shutil
import tempfile
import time

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hrl_from_scratch.agents.config import CHOICES, FLOAT_RANGES, INT_RANGES, REMOVED, Config
from hrl_from_scratch.cli import main


class Reached(Exception):
    """The arguments were accepted and the work would start here."""


def _reached(*args, **kwargs):
    raise Reached


@pytest.fixture
def stand_ins(monkeypatch):
    import hrl_from_scratch.demo  # noqa: F401  (imported first: it binds evaluate_agent)
    from hrl_from_scratch.agents import evaluate, trainer

    monkeypatch.setattr(trainer, "Trainer", _reached)
    monkeypatch.setattr(evaluate, "evaluate_agent", _reached)


def around(low, high):
    """Integers in [low, high], at its edges and just beyond."""
    edges = [low - 1, low, high, high + 1]
    return st.one_of(st.sampled_from(edges), st.integers(low - 2, high + 2),
                     st.integers(-2**64, 2**64))


def float_values(low, high):
    return st.one_of(st.floats(allow_nan=True, allow_infinity=True),
                     st.floats(low - 1.0, high + 1.0), st.sampled_from([low, high]))


def set_item():
    """KEY=VALUE for --set: every field with values of its type around its range, values of
    the wrong type, removed and unknown keys."""
    fields = [f.name for f in dataclasses.fields(Config)]
    key = st.sampled_from(fields + list(REMOVED) + ["gama", ""])

    def value(k):
        if k in INT_RANGES:
            v = around(*INT_RANGES[k]).map(json.dumps)
        elif k in FLOAT_RANGES:
            low, high, _ = FLOAT_RANGES[k]
            v = float_values(low, high).map(
                lambda x: "NaN" if math.isnan(x) else json.dumps(x))
        elif k in CHOICES:
            v = st.sampled_from(list(CHOICES[k]) + ["nope", "1", '"x"'])
        elif k == "hidden_sizes":
            v = st.lists(around(1, 512), max_size=10).map(json.dumps)
        else:
            v = st.sampled_from(["true", "false", "1", "yes", "[1]"])
        return st.one_of(v, st.text(max_size=8)).map(lambda text: f"{k}={text}")

    return key.flatmap(value)


def schedule():
    phase = st.tuples(around(4, 200), st.one_of(st.none(), around(4, 200)),
                      st.one_of(st.none(), around(1, 10_000_000))).map(
        lambda p: f"{p[0]}{'' if p[1] is None else f'-{p[1]}'}"
                  f"{'' if p[2] is None else f':{p[2]}'}")
    return st.one_of(st.lists(phase, min_size=1, max_size=3).map(",".join),
                     st.text(max_size=10))


FLAGS = {
    "--length": around(4, 200).map(str), "--max-length": around(4, 200).map(str),
    "--first-episodes": around(0, 10_000_000).map(str),
    "--episodes": around(1, 10_000_000).map(str), "--agents": around(1, 1024).map(str),
    "--seed": around(0, 2**63 - 1).map(str),
    "--hidden": st.lists(around(1, 512), min_size=0, max_size=4).map(
        lambda h: ",".join(map(str, h))),
    "--schedule": schedule(), "--arch": st.sampled_from(["m3lstm", "lstm", "gru"]),
    "--preset": st.sampled_from(["default", "dissertation", "dueling"]),
    "--gating": st.sampled_from(["soft", "discrete", "hard"]),
    "--max-memory": st.sampled_from(["1M", "100M", "4G", "1T", "0", "lots", "0.5K"]),
}


def train_argv():
    flags = st.dictionaries(st.sampled_from(sorted(FLAGS)), st.just(None), max_size=6)
    return st.tuples(flags.flatmap(lambda d: st.fixed_dictionaries(
        {k: FLAGS[k] for k in d})), st.lists(set_item(), max_size=3))


def _run(argv, capsys):
    """(outcome, stderr lines, CPU seconds): outcome 'work' or the exit code. CPU time, not
    wall time: the machine the tests run on may be shared."""
    capsys.readouterr()
    t0 = time.process_time()
    try:
        outcome = main(argv)
    except Reached:
        outcome = "work"
    except SystemExit as e:          # argparse: a flag's syntax
        outcome = e.code
    return outcome, capsys.readouterr().err.strip().splitlines(), time.process_time() - t0


def _check(argv, outcome, err, seconds):
    assert outcome in ("work", 2), (argv, outcome, err)
    if outcome == 2:
        assert len(err) == 1 and "Traceback" not in err[0], (argv, err)
        assert seconds < 1.0, (" ".join(argv), seconds)


@settings(max_examples=250, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(train_argv())
def test_train_argv_is_accepted_or_refused_in_one_line(stand_ins, capsys, drawn):
    flags, sets = drawn
    out = tempfile.mkdtemp()
    try:
        argv = ["train", "--out", f"{out}/run", "--no-progress"]
        for k, v in flags.items():
            argv += [f"{k}={v}"]
        for item in sets:
            argv += ["--set", item]
        _check(argv, *_run(argv, capsys))
    finally:
        shutil.rmtree(out)


EVAL_FLAGS = {"--length": around(4, 200).map(str), "--episodes": around(1, 100_000).map(str),
              "--seed": around(0, 2**63 - 1).map(str), "--max-memory": FLAGS["--max-memory"]}
TARGETS = ["taxi_agent", "crbm_stack", "no_such_model", "", "/",
           "hrl_from_scratch/pretrained/data/taxi_agent.npz"]


def evaluate_argv():
    flags = st.dictionaries(st.sampled_from(sorted(EVAL_FLAGS)), st.just(None), max_size=4)
    return st.tuples(st.sampled_from(TARGETS), flags.flatmap(
        lambda d: st.fixed_dictionaries({k: EVAL_FLAGS[k] for k in d})))


@settings(max_examples=60, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(evaluate_argv())
def test_evaluate_argv_is_accepted_or_refused_in_one_line(stand_ins, capsys, drawn):
    target, flags = drawn
    argv = ["evaluate", target, *(f"{k}={v}" for k, v in flags.items())]
    _check(argv, *_run(argv, capsys))
