"""Small trained models shipped inside the package, with the training histories behind their
learning-curve figures, so a lesson can show a trained model in seconds.

    from hrl_from_scratch.pretrained import load, names
    names()                       # ['boundary_toy', ..., 'taxi_agent', ...]
    pre = load("taxi_agent")
    pre.model                     # the trained object (below), as the training code returns it
    pre.history                   # {key: 1-D numpy array}, possibly empty
    pre.info                      # the JSON sidecar: how it was made and what it gives

`info` holds at least "command" (the one command that makes the file,
`python tools/export_pretrained.py NAME`), "training_command" (the README's command for the same
training), "seed", "wall_seconds" (of the training, on the machine that exported it), "stated"
(the numbers the README states for it, {number: [op, value]}, see checks.py) and
"measured_at_export".

What `model` is, by name:
    taxi_agent             a Trainer (agents/trainer.py): `.agent`, `.predictor`, `.config`,
                           `.history`; the demo's run, `Config.preset("default")`, the
                           curriculum 16,000 episodes on length 6 then lengths 6-15 to 72,000,
                           training seed 0
    taxi_agent_length6     a Trainer: the transfer experiment's length-6 model (seed 0, trained on
                           length 6 until 95% training success), the parent of the transfer run;
                           its history is the length-6 phase (Fig. 34)
    taxi_transfer          a Trainer: that model trained on lengths 6-15 until 95% success; its
                           history holds both phases (`info["switch"]` is the episode where the
                           6-15 phase starts; Fig. 35)
    taxi_scratch           a Trainer: the same budget on lengths 6-15 from scratch (Fig. 35's
                           comparison)
    taxi_flat_lstm         a Trainer: notebook 07's flat baseline, the demo's recipe and curriculum
                           (seed 0, 72,000 episodes) with one LSTM layer of 15 units
    crbm_stack             a CRBMStack (rbm/stack.py); history: the free energy per epoch and level
    modulo_counter         the literal counter, a SequenceClassifier over an MDLSTMSequence
                           (tasks/modulo_counter.py); history: the train_counter history
    modulo_counter_memory  the memory (tick) counter, same type
    boundary_toy*          an M3LSTM (rnn/m3lstm.py) trained on the boundary toy
                           (tasks/boundary_toy.py); its readout head is `pre.parts["head"]` and
                           `pre.model.slope` is the slope training ended at (`info["slope"]`)

A Trainer comes back with fresh optimiser states and an empty trajectory store: it evaluates
exactly like the trained run, but training on from it is not the continuation of that run
(resume a run with `Trainer.load` on its own checkpoint instead).

Every name is made by one command, `python tools/export_pretrained.py NAME` (or `all`), which
runs the training the README states for it and writes `data/NAME.npz` (weights and history,
no pickle) and `data/NAME.json` (this `info`). `tests/test_pretrained.py` loads each one and
checks it still gives the numbers `info["stated"]` holds.
"""

import os
from dataclasses import dataclass, field

from hrl_from_scratch.pretrained import kinds, store

__all__ = ["Pretrained", "load", "load_file", "names", "info"]


@dataclass(frozen=True)
class Pretrained:
    name: str
    model: object
    history: dict
    info: dict
    parts: dict = field(default_factory=dict)   # other trained objects (the toy's readout head)


def names():
    """The shipped checkpoints, sorted."""
    if not os.path.isdir(store.DATA_DIR):
        return []
    return sorted(f[:-4] for f in os.listdir(store.DATA_DIR)
                  if f.endswith(".npz") and os.path.isfile(store.paths(f[:-4])[1]))


def load(name):
    """The shipped checkpoint `name` as a Pretrained; ValueError for an unknown name."""
    available = names()
    if not isinstance(name, str) or name not in available:
        raise ValueError(f"name: expected one of {available}, got {name!r}")
    return _unpack(name, *store.read(name))


def load_file(path):
    """A shipped model's .npz at `path` (a copy anywhere), with its .json sidecar if one lies
    beside it ({} otherwise); ValueError (core.io.CheckpointError) for any other file."""
    parts, config, history, info = store.read_file(path)
    return _unpack(os.path.basename(os.fspath(path)).removesuffix(".npz"), parts, config,
                   history, info)


def info(name):
    """The JSON sidecar of shipped model `name` (how it was made, its stated numbers)."""
    if name not in names():
        raise ValueError(f"name: expected one of {names()}, got {name!r}")
    return store.read_info(store.paths(name)[1])


def _unpack(name, parts, config, history, info):
    kind = config.get("kind")
    if kind not in kinds.UNPACK:
        raise ValueError(f"{name}: the file's kind {kind!r} is not one of {sorted(kinds.UNPACK)}")
    model = kinds.UNPACK[kind](parts, config, history)
    extra = {}
    if kind == "boundary_toy":
        model, extra["head"] = model
    return Pretrained(name, model, history, info, extra)
