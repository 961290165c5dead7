# %% [markdown]
# # 07 Curriculum and transfer: length 6 first, then lengths 6-15
#
# **Running time**, the notebook kernel's CPU time on a 2-core machine
# (`python tools/time_lessons.py 07`): full mode (without `HRL_FAST`) about 100 s with the default
# threading and about 95 s with one thread (`OMP_NUM_THREADS=1`); fast mode (`HRL_FAST=1`) about 7 s
# and about 5 s respectively. The library runs its training on one BLAS thread whatever the
# threading (`HRL_THREADS=N` asks for more). On an idle machine the wall-clock time is about the CPU
# time. Full mode runs the transfer experiment on seed 0 (a length-6 phase, the move to lengths
# 6-15, and the same from scratch); fast mode loads the shipped checkpoints and training histories
# of the same runs (seed 0, made on the machine that exported them). Both modes load the demo's
# agent and the flat LSTM baseline, shipped and made by the training that the baseline's section
# names. Every number below is printed by the run in front of you.

# %%
import copy
import os

import numpy as np

from hrl_from_scratch.agents.config import Config
from hrl_from_scratch.agents.curriculum import Schedule
from hrl_from_scratch.agents.evaluate import evaluate_agent
from hrl_from_scratch.agents.networks import flat_params
from hrl_from_scratch.agents.trainer import Trainer
from hrl_from_scratch.agents.transfer import episodes_to_success
from hrl_from_scratch.demo import FULL, phase_history
from hrl_from_scratch.pretrained import load
from hrl_from_scratch.viz.findings import Findings
from hrl_from_scratch.viz.source import show_source
from hrl_from_scratch.viz.style import show_figures_inline
from hrl_from_scratch.viz.training_figures import (
    plot_length_ratio,
    plot_success_to_target,
    scripted_ratio,
)

show_figures_inline()
FAST = bool(os.environ.get("HRL_FAST"))


# %% [markdown]
# ## Background
# Sec. 3.4.5: "curriculum learning had to be employed. This means that first shorter, simpler
# worlds need to be trained on before proceeding with larger and/or complex worlds." The taxi of
# notebook 06 sees 4 bits of its own cell and nothing else, and it is rewarded only when it
# delivers. On a long track a random policy almost never delivers, so there is almost nothing to
# learn from. On 6 cells it delivers often enough. Fig. 34 shows the first run on 6 cells;
# Fig. 35 shows the same weights moved to tracks of up to 15 cells. The discussion claims "faster
# adaptation to the larger worlds". This notebook measures that claim with the `default` agent
# of notebook 06. It counts the episodes needed to reach 95% training success on random lengths
# 6-15, starting from the length-6 model and starting from scratch. Then it asks whether the
# hierarchy is what made it work, using a flat LSTM of the same size.

# %% [markdown]
# ## Key definitions
# - A **schedule** is a list of phases $(n_k, L^{min}_k, L^{max}_k)$. Each batch of $B$ episodes
#   draws its track lengths uniformly from the phase it falls in. The `default` curriculum is
#   16,000 episodes on $L = 6$, then $L \sim U\{6, \dots, 15\}$ up to 72,000 episodes in all.
# - **Episodes to target**: the smallest number of episodes $n$ after which the success rate
#   of the last $W = 400$ training episodes with a packet is at least 0.95, checked after every
#   update of $B$ episodes. The exploration of that moment stays on. Episodes are counted over
#   all $B$ agents, as the dissertation counts them.
# - **Length ratio** (Figs. 34-35): episode length over the oracle's shortest length (the
#   oracle knows where the packet is), clipped at 2. The oracle's ratio is 1. The Bayes-optimal
#   policy that does not know where the packet is (the scripted policy) has to search, so its
#   ratio stays above 1; the figures draw it as the reference.

# %% [markdown]
# ## The code
# The schedule draws the lengths of each batch. The trainer asks it at every update, so moving
# a model to longer tracks only means giving it a new schedule:

# %%
show_source(Schedule.lengths)
show_source(episodes_to_success)

# %% [markdown]
# ## Checks

# %%
schedule = Schedule.curriculum(FULL["first"], 6, 15)
rng = np.random.default_rng(0)
assert set(schedule.lengths(0, 100, rng)) == {6}
assert set(schedule.lengths(FULL["first"], 1000, rng)) == set(range(6, 16))
print(f"schedule {schedule.to_text()}; lengths of a first batch: "
      f"{' '.join(map(str, schedule.lengths(0, 8, rng)))}; after 16,000 episodes: "
      f"{' '.join(map(str, schedule.lengths(20_000, 8, rng)))}")


def episodes_to_target(history, batch, start=0, end=np.inf, target=0.95, window=400):
    """episodes_to_success read from a stored history: the episodes after `start` (a batch
    boundary) until, at the end of an update of `batch` episodes, the last `window` training
    episodes with a packet (the history's entries) reached `target` success; None if never
    (up to `end`)."""
    ep = np.asarray(history["episodes"])
    keep = (ep > start) & (ep <= end)
    ep, ok = ep[keep], np.asarray(history["success"], float)[keep]
    done = np.concatenate([[0.0], np.cumsum(ok)])
    for E in np.unique(-(-ep // batch) * batch):  # the end of every update
        n = np.searchsorted(ep, E, side="right")   # entries up to that update
        if n >= window and (done[n] - done[n - window]) / window >= target:
            return int(E - start)
    return None


toy = {"episodes": np.arange(1, 1001), "success": np.arange(1, 1001) > 500}
assert episodes_to_target(toy, batch=10, window=100) == 600  # 95/100 at 595, at an update: 600
assert episodes_to_target(toy, batch=1, start=600, window=100) == 100
assert episodes_to_target({"episodes": [1, 2], "success": [1, 1]}, batch=1) is None

# %% [markdown]
# ## The transfer experiment, seed 0
# The transferred arm trains on length 6 until 95%, keeps the weights and moves to lengths
# 6-15 until 95% again. The from-scratch arm starts on lengths 6-15 with the same seed. The
# budgets are those of `tools/transfer_experiment.py` (at most 40,000 episodes for the first
# phase, 60,000 for each arm on 6-15). Fast mode loads the three shipped checkpoints of exactly
# these runs: `taxi_agent_length6` (the model at the switch), `taxi_transfer` and
# `taxi_scratch`.

# %%
config, NOTE = Config.preset("default"), ""
B = config.num_agents
if FAST:
    parent = load("taxi_agent_length6").model
    shipped, scratch_run = load("taxi_transfer"), load("taxi_scratch")
    moved, switch = shipped.model, shipped.info["switch"]
    changed = sorted(k for k, v in config.to_dict().items() if moved.config.to_dict()[k] != v)
    if changed:  # the package's checkpoints predate a change of the default preset
        NOTE = f"  [fast mode: the shipped runs' preset differs from today's in {changed}]"
    first, transferred = shipped.info["first_phase"], shipped.info["transferred"]
    fresh = scratch_run.info["scratch"]
    history, scratch_history = shipped.history, scratch_run.history
    print("loaded the shipped checkpoints, made by:", shipped.info["command"])
else:
    moved = Trainer(config, Schedule.fixed(6), seed=0)
    first = episodes_to_success(moved, 40_000)
    parent, switch = copy.deepcopy(moved), moved.episodes  # the length-6 model
    moved.schedule = Schedule.fixed(6, 15)  # same weights, longer tracks
    transferred = episodes_to_success(moved, 60_000)
    scratch = Trainer(config, Schedule.fixed(6, 15), seed=0)
    fresh = episodes_to_success(scratch, 60_000)
    history, scratch_history = moved.history, scratch.history
def count(n):
    return "not reached within 60,000" if n is None else f"{n:,}"


print(f"length-6 phase: {count(first)} episodes to 95%; then on lengths 6-15: transferred "
      f"{count(transferred)}, from scratch {count(fresh)}{NOTE}")
# the stored histories give the same counts
assert episodes_to_target(history, B, end=switch) == first
assert episodes_to_target(history, B, start=switch) == transferred
assert episodes_to_target(scratch_history, B) == fresh

# %% [markdown]
# ## Results: Fig. 34, the first phase on length 6

# %%
plot_length_ratio(phase_history(history, 0, switch),
                  "Fig. 34: length over oracle length, first phase (length 6)",
                  labels=("default agent, length 6", ""), window=400,
                  reference=("scripted policy\n(Bayes-optimal)", scripted_ratio([6])))

# %% [markdown]
# ## Results: episodes to 95% on lengths 6-15, transferred beside from scratch
# The claim is about how many episodes each arm needs, so first the curve behind that count:
# the training success rate over the last 400 episodes, the stopping rule's own measure, from
# episode 0 of each arm's 6-15 training. A dot marks where each arm's count ends.

# %%
def after_switch(h, start):
    """The per-episode entries of history h after episode `start`, counted from there."""
    ep = np.asarray(h["episodes"])
    keep = ep > start
    return {"episodes": ep[keep] - start, "success": np.asarray(h["success"])[keep],
            "steps": np.asarray(h["steps"])[keep],
            "oracle_steps": np.asarray(h["oracle_steps"])[keep]}


after, fresh_run = after_switch(history, switch), after_switch(scratch_history, 0)
plot_success_to_target({"transferred from length 6": (after, transferred),
                        "from scratch": (fresh_run, fresh)},
                       "Episodes to 95% training success on lengths 6-15", window=400)

# %% [markdown]
# Fig. 35 as the dissertation draws it, the length ratio over the same episodes; the dashed
# line is the scripted policy's ratio on lengths 6-15, each length equally likely.

# %%
plot_length_ratio(after, "Fig. 35: lengths 6-15, the length-6 model against from scratch",
                  compare=fresh_run, labels=("transferred from length 6", "from scratch"),
                  window=400, reference=("scripted policy\n(Bayes-optimal)",
                                         scripted_ratio(range(6, 16))))

# %% [markdown]
# ## What the length-6 model already knows
# The length-6 parent has never seen a track longer than 6 cells. Evaluate it and the
# transferred agent greedily on 1,000 fresh length-10 episodes (evaluation seed 12345, as the
# README uses).

# %%
on_10 = {}
for name, run in (("length-6 parent", parent), ("after lengths 6-15", moved)):
    on_10[name] = rep = evaluate_agent(run.agent, run.predictor, run.config, 10, 1000,
                                       seed=12345)
    print(f"{name:20s} success {rep['success_rate']:.3f}  mean steps {rep['mean_steps']:.2f} "
          f"(scripted {rep['mean_scripted_steps']:.2f}){NOTE}")

# %% [markdown]
# ## The flat baseline: is the hierarchy what makes it work?
# One LSTM layer of 15 units has about as many weights as the 2 x 8 M3LSTM. Both networks get
# the previous action and reward as inputs. Both are trained with the same recipe on the demo's
# curriculum (16,000 episodes on length 6, then lengths 6-15 to 72,000). The flat network has
# no indicator. Its closest number is the best single hidden unit on the same pickup-alignment
# measure (`best_unit_alignment`). Both networks are shipped, made by exactly this training:
# the M3LSTM is the demo's agent `taxi_agent` (notebook 06 trains it), the flat network is
# `taxi_flat_lstm`. Both modes load them rather than spend nearly three more minutes training
# them; a full run trains a network here only if the shipped one was made with another recipe
# than today's default. `hrl-from-scratch train --arch lstm --hidden 15 --schedule 6:16000,6-15
# --episodes 72000 --seed 0` trains the flat network yourself.

# %%
flat_config = config.replace(arch="lstm", hidden_sizes=(15,))
runs, WHO = {}, {}
for name, shipped_name, cfg in (("M3LSTM 2 x 8", "taxi_agent", config),
                                ("flat LSTM 15", "taxi_flat_lstm", flat_config)):
    shipped_run = load(shipped_name)
    if FAST or shipped_run.model.config == cfg:
        runs[name], WHO[name] = shipped_run.model, f"the shipped `{shipped_name}`"
        print(f"{name}: loaded `{shipped_name}`, made by "
              f"`{shipped_run.info['training_command']}`")
    else:   # the shipped model predates today's recipe: train it as it was trained
        runs[name] = Trainer(cfg, schedule, seed=0).train(FULL["total"], progress=False)
        WHO[name] = "trained by this run"
        print(f"{name}: trained here, {FULL['total']:,} episodes")
    assert runs[name].episodes == FULL["total"]
m3, flat = runs["M3LSTM 2 x 8"], runs["flat LSTM 15"]
baseline = {}
for name, run in (("M3LSTM 2 x 8", m3), ("flat LSTM 15", flat)):
    rep = evaluate_agent(run.agent, run.predictor, run.config, 10, 1000, seed=12345)
    n_weights = sum(v.size for v in flat_params(run.agent.parts).values())
    unit = rep["best_unit_alignment"]
    baseline[name] = {"weights": n_weights, "success": rep["success_rate"],
                      "ratio": rep["mean_steps"] / rep["mean_scripted_steps"],
                      "unit": None if unit is None else unit["alignment"]}
    b = baseline[name]
    print(f"{name:14s} {n_weights:5d} weights  success {b['success']:.3f}  steps / scripted "
          f"{b['ratio']:.3f}  best unit's alignment "
          f"{'-' if b['unit'] is None else format(b['unit'], '.3f')}")

# %% [markdown]
# ## What we found

# %%
found = Findings("Measured by this run, on the shipped runs `taxi_agent_length6`, "
                 "`taxi_transfer`, `taxi_scratch`, `taxi_agent` and `taxi_flat_lstm` (seed 0)"
                 if FAST else "Measured by this run (training seed 0); beside the transfer runs "
                 f"it trains, the M3LSTM and the flat baseline are {WHO['M3LSTM 2 x 8']} and "
                 f"{WHO['flat LSTM 15']}")
faster = (fresh if fresh is not None else np.inf) / transferred if transferred else 0.0
found.claim(
    f"The curriculum transfers. The length-6 phase takes {count(first)} episodes; after it the "
    f"agent reaches 95% on lengths 6-15 in {count(transferred)} episodes, against "
    f"{count(fresh)} from scratch.",
    {"transferred arm reached 95%": (transferred is not None, "==", True),
     "from scratch over transferred": (faster, ">", 1)},
    otherwise=f"The curriculum does not speed up training on lengths 6-15 in this run "
              f"(transferred {count(transferred)}, from scratch {count(fresh)})")
parent_10, moved_10 = on_10["length-6 parent"], on_10["after lengths 6-15"]
found.claim(
    f"The length-6 model already generalises in part: on length 10 it delivers in "
    f"{parent_10['success_rate']:.3f} of the episodes ({parent_10['mean_steps']:.1f} steps on "
    f"average). After the 6-15 phase it delivers in {moved_10['success_rate']:.3f}, at "
    f"{moved_10['mean_steps']:.2f} steps against the scripted policy's "
    f"{moved_10['mean_scripted_steps']:.2f}.",
    {"success after the 6-15 phase": (moved_10["success_rate"], ">=", 0.95),
     "gain over the parent": (moved_10["success_rate"] - parent_10["success_rate"], ">=", 0)},
    otherwise="The 6-15 phase does not bring the agent to 95% on length 10 in this run")
h, f = baseline["M3LSTM 2 x 8"], baseline["flat LSTM 15"]


def fmt(v):
    return "-" if v is None else f"{v:.3f}"   # None: no episode to score


found.claim(
    f"The flat LSTM of 15 units ({f['weights']:,} weights against the M3LSTM's "
    f"{h['weights']:,}) also solves the taxi: success {f['success']:.3f} at {f['ratio']:.3f} x "
    f"the scripted steps, against the M3LSTM's {h['success']:.3f} at {h['ratio']:.3f} x; its "
    f"best unit peaks within a step of the pickup in {fmt(f['unit'])} of the episodes (the "
    f"M3LSTM's: {fmt(h['unit'])}). The hierarchy adds a named signal, one designated indicator "
    f"per layer that marks the pickup (notebook 06), not a better policy.",
    {"flat success": (f["success"], ">=", 0.99), "flat steps / scripted": (f["ratio"], "<=", 1.05)},
    otherwise=f"The flat LSTM does not solve the taxi in this run (success {f['success']:.3f})")
found.show()

# %% [markdown]
# **Other training seeds and other machines.** Not measured by this notebook: episodes to 95%
# for seeds 0-2, measured with `python tools/transfer_experiment.py --seeds 0 1 2
# --first-budget 40000 --budget 60000` (`docs/reproducing.md`):
#
# | training seed | length-6 phase | then lengths 6-15, transferred | lengths 6-15 from scratch |
# |---|---|---|---|
# | 0 | 23,168 | 3,264 | 34,656 |
# | 1 | 17,760 | 2,304 | 32,000 |
# | 2 | 21,440 | 3,360 | 27,936 |
# | median | | 3,264 | 32,000 (0.102 of the episodes) |
#
# A run of seed 0 on another CPU can differ in detail: floating-point results differ in the
# last bit between CPUs and BLAS builds, and tens of thousands of training episodes amplify
# that (two machines' training histories of the same run first differed at entry 2, by 2.2e-16,
# and their agents differed in Table 5 and in the indicator's precision; notebook 06). The runs
# behind these numbers are in `docs/experiments/curriculum_transfer_variants.md` and
# `docs/experiments/idle_action_cost.md`.

# %% [markdown]
# ## Exercises
# 1. Change the first phase's target from 95% to 50%: does a half-trained length-6 model still
#    transfer?
# 2. Make the second phase lengths 10-15 only (`Schedule.parse("6:16000,10-15")`). Which layouts
#    does the agent fail on first?
# 3. Compare `z_penalty=0.02` (a sparsity cost on the indicators) with 0 on the alignment
#    measure.
