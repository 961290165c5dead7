"""Checkpoints: params + optimiser state + JSON config + the generator's state in one .npz.

Layout inside the archive (plain arrays only, no pickle):
    params/<name>      every parameter array
    optim/<key>        the optimiser's state_dict()
    extra/<key>        anything else a trainer needs to resume (counters, replay arrays)
    __config__         JSON text of the config dict
    __rng__            JSON text of the generator's bit_generator.state
    __format__         the format version

Writes are atomic: the archive goes to a temporary file `.tmp-*` in the same folder, is flushed
to disk, and only then replaces the target with os.replace, so an interrupted write leaves the
old checkpoint intact; a write that fails (disk full, no permission) raises SaveError naming the
file and the reason, and removes its temporary file. A process killed during a write leaves its
`.tmp-*` file behind; remove_stale_temporaries clears them (the trainer's CLI does at start).
New files get the mode the umask gives (0o666 & ~umask), like any file the user creates.
Reads use allow_pickle=False, so a file that carries pickled objects is refused
(unpickling can run arbitrary code); any file that is not a checkpoint is reported as "not a
checkpoint of this library" with the reason, and so is one whose weights are not finite.
"""

import errno
import glob
import json
import os
import stat
import tempfile
import zipfile
from dataclasses import dataclass, field

import numpy as np

FORMAT = 1


class CheckpointError(ValueError):
    """A checkpoint file that cannot be read: missing, a directory, truncated, pickled, or of
    another format or architecture."""


class SaveError(OSError):
    """A file that could not be written; the message names it and the operating system's
    reason. The file it would have replaced is unchanged."""

    def __init__(self, path, error):
        reason = error.strerror or str(error)
        super().__init__(error.errno, f"cannot write {path!r}: {reason}")
        self.path = path


@dataclass
class Checkpoint:
    params: dict
    config: dict = field(default_factory=dict)
    rng_state: dict | None = None
    optim: dict = field(default_factory=dict)
    extra: dict = field(default_factory=dict)

    def rng(self):
        """A fresh np.random.Generator continuing exactly where the saved one stopped."""
        if self.rng_state is None:
            raise CheckpointError("checkpoint: it holds no generator state")
        return restore_rng(self.rng_state)


def restore_rng(state):
    """Rebuild a Generator from a bit_generator.state dict."""
    name = state.get("bit_generator") if isinstance(state, dict) else None
    bitgen_type = getattr(np.random, str(name), None)
    if not (isinstance(bitgen_type, type) and issubclass(bitgen_type, np.random.BitGenerator)):
        raise CheckpointError(f"checkpoint: the saved generator state names an unknown bit "
                              f"generator {name!r}")
    bitgen = bitgen_type()
    try:
        bitgen.state = state
    except (TypeError, ValueError, KeyError) as e:
        raise CheckpointError(f"checkpoint: the saved {name} generator state is malformed "
                              f"({e})") from None
    return np.random.Generator(bitgen)


def save_checkpoint(path, params, config=None, rng=None, optim=None, extra=None):
    """Write the checkpoint atomically to `path` (a .npz file); return the path."""
    path = os.fspath(path)
    arrays = {f"params/{k}": np.asarray(v) for k, v in params.items()}
    arrays.update({f"optim/{k}": np.asarray(v) for k, v in (optim or {}).items()})
    arrays.update({f"extra/{k}": np.asarray(v) for k, v in (extra or {}).items()})
    for key, a in arrays.items():
        if a.dtype == object:
            raise ValueError(f"{key}: expected a numeric array, got an object array")
    arrays["__config__"] = np.array(json.dumps(config or {}, sort_keys=True))
    arrays["__rng__"] = np.array(json.dumps(None if rng is None else rng.bit_generator.state))
    arrays["__format__"] = np.array(FORMAT)
    try:
        os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
        atomic_write(path, lambda f: np.savez(f, **arrays))
    except SaveError:
        raise
    except OSError as e:
        raise SaveError(path, e) from None
    return path


def atomic_write(path, write_to, mode="wb", permissions=None):
    """Call write_to(f) on a temporary file beside `path`, then move it over `path` in one step,
    so a reader never sees a half-written file; on any error the temporary file is removed.
    permissions: an octal mode for the new file (default: 0o666 less the umask, the mode of a
    file opened for writing)."""
    fd, tmp = tempfile.mkstemp(prefix=TMP_PREFIX, dir=os.path.dirname(os.path.abspath(path)))
    try:
        os.chmod(tmp, 0o666 & ~_umask() if permissions is None else permissions)
        with os.fdopen(fd, mode) as f:
            write_to(f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.remove(tmp)
        raise


TMP_PREFIX = ".tmp-"


def _umask():
    """The process's umask, read without changing it where Linux reports it."""
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def remove_stale_temporaries(folder):
    """Remove the `.tmp-*` files an interrupted write left in `folder`; return their names.
    Only call it while no other process writes there (the run folder's lock)."""
    gone = []
    for tmp in sorted(glob.glob(os.path.join(glob.escape(os.fspath(folder)), TMP_PREFIX + "*"))):
        try:
            os.remove(tmp)
            gone.append(os.path.basename(tmp))
        except FileNotFoundError:
            pass
    return gone


def file_problem(path):
    """None if `path` is a regular file (after symlinks); else a short reason: 'no such file',
    'is a directory', 'is a symbolic link loop', 'is a FIFO (named pipe)', ..."""
    try:
        st = os.stat(path)
    except OSError as e:
        if e.errno == errno.ELOOP:
            return "is a symbolic link loop"
        if e.errno in (errno.ENOENT, errno.ENOTDIR):
            return "no such file" if not os.path.islink(path) else "is a broken symbolic link"
        return f"cannot be read ({e.strerror})"
    if stat.S_ISREG(st.st_mode):
        return None
    for test, what in ((stat.S_ISDIR, "is a directory"), (stat.S_ISFIFO, "is a FIFO (named pipe)"),
                       (stat.S_ISSOCK, "is a socket"), (stat.S_ISCHR, "is a character device"),
                       (stat.S_ISBLK, "is a block device")):
        if test(st.st_mode):
            return what
    return "is not a regular file"


NOT_OURS = "is not a checkpoint of this library"


def _refuse(path, reason):
    return CheckpointError(f"checkpoint: {path!r} {NOT_OURS}: {reason}")


def _check_is_archive(path):
    """CheckpointError unless `path` is a file holding a zip archive (what np.savez writes)."""
    if os.path.isdir(path):
        found = sorted(f for f in os.listdir(path) if f.endswith(".npz"))
        inside = f" (it holds {', '.join(found)})" if found else ""
        raise CheckpointError(f"checkpoint: {path!r} is a directory; expected the checkpoint "
                              f"file inside it, such as {os.path.join(path, 'checkpoint.npz')!r}"
                              f"{inside}")
    problem = file_problem(path)
    if problem == "no such file":
        raise CheckpointError(f"checkpoint: no such file {path!r}")
    if problem is not None:
        raise CheckpointError(f"checkpoint: {path!r} {problem}; expected a checkpoint file")
    with open(path, "rb") as f:
        head = f.read(8)
    if head.startswith(b"\x93NUMPY"):
        raise _refuse(path, "it is a single .npy array, not an .npz archive")
    if not zipfile.is_zipfile(path):
        what = "an empty file" if not head else f"a file starting with {head[:4]!r}"
        raise _refuse(path, f"it is not a zip/.npz archive ({what}; truncated, or another "
                            f"kind of file)")


def load_checkpoint(path):
    """Read a checkpoint written by save_checkpoint; any other file raises CheckpointError
    saying why it is not one (not a zip/.npz, pickled content refused, entries missing)."""
    path = os.fspath(path)
    _check_is_archive(path)
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {}
            for k in data.files:
                try:
                    arrays[k] = data[k]
                    if not isinstance(arrays[k], np.ndarray):
                        raise _refuse(path, f"entry {k!r} is not a .npy array")
                except ValueError as e:
                    if isinstance(e, CheckpointError):
                        raise
                    if "pickle" in str(e):
                        raise _refuse(path, f"entry {k!r} holds pickled Python objects, which "
                                            f"are never loaded (they can run code)") from None
                    raise _refuse(path, f"entry {k!r} is not a readable array "
                                        f"({_one_line(e)})") from None
    except (zipfile.BadZipFile, EOFError, OSError, ValueError) as e:
        if isinstance(e, CheckpointError):
            raise
        raise _refuse(path, f"the archive is truncated or damaged ({_one_line(e)})") from None
    fmt = arrays.get("__format__")
    if fmt is None:
        raise _refuse(path, f"it has no __format__ entry (it holds {_names(arrays)})")
    if fmt.shape != () or fmt.dtype.kind not in "iu" or int(fmt) != FORMAT:
        raise _refuse(path, f"its __format__ is {fmt!r}, expected {FORMAT}")
    config = _json_entry(path, arrays, "__config__", dict)
    rng_state = _json_entry(path, arrays, "__rng__", (dict, type(None)))

    def section(prefix):
        n = len(prefix)
        return {k[n:]: v for k, v in arrays.items() if k.startswith(prefix)}

    for key, a in arrays.items():
        if key.startswith(("params/", "optim/")) and a.dtype.kind in "fc" \
                and not np.isfinite(a).all():
            raise _refuse(path, f"entry {key!r} holds {int(np.size(a) - np.isfinite(a).sum())} "
                                f"non-finite values (NaN or inf); a trained model never does")

    return Checkpoint(
        params=section("params/"),
        config=config,
        rng_state=rng_state,
        optim=section("optim/"),
        extra=section("extra/"),
    )


def _names(arrays, n=5):
    names = sorted(arrays)
    return ", ".join(names[:n]) + (f" and {len(names) - n} more" if len(names) > n else "") \
        if names else "no arrays"


def _one_line(e):
    return " ".join(str(e).split())


def _json_entry(path, arrays, key, kinds):
    """The JSON text stored under `key`, decoded, or CheckpointError if missing or malformed."""
    try:
        value = json.loads(str(arrays[key]))
    except KeyError:
        raise _refuse(path, f"it has no {key} entry") from None
    except json.JSONDecodeError as e:
        raise _refuse(path, f"its {key} entry is not valid JSON ({e})") from None
    if not isinstance(value, kinds):
        raise _refuse(path, f"its {key} entry is a JSON {type(value).__name__}, expected an "
                            f"object")
    return value


def assign_params(params, saved, source="checkpoint"):
    """Copy `saved` arrays into the `params` dict in place, after checking names and shapes match.

    A checkpoint from another architecture (other names or shapes) raises CheckpointError.
    """
    if set(saved) != set(params):
        extra, missing = sorted(set(saved) - set(params)), sorted(set(params) - set(saved))
        raise CheckpointError(
            f"{source}: saved for another architecture: parameter names {sorted(saved)} do not "
            f"match this model's {sorted(params)} (missing {missing}, unexpected {extra})"
        )
    for k, v in saved.items():
        if v.shape != params[k].shape:
            raise CheckpointError(
                f"{source}: saved for another architecture: parameter {k!r} has shape "
                f"{v.shape}, this model expects {params[k].shape}"
            )
    for k, v in saved.items():
        params[k][...] = v
    return params
