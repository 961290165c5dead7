"""Optional cross-check against torch.nn.LSTM in float64 (skipped when torch is not installed).

Gate order: ours is f, i, o, g along the 4H axis of W (D, 4H), U (H, 4H), b (4H,); torch stacks
rows i, f, g, o in weight_ih_l0 (4H, D), weight_hh_l0 (4H, H) and two biases that it sums.
"""

import numpy as np
import pytest

from hrl_from_scratch.core.gradcheck import randomize_params
from hrl_from_scratch.rnn import LSTM, LSTMState, gate_slice

torch = pytest.importorskip("torch")

TORCH_ORDER = ("i", "f", "g", "o")


def to_torch_rows(A, H):
    """Our (.., 4H) columns in f, i, o, g order -> torch's (4H, ..) rows in i, f, g, o order."""
    return np.concatenate([A[..., gate_slice(name, H)] for name in TORCH_ORDER], axis=-1).T


def from_torch_rows(G, H):
    """Inverse of to_torch_rows: torch's (4H, ..) gradient rows -> our (.., 4H) columns."""
    blocks = {name: G[k * H:(k + 1) * H] for k, name in enumerate(TORCH_ORDER)}
    return np.concatenate([blocks[name] for name in ("f", "i", "o", "g")], axis=0).T


def test_lstm_matches_torch_forward_and_every_gradient():
    T, B, D, H = 6, 3, 4, 5
    rng = np.random.default_rng(0)
    ours = randomize_params(LSTM(D, H, rng), rng)
    p = ours.params
    x = rng.normal(size=(T, B, D))
    s0 = LSTMState(rng.normal(size=(B, H)), rng.normal(size=(B, H)))
    dhs, dh_T, dm_T = (rng.normal(size=s) for s in ((T, B, H), (B, H), (B, H)))

    net = torch.nn.LSTM(D, H).double()
    half_b = to_torch_rows(p["b"], H) / 2.0
    with torch.no_grad():
        net.weight_ih_l0.copy_(torch.from_numpy(to_torch_rows(p["W"], H)))
        net.weight_hh_l0.copy_(torch.from_numpy(to_torch_rows(p["U"], H)))
        net.bias_ih_l0.copy_(torch.from_numpy(half_b))
        net.bias_hh_l0.copy_(torch.from_numpy(half_b))
    xt = torch.tensor(x, requires_grad=True)
    h0 = torch.tensor(s0.h[None], requires_grad=True)
    c0 = torch.tensor(s0.m[None], requires_grad=True)
    hs_t, (hT_t, cT_t) = net(xt, (h0, c0))
    loss = (hs_t * torch.from_numpy(dhs)).sum() + (hT_t[0] * torch.from_numpy(dh_T)).sum() \
        + (cT_t[0] * torch.from_numpy(dm_T)).sum()
    loss.backward()

    (hs, final), cache = ours.forward(x, s0)
    (dx, ds0), grads = ours.backward((dhs, LSTMState(dh_T, dm_T)), cache)
    np.testing.assert_allclose(hs, hs_t.detach().numpy(), rtol=1e-12, atol=1e-13)
    np.testing.assert_allclose(final.m, cT_t[0].detach().numpy(), rtol=1e-12, atol=1e-13)
    np.testing.assert_allclose(dx, xt.grad.numpy(), rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(ds0.h, h0.grad.numpy()[0], rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(ds0.m, c0.grad.numpy()[0], rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(grads["W"], from_torch_rows(net.weight_ih_l0.grad.numpy(), H),
                               rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(grads["U"], from_torch_rows(net.weight_hh_l0.grad.numpy(), H),
                               rtol=1e-10, atol=1e-12)
    for bias in (net.bias_ih_l0, net.bias_hh_l0):
        np.testing.assert_allclose(grads["b"], from_torch_rows(bias.grad.numpy()[:, None], H)[0],
                                   rtol=1e-10, atol=1e-12)
