"""Forward + backward timings of the recurrent networks, ours beside the same job in PyTorch.

One timed call is one forward and one backward pass over a batch of B sequences of T steps, with
a fixed random output gradient (the loss sum(out * R)); torch's parameter gradients are reset to
None before each call so that it does no accumulation work we skip. Sizes:
    dissertation: 5 units, batch 8, T = 30 (input size = units); MDLSTM: the 4 x 4 grid of the
                  modulo counter (Sec. 3.3.2), 4 sublayers
    large:        128 units, batch 32, T = 50; MDLSTM: 8 x 8 grid, 4 sublayers, T = MDLSTM_LARGE_T
The M3LSTM has two layers of that many units (Fig. 23's stack) and the top layer's indicator.
torch counterparts: torch.nn.LSTM (its fused CPU kernel) for the LSTM; for the M3LSTM and the
MDLSTM the autograd twins of benchmarks/torch_twins.py.
Work ours skips that the twins do: with the same input vector at every cell (the MDLSTM rows),
x W is computed once per sublayer, not per cell; without a previous state (the first step, and
so the whole large MDLSTM row, which has T = 1) the zero time predecessor's products are skipped.
"""

from dataclasses import dataclass

import numpy as np

from benchmarks import torch_twins
from hrl_from_scratch.core.gradcheck import randomize_params
from hrl_from_scratch.fast.lstm import FastLSTM
from hrl_from_scratch.fast.m3lstm import FastM3LSTM
from hrl_from_scratch.fast.mdlstm import FastMDLSTMSequence
from hrl_from_scratch.rnn.mdlstm import DIRECTIONS

MDLSTM_LARGE_T = 1  # 8 x 8 grid x 4 sublayers x 128 units: one step is 15 batched diagonal steps


@dataclass(frozen=True)
class Size:
    name: str
    H: int
    B: int
    T: int
    grid: tuple = None

    def label(self):
        g = f", grid {self.grid[0]}x{self.grid[1]}" if self.grid else ""
        return f"{self.name}: H={self.H}, B={self.B}, T={self.T}{g}"


SIZES = {
    "lstm": (Size("dissertation", 5, 8, 30), Size("large", 128, 32, 50)),
    "m3lstm": (Size("dissertation", 5, 8, 30), Size("large", 128, 32, 50)),
    "mdlstm": (Size("dissertation", 5, 8, 30, (4, 4)), Size("large", 128, 32, MDLSTM_LARGE_T,
                                                                (8, 8))),
}


def _data(rng, size, dtype, D, out_shape):
    x = rng.normal(size=(size.T, size.B, D)).astype(dtype)
    R = rng.normal(size=out_shape).astype(dtype)
    return x, R


# ---------------------------------------------------------------------------------- LSTM
def lstm_pair(size, dtype, torch=None, seed=0):
    """(ours, theirs) zero-argument callables: one forward + backward of an LSTM each.

    ours() returns our backward's ((dx, dstate0), grads), theirs() torch's dx (theirs is None
    without torch). Same for every pair below; the M3LSTM and MDLSTM pairs share the weights, so
    their dx agree (tests/test_bench.py); torch.nn.LSTM keeps its own initial weights here (the
    weight-copying cross-check is tests/test_lstm_torch.py).
    """
    rng = np.random.default_rng(seed)
    net = randomize_params(FastLSTM(size.H, size.H, rng), rng).astype(dtype)
    x, R = _data(rng, size, dtype, size.H, (size.T, size.B, size.H))

    def ours():
        (hs, _), cache = net.forward(x)
        return net.backward((R, None), cache)

    if torch is None:
        return ours, None
    tnet = torch.nn.LSTM(size.H, size.H).to(getattr(torch, np.dtype(dtype).name))
    xt, Rt = torch.tensor(x, requires_grad=True), torch.tensor(R)

    def theirs():
        for p in tnet.parameters():
            p.grad = None
        xt.grad = None
        hs, _ = tnet(xt)
        (hs * Rt).sum().backward()
        return xt.grad

    return ours, theirs


# ---------------------------------------------------------------------------------- M3LSTM
def m3lstm_pair(size, dtype, torch=None, gating="soft", seed=0):
    """(ours, theirs) for a two-layer M3LSTM with `gating` "soft" or "discrete"."""
    rng = np.random.default_rng(seed)
    sizes = (size.H, size.H)
    net = randomize_params(FastM3LSTM(size.H, sizes, rng, gating=gating), rng).astype(dtype)
    x, R = _data(rng, size, dtype, size.H, (size.T, size.B, size.H))
    dout_h = (R, R)

    def ours():
        out, cache = net.forward(x)
        dout = type(out)(dout_h, None, None)
        return net.backward(dout, cache)

    if torch is None:
        return ours, None
    p = torch_twins.to_torch(net.params)
    xt, Rt = torch.tensor(x, requires_grad=True), torch.tensor(R)
    state0 = tuple(tuple(torch.tensor(a) for a in part) for part in net.initial_state(size.B))

    def theirs():
        for v in p.values():
            v.grad = None
        xt.grad = None
        h_seq, _, _ = torch_twins.m3lstm_forward(p, xt, state0, sizes, net.slope, gating)
        sum((h * Rt).sum() for h in h_seq).backward()
        return xt.grad

    return ours, theirs


# ---------------------------------------------------------------------------------- MDLSTM
def mdlstm_pair(size, dtype, torch=None, seed=0):
    """(ours, theirs) for the grid recurrent in time (MDLSTMSequence), 4 sublayers."""
    rng = np.random.default_rng(seed)
    net = randomize_params(FastMDLSTMSequence(size.H, size.H, size.grid, rng), rng).astype(dtype)
    R_, C_ = size.grid
    x, R = _data(rng, size, dtype, size.H, (size.T, size.B, R_ * C_ * size.H))

    def ours():
        out, cache = net.forward(x)
        return net.backward((R, None), cache)

    if torch is None:
        return ours, None
    p = torch_twins.to_torch(net.params)
    xt, Rt = torch.tensor(x, requires_grad=True), torch.tensor(R)

    def theirs():
        for v in p.values():
            v.grad = None
        xt.grad = None
        ys, _ = torch_twins.mdlstm_sequence(p, xt, tuple(DIRECTIONS), size.grid)
        (ys * Rt).sum().backward()
        return xt.grad

    return ours, theirs


CASES = (
    ("LSTM", "lstm", lstm_pair, "torch.nn.LSTM"),
    ("M3LSTM soft", "m3lstm", lambda s, d, t: m3lstm_pair(s, d, t, "soft"), "autograd twin"),
    ("M3LSTM discrete", "m3lstm", lambda s, d, t: m3lstm_pair(s, d, t, "discrete"),
     "autograd twin"),
    ("MDLSTM sweep", "mdlstm", mdlstm_pair, "autograd twin"),
)
