"""What the straight-through estimator predicts against what really happens: switch a class of
an indicator's firings off and compare the true change of the loss with the estimator's
first-order prediction of it.

The straight-through rule trains a discrete indicator z in {0, 1} as if the loss L were smooth
in z, along -dL/dz. Seen as a prediction, the gradient says that moving z from 1 to 0 at a set S
of steps changes the loss by about

    Delta L ~ -sum_{t in S} dL/dz_t          (first order, the estimator's view)

while the true change is L(z with z_t = 0 on S) - L(z), two forward passes. The gradient
dL/dz_t is exact for the product form of Eq. (7) at z_t = 1 (backward's gradient of z_given in
M3LSTM.forward), so any gap between the two numbers is the error of the first-order view of a
jump from 1 to 0 (UPDATE becoming COPY), not a bug in backward.

    view = switch_off_view(model, head, data, z_penalty)   # boundary_toy's model and readout
"""

import numpy as np

from hrl_from_scratch.tasks.boundary_toy import mean_by_position, word_positions


def given(model, z1):
    """z_given for M3LSTM.forward: z^1 (T, B) as given, the upper layers' (unused) zeros."""
    T, B = z1.shape
    return (z1[..., None],) + tuple(np.zeros((T, B, 1)) for _ in range(model.L - 1))


def loss_and_backward(model, head, data, z1):
    """Forward with z^1 = z1 given, the readout's next-symbol loss on data; backward.
    Returns (loss, grads of every parameter, dL/dz^1 of shape (T, B))."""
    out, cache = model.forward(data.x, z_given=given(model, z1))
    loss, dfeat, g_head = head.loss_and_grad(model.concat_h(out.h), data.target)
    dout = out._replace(h=model.split_h(dfeat), z=None, final=None)
    (_, _, dz_given), g_model = model.backward(dout, cache)
    return loss, {**g_model, **g_head}, dz_given[0][..., 0]


def switch_off_view(model, head, data, z_penalty):
    """At the model's own discrete z^1 on data, for every class (word's first symbol, position
    in the word) that fires: (fraction of the class's steps that fire, true loss change when
    they are all switched off, the straight-through prediction -sum dL/dz over them, the firing
    cost z_penalty * (share of all steps switched off) that switching them off saves)."""
    z = (model.forward(data.x)[0].z[0][..., 0] > 0.5).astype(float)
    loss, _, dz = loss_and_backward(model, head, data, z)
    first, pos = word_positions(data)
    view = {}
    for a, k in mean_by_position(z, data, burn_in=0):  # every (first symbol, position)
        here = (first == a) & (pos == k)
        off = here & (z > 0)
        if off.any():
            changed = loss_and_backward(model, head, data, np.where(off, 0.0, z))[0]
            view[(a, k)] = (off.sum() / here.sum(), changed - loss, -float(dz[off].sum()),
                            z_penalty * off.mean())
    return view
