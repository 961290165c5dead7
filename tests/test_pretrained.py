"""The shipped checkpoints: each loads into the type its training returns and still gives the
numbers stated for it (info["stated"], the README's numbers written by tools/export_pretrained.py
from its own constants, not from the run), and a damaged model fails those statements."""

import json
import os
import sys

import numpy as np
import pytest

from hrl_from_scratch.core.io import load_checkpoint
from hrl_from_scratch.pretrained import Pretrained, checks, kinds, load, names, store

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
EXPECTED_TYPES = {"taxi_trainer": "Trainer", "crbm_stack": "CRBMStack",
                  "modulo_counter": "SequenceClassifier", "boundary_toy": "M3LSTM"}


def test_names_sorted_and_known():
    n = names()
    assert n == sorted(n) and all(isinstance(x, str) for x in n)
    assert {"taxi_agent", "crbm_stack", "modulo_counter", "boundary_toy"} <= set(n)


def test_unknown_name_is_a_value_error_listing_the_names():
    with pytest.raises(ValueError, match="taxi_agent") as e:
        load("taxi")
    assert "'taxi'" in str(e.value)
    with pytest.raises(ValueError):
        load(3)


@pytest.mark.parametrize("name", names())
def test_shipped_checkpoint_gives_its_stated_numbers(name):
    pre = load(name)
    assert isinstance(pre, Pretrained) and pre.name == name
    with pytest.raises(AttributeError):
        pre.name = "other"          # frozen
    info = pre.info
    for key in ("command", "training_command", "seed", "wall_seconds", "stated", "kind"):
        assert key in info, key
    assert info["command"] == f"python tools/export_pretrained.py {name}"
    assert type(pre.model).__name__ == EXPECTED_TYPES[info["kind"]]
    assert all(isinstance(v, np.ndarray) and v.ndim == 1 for v in pre.history.values())
    npz, side = store.paths(name)
    assert os.path.getsize(npz) < 600 * 1024, "keep shipped checkpoints small"
    with np.load(npz, allow_pickle=False) as data:      # no pickled objects inside
        assert "__config__" in data.files
    # the CRBM stack's full measurement takes about 35 s of CPU time (most in replaying 40
    # held-out traces); the test replays 2 per length and runs closed loops of 5 episodes,
    # which checks every 100% statement but not the mean bits (0.918, checked by the export)
    measured = checks.measure(name, pre, quick=True)
    stated = {k: v for k, v in info["stated"].items() if k not in checks.QUICK.get(name, ())}
    assert checks.failures(measured, stated) == []


def test_taxi_agent_is_the_demo_agent_and_fully_evaluated():
    """The statement is about 1,000 length-10 episodes with evaluation seed 12345."""
    pre = load("taxi_agent")
    assert pre.info["eval_episodes"] == 1000 and pre.info["eval_seed"] == 12345
    assert pre.info["stated"]["success_L10"] == ["==", 1.0]
    assert pre.model.seed == 0 and pre.model.episodes >= 72_000
    h = pre.history
    assert len(h["episodes"]) == len(h["steps"]) == len(h["oracle_steps"]) > 1000
    assert pre.model.history["steps"] == h["steps"].tolist()


def test_a_damaged_model_fails_its_statements():
    """The comparison can fail: the literal counter with its readout zeroed no longer counts."""
    pre = load("modulo_counter")
    for k, v in pre.model.params.items():
        if k.startswith("out."):
            v[...] = 0.0
    bad = checks.failures(checks.measure("modulo_counter", pre), pre.info["stated"])
    assert any(line.startswith("accuracy") for line in bad)


def test_failures_reads_every_operator():
    stated = {"a": ["==", 1.0], "b": [">=", 0.5], "c": ["<=", 2.0], "d": ["~", 1.0, 0.01]}
    assert checks.failures({"a": 1.0, "b": 0.5, "c": 2.0, "d": 1.005}, stated) == []
    bad = checks.failures({"a": 0.99, "b": 0.4, "c": 2.1, "d": 1.02}, stated)
    assert [line.split(":")[0] for line in bad] == ["a", "b", "c", "d"]
    assert checks.failures({}, {"a": ["==", 1.0]}) == ["a: stated ['==', 1.0], not measured"]


def test_store_round_trip(tmp_path):
    from hrl_from_scratch.tasks.modulo_counter import counter_model
    model = counter_model(4, "literal", np.random.default_rng(1), 1)
    parts, config = kinds.pack_counter(model, 4, "literal", 1)
    history = {"loss": [0.5, 0.25], "step": [0, 1], "ok": [True, False]}
    store.write("x", parts, config, history, {"stated": {}}, tmp_path)
    ck = load_checkpoint(tmp_path / "x.npz")           # core/io's reader accepts the layout
    assert ck.config["kind"] == "modulo_counter"
    got_parts, got_config, got_history, info = store.read("x", tmp_path)
    assert got_config == config and info == {"stated": {}}
    assert got_history["step"].dtype == np.int32 and got_history["ok"].dtype == bool
    assert got_history["loss"].dtype == np.float64
    back = kinds.unpack_counter(got_parts, got_config, got_history)
    x = np.random.default_rng(2).normal(size=(5, 3, 4))
    assert np.array_equal(back.forward(x)[0], model.forward(x)[0])
    with open(tmp_path / "x.json") as f:
        assert json.load(f) == {"stated": {}}


def test_unpack_refuses_other_shapes(tmp_path):
    from hrl_from_scratch.tasks.modulo_counter import counter_model
    model = counter_model(4, "literal", np.random.default_rng(1), 2)
    parts, config = kinds.pack_counter(model, 4, "literal", 1)     # config says 1 unit
    with pytest.raises(ValueError, match="shape"):
        kinds.unpack_counter(parts, config, {})


def test_pyproject_ships_the_data():
    if sys.version_info < (3, 11):
        pytest.skip("tomllib needs Python 3.11")
    import tomllib
    with open(os.path.join(ROOT, "pyproject.toml"), "rb") as f:
        project = tomllib.load(f)
    data = project["tool"]["setuptools"]["package-data"]["hrl_from_scratch.pretrained"]
    assert "data/*.npz" in data and "data/*.json" in data


def test_export_from_checkpoint_refuses_another_run(tmp_path):
    """taxi_agent --from-checkpoint accepts only the demo's own run."""
    sys.path.insert(0, os.path.join(ROOT, "tools"))
    try:
        import export_pretrained
    finally:
        sys.path.pop(0)
    from hrl_from_scratch.agents.config import Config
    from hrl_from_scratch.agents.curriculum import Schedule
    from hrl_from_scratch.agents.trainer import Trainer
    path = Trainer(Config.preset("default"), Schedule.fixed(6), seed=0).save(tmp_path / "c.npz")
    with pytest.raises(ValueError, match="not the demo's run"):
        export_pretrained.taxi_agent(path)


def test_trainer_round_trip_evaluates_identically(tmp_path):
    """pack -> file -> unpack gives back an agent that acts exactly like the trained one."""
    from hrl_from_scratch.agents.config import Config
    from hrl_from_scratch.agents.curriculum import Schedule
    from hrl_from_scratch.agents.evaluate import evaluate_agent
    from hrl_from_scratch.agents.trainer import Trainer
    tr = Trainer(Config.preset("default"), Schedule.curriculum(64, 6, 15), seed=3)
    tr.train(128, progress=False)
    parts, config = kinds.pack_trainer(tr)
    store.write("t", parts, config, tr.history, {"stated": {}}, tmp_path)
    got_parts, got_config, history, _ = store.read("t", tmp_path)
    back = kinds.unpack_trainer(got_parts, got_config, history)
    assert back.episodes == tr.episodes and back.slope() == tr.slope()
    assert back.history["steps"] == tr.history["steps"]
    a = evaluate_agent(tr.agent, tr.predictor, tr.config, 8, 20, 7)
    b = evaluate_agent(back.agent, back.predictor, back.config, 8, 20, 7)
    assert a == b
