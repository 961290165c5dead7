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

from hrl_from_scratch.agents.config import DUELING, Config
from hrl_from_scratch.agents.curriculum import Schedule
from hrl_from_scratch.agents.evaluate import evaluate_agent
from hrl_from_scratch.agents.networks import flat_params
from hrl_from_scratch.agents.trainer import Trainer
from hrl_from_scratch.agents.transfer import transfer_experiment
from hrl_from_scratch.viz.training_figures import plot_length_ratio

FAST = bool(os.environ.get("HRL_FAST"))
# The transfer and baseline runs below were measured with the DUELING configuration (2 x 8, the
# dueling critic of Eq. 12, a fixed lr: the default up to the 28,000-episode demo); the default
# now adds the compositional critic and the annealing of the last section.
config = Config(**DUELING)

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
# Measured with `python tools/transfer_experiment.py --preset dueling --seeds 0 1 2
# --first-budget 30000 --budget 40000` at commit ad49097, when DUELING was the default (29 min
# on the loaded 2-core machine):
# episodes to 95% on lengths 6-15 after the length-6 phase 1824, 544, 448 (median 544); from scratch
# 36544, not reached in 40000, 26304 (median 36544). The length-6 phase itself took 25344, 17824,
# 19360 episodes, so even counting it the curriculum reaches the target first (median 19808 against
# 36544).
# With the current default (`python tools/transfer_experiment.py --preset default --seeds S
# --first-budget 30000 --budget 40000`, one process per seed, 447-528 s each): after the length-6
# phase (15456, 24608, 16192 episodes) 1024, 1216, 9824 (median 1216); from scratch 32672, 32608,
# 36640 (median 32672): ratio 0.037.

# %%
first_budget, budget, seeds = (64, 64, [0]) if FAST else (30_000, 40_000, [0, 1, 2])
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
# previous action and reward as inputs). Counted with `flat_params(agent.parts)` on the
# `default` preset: the M3LSTM actor-critic has 1,573 weights (base 1,419; the compositional
# critic 86, two value heads of 8 + 1 and the advantage stream 16 x 4 + 4; actor 68), the flat
# LSTM 1,644 with 15 units (base 1,500, critic 80, actor 64) and 1,479 with 14, so 15 units is
# the closer budget (+4.5% against -6.0%); the predictors have 1,471 and 1,520. For one LSTM
# layer the compositional critic is one value head plus the advantage stream, as many weights
# as the dueling head (5 H + 5), and Eq. (13) reduces to one segment per episode: V_1 is
# regressed on the discounted return of the whole episode (the `Departure:` line of
# `actor_critic.segment_value_grads`). Same curriculum, same budget; greedy evaluation on
# length 10. The flat network has no indicator, so its number beside the M3LSTM's layers is
# its best single hidden unit on the same alignment measure (`best_unit_alignment` of
# `evaluate`, which reports it for the M3LSTM's 16 hidden units too).
#
# With the `default` recipe, measured with `hrl-from-scratch train --preset default --arch lstm
# --hidden 15 --schedule 6:16000,6-15 --episodes 72000 --seed S --out DIR` (the plain dueling
# critic: the same plus `--set critic='"dueling"'`) and `hrl-from-scratch evaluate
# DIR/checkpoint.npz --length 10 --episodes 1000 --seed 12345 --json`. The steps ratio is
# `mean_steps` over `mean_scripted_steps` (as in the tables below); in brackets the per-episode
# mean `mean_ratio_to_scripted`. The M3LSTM rows are the `default` preset (`--preset default`
# without `--arch`; on seed 0 the demo's checkpoint evaluates to the same JSON). Flat runs took
# 107-113 s of CPU each, the M3LSTM 265-281 s (loaded 2-core machine).
#
# | network | seed | success | steps ratio | best single unit (index) | best layer's alignment |
# |---|---|---|---|---|---|
# | flat LSTM 15, compositional critic (`default`) | 0 | 1.000 | 1.042 (1.028) | 0.90 (2) | - |
# | the same | 1 | 1.000 | 1.036 (1.024) | 0.94 (12) | - |
# | the same | 2 | 1.000 | **1.000** (1.000) | **1.00** (0) | - |
# | flat LSTM 15, dueling critic | 0 | 1.000 | 1.018 (1.011) | 0.90 (2) | - |
# | the same | 1 | 1.000 | 1.036 (1.024) | **1.00** (0) | - |
# | the same | 2 | 1.000 | 1.027 (1.017) | **1.00** (6) | - |
# | M3LSTM 2 x 8 (`default`) | 0 | 1.000 | **1.000** (1.000) | 0.88 (4) | **1.00** (layer 1) |
# | the same | 1 | 1.000 | 1.056 (1.036) | **1.00** (2) | **1.00** (layer 1) |
# | the same | 2 | 1.000 | 1.061 (1.039) | **1.00** (9) | 0.58 (layer 2) |
#
# On the default recipe the flat baseline meets the steps target on every seed (the M3LSTM on
# seed 0 only), and some single unit of every network, flat or not, peaks within one step of
# the pickup in at least 0.88 of the episodes: the best-unit measure does not tell the two
# apart. What the flat network lacks is a named signal: the M3LSTM's indicator is one
# designated unit per layer, and the best of 15 or 16 units is chosen after the fact on the
# evaluation episodes themselves. Table 3's optimal trace comes out of every one of these
# checkpoints; on Table 4's layout (`demo.table_traces`) the flat LSTM turns at both edges and
# drops 0 times except the dueling seed 2 (3 drops), but it tries to pick on the empty cells
# (12, 1 and 0 picks on seeds 0-2 with the compositional critic).
#
# Earlier, with DUELING (`--preset dueling` on the command line), measured with
# `hrl-from-scratch train --schedule 6:16000,6-15 --agents 32 --seed 0 ...` and
# `hrl-from-scratch evaluate CHECKPOINT --length 10 --episodes 1000 --seed 1`: the dueling
# M3LSTM (44,000 episodes) 100% success, 1.052 x the scripted mean steps, layer alignments
# 0.108 / 0.22; the compositional critic (`--set critic='"compositional"'`, 28,000 episodes)
# 100%, 1.149 x, layer alignments 0.94 / 0.108 (at 44,000 episodes: 1.064 x, 0.81 / 0.378);
# the flat LSTM of 15 units (`--preset dueling --arch lstm --hidden 15`, 44,000 episodes) 100%,
# 1.200 x, best unit 0.969. The code cell below reruns that DUELING comparison on 28,000
# episodes.

# %%
first, total = (64, 128) if FAST else (16_000, 28_000)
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
# ## Subgoal discovery over training seeds, and discrete gating
# The `subgoal` preset (the compositional critic, exploration down to 0.01, the lr annealed
# from 3e-3 to 3e-4 after 36,000 episodes), measured with `hrl-from-scratch train --preset
# subgoal --schedule 6:16000,6-15 --agents 32 --episodes 90000 --seed S --out DIR` and
# `hrl-from-scratch evaluate DIR/checkpoint.npz --length 10 --episodes 1000 --seed 12345
# --json`, all at 100% success:
#
# | training seed | mean steps / scripted | boundary alignment, layer 1 / layer 2 |
# |---|---|---|
# | 0 | 1.020 | 0.79 / - (best layer 1) |
# | 1 | 1.029 | **1.00** / 0.11 |
# | 2 | 1.036 | 0.34 / 0.11 |
#
# The steps target holds on every seed; the alignment target (>= 0.9) only on seed 1, so the
# median over seeds is 0.79. Seed 2's layer-1 indicator codes a level (near 1 at the start and
# after the pickup, lower while searching) rather than a spike, and its largest departure from
# the median falls in the search. Variants tried (each a Config field: the predictor's
# intrinsic reward `intrinsic_c=0.05`, `z_penalty=0.003`, `lr=0.01` decayed from 16,000
# episodes, `lr=0.006` likewise, `lr=0.01` falling to 1e-3 over episodes 8,000-32,000) did not
# make the alignment robust: the high learning rate marks the pickup on layer 2 of seed 2
# (alignment 1.00 at 1.057 x) but collapses seed 0 to 24% success, and seed 0 ends at 0.79 with
# every variant above that trains it to the end (its misses are the episodes with the packet
# between the base and the first edge, where the agent picks up and drives on to the edge).
# Closest: 64 agents with `lr=0.01` decayed from 16,000 episodes (`--agents 64 --set lr=0.01
# --set lr_decay_start=16000 --set lr_decay_episodes=74000`, about 270-315 s of training each,
# measured on evaluation seeds 777 / 778): seed 0 1.018 x, best layer 0.905 / 0.888 (layer 1);
# seed 1 1.037 / 1.045 x, 0.12 / 0.11; seed 2 1.037 / 1.045 x, 1.00 / 1.00 (layer 2); seed 3
# 1.074 / 1.076 x, 0.32 / 0.33. The median over seeds 0-2 sits at the threshold, seed 1 briefly
# collapsed to 17% training success and seed 3 misses both targets, so it is not adopted.
# With 128 agents (the same arguments, `--agents 128`, 150-160 s each): seed 0 1.028 / 1.037 x,
# 1.00 / 1.00 (layer 1); seed 1 1.037 / 1.045 x, 0.12 / 0.11; seed 2 1.037 / 1.045 x,
# 0.885 / 0.905 (layer 1): the same pattern, seed 1 fails. With 128 agents and the whole
# schedule doubled (`--schedule 6:32000,6-15 --episodes 180000 --set lr_decay_start=32000
# --set lr_decay_episodes=148000 --set eps_decay_episodes=60000`, 275-330 s each): best layer
# 0.29, 0.22, 0.79 on seeds 0, 1, 2 (evaluation seed 777; 1.020 / 1.055 / 1.055 x), worse.
#
# Discrete gating with the `default` recipe, measured with `hrl-from-scratch train --preset
# default --gating discrete --set slope_end=5.0 --set slope_anneal_episodes=60000 --schedule
# 6:16000,6-15 --episodes 72000 --seed S --out DIR` (the slope annealed from 1 to 5 over 60,000
# episodes; 266-279 s of CPU each, loaded machine) and `hrl-from-scratch evaluate
# DIR/checkpoint.npz --length 10 --episodes 1000 --seed 12345 --json`. Precision / recall / F1
# score every step with z > 0.5 against the pickup step, one-to-one within one step, pooled over
# the episodes (`boundary_prf`); the firing rates are the share of edge turns and base passes
# with a firing step within one step (`firing_rates`); steps ratio as in the tables above.
#
# | seed | success | steps ratio | alignment layer 1 / 2 | P / R / F1 layer 1 | P / R / F1 layer 2 | fires at edge turns, layer 1 / 2 | at base passes, layer 1 / 2 |
# |---|---|---|---|---|---|---|---|
# | 0 | 1.000 | **1.000** | 0.11 / 0.11 | 0.211 / 1.000 / 0.349 | 0.163 / 1.000 / 0.280 | 0.78 / 0.49 | 0.44 / 1.00 |
# | 1 | 0.954 | 1.286 | 0.12 / 0.00 | 0.088 / 1.000 / 0.163 | - / 0.000 / - (never fires) | 0.92 / 0.00 | 0.31 / 0.00 |
# | 2 | 1.000 | 1.018 | 0.11 / 0.12 | 0.198 / 0.919 / 0.326 | 0.143 / 0.230 / 0.176 | 0.32 / 0.49 | 0.00 / 0.00 |
#
# The best single hidden unit of each of the three agents reaches 1.00. The discrete
# indicators code levels, not spikes: on seed 0, layer 2 is on for most steps before the
# pickup and never from the pickup on (in all 1,000 episodes), and layer 1 switches on at the
# pickup and stays on (after one step off) while the packet is carried, so layer 1 fires on 40%
# of all steps (layer 2 on 52%). The alignment measure does not fit such a binary level: in
# 79% of seed 0's episodes layer 1 is on for exactly half the steps (the way back is as long as
# the way out), its median is 0.5, every step departs from it equally and `peak_step` takes
# step 0, which gives the alignment of 0.11. Counting only the first step of each firing run
# (`boundary_prf(..., onsets=True)`, not printed by `evaluate`), layer 1's precision / recall /
# F1 are 0.453 / 1.000 / 0.623 on seed 0, 0.459 / 0.555 / 0.502 on seed 1 and 0.346 / 0.576 /
# 0.432 on seed 2; its first onset lies within one step of the pickup in 0.79, 0.36 and 0.23
# of the successful episodes (on seed 0 the other 0.21 are the episodes with the packet behind
# the base, an edge turn before the pickup; in 113 of those 209 it first fires within one step
# of that turn). Seed 1's layer-2 indicator never fires and the agent stays below the success
# target. On Table 4's layout (`demo.table_traces`) the greedy traces turn at both edges; seed
# 0 drops once (at the base), seeds 1 and 2 never.
#
# Earlier, with the `subgoal` preset (`--preset subgoal --gating discrete --set slope_end=5.0
# --set slope_anneal_episodes=60000`, seed 0, 90,000 episodes, evaluated on seed 12345): 100%
# success, 1.036 x; alignment 0.11 / 0.04; thresholded boundaries against the pickup (tolerance
# one step) precision 0.056, recall 0.24, F1 0.090 for layer 1 and 0.044 / 0.036 / 0.039 for
# layer 2. Layer 1 fired at every base pass (rate 1.00), at 19% of edge turns and on 48% of
# other steps; layer 2 never at edge turns or base passes and on 10% of other steps (mostly the
# final approach to the base). Both discrete indicators fired at step 0, which was their
# largest departure from the median. The best single hidden unit of the same agent reached
# 0.96.

# %% [markdown]
# ## The compositional preset on the demo's budget, its variants, and the default
# The `compositional` preset is the subgoal recipe fitted to the 72,000 episodes of
# `hrl-from-scratch demo` (the lr annealed over episodes 30,000-72,000). Measured with
# `hrl-from-scratch train --preset compositional --schedule 6:16000,6-15 --agents 32 --episodes
# 72000 --seed S --out DIR [--set ...]` and
# `hrl-from-scratch evaluate DIR/checkpoint.npz --length 10 --episodes 1000 --seed 12345
# --json`. The steps ratio is mean steps over the scripted policy's mean steps; CPU seconds of
# training on the loaded 2-core machine (`/usr/bin/time -v`). Replay (R) is `--set
# replay_start=0.25 --set replay_decay_episodes=60000`; P is `--set p_no_packet=0.1`. The
# compositional seeds 0-2 (and the `top_indicator`, `--hidden` rows) ran as `--preset subgoal
# --set lr_decay_start=30000 --set lr_decay_episodes=42000`, the same configuration. The
# `default` preset is compositional + P + R (its rows are the last three).
#
# | variant (`--set`) | seed | success | steps ratio | alignment layer 1 / 2 | CPU s |
# |---|---|---|---|---|---|
# | compositional | 0 | 1.000 | 1.036 | 0.88 / 0.74 | 191 |
# | compositional | 1 | 1.000 | 1.027 | **1.00** / 0.00 | 211 |
# | compositional | 2 | 1.000 | 1.033 | 0.22 / 0.23 | 286 |
# | compositional | 3 | 1.000 | 1.018 | 0.32 / 0.24 | 226 |
# | compositional | 4 | 1.000 | 1.000 | 0.30 / 0.55 | 215 |
# | `z_bias=-0.5` | 0 | 1.000 | 1.000 | **0.90** / 0.11 | 194 |
# | `z_bias=-0.5` | 1 | 1.000 | 1.019 | 0.11 / 0.11 | 206 |
# | `z_bias=-0.5` | 2 | 0.791 | 1.371 | 0.44 / 0.14 | 298 |
# | `z_bias=-0.5`, `entropy_coef=0.02` | 2 | 0.791 | 1.371 | 0.44 / 0.14 | 300 |
# | `z_bias=-0.5`, replay (R) | 0 | 1.000 | 1.000 | **1.00** / 0.32 | 197 |
# | the same | 1 | 1.000 | 1.044 | 0.23 / 0.68 | 227 |
# | the same | 2 | 1.000 | 1.018 | 0.00 / 0.23 | 206 |
# | the same | 3 | 1.000 | 1.000 | 0.32 / 0.00 | 194 |
# | replay (R) | 0 | 1.000 | 1.000 | **0.90** / 0.44 | 184 |
# | the same | 2 | 1.000 | 1.051 | 0.09 / 0.67 | 195 |
# | `top_indicator=false` (no z on the top layer) | 0 | 1.000 | 1.054 | 0.27 / - | 201 |
# | the same | 1 | 0.791 | 1.371 | 0.86 / - | 292 |
# | `--hidden 4,8` (a smaller layer 1) | 0 | 1.000 | 1.049 | 0.40 / 0.44 | 214 |
# | P | 0 | 1.000 | 1.036 | **1.00** / 0.40 | 274 |
# | the same | 1 | 1.000 | 1.054 | **1.00** / 0.63 | 284 |
# | the same | 2 | 0.791 | 1.371 | 0.33 / 0.86 | 302 |
# | P, R decayed over 40k | 0 | 1.000 | 1.000 | **1.00** / 1.00 | 268 |
# | the same | 1 | 1.000 | 1.031 | 0.88 / 0.00 | 275 |
# | the same | 2 | 1.000 | 1.064 | 0.66 / 0.35 | 276 |
# | P, R (the `default` preset) | 0 | 1.000 | **1.000** | **1.00** / 0.56 | 274 |
# | the same | 1 | 1.000 | 1.056 | **1.00** / 0.11 | 281 |
# | the same | 2 | 1.000 | 1.061 | 0.54 / 0.58 | 277 |
#
# The steps target holds for the default on every seed; training seed 2 sits on the 79%
# plateau (the packet behind the base) until about 56,000 episodes and leaves it while the lr
# anneals. Two of the variants fall into that plateau for good (success 0.791); experience
# replay (Algorithm 1 line 8) gets seed 2 of `z_bias=-0.5` out of it. The alignment target is
# met on one training seed of each variant and never on most: the layer-1 indicator learns a
# level per phase (first sweep, search back, carrying) rather than a spike, and the largest
# departure from its median falls on the pickup, the first edge turn or the first steps of
# the episode depending on the seed. The default keeps the highest median over seeds 0-2
# (0.88; 0.55 over seeds 0-4). Table 5's patrol (both edges, no drop) is also seed-dependent:
# the default's greedy trace on Table 4's layout drops at the base 2, 0, 1, 0, 1 times on
# seeds 0-4 (the demo's seed 0 included); `z_bias=-0.5` with replay 0, 2, 1, 0 times on seeds
# 0-3. That variant's seed 0 meets every target (1.000 x, alignment 1.00, no drop), but over
# seeds it is no better.
#
# Packet-free training episodes (P) are what Table 5 asks about: an agent that never met an
# empty track has no reason to patrol it. With P and replay (the `default` preset) the greedy
# trace on Table 4's layout drops 0 times on all three seeds, the layer-1 indicator marks the
# pickup on two of three (1.00, 1.00, 0.54; evaluation seed 777 within 0.002), and the steps
# target holds on seed 0 only (1.000, 1.056, 1.061): the first variant to mark the subgoal on
# most seeds, paid for with about 0.03 x of steps on two of them. P alone leaves seed 2 on the
# 79% plateau; replay decayed faster (40k) marks the pickup on one seed and drops 19 times on
# seed 0. The evaluations on Table 4's layout come from `demo.table_traces` on each checkpoint.

# %% [markdown]
# ## Exercises
# 1. Change the first phase's target from 95% to 50%: does a half-trained length-6 model still
#    transfer?
# 2. Make the second phase lengths 10-15 only (`Schedule.parse("6:16000,10-15")`). Which layouts
#    does the agent fail on first?
# 3. Compare `z_penalty=0.02` (a sparsity cost on the indicators) with 0 on the alignment
#    measure.
