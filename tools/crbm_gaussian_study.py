"""Level 1 of the cart stack with Gaussian or Bernoulli observation units, side by side.

    OMP_NUM_THREADS=1 python tools/crbm_gaussian_study.py [--seeds 0 1 2]

Sec. 3.2 says the visible nodes are "usually Gaussian nodes due to the nature of input
features". The cart's observation is three bits. This trains level 1 alone (obs, action,
level-1 label, reward; 32 hidden units, 3 frames of history) by CD-1 with the stack's recipe,
once with Bernoulli and once with Gaussian observation units (standardised with the training
frames' mean and standard deviation, unit variance), and reads both by the same mean-field
inference (rbm/clamped.py; a Gaussian unit cannot be enumerated, so level 1's exact training
and inference are out for it). On held-out expert traces of lengths 5, 7, 9 and 20 it prints
  obs bits   p(obs_t | history) with every unit of step t free: bits right (Gaussian: the mean
             above the standardised midpoint of 0 and 1)
  action     the level-1 policy: the most probable action given obs_t, label1_t and the history
"""

import argparse

import numpy as np

from hrl_from_scratch.envs.cart_delivery import expert_traces
from hrl_from_scratch.rbm.cd import CDConfig
from hrl_from_scratch.rbm.clamped import mean_field
from hrl_from_scratch.rbm.crbm import CRBM, history_windows
from hrl_from_scratch.rbm.crbm_cd import train_crbm
from hrl_from_scratch.rbm.stack import N_OBS, level1_frames
from hrl_from_scratch.rbm.units import Group, Layout

HELD_OUT = (5, 7, 9, 20)
EPOCHS = 100


def layout(obs_kind):
    return Layout([Group("obs", obs_kind, N_OBS), Group("action", "softmax", 4),
                   Group("label", "softmax", 4), Group("reward", "bernoulli", 1)])


def windows(frames, order):
    w = [history_windows(f[:, None, :], order) for f in frames]
    return np.concatenate([v[:, 0] for v, _ in w]), np.concatenate([u[:, 0] for _, u in w])


def run(obs_kind, seed, order=3, hidden=32):
    rng = np.random.default_rng(seed)
    train = [level1_frames(t) for t in expert_traces(range(4, 11), 20, rng)]
    mean = std = None
    if obs_kind == "gaussian":
        obs = np.concatenate(train)[:, :N_OBS]
        mean, std = obs.mean(axis=0), obs.std(axis=0)

    def prep(frames):
        if mean is None:
            return frames
        out = [f.copy() for f in frames]
        for f in out:
            f[:, :N_OBS] = (f[:, :N_OBS] - mean) / std
        return out
    crbm = CRBM(layout(obs_kind), hidden, order, rng, hidden_bias=-1.0)
    v, u = windows(prep(train), order)
    train_crbm(crbm, v, u, rng, CDConfig(k=1, lr=0.05, epochs=EPOCHS, batch_size=100),
               progress=False)
    mid = np.full(N_OBS, 0.5) if mean is None else (0.5 - mean) / std
    s = crbm.layout.slices
    bits, acts = [], []
    for L in HELD_OUT:
        frames = [level1_frames(t) for t in expert_traces([L], 10, np.random.default_rng(100 + L))]
        v, u = windows(prep(frames), order)
        true_obs = v[:, s["obs"]] > mid
        start = np.zeros_like(v)
        start[:, s["obs"]] = 0.0 if mean is not None else 0.5
        start[:, s["action"]] = start[:, s["label"]] = 0.25
        start[:, s["reward"]] = 0.5
        free = np.zeros(v.shape[1], dtype=bool)
        pred, _ = mean_field(crbm, start, u, free, n_iter=10)
        bits.append(float(np.mean((pred[:, s["obs"]] > mid) == true_obs)))
        clamp = np.zeros(v.shape[1], dtype=bool)
        clamp[s["obs"]] = clamp[s["label"]] = True
        given = np.where(clamp, v, start)
        pred, _ = mean_field(crbm, given, u, clamp, n_iter=10)
        acts.append(float(np.mean(pred[:, s["action"]].argmax(1) == v[:, s["action"]].argmax(1))))
    return np.mean(bits), np.mean(acts), bits, acts


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    args = p.parse_args()
    for kind in ("bernoulli", "gaussian"):
        rows = [run(kind, s) for s in args.seeds]
        for s, (b, a, bl, al) in zip(args.seeds, rows):
            print(f"{kind:9s} seed {s}: obs bits {b:.3f} (lengths {HELD_OUT}: "
                  f"{np.round(bl, 3).tolist()}), level-1 action {a:.3f} "
                  f"({np.round(al, 3).tolist()})", flush=True)
        print(f"{kind:9s} median over seeds: obs bits {np.median([r[0] for r in rows]):.3f}, "
              f"action {np.median([r[1] for r in rows]):.3f}", flush=True)


if __name__ == "__main__":
    main()
