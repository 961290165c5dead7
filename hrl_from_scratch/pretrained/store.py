"""The files of a shipped checkpoint: `data/<name>.npz` (weights and history) beside
`data/<name>.json` (how it was made and the numbers it is stated to give).

The .npz follows core/io.py's checkpoint layout (params/<part>/<key>, extra/history/<key>,
__config__ JSON, __format__; no generator state, no optimiser state), so load_checkpoint reads
it with allow_pickle=False. It is written compressed (np.savez_compressed) and atomically: a
temporary file in the same folder, then os.replace.
"""

import json
import os

import numpy as np

from hrl_from_scratch.core.io import FORMAT, atomic_write, load_checkpoint

DATA_DIR = os.path.join(os.path.dirname(os.path.abspath(__file__)), "data")


def paths(name, folder=None):
    """(npz path, json path) of checkpoint `name` in `folder` (default: the package's data)."""
    folder = DATA_DIR if folder is None else os.fspath(folder)
    return os.path.join(folder, f"{name}.npz"), os.path.join(folder, f"{name}.json")


def compact(values):
    """A 1-D history array in a small exact dtype: bool stays bool, integers become int32
    (an episode count or a step count), everything else float64."""
    a = np.asarray(values)
    if a.ndim != 1:
        raise ValueError(f"history: expected 1-D sequences, got shape {a.shape}")
    if a.dtype == bool:
        return a
    if a.dtype.kind in "iu":
        if a.size and np.abs(a).max() >= 2 ** 31:
            raise ValueError("history: an integer beyond int32's range")
        return a.astype(np.int32)
    return a.astype(np.float64)


def write(name, parts, config, history, info, folder=None):
    """Write `name`: parts {part: {key: array}}, config (JSON, what rebuilds the model),
    history {key: 1-D sequence}, info (JSON sidecar). Returns the two paths."""
    npz, side = paths(name, folder)
    arrays = {f"params/{p}/{k}": np.asarray(v) for p, d in parts.items() for k, v in d.items()}
    arrays.update({f"extra/history/{k}": compact(v) for k, v in history.items()})
    for key, a in arrays.items():
        if a.dtype == object:
            raise ValueError(f"{key}: expected a numeric array, got an object array")
    arrays["__config__"] = np.array(json.dumps(config, sort_keys=True))
    arrays["__rng__"] = np.array(json.dumps(None))
    arrays["__format__"] = np.array(FORMAT)
    os.makedirs(os.path.dirname(npz), exist_ok=True)
    # package data: readable by everyone, like any installed file
    atomic_write(npz, lambda f: np.savez_compressed(f, **arrays), "wb", permissions=0o644)
    atomic_write(side, lambda f: f.write(json.dumps(info, indent=2, sort_keys=True) + "\n"), "w",
                 permissions=0o644)
    return npz, side


def read(name, folder=None):
    """(parts {part: {key: array}}, config, history {key: array}, info) of checkpoint `name`."""
    npz, side = paths(name, folder)
    parts, config, history, _ = read_file(npz, sidecar=False)
    return parts, config, history, read_info(side)


def read_info(side):
    with open(side) as f:
        return json.load(f)


def read_file(npz, sidecar=True):
    """read() of a shipped model's file at any path; info from the .json beside it, or {}."""
    npz = os.fspath(npz)
    ck = load_checkpoint(npz)
    parts = {}
    for key, v in ck.params.items():
        part, _, k = key.partition("/")
        parts.setdefault(part, {})[k] = v
    prefix = "history/"
    history = {k[len(prefix):]: v for k, v in ck.extra.items() if k.startswith(prefix)}
    side = npz.removesuffix(".npz") + ".json"
    info = read_info(side) if sidecar and os.path.isfile(side) else {}
    return parts, ck.config, history, info
