import numpy as np
import pytest

from hrl_from_scratch.core.gradcheck import randomize_params
from hrl_from_scratch.rbm import RBM, exact
from hrl_from_scratch.rbm.ais import ais_log_z


@pytest.mark.parametrize("seed", [0, 1])
def test_ais_within_005_nats_of_exact_on_12_unit_model(seed):
    rng = np.random.default_rng(seed)
    rbm = randomize_params(RBM(12, 10, rng), rng, scale=1.0)
    est = ais_log_z(rbm, np.random.default_rng(100 + seed), n_runs=100, n_betas=2000)
    assert abs(est.log_z - exact.log_partition(rbm)) < 0.05


def test_ais_refuses_gaussian_visibles():
    rng = np.random.default_rng(2)
    with pytest.raises(ValueError, match="Bernoulli"):
        ais_log_z(RBM(3, 2, rng, visible="gaussian"), rng)
