"""Argument checks of the command line, run before any work starts.

Every check raises ArgumentError with one line naming the flag, the value received and what is
expected; cli.main prints it and exits 2. Syntax (an integer that is not one) is argparse's job
through the `int_flag` type; the ranges of the values that are not config fields (lengths,
episodes, seeds), schedules, paths and memory sizes are checked here. Values that become config
fields (`--agents`, `--hidden`, `--arch`, `--gating`, `--set`) are only parsed here: their
ranges are checked once, by Config (agents/config.py), whose ConfigError names the field.
"""

import argparse
import dataclasses
import difflib
import json
import math
import os

MIN_LENGTH = 4          # the shortest track (envs/taxi_rules.py)
MAX_LENGTH = 200        # longest track accepted: an episode runs up to 4 x length steps
MAX_EPISODES = 10_000_000
MAX_EVAL_EPISODES = 100_000
MIN_MEMORY = 2**20
CHECKPOINT_NAME = "checkpoint.npz"


class ArgumentError(ValueError):
    """A command-line value that is refused (the message names the flag)."""


def int_flag(text):
    """argparse type: an integer written in decimal (its range is checked later, by flag)."""
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None


def check_range(flag, value, low, high, what="an integer"):
    """value in [low, high], or ArgumentError naming the flag and the range."""
    if value is None:
        return None
    if not low <= value <= high:
        raise ArgumentError(f"{flag}: expected {what} from {low:,} to {high:,}, got {value}")
    return value


def check_length(flag, value):
    return check_range(flag, value, MIN_LENGTH, MAX_LENGTH,
                       f"a track length (an integer; the maximum is {MAX_LENGTH})")


def parse_schedule(text):
    """--schedule 'L[-M][:episodes],...' -> Schedule, every phase checked (lengths within
    [MIN_LENGTH, MAX_LENGTH], episodes >= 1, a count on every phase but the last)."""
    from hrl_from_scratch.agents.curriculum import Schedule

    syntax = ("'L[-M][:EPISODES],...' with track lengths L <= M from "
              f"{MIN_LENGTH} to {MAX_LENGTH}, e.g. '6:16000,6-15'")
    parts = str(text).split(",")
    phases = []
    for k, part in enumerate(parts):
        span, colon, count = part.strip().partition(":")
        lo, dash, hi = span.partition("-")
        try:
            lo, hi = int(lo), int(hi) if dash else int(lo)
            episodes = int(count) if colon else None
        except ValueError:
            raise ArgumentError(f"--schedule: expected {syntax}, got {text!r} (phase "
                                f"{part!r})") from None
        for value in (lo, hi):
            if not MIN_LENGTH <= value <= MAX_LENGTH:
                hint = ""
                if dash and value == hi and hi > MAX_LENGTH:
                    hint = f"; did you mean '{lo}:{hi}' ({hi} episodes on length {lo})?"
                raise ArgumentError(f"--schedule: phase {part!r} has track length {value}; "
                                    f"expected lengths from {MIN_LENGTH} to {MAX_LENGTH} (the "
                                    f"maximum){hint}")
        if hi < lo:
            raise ArgumentError(f"--schedule: phase {part!r} has lengths {lo}-{hi}; expected "
                                f"the smaller length first")
        if episodes is not None and not 1 <= episodes <= MAX_EPISODES:
            raise ArgumentError(f"--schedule: phase {part!r} has {episodes} episodes; expected "
                                f"1 to {MAX_EPISODES:,}")
        if episodes is None and k < len(parts) - 1:
            raise ArgumentError(f"--schedule: phase {part!r} has no ':EPISODES' but is not the "
                                f"last phase, so the phases after it would never run; expected "
                                f"{syntax}")
        phases.append((episodes, lo, hi))
    return Schedule(phases)


def parse_hidden(text):
    """--hidden '8,8' -> (8, 8) (integers; their range and count are Config's checks)."""
    try:
        return tuple(int(h) for h in str(text).split(","))
    except ValueError:
        raise ArgumentError(f"--hidden: expected comma-separated layer widths such as '8,8', "
                            f"got {text!r}") from None


UNITS = {"": 1, "b": 1, "k": 2**10, "kb": 2**10, "kib": 2**10, "m": 2**20, "mb": 2**20,
         "mib": 2**20, "g": 2**30, "gb": 2**30, "gib": 2**30, "t": 2**40, "tb": 2**40,
         "tib": 2**40}


def parse_memory(text):
    """--max-memory '4G' -> bytes: a number with an optional unit K, M, G or T (powers of
    1024), at least 1 MiB."""
    want = "a size such as 4G, 512M or 2.5GiB (at least 1M)"
    t = str(text).strip().lower().replace(" ", "")
    number = t.rstrip("kmgtib")
    unit = t[len(number):]
    try:
        value = float(number) * UNITS[unit]
    except (ValueError, KeyError):
        raise ArgumentError(f"--max-memory: expected {want}, got {text!r}") from None
    if not math.isfinite(value) or value < MIN_MEMORY:
        raise ArgumentError(f"--max-memory: expected {want}, got {text!r}")
    return int(value)


def _field_kind(field):
    """'str', 'bool', 'int', 'float' or 'tuple' for a Config field, from its default."""
    default = field.default
    for kind in (bool, int, float, str, tuple):
        if isinstance(default, kind):
            return kind.__name__
    return "json"


def parse_set(items):
    """--set KEY=VALUE (repeatable) -> a dict of Config overrides, each value of its field's type.

    A bare word is taken as a string for a string field (--set critic=dueling); other fields
    take JSON (numbers, true/false, [8, 8]). Unknown keys name the closest fields."""
    from hrl_from_scratch.agents.config import REMOVED, Config

    fields = {f.name: f for f in dataclasses.fields(Config)}
    out = {}
    for item in items or []:
        key, eq, text = item.partition("=")
        key = key.strip()
        if not eq or not key:
            raise ArgumentError(f"--set: expected KEY=VALUE (e.g. entropy_coef=0.02), got "
                                f"{item!r}")
        if key in REMOVED:
            raise ArgumentError(f"--set {item!r}: the field {key!r} was removed (the code always "
                                f"uses {REMOVED[key]!r}; docs/experiments/"
                                f"removed_config_fields.md)")
        if key not in fields:
            close = difflib.get_close_matches(key, fields, n=3, cutoff=0.6)
            hint = (f"did you mean {', '.join(close)}?" if close
                    else "run `python -c 'from hrl_from_scratch.agents.config import Config; "
                         "help(Config)'` for the list")
            raise ArgumentError(f"--set {item!r}: unknown key {key!r}; {hint}")
        out[key] = _set_value(key, text, _field_kind(fields[key]), item)
    return out


def _set_value(key, text, kind, item):
    if kind == "str":
        try:
            value = json.loads(text)
        except json.JSONDecodeError:
            value = text             # a bare word
        if not isinstance(value, str):
            raise ArgumentError(f"--set {item!r}: {key} expects a string, got {text!r}")
        return value
    names = {"bool": "true or false", "int": "an integer", "float": "a number",
             "tuple": "a JSON list of integers such as [8, 8]", "json": "a JSON value"}
    try:
        value = json.loads(text)
    except json.JSONDecodeError:
        raise ArgumentError(f"--set {item!r}: {key} expects {names[kind]}, got {text!r}") from None
    ok = {"bool": isinstance(value, bool),
          "int": isinstance(value, int) and not isinstance(value, bool),
          "float": isinstance(value, (int, float)) and not isinstance(value, bool),
          "tuple": isinstance(value, list) and all(isinstance(v, int)
                                                   and not isinstance(v, bool) for v in value),
          "json": True}[kind]
    if not ok:
        raise ArgumentError(f"--set {item!r}: {key} expects {names[kind]}, got {text!r}")
    return tuple(value) if kind == "tuple" else value


def check_out_folder(flag, out):
    """--out DIR for a run: a name, not an existing file, its parent an existing writable
    folder. Returns the checkpoint's path inside it."""
    if not str(out).strip():
        raise ArgumentError(f"{flag}: expected a folder name, got {out!r}")
    path = os.path.abspath(os.fspath(out))
    if os.path.exists(path) and not os.path.isdir(path):
        raise ArgumentError(f"{flag}: expected a folder, got {out!r}, which is a file")
    parent = path
    while not os.path.exists(parent):
        parent = os.path.dirname(parent)
    if not (os.path.isdir(parent) and os.access(parent, os.W_OK)):
        raise ArgumentError(f"{flag}: expected a folder that can be created, got {out!r} "
                            f"({parent!r} is not a writable folder)")
    return os.path.join(path, CHECKPOINT_NAME)


def check_run_state(flag, out, ck, resume):
    """Once the folder is locked: a fresh run must not overwrite an earlier run's checkpoint,
    and --resume needs one."""
    if not resume and os.path.exists(ck):
        raise ArgumentError(f"{flag}: {out!r} already holds {CHECKPOINT_NAME} from an earlier "
                            f"run; expected --resume to continue it, or another folder")
    if resume and not os.path.isfile(ck):
        raise ArgumentError(f"--resume: expected {ck!r} to resume from, but there is no such "
                            f"file")


def check_checkpoint_file(flag, path, names=()):
    """A checkpoint path: an existing regular file; for a folder, the file expected inside it.
    names: the shipped models, suggested when the file is not there."""
    from hrl_from_scratch.core.io import file_problem

    problem = file_problem(path)
    if problem == "is a directory":
        inside = os.path.join(path, CHECKPOINT_NAME)
        there = "it exists" if os.path.isfile(inside) else "it is not there either"
        raise ArgumentError(f"{flag}: {path!r} is a directory; expected a checkpoint file such "
                            f"as {inside!r} ({there})")
    if problem == "no such file":
        shipped = f", or a shipped model's name ({', '.join(names)})" if names else ""
        raise ArgumentError(f"{flag}: no such file {path!r}; expected a {CHECKPOINT_NAME} "
                            f"written by `hrl-from-scratch train`{shipped}")
    if problem is not None:
        raise ArgumentError(f"{flag}: {path!r} {problem}; expected a checkpoint file")
    return path


def check_memory(what, need, limit, flag="--max-memory"):
    """ArgumentError if the estimated peak `need` bytes exceeds `limit` (None: no limit)."""
    from hrl_from_scratch.agents.memory import LIMIT_SHARE, format_bytes

    if limit is not None and need > limit:
        source = (f"{flag} {format_bytes(limit)}" if flag else
                  f"{LIMIT_SHARE:.0%} of the available memory, {format_bytes(limit)}")
        raise ArgumentError(f"memory: {what} needs about {format_bytes(need)} at its peak, more "
                            f"than the limit ({source}); expected a smaller run (fewer agents, "
                            f"narrower layers, shorter tracks or fewer episodes) or a larger "
                            f"{flag or '--max-memory'}")


def whole_batches(target, done, agents):
    """Episodes to train to: `target` rounded up so that the episodes still to run fill whole
    batches of `agents` (every update runs one episode per agent)."""
    todo = target - done
    return done + math.ceil(todo / agents) * agents
