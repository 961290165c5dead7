"""Our hand-written backward passes against PyTorch autograd, in float64 (skipped without torch).

The LSTM against torch.nn.LSTM with copied weights lives in tests/test_lstm_torch.py (forward and
every gradient: W, U, b, x, h0, m0). Here: the soft M3LSTM and the MDLSTM sweep against their
autograd twins in benchmarks/torch_twins.py, the same weights in both, comparing the
forward outputs and the gradient of sum(out * R) with respect to every parameter, the input and
the initial state. The discrete M3LSTM is compared too: torch's straight-through idiom
z~ + (step(z~) - z~).detach() must give the same gradients as rnn/slope.py's rule.
"""

import numpy as np
import pytest

from benchmarks import torch_twins
from hrl_from_scratch.core.gradcheck import randomize_params
from hrl_from_scratch.rnn.lstm import LSTMState
from hrl_from_scratch.rnn.m3lstm import M3LSTM, M3Output, M3State
from hrl_from_scratch.rnn.mdlstm import DIRECTIONS, MDLSTM2D, MDLSTMSequence

torch = pytest.importorskip("torch")

RTOL, ATOL = 1e-10, 1e-12


def _t(a):
    return torch.tensor(a, requires_grad=True)


def _close(ours, theirs, what):
    np.testing.assert_allclose(ours, theirs.detach().numpy(), rtol=RTOL, atol=ATOL, err_msg=what)


def _param_grads_match(grads, p):
    assert set(grads) == set(p)
    for k, v in p.items():
        _close(grads[k], v.grad, f"grad {k}")


# ------------------------------------------------------------------------------------ M3LSTM
M3_CONFIGS = [
    dict(hidden_sizes=(3, 4), gating="soft"),
    dict(hidden_sizes=(3, 4, 2), gating="soft", peepholes=True, top_indicator=False),
    dict(hidden_sizes=(3, 2), gating="soft", slope=2.5),
    dict(hidden_sizes=(3, 4), gating="discrete", slope=1.5),
]


@pytest.mark.parametrize("config", M3_CONFIGS, ids=lambda c: "-".join(map(str, c.values())))
def test_m3lstm_matches_torch_twin(config):
    T, B, D = 7, 3, 2
    rng = np.random.default_rng(11)
    net = randomize_params(M3LSTM(D, rng=rng, **config), rng)
    sizes = net.hidden_sizes
    x = rng.normal(size=(T, B, D))
    z0 = tuple(rng.uniform(0.05, 0.95, size=(B, 1)) if config["gating"] == "soft"
               else (rng.random((B, 1)) < 0.5).astype(float) for _ in sizes)
    s0 = M3State(tuple(rng.normal(size=(B, H)) for H in sizes),
                 tuple(rng.normal(size=(B, H)) for H in sizes), z0)
    R_h = tuple(rng.normal(size=(T, B, H)) for H in sizes)
    R_z = tuple(rng.normal(size=(T, B, 1)) for _ in sizes)
    R_fin = M3State(tuple(rng.normal(size=(B, H)) for H in sizes),
                    tuple(rng.normal(size=(B, H)) for H in sizes),
                    tuple(rng.normal(size=(B, 1)) for _ in sizes))

    out, cache = net.forward(x, s0)
    (dx, ds0), grads = net.backward(M3Output(R_h, R_z, R_fin), cache)

    p = torch_twins.to_torch(net.params)
    xt = _t(x)
    s0t = tuple(tuple(_t(a) for a in part) for part in s0)
    h_seq, z_seq, final = torch_twins.m3lstm_forward(p, xt, s0t, sizes, net.slope,
                                                     config["gating"])
    loss = sum((a * torch.tensor(r)).sum() for a, r in zip(h_seq + z_seq, R_h + R_z))
    for part_t, part_r in zip(final, R_fin):
        loss = loss + sum((a * torch.tensor(r)).sum() for a, r in zip(part_t, part_r))
    loss.backward()

    for k in range(len(sizes)):
        _close(out.h[k], h_seq[k], f"h[{k}]")
        _close(out.z[k], z_seq[k], f"z[{k}]")
        for field in range(3):
            _close(out.final[field][k], final[field][k], f"final[{field}][{k}]")
    _param_grads_match(grads, p)
    _close(dx, xt.grad, "dx")
    for field in range(3):
        for k in range(len(sizes)):
            _close(ds0[field][k], s0t[field][k].grad, f"dstate0[{field}][{k}]")


# ------------------------------------------------------------------------------------ MDLSTM
def _lstm_state(rng, shape):
    return LSTMState(rng.normal(size=shape), rng.normal(size=shape))


@pytest.mark.parametrize("directions", [tuple(DIRECTIONS), ("br",), ("tr", "bl")])
@pytest.mark.parametrize("temporal", [False, True])
def test_mdlstm_sweep_matches_torch_twin(directions, temporal):
    B, D, H, grid = 2, 3, 2, (3, 4)
    rng = np.random.default_rng(5)
    layer = randomize_params(MDLSTM2D(D, H, grid, rng, directions, temporal), rng)
    nd = len(directions)
    x = rng.normal(size=(B,) + grid + (D,))
    prev = _lstm_state(rng, (nd, B) + grid + (H,)) if temporal else None
    R_y = rng.normal(size=(B,) + grid + (H,))
    R_state = _lstm_state(rng, (nd, B) + grid + (H,))

    (y, state), cache = layer.forward(x, prev)
    (dx, dprev), grads = layer.backward((R_y, R_state), cache)

    p = torch_twins.to_torch(layer.params)
    xt = _t(x)
    prev_t = None if prev is None else tuple(_t(a) for a in prev)
    dims = ("up", "left", "time") if temporal else ("up", "left")
    y_t, (h_t, m_t) = torch_twins.mdlstm_sweep(p, xt, directions, dims, prev_t)
    loss = (y_t * torch.tensor(R_y)).sum() + (h_t * torch.tensor(R_state.h)).sum() \
        + (m_t * torch.tensor(R_state.m)).sum()
    loss.backward()

    _close(y, y_t, "y")
    _close(state.h, h_t, "state.h")
    _close(state.m, m_t, "state.m")
    _param_grads_match(grads, p)
    _close(dx, xt.grad, "dx")
    if temporal:
        _close(dprev.h, prev_t[0].grad, "dstate_prev.h")
        _close(dprev.m, prev_t[1].grad, "dstate_prev.m")


def test_mdlstm_sequence_matches_torch_twin():
    T, B, D, H, grid = 4, 2, 3, 2, (2, 3)
    rng = np.random.default_rng(6)
    seq = randomize_params(MDLSTMSequence(D, H, grid, rng), rng)
    x = rng.normal(size=(T, B, D))
    s0 = _lstm_state(rng, (4, B) + grid + (H,))
    R_y = rng.normal(size=(T, B, grid[0] * grid[1] * H))
    R_fin = _lstm_state(rng, (4, B) + grid + (H,))

    (ys, final), cache = seq.forward(x, s0)
    (dx, ds0), grads = seq.backward((R_y, R_fin), cache)

    p = torch_twins.to_torch(seq.params)
    xt, s0t = _t(x), tuple(_t(a) for a in s0)
    ys_t, (h_t, m_t) = torch_twins.mdlstm_sequence(p, xt, tuple(DIRECTIONS), grid, s0t)
    loss = (ys_t * torch.tensor(R_y)).sum() + (h_t * torch.tensor(R_fin.h)).sum() \
        + (m_t * torch.tensor(R_fin.m)).sum()
    loss.backward()

    _close(ys, ys_t, "ys")
    _close(final.h, h_t, "final.h")
    _close(final.m, m_t, "final.m")
    _param_grads_match(grads, p)
    _close(dx, xt.grad, "dx")
    _close(ds0.h, s0t[0].grad, "dstate0.h")
    _close(ds0.m, s0t[1].grad, "dstate0.m")
