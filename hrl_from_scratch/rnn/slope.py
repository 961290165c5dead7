"""The boundary indicator z of the M3LSTM: hard sigmoid, binarisation, straight-through, slope.

    z~ = hard_sigm(s_z; a) = max(0, min(1, (a s_z + 1) / 2))          (the z row of Eq. 9)
    soft gating:     z = z~                       (the "gradual" indicator of Sec. 3.4.5)
    discrete gating: z = 1 if z~ > 0.5 else 0  (a step: its derivative is 0 almost everywhere)

Straight-through (Sec. 3.4.1.1, after Hinton; HM-LSTM Sec. 3.2): the backward pass treats the step
as the identity, so dL/dz~ = dL/dz, and then multiplies by the hard sigmoid's derivative,
    dL/ds_z = dL/dz * a/2   inside |s_z| < 1/a,   0 outside.
The slope a is annealed upward during training, a = min(a_max, 1 + rate * epoch), which makes
z~ steeper and the estimator's bias smaller (HM-LSTM: a_max 5, rate 0.04 on Penn Treebank).
"""


from hrl_from_scratch.core.functional import hard_sigmoid, hard_sigmoid_deriv
from hrl_from_scratch.core.validate import check_float

GATINGS = ("soft", "discrete")


def binarize(z_tilde):
    """The forward step of discrete gating: 1 where z~ > 0.5, else 0 (same dtype as z~)."""
    return (z_tilde > 0.5).astype(z_tilde.dtype)


def indicator(s_z, slope, gating):
    """z~ = hard_sigm(s_z; slope) and z (z~ itself if soft, binarize(z~) if discrete)."""
    z_tilde = hard_sigmoid(s_z, slope)
    z = z_tilde if gating == "soft" else binarize(z_tilde)
    return z_tilde, z


def straight_through_backward(dz, s_z, slope):
    """dL/ds_z = dL/dz * d hard_sigm(s_z; slope)/ds_z: the step passes dz unchanged (identity),
    then the hard sigmoid's derivative a/2 applies inside |s_z| < 1/a, 0 outside.

    In soft gating the same line is the exact chain rule, because there z = z~.
    """
    return dz * hard_sigmoid_deriv(s_z, slope).astype(s_z.dtype, copy=False)  # float32 stays


class SlopeSchedule:
    """Slope annealing a(epoch) = min(a_max, a_0 + rate * epoch), with a_0 = 1 by default."""

    def __init__(self, a_max=5.0, rate=0.04, a_0=1.0):
        self.a_0 = check_float("a_0", a_0, low=0.0, low_open=True)
        self.a_max = check_float("a_max", a_max, low=self.a_0)
        self.rate = check_float("rate", rate, low=0.0)

    def __call__(self, epoch):
        """The slope for `epoch` (a float, so fractions of an epoch work too)."""
        epoch = check_float("epoch", epoch, low=0.0)
        return min(self.a_max, self.a_0 + self.rate * epoch)

    def __repr__(self):
        return f"SlopeSchedule(a_max={self.a_max}, rate={self.rate}, a_0={self.a_0})"
