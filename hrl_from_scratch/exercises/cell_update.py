"""Exercise (notebook 05): the product-form UPDATE / COPY / FLUSH cell update of the M3LSTM.

Task. Eq. (7) gives the cell of layer l three cases, chosen by the layer's own indicator at the
last step, z_{t-1}^l, and the indicator of the layer below now, z_t^{l-1}:
    FLUSH  (z_{t-1}^l = 1):                      m_t = i * g
    UPDATE (z_{t-1}^l = 0, z_t^{l-1} = 1):       m_t = f * m_{t-1} + i * g
    COPY   (z_{t-1}^l = 0, z_t^{l-1} = 0):       m_t = m_{t-1}
Written as one product with the selectors zF = z_{t-1}^l, zU = (1 - z_{t-1}^l) z_t^{l-1},
zC = (1 - z_{t-1}^l)(1 - z_t^{l-1}) (which sum to 1),
    m_t = zF (i g) + zU (f m_{t-1} + i g) + zC m_{t-1},
it is Eq. (7) case by case for binary z, blends the cases for soft z in [0, 1], and is a
polynomial in z, so the gradient reaches the indicators. Eq. (8) treats h the same way:
h_t = (1 - zC) o tanh(m_t) + zC h_{t-1}; Eq. (6) is the whole step composed of these.

Signature and shapes (B rows, H cells):
    cell_update(f, i, g, m_prev, zF, zU, zC) -> m
    f, i, g, m_prev: (B, H); zF, zU, zC: (B, 1) (they broadcast over the H cells); m: (B, H).

Solution: `hrl_from_scratch.rnn.m3lstm_step.cell_update` (the selectors come from
`m3lstm_step.selectors`).

Typical mistakes:
- FLUSH keeping f * m_{t-1} (a flush forgets the old segment entirely);
- COPY returning i * g or 0 instead of m_{t-1};
- UPDATE without the forget term f * m_{t-1};
- choosing the case with if / np.where on z: right for binary z, wrong for soft z.
"""

import functools

import numpy as np

from hrl_from_scratch.core.functional import sigmoid
from hrl_from_scratch.exercises.report import Case, run
from hrl_from_scratch.rnn.m3lstm_step import cell_update, selectors

EXERCISE = "cell_update"
SOLUTION = (cell_update,)   # shown after the exercise
OPS = {"FLUSH": "zF", "UPDATE": "zU", "COPY": "zC"}
OP_HINTS = {
    "FLUSH": "FLUSH (zF = 1) starts a new segment: m_t = i * g, nothing of m_{t-1} is kept.",
    "UPDATE": "UPDATE (zU = 1) is the ordinary LSTM cell: m_t = f * m_{t-1} + i * g.",
    "COPY": "COPY (zC = 1) leaves the cell alone: m_t = m_{t-1}.",
}


def stub(f, i, g, m_prev, zF, zU, zC):
    """Eq. (7): m = zF (i g) + zU (f m_prev + i g) + zC m_prev."""
    raise NotImplementedError("write cell_update")


def _setup(seed, B, H, z_prev, z_below):
    rng = np.random.default_rng(seed)
    f, i = sigmoid(rng.normal(size=(B, H))), sigmoid(rng.normal(size=(B, H)))
    g, m_prev = np.tanh(rng.normal(size=(B, H))), rng.normal(size=(B, H))
    zF, zU, zC = selectors(np.array(z_prev, float).reshape(B, 1),
                           np.array(z_below, float).reshape(B, 1))
    return f, i, g, m_prev, zF, zU, zC


SPECS = [   # label, B, H, z_{t-1}^l, z_t^{l-1}
    ("UPDATE only, B=1, H=1", 1, 1, [0], [1]),
    ("COPY only, B=3, H=1", 3, 1, [0, 0, 0], [0, 0, 0]),
    ("FLUSH only, B=2, H=3", 2, 3, [1, 1], [0, 1]),
    ("all three, B=6, H=2", 6, 2, [1, 0, 0, 1, 0, 0], [0, 1, 0, 1, 1, 0]),
    ("soft z in (0, 1), B=4, H=3", 4, 3, [0.2, 0.7, 0.5, 0.05], [0.9, 0.3, 0.5, 0.6]),
]


@functools.cache   # the same cases every call: built once
def cases():
    out = []
    for n, (label, B, H, z_prev, z_below) in enumerate(SPECS):
        def make(seed=500 + n, B=B, H=H, z_prev=z_prev, z_below=z_below):
            return _setup(seed, B, H, z_prev, z_below)

        soft = "soft" in label
        hint = ("With soft z the three cases blend: multiply by zF, zU and zC; an if or np.where "
                "on z is only right when z is 0 or 1." if soft else "")
        out.append(Case(label, make, ("f", "i", "g", "m_prev", "zF", "zU", "zC"),
                        {"m": cell_update(*make())}, hint=hint, info={"soft": soft}))
    return out


def diagnose(case, mismatch, got, args):
    if mismatch.got is None or mismatch.index is None:
        return "Return m of shape (B, H): the (B, 1) selectors broadcast over the H cells."
    if case.info["soft"]:
        return case.hint
    args = case.make()
    row = mismatch.index[0]
    z = dict(zip(("zF", "zU", "zC"), args[4:]))
    op = next(name for name, key in OPS.items() if z[key][row, 0] == 1.0)
    article = "an" if op == "UPDATE" else "a"
    return f"Row {row} is {article} {op} row. " + OP_HINTS[op]


def check_cell_update(fn):
    """Check cell_update(f, i, g, m_prev, zF, zU, zC) against m3lstm_step.cell_update."""
    return run(EXERCISE, fn, cases(), lambda r, case: {"m": r}, diagnose,
               "m3lstm_step.cell_update", coverage="each operation alone, all three mixed, "
               "soft z, batch 1 and width 1 included")
