"""Input checks shared by every public constructor and forward pass.

Each check raises ValueError naming the argument, what was expected and what was received, so
that a wrongly shaped array never broadcasts silently into a wrong answer.
"""

import numbers

import numpy as np


def check_array(name, x, ndim=None, shape=None, finite=True, dtype_kind="f"):
    """Return `x` as an ndarray after checking rank, shape, dtype kind and finiteness.

    shape: a tuple whose entries are ints (must match) or None (any size, but at least 1).
    dtype_kind: "f" accepts float arrays (ints are refused: they hide integer division and
    wrong casts), "i" accepts integer arrays, None accepts anything numeric.
    """
    if not isinstance(x, np.ndarray):
        raise ValueError(f"{name}: expected a NumPy array, got {type(x).__name__}")
    if dtype_kind == "f" and x.dtype.kind != "f":
        raise ValueError(f"{name}: expected a float array, got dtype {x.dtype}")
    if dtype_kind == "i" and x.dtype.kind not in "iu":
        raise ValueError(f"{name}: expected an integer array, got dtype {x.dtype}")
    if dtype_kind is None and x.dtype.kind not in "biuf":
        raise ValueError(f"{name}: expected a numeric array, got dtype {x.dtype}")
    if shape is not None:
        ndim = len(shape)
    if ndim is not None and x.ndim != ndim:
        want = f"shape {_shape_str(shape)}" if shape is not None else f"{ndim} dimensions"
        raise ValueError(f"{name}: expected {want}, got an array of shape {x.shape}")
    if shape is not None:
        for want, got in zip(shape, x.shape):
            if (want is None and got < 1) or (want is not None and want != got):
                raise ValueError(
                    f"{name}: expected shape {_shape_str(shape)}, got {x.shape}"
                )
    if x.size == 0:
        raise ValueError(f"{name}: expected a non-empty array, got shape {x.shape}")
    if finite and x.dtype.kind == "f" and not np.all(np.isfinite(x)):
        raise ValueError(f"{name}: expected finite values, got NaN or inf")
    return x


def _shape_str(shape):
    parts = ["any" if s is None else str(s) for s in shape]
    return "(" + ", ".join(parts) + ("," if len(parts) == 1 else "") + ")"


def check_int(name, value, low=None, high=None):
    """Return `value` as int after checking it is an integer in [low, high]."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise ValueError(f"{name}: expected an integer, got {value!r}")
    if (low is not None and value < low) or (high is not None and value > high):
        raise ValueError(f"{name}: expected an integer in {_range_str(low, high)}, got {value}")
    return int(value)


def check_float(name, value, low=None, high=None, low_open=False):
    """Return `value` as float after checking it is a finite number in its range.

    low_open=True excludes the lower bound (for "must be > 0" arguments such as a slope).
    """
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ValueError(f"{name}: expected a number, got {value!r}")
    value = float(value)
    bad_low = low is not None and (value <= low if low_open else value < low)
    if not np.isfinite(value) or bad_low or (high is not None and value > high):
        lo = f"({low}" if low_open else f"[{low}"
        rng = f"{lo if low is not None else '(-inf'}, {high if high is not None else 'inf'}]"
        raise ValueError(f"{name}: expected a finite number in {rng}, got {value}")
    return value


def check_choice(name, value, choices):
    """Return `value` after checking it is one of `choices`."""
    if value not in choices:
        raise ValueError(f"{name}: expected one of {sorted(choices)}, got {value!r}")
    return value


def check_rng(name, rng):
    """Return `rng` after checking it is an np.random.Generator (no global np.random here)."""
    if not isinstance(rng, np.random.Generator):
        raise ValueError(
            f"{name}: expected an np.random.Generator (np.random.default_rng(seed)), "
            f"got {type(rng).__name__}"
        )
    return rng


def _range_str(low, high):
    return f"[{'-inf' if low is None else low}, {'inf' if high is None else high}]"


def check_input(name, x, shape, dtype, copy=True):
    """check_array(name, x, shape=shape), then x as a new array of `dtype`, the dtype of the
    module's parameters: the module's own copy, which its cache may keep (the caller may edit x
    after forward), and the one cast of a float32 x into a float64 module (or back).
    copy=False: cast only (no copy when x has the dtype), for a caller that copies x into
    arrays of its own anyway."""
    x = check_array(name, x, shape=shape)
    return np.array(x, dtype=dtype) if copy else x.astype(dtype, copy=False)


def check_grad(name, g, shape, dtype):
    """An upstream gradient (a backward's dout or dstate): check_array(name, g, shape=shape), so
    a wrongly shaped, non-float or non-finite gradient is refused instead of broadcast, then cast
    to `dtype` (no copy when it already has it: backward never writes into its dout)."""
    return check_array(name, g, shape=shape).astype(dtype, copy=False)
