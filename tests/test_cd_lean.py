"""train_rbm's unchecked minibatch step (bernoulli_cd_gradient) against cd_gradient: the same
chain and random draws, the same estimate within 1e-12."""

import numpy as np
import pytest

from hrl_from_scratch.rbm.cd import CDConfig, bernoulli_cd_gradient, cd_gradient, train_rbm
from hrl_from_scratch.rbm.rbm import RBM


@pytest.mark.parametrize("k", [1, 3])
@pytest.mark.parametrize("persistent", [False, True])
def test_lean_step_equals_cd_gradient(k, persistent):
    rng = np.random.default_rng(0)
    rbm = RBM(7, 5, rng, scale=0.5)
    rbm.params["a"][:] = rng.normal(size=7)
    rbm.params["b"][:] = rng.normal(size=5)
    v0 = (rng.random((4, 7)) < 0.5).astype(float)
    chain = (rng.random((4, 5)) < 0.5).astype(float) if persistent else None   # hidden states
    ref = cd_gradient(rbm, v0, k, np.random.default_rng(3), chain=chain)
    lean = bernoulli_cd_gradient(rbm.params, v0, k, np.random.default_rng(3), chain)
    if persistent:
        assert ref.chain.shape == (4, 5) and set(np.unique(ref.chain)) <= {0.0, 1.0}
        np.testing.assert_array_equal(lean.chain, ref.chain)
    else:
        assert ref.chain is None and lean.chain is None
    for name in ref.grads:
        np.testing.assert_allclose(lean.grads[name], ref.grads[name], rtol=0, atol=1e-12)
    assert np.abs(ref.grads["W"]).max() > 1e-3


def test_record_false_trains_the_same_weights():
    data = (np.random.default_rng(1).random((30, 6)) < 0.4).astype(float)
    out = []
    for record in (True, False):
        rng = np.random.default_rng(2)
        rbm = RBM(6, 4, rng)
        hist = train_rbm(rbm, data, rng, CDConfig(k=1, epochs=3, batch_size=7, record=record),
                         progress=False)
        out.append((rbm.params["W"].copy(), len(hist)))
    np.testing.assert_array_equal(out[0][0], out[1][0])
    assert out[0][1] == 3 and out[1][1] == 0
