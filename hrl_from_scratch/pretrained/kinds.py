"""How each kind of trained object becomes arrays + a JSON config, and back.

A kind is a pair of functions: `pack(obj) -> (parts, config)` with parts {part: {key: array}}
(the parameter dicts, by reference) and config the JSON that rebuilds the architecture, and
`unpack(parts, config, history) -> obj`, which builds the same architecture and copies the
weights in (core/io.assign_params, which checks every name and shape).
"""

from dataclasses import asdict

import numpy as np

from hrl_from_scratch.core.io import assign_params


def _assign(targets, parts, source):
    if set(parts) != set(targets):
        raise ValueError(f"{source}: expected parts {sorted(targets)}, the file holds "
                         f"{sorted(parts)}")
    for part, params in targets.items():
        assign_params(params, parts[part], f"{source} part {part!r}")


# ------------------------------------------------------------------ the taxi agent (a Trainer)
def pack_trainer(trainer):
    """The agent, predictor (and target network) weights; the config, schedule and counters."""
    from hrl_from_scratch.agents.networks import flat_params
    parts = {"agent": trainer.params, "predictor": trainer.pred_params}
    if trainer.target is not None:
        parts["target"] = flat_params(trainer.target.parts)
    config = {"kind": "taxi_trainer", "agent_config": trainer.config.to_dict(),
              "schedule": trainer.schedule.to_text(), "seed": trainer.seed,
              "episodes": trainer.episodes, "updates": trainer.updates}
    return parts, config


def unpack_trainer(parts, config, history):
    """A Trainer with the trained weights, its episode and update counters, and `history` as
    its training history (lists, as Trainer keeps them). Its optimiser states and trajectory
    store are fresh, so training on from here is not the continuation of the original run."""
    from hrl_from_scratch.agents.config import Config
    from hrl_from_scratch.agents.curriculum import Schedule
    from hrl_from_scratch.agents.networks import flat_params
    from hrl_from_scratch.agents.trainer import Trainer
    tr = Trainer(Config.from_stored(config["agent_config"]), Schedule.parse(config["schedule"]),
                 config["seed"])
    targets = {"agent": tr.params, "predictor": tr.pred_params}
    if tr.target is not None:
        targets["target"] = flat_params(tr.target.parts)
    _assign(targets, parts, "taxi_trainer")
    tr.episodes, tr.updates = int(config["episodes"]), int(config["updates"])
    for k in tr.history:
        if k in history:
            v = history[k]
            tr.history[k] = [bool(x) for x in v] if k == "success" else v.tolist()
    tr._apply_slope()  # greedy evaluation runs at the slope training reached
    return tr


# ------------------------------------------------------------------ the CRBM stack
def pack_stack(stack):
    parts = {f"level{l + 1}": c.params for l, c in enumerate(stack.levels)}
    return parts, {"kind": "crbm_stack", "stack_config": _jsonable(asdict(stack.config))}


def unpack_stack(parts, config, history):
    from hrl_from_scratch.rbm.cd import CDConfig
    from hrl_from_scratch.rbm.stack import CRBMStack, StackConfig
    d = dict(config["stack_config"])
    d["cd"] = CDConfig(**_tuples(d["cd"]))
    d["level1_exact"] = None if d["level1_exact"] is None else CDConfig(
        **_tuples(d["level1_exact"]))
    stack = CRBMStack(np.random.default_rng(0), StackConfig(**_tuples(d)))
    _assign({f"level{l + 1}": c.params for l, c in enumerate(stack.levels)}, parts, "crbm_stack")
    return stack


# ------------------------------------------------------------------ the modulo counter
def pack_counter(model, K, variant, hidden_size):
    return {"model": model.params}, {"kind": "modulo_counter", "K": K, "variant": variant,
                                     "hidden_size": hidden_size}


def unpack_counter(parts, config, history):
    from hrl_from_scratch.tasks.modulo_counter import counter_model
    model = counter_model(config["K"], config["variant"], np.random.default_rng(0),
                          config["hidden_size"])
    _assign({"model": model.params}, parts, "modulo_counter")
    return model


# ------------------------------------------------------------------ the boundary toy
def pack_boundary(model, head, slope):
    parts = {"m3lstm": model.params, "head": head.params}
    config = {"kind": "boundary_toy", "input_size": model.input_size,
              "hidden_sizes": list(model.hidden_sizes), "gating": model.gating,
              "top_indicator": model.top_indicator, "peepholes": bool(model.peepholes),
              "readout_hidden": head.n_hidden,
              "n_features": int(head.params["W_r" if head.n_hidden else "W_y"].shape[0]),
              "vocab": int(head.params["W_y"].shape[1]), "slope": float(slope)}
    return parts, config


def unpack_boundary(parts, config, history):
    """(M3LSTM, Readout); the M3LSTM's `slope` is set to the slope training ended at."""
    from hrl_from_scratch.rnn.m3lstm import M3LSTM
    from hrl_from_scratch.tasks.boundary_toy import Readout
    rng = np.random.default_rng(0)
    model = M3LSTM(config["input_size"], tuple(config["hidden_sizes"]), rng,
                   gating=config["gating"], slope=config["slope"],
                   top_indicator=config["top_indicator"], peepholes=config["peepholes"])
    head = Readout(config["n_features"], config["vocab"], rng, config["readout_hidden"])
    _assign({"m3lstm": model.params, "head": head.params}, parts, "boundary_toy")
    return model, head


UNPACK = {"taxi_trainer": unpack_trainer, "crbm_stack": unpack_stack,
          "modulo_counter": unpack_counter, "boundary_toy": unpack_boundary}


def _jsonable(x):
    if isinstance(x, dict):
        return {k: _jsonable(v) for k, v in x.items()}
    if isinstance(x, (tuple, list)):
        return [_jsonable(v) for v in x]
    return x


def _tuples(d):
    """JSON lists back to the tuples the dataclasses hold."""
    return {k: tuple(v) if isinstance(v, list) else v for k, v in d.items()}
