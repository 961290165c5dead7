# %% [markdown]
# # 07 Curriculum and transfer: length 6, then lengths 6-15; the flat baseline; Eq. (13)
#
# **Background.** Sec. 3.4.5: "curriculum learning had to be employed. This means that first
# shorter, simpler worlds need to be trained on before proceeding with larger and/or complex
# worlds." Fig. 34 shows the first run on 6 cells, Fig. 35 the same weights moved to tracks of
# up to 15 cells. The discussion claims "faster adaptation to the larger worlds". Here the claim
# is measured: episodes (all agents) until 95% training success on random lengths 6-15, from
# the length-6 model against from scratch.
#
# Two comparisons follow on the same trainer: the flat LSTM baseline (no indicators, about the
# same number of weights) and the compositional critic of Eq. (13),
# $V^s = \sum_l V^s_l$ with each $V_l$ regressed on the discounted reward inside its own
# layer's indicator-delimited segments, against the plain dueling critic of Eq. (12).

# %%
import os

import numpy as np

from hrl_from_scratch.agents.config import Config
from hrl_from_scratch.agents.curriculum import Schedule
from hrl_from_scratch.agents.evaluate import evaluate_agent
from hrl_from_scratch.agents.networks import flat_params
from hrl_from_scratch.agents.trainer import Trainer
from hrl_from_scratch.agents.transfer import transfer_experiment
from hrl_from_scratch.viz.training_figures import plot_length_ratio

FAST = bool(os.environ.get("HRL_FAST"))
config = Config.preset("default")

# %% [markdown]
# ## The schedule
# A `Schedule` is a list of phases (episodes, min length, max length); each batch draws its
# track lengths uniformly from the current phase.

# %%
schedule = Schedule.parse("6:16000,6-15")
rng = np.random.default_rng(0)
print(schedule, schedule.lengths(0, 8, rng), schedule.lengths(20_000, 8, rng))
assert set(schedule.lengths(0, 100, rng)) == {6}

# %% [markdown]
# ## Transfer against from scratch
# Full run (3 seeds, medians in the README): `first_budget` 40,000 and `budget` 60,000 episodes.

# %%
first_budget, budget, seeds = (64, 64, [0]) if FAST else (40_000, 60_000, [0, 1, 2])
results = [transfer_experiment(config, s, first_budget, budget) for s in seeds]
for r in results:
    print({k: r[k] for k in ("seed", "first_phase", "transferred", "scratch")})


def median(values):
    done = [v for v in values if v is not None]
    return float(np.median(done)) if len(done) == len(values) else None


print("median episodes to 95%: transferred", median([r["transferred"] for r in results]),
      "scratch", median([r["scratch"] for r in results]))

# %% [markdown]
# ## Fig. 35: the 6-15 phase, transferred beside from scratch

# %%
r = results[0]


def phase(history, after):
    ep = np.array(history["episodes"])
    keep = ep > after
    return {"episodes": ep[keep] - after,
            **{k: np.array(history[k])[keep] for k in ("steps", "oracle_steps")}}


plot_length_ratio(phase(r["history_transferred"], r["switch"]),
                  "Lengths 6-15: transferred vs from scratch (Fig. 35)",
                  compare=phase(r["history_scratch"], 0), window=50 if FAST else 400)

# %% [markdown]
# ## The flat baseline and the compositional critic
# One LSTM layer of 15 units has about as many weights as the 2 x 8 M3LSTM (both with the
# previous action and reward as inputs). Same curriculum, same budget; greedy evaluation on
# length 10. The flat network has no indicator, so its number beside the M3LSTM's layers is
# its best single hidden unit on the same alignment measure.

# %%
first, total = (64, 128) if FAST else (16_000, 40_000)
variants = {
    "m3lstm 2x8, dueling (Eq. 12)": config,
    "m3lstm 2x8, compositional (Eq. 13)": config.replace(critic="compositional"),
    "flat lstm 15": config.replace(arch="lstm", hidden_sizes=(15,)),
}
rows = {}
for name, cfg in variants.items():
    tr = Trainer(cfg, Schedule.curriculum(first, 6, 15), seed=0).train(total, progress=False)
    rep = evaluate_agent(tr.agent, tr.predictor, cfg, 10, 40 if FAST else 1000, seed=1)
    n_weights = sum(v.size for v in flat_params(tr.agent.parts).values())
    rows[name] = (n_weights, rep["success_rate"], rep["mean_ratio_to_scripted"],
                  rep["boundary_alignment"], rep["best_unit_alignment"])
for name, row in rows.items():
    print(f"{name:36s} weights {row[0]:5d} success {row[1]:.3f} ratio {row[2]:.3f} "
          f"layers {row[3]} best unit {row[4]}")
assert all(0.0 <= row[1] <= 1.0 for row in rows.values())

# %% [markdown]
# ## Exercises
# 1. Change the first phase's target from 95% to 50%: does a half-trained length-6 model still
#    transfer?
# 2. Make the second phase lengths 10-15 only (`Schedule.parse("6:16000,10-15")`). Which layouts
#    does the agent fail on first?
# 3. Compare `z_penalty=0.02` (a sparsity cost on the indicators) with 0 on the alignment
#    measure.
