"""Elementwise activations and their derivatives, stable for inputs up to |x| = 1e4.

Each function `f(x)` has a partner `f_deriv(x)` = df/dx evaluated at the same input. Cells that
already hold the activation's output use the cheaper output forms instead (sigmoid: y (1 - y),
tanh: 1 - y^2); those are written inline where they are used, next to the equation.

Softmax is not elementwise, so it comes with a vector-Jacobian product `softmax_backward`.
"""

import numpy as np


def sigmoid(x):
    """sigm(x) = 1 / (1 + exp(-x)), computed from exp(-|x|) so that exp never overflows."""
    x = np.asarray(x)
    e = np.exp(-np.abs(x))
    return np.where(x >= 0, 1.0 / (1.0 + e), e / (1.0 + e))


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
    return np.clip((slope * np.asarray(x) + 1.0) / 2.0, 0.0, 1.0)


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
