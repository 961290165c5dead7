import pickle

import numpy as np
import pytest

from hrl_from_scratch.core import io
from hrl_from_scratch.core.io import (
    CheckpointError,
    assign_params,
    load_checkpoint,
    save_checkpoint,
)


def _params(seed=0):
    rng = np.random.default_rng(seed)
    return {"W": rng.normal(size=(3, 4)), "b": rng.normal(size=4).astype(np.float32)}


def test_round_trip_is_exact(tmp_path):
    rng = np.random.default_rng(5)
    rng.normal(size=10)  # advance the generator
    params, config = _params(), {"hidden": 5, "gating": "soft", "lengths": [6, 15]}
    path = save_checkpoint(tmp_path / "ck.npz", params, config, rng,
                           optim={"t": np.array(3)}, extra={"episode": np.array(12)})
    ck = load_checkpoint(path)
    for k in params:
        np.testing.assert_array_equal(ck.params[k], params[k])
        assert ck.params[k].dtype == params[k].dtype
    assert ck.config == config
    assert int(ck.optim["t"]) == 3 and int(ck.extra["episode"]) == 12
    np.testing.assert_array_equal(ck.rng().normal(size=5), rng.normal(size=5))


def test_interrupted_write_leaves_the_old_file_intact(tmp_path, monkeypatch):
    path = tmp_path / "ck.npz"
    save_checkpoint(path, _params(0))

    def crash(*args, **kwargs):
        raise KeyboardInterrupt("killed mid-write")

    monkeypatch.setattr(io.np, "savez", crash)
    with pytest.raises(KeyboardInterrupt):
        save_checkpoint(path, _params(1))
    np.testing.assert_array_equal(load_checkpoint(path).params["W"], _params(0)["W"])
    assert [p.name for p in tmp_path.iterdir()] == ["ck.npz"]  # no temp file left behind


def test_pickle_bearing_file_is_refused(tmp_path):
    path = tmp_path / "evil.npz"
    np.savez(path, __format__=np.array(1), payload=np.array([{"a": 1}], dtype=object))
    with pytest.raises(CheckpointError, match="evil.npz.*pickled"):
        load_checkpoint(path)


def test_truncated_file_is_refused(tmp_path):
    path = save_checkpoint(tmp_path / "ck.npz", _params())
    data = open(path, "rb").read()
    open(path, "wb").write(data[: len(data) // 2])
    with pytest.raises(CheckpointError, match="truncated"):
        load_checkpoint(path)


def test_foreign_files_are_refused(tmp_path):
    path = tmp_path / "other.npz"
    np.savez(path, W=np.zeros(3))
    with pytest.raises(CheckpointError, match="not a checkpoint of this library: it has no"):
        load_checkpoint(path)
    raw = tmp_path / "raw.npz"
    raw.write_bytes(pickle.dumps({"W": 1}))
    with pytest.raises(CheckpointError):
        load_checkpoint(raw)
    with pytest.raises(CheckpointError, match="no such file"):
        load_checkpoint(tmp_path / "missing.npz")


def test_assign_params_checks_architecture():
    params = _params()
    with pytest.raises(CheckpointError, match="names"):
        assign_params(params, {"W": np.zeros((3, 4))})
    with pytest.raises(CheckpointError, match="shape"):
        assign_params(params, {"W": np.zeros((4, 4)), "b": np.zeros(4)})
    W = params["W"]
    assign_params(params, {"W": np.ones((3, 4)), "b": np.ones(4)})
    assert params["W"] is W and np.all(W == 1.0)


def test_object_arrays_are_not_saved(tmp_path):
    with pytest.raises(ValueError, match="params/W"):
        save_checkpoint(tmp_path / "x.npz", {"W": np.array([None], dtype=object)})
