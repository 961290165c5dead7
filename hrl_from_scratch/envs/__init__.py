"""Environments: the sparse-observation 1-D taxi of Sec. 3.4.5, one track (Taxi1D) or B tracks
in lockstep (VectorTaxi), the cart-delivery domain of Sec. 3.2.1 (cart_delivery.py) and its
reference predictors (cart_bayes.py). Gymnasium is optional: `register_gymnasium()` makes Taxi1D
available as gymnasium.make("hrl_from_scratch/Taxi1D-v0") and is the only place that imports it."""

from hrl_from_scratch.envs.spaces import Discrete, MultiBinary
from hrl_from_scratch.envs.taxi import Taxi1D
from hrl_from_scratch.envs.taxi_rules import (
    DROP,
    LEFT,
    NO_PACKET,
    PICK,
    RIGHT,
    TABLE2_LAYOUT,
    TABLE4_LAYOUT,
    Layout,
    all_layouts,
    observation_code,
    sample_layout,
    start_cells,
)
from hrl_from_scratch.envs.vector import VectorTaxi, layouts_from_info, track_seeds


def register_gymnasium(env_id="hrl_from_scratch/Taxi1D-v0"):
    """Register Taxi1D with Gymnasium (imported here, lazily) and return the id to make."""
    from hrl_from_scratch.envs.gym_taxi import register

    return register(env_id)


__all__ = ["Taxi1D", "VectorTaxi", "Layout", "Discrete", "MultiBinary", "LEFT", "RIGHT", "PICK",
           "DROP", "NO_PACKET", "TABLE2_LAYOUT", "TABLE4_LAYOUT", "all_layouts", "sample_layout",
           "start_cells", "observation_code", "layouts_from_info", "track_seeds",
           "register_gymnasium"]
