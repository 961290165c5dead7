"""Throughput rows of the bench: RBM CD-1 updates per second, VectorTaxi steps per second, and
the wall time of one actor-critic update (when hrl_from_scratch.agents has a trainer).

These have no PyTorch counterpart in the table: they measure our own loops.
    RBM CD-1 update: cd_gradient with k = 1 on a minibatch, then apply_update (momentum 0.9,
                     weight decay), i.e. one step of train_rbm's inner loop.
    VectorTaxi step: env.step(actions) for B tracks with auto_reset=True and random actions;
                     reported as calls per second and as track-steps (B x calls) per second.
"""

import importlib

import numpy as np

from hrl_from_scratch.envs.vector import VectorTaxi
from hrl_from_scratch.rbm.cd import apply_update, cd_gradient
from hrl_from_scratch.rbm.rbm import RBM

RBM_SIZES = (("bars-and-stripes 3x3", 9, 16, 100), ("784-500", 784, 500, 100))
TAXI_BATCHES = (1, 8, 64)
TAXI_STEPS_PER_CALL = 200


def rbm_update(n_visible, n_hidden, batch, dtype, seed=0):
    """A zero-argument callable doing one CD-1 update of an RBM on a random binary batch."""
    rng = np.random.default_rng(seed)
    rbm = RBM(n_visible, n_hidden, rng)
    rbm.astype(dtype)
    v0 = (rng.random((batch, n_visible)) < 0.5).astype(dtype)
    velocity = {k: np.zeros_like(p) for k, p in rbm.params.items()}

    def update():
        est = cd_gradient(rbm, v0, 1, rng)
        apply_update(rbm.params, velocity, est.grads, 0.01, 0.9, 1e-4, where="bench")

    return update


def taxi_steps(B, seed=0, n_steps=TAXI_STEPS_PER_CALL):
    """A callable doing n_steps VectorTaxi steps on B tracks (random actions, auto_reset)."""
    env = VectorTaxi(length=10, num_envs=B, auto_reset=True, seed=seed)
    env.reset()
    actions = np.random.default_rng(seed).integers(0, 4, size=(n_steps, B))

    def run():
        for a in actions:
            env.step(a)

    return run


def actor_critic_update(preset="dissertation", length=6, seed=0):
    """A callable doing one actor-critic update (Algorithm 1 lines 4-19 over B parallel episodes:
    rollout, predictor step, losses and gradients, clipping, Adam), or None when
    hrl_from_scratch.agents has no trainer.

    preset "dissertation": the literal 2 x 5 M3LSTM with 8 agents; "default": the trainer's
    calibrated preset (8 x 8 units, 32 agents). Tracks of `length` cells.
    """
    try:
        trainer_module = importlib.import_module("hrl_from_scratch.agents.trainer")
        config_module = importlib.import_module("hrl_from_scratch.agents.config")
        curriculum = importlib.import_module("hrl_from_scratch.agents.curriculum")
    except ImportError:
        return None
    config = config_module.Config.preset(preset)
    trainer = trainer_module.Trainer(config, curriculum.Schedule.fixed(length), seed=seed)
    return trainer.update


AC_PRESETS = (("dissertation", "2x5 M3LSTM, 8 agents"), ("default", "2x8 M3LSTM, 32 agents"))
AC_LENGTH = 6
