"""Elementwise activations and their derivatives, stable for inputs up to |x| = 1e4.

Each function `f(x)` has a partner `f_deriv(x)` = df/dx evaluated at the same input. Cells that
already hold the activation's output use the cheaper output forms instead (sigmoid: y (1 - y),
tanh: 1 - y^2); those are written inline where they are used, next to the equation.

Softmax is not elementwise, so it comes with a vector-Jacobian product `softmax_backward`.
"""

import numpy as np

_ONES = {}


def _one(dtype):
    """A 0-d 1 of `dtype`: as a ufunc operand it costs about 1 us less per call than Python's 1.0
    (which the ufunc must convert each time); that matters in per-step loops over small arrays."""
    if dtype not in _ONES:
        _ONES[dtype] = np.ones((), dtype)
    return _ONES[dtype]


def sigmoid(x):
    """sigm(x) = 1 / (1 + exp(-x)), computed from exp(-|x|) so that exp never overflows."""
    x = np.asarray(x)
    e = np.exp(-np.abs(x))
    return np.where(x >= 0, 1.0 / (1.0 + e), e / (1.0 + e))


def sigmoid_into(x, out):
    """out <- sigm(x) = 1 / (1 + exp(-x)) in place (out may be x itself): four passes, no temporary.

    Equal to sigmoid(x) within 5e-16 relative. For x < -709 exp(-x) overflows to inf and the result
    is the limit 0 (sigmoid gives a denormal there); call it inside np.errstate(over="ignore").
    """
    np.negative(x, out=out)
    np.exp(out, out=out)
    np.add(out, _one(out.dtype), out=out)
    # divide rather than reciprocal: the same correctly rounded 1 / x, but NumPy's float divide
    # loop is vectorised and its reciprocal is not (about 2x on 10^4 entries)
    return np.divide(_one(out.dtype), out, out=out)


def tanh_into(x, out):
    """out <- tanh(x) in place (out may be x itself); for float64 arrays of 256 entries or more as
    tanh(x) = 1 - 2 / (1 + exp(2x)).

    Why: how fast NumPy's float64 tanh is depends on the CPU's SIMD path. On an AMD EPYC it cost
    about five times its exp (47 vs 10 ns per entry), and this form won; on an Intel Xeon np.tanh
    itself is faster (1.3-2.4 ns per entry against this form's 2.1-10, from 64k down to 256
    entries). On small arrays the four extra calls cost more than they save. The exp form differs
    from np.tanh by at most 4e-16 (absolute; not relatively accurate near 0). exp(2x) overflows
    to inf for x > 354, which gives the limit 1; call it inside np.errstate(over="ignore").
    """
    if out.dtype != np.float64 or out.size < 256:
        return np.tanh(x, out=out)
    np.multiply(x, 2.0, out=out)
    np.exp(out, out=out)
    out += 1.0
    np.divide(-2.0, out, out=out)
    out += 1.0
    return out


def sigmoid_deriv(x):
    """d sigm / dx = sigm(x) (1 - sigm(x))."""
    s = sigmoid(x)
    return s * (1.0 - s)


def tanh(x):
    """tanh(x); NumPy's tanh saturates cleanly at +-1."""
    return np.tanh(x)


def tanh_deriv(x):
    """d tanh / dx = 1 - tanh(x)^2."""
    t = np.tanh(x)
    return 1.0 - t * t


def hard_sigmoid(x, slope=1.0):
    """hard_sigm(x) = max(0, min(1, (slope * x + 1) / 2)), the indicator nonlinearity of Eq. (9)."""
    # np.clip's values without its Python wrapper (a third of the time on small arrays)
    return np.minimum(np.maximum((slope * np.asarray(x) + 1.0) / 2.0, 0.0), 1.0)


def hard_sigmoid_deriv(x, slope=1.0):
    """d hard_sigm / dx = slope / 2 inside |x| < 1 / slope, 0 outside (the kinks are excluded)."""
    x = np.asarray(x)
    return np.where(np.abs(slope * x) < 1.0, slope / 2.0, 0.0)


def relu(x):
    """relu(x) = max(0, x)."""
    return np.maximum(x, 0.0)


def relu_deriv(x):
    """d relu / dx = 1 for x > 0, else 0."""
    return (np.asarray(x) > 0).astype(np.result_type(x, np.float32))


def softplus(x):
    """softplus(x) = log(1 + exp(x)), as logaddexp(0, x): log(1 + exp(x)) overflows at x ~ 710."""
    return np.logaddexp(0.0, x)


def softplus_and_sigmoid(x):
    """(softplus(x), sigm(x)) from one exp: with e = exp(-|x|),
    softplus(x) = max(x, 0) + log(1 + e) and sigm(x) = 1 / (1 + e) for x >= 0, e / (1 + e) below.

    The same formulas as softplus (np.logaddexp(0, x) evaluates exactly this) and sigmoid; the
    exp is the costly pass (about 25 ns per float64 entry where NumPy has no SIMD exp), so
    computing it once halves the work where both are needed (an RBM's free energy and p(h | v)).
    """
    x = np.asarray(x)
    e = np.exp(-np.abs(x))
    one_e = 1.0 + e
    pos = (x >= 0).astype(one_e.dtype)
    # (pos + (1 - pos) e) / (1 + e) is 1 / (1 + e) or e / (1 + e) exactly, without np.where,
    # which costs about 25 ns an entry on a random sign pattern
    return np.maximum(x, 0.0) + np.log1p(e), (pos + (1.0 - pos) * e) / one_e


def softplus_deriv(x):
    """d softplus / dx = sigm(x)."""
    return sigmoid(x)


def log_softmax(x, axis=-1):
    """log softmax(x)_k = x_k - logsumexp(x), with the maximum subtracted first."""
    x = np.asarray(x)
    shifted = x - np.max(x, axis=axis, keepdims=True)
    return shifted - np.log(np.sum(np.exp(shifted), axis=axis, keepdims=True))


def softmax(x, axis=-1):
    """softmax(x)_k = exp(x_k) / sum_j exp(x_j), from the shifted exponentials."""
    x = np.asarray(x)
    e = np.exp(x - np.max(x, axis=axis, keepdims=True))
    return e / np.sum(e, axis=axis, keepdims=True)


def softmax_backward(dy, y, axis=-1):
    """Vector-Jacobian product of softmax: dx = y * (dy - sum(dy * y)), with y = softmax(x)."""
    return y * (dy - np.sum(dy * y, axis=axis, keepdims=True))


def log_softmax_backward(dy, x, axis=-1):
    """Vector-Jacobian product of log_softmax: dx = dy - softmax(x) * sum(dy)."""
    return dy - softmax(x, axis=axis) * np.sum(dy, axis=axis, keepdims=True)
