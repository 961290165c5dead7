"""Taxi1D as a gymnasium.Env, for users who want `gymnasium.make`. Importing this module imports
Gymnasium; nothing else in the package does. Call `hrl_from_scratch.envs.register_gymnasium()`.

The wrapper only translates: the spaces become gymnasium.spaces.MultiBinary(4) (holding float64
bits, which MultiBinary accepts) and Discrete(4), and Gymnasium's generator is the one the
wrapped Taxi1D draws from, so a seed gives the same episodes with or without Gymnasium.
"""

import gymnasium
from gymnasium import spaces

from hrl_from_scratch.envs.taxi import Taxi1D

ENV_ID = "hrl_from_scratch/Taxi1D-v0"


class GymTaxi1D(gymnasium.Env):
    """gymnasium.Env around Taxi1D; takes Taxi1D's constructor arguments."""

    metadata = Taxi1D.metadata

    def __init__(self, **kwargs):
        self.taxi = Taxi1D(**kwargs)
        self.render_mode = self.taxi.render_mode
        self.observation_space = spaces.MultiBinary(4)
        self.action_space = spaces.Discrete(4)

    def reset(self, *, seed=None, options=None):
        obs, info = self.taxi.reset(seed=seed, options=options)
        self._np_random = self.taxi.np_random
        return obs, info

    def step(self, action):
        return self.taxi.step(action)

    def render(self):
        return self.taxi.render()


def register(env_id=ENV_ID):
    """Register GymTaxi1D under `env_id` (once); returns the id."""
    if env_id not in gymnasium.registry:
        gymnasium.register(id=env_id, entry_point=GymTaxi1D)
    return env_id
