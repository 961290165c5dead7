"""Gradcheck cases for the core layers: Linear and the dueling head of Eq. (12)."""

import numpy as np

from hrl_from_scratch.core.gradcheck import TOL_STEP, check_module, randomize_params, register_case
from hrl_from_scratch.core.layers import DuelingHead, Linear


@register_case("linear")
def linear_case():
    rng = np.random.default_rng(1)
    layer = randomize_params(Linear(4, 3, rng), rng)
    return check_module("linear", layer, (rng.normal(size=(5, 4)),), TOL_STEP, rng)


@register_case("dueling_head")
def dueling_head_case():
    rng = np.random.default_rng(2)
    head = randomize_params(DuelingHead(6, 4, rng), rng)
    return check_module("dueling_head", head, (rng.normal(size=(5, 6)),), TOL_STEP, rng)
