# %% [markdown]
# # 07 Curriculum and transfer: length 6 first, then lengths 6-15
#
# **Running time.** Full mode (without `HRL_FAST`): about 15 minutes on a 2-core machine (it
# trains the `default` agent with the curriculum, about 5 minutes, a second agent from scratch
# on lengths 6-15, about 5 minutes, and the flat baseline, about 2 minutes). Fast mode
# (`HRL_FAST=1`): a few seconds; it loads the shipped agent, its length-6 parent and their
# training histories instead of training them, and labels every number that differs from the
# full run.

# %%
import copy
import inspect
import os

import numpy as np
from IPython.display import Markdown, display

from hrl_from_scratch.agents.config import Config
from hrl_from_scratch.agents.curriculum import Schedule
from hrl_from_scratch.agents.evaluate import evaluate_agent
from hrl_from_scratch.agents.networks import flat_params
from hrl_from_scratch.agents.trainer import Trainer
from hrl_from_scratch.agents.transfer import episodes_to_success
from hrl_from_scratch.demo import FULL, phase_history
from hrl_from_scratch.pretrained import load, names
from hrl_from_scratch.viz.style import show_figures_inline
from hrl_from_scratch.viz.training_figures import plot_length_ratio

show_figures_inline()
FAST = bool(os.environ.get("HRL_FAST"))
FAST_NOTE = "  [fast mode: differs from the full run]" if FAST else ""


def show_source(obj):
    """The library's own source of `obj`, displayed as a code block."""
    display(Markdown(f"```python\n{inspect.getsource(obj)}```"))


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
#
# ## Key definitions
# - A **schedule** is a list of phases $(n_k, L^{min}_k, L^{max}_k)$. Each batch of $B$ episodes
#   draws its track lengths uniformly from the phase it falls in. The `default` curriculum is
#   16,000 episodes on $L = 6$, then $L \sim U\{6, \dots, 15\}$ up to 72,000 episodes in all.
# - **Episodes to target**: the smallest number of episodes $n$ after which the success rate
#   of the last $W = 400$ training episodes is at least 0.95. The exploration of that moment
#   stays on. Episodes are counted over all $B$ agents, as the dissertation counts them.
# - **Length ratio** (Figs. 34-35): episode length over the oracle's shortest length (the
#   oracle knows where the packet is), clipped at 2. A ratio of 1 is optimal. The
#   Bayes-optimal policy that does not know where the packet is searches, so it stays above 1.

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
print(schedule, "first batch:", schedule.lengths(0, 8, rng),
      " after 16,000 episodes:", schedule.lengths(20_000, 8, rng))


def episodes_to_target(history, start=0, end=np.inf, target=0.95, window=400):
    """Episodes after `start` (up to `end`) until the last `window` training episodes reach
    `target` success (the measure of episodes_to_success, read from a stored history); None if
    never."""
    ep = np.asarray(history["episodes"])
    keep = (ep > start) & (ep <= end)
    ep, ok = ep[keep] - start, np.asarray(history["success"], float)[keep]
    if len(ok) < window:
        return None
    rate = np.convolve(ok, np.ones(window) / window, mode="valid")  # rate[i]: episodes i..i+W-1
    hit = np.flatnonzero(rate >= target)
    return int(ep[hit[0] + window - 1]) if hit.size else None


toy = {"episodes": np.arange(1, 1001), "success": np.arange(1, 1001) > 500}
assert episodes_to_target(toy, window=100) == 595  # 95 of the last 100 first at episode 595
assert episodes_to_target(toy, start=600, window=100) == 100
assert episodes_to_target({"episodes": [1, 2], "success": [1, 1]}) is None

# %% [markdown]
# ## Train with the curriculum, and from scratch
# Full mode trains the `default` preset with seed 0 as `hrl-from-scratch demo` does: 16,000
# episodes on length 6, then lengths 6-15 up to 72,000. The model at 16,000 episodes is kept as
# the length-6 parent. A second agent with the same seed trains from scratch on lengths 6-15
# for the same 56,000 episodes. Fast mode loads the shipped checkpoints of the same runs.

# %%
config = Config.preset("default")
FIRST, TOTAL = FULL["first"], FULL["total"]
SCRATCH = TOTAL - FIRST
if FAST:
    shipped = load("taxi_agent")
    trainer, history = shipped.model, shipped.history
    parent = load("taxi_agent_length6").model
    print("loaded the shipped agent:", shipped.info.get("command", ""))
else:
    trainer = Trainer(config, schedule, seed=0)
    trainer.train(FIRST, progress=False)
    parent = copy.deepcopy(trainer)  # the length-6 model, before any longer track
    trainer.train(TOTAL, progress=False)
    history = trainer.history
assert trainer.config == config and trainer.episodes == TOTAL
assert parent.episodes == FIRST

if FAST and "taxi_scratch" in names():
    scratch_history = load("taxi_scratch").history
    scratch_note = ""
else:
    scratch = Trainer(config, Schedule.fixed(6, 15), seed=0)
    scratch.train(128 if FAST else SCRATCH, progress=False)
    scratch_history = scratch.history
    scratch_note = FAST_NOTE and "  [fast mode: 128 episodes from scratch, not 56,000]"

# %% [markdown]
# ## Results: Fig. 34, the first phase on length 6

# %%
plot_length_ratio(phase_history(history, 0, FIRST),
                  "Fig. 34: length over oracle length, first phase (length 6)",
                  labels=("default agent, length 6", ""), window=400)

# %% [markdown]
# ## Results: Fig. 35, lengths 6-15, transferred beside from scratch
# Both curves start at episode 0 of their 6-15 training.

# %%
after = phase_history(history, FIRST, np.inf)
after["episodes"] = after["episodes"] - FIRST
plot_length_ratio(after, "Fig. 35: lengths 6-15, the length-6 model against from scratch",
                  compare=phase_history(scratch_history, 0, np.inf),
                  labels=("transferred from length 6", "from scratch"), window=400)

# %%
moved = episodes_to_target(history, start=FIRST)
fresh = episodes_to_target(scratch_history)
first = episodes_to_target(history, end=FIRST)
print(f"episodes to 95% on lengths 6-15: transferred {moved}, from scratch {fresh}"
      f"{scratch_note} (None: not reached)")
print(f"episodes to 95% on length 6 in the first phase: {first}")

# %% [markdown]
# ## What the length-6 model already knows
# The length-6 parent has never seen a track longer than 6 cells. Evaluate it and the final
# agent greedily on 1,000 fresh length-10 episodes (evaluation seed 12345, as the README uses).

# %%
for name, run in (("length-6 parent", parent), ("after lengths 6-15", trainer)):
    rep = evaluate_agent(run.agent, run.predictor, config, 10, 1000, seed=12345)
    print(f"{name:20s} success {rep['success_rate']:.3f}  mean steps {rep['mean_steps']:.2f} "
          f"(scripted {rep['mean_scripted_steps']:.2f})")
final = rep

# %% [markdown]
# ## The flat baseline: is the hierarchy what makes it work?
# One LSTM layer of 15 units has about as many weights as the 2 x 8 M3LSTM. Both networks get
# the previous action and reward as inputs. Same recipe, same curriculum, same budget. The flat
# network has no indicator. Its closest number is the best single hidden unit on the same
# pickup-alignment measure (`best_unit_alignment`).

# %%
flat_config = config.replace(arch="lstm", hidden_sizes=(15,))
flat = Trainer(flat_config, schedule, seed=0)
for name, run in (("M3LSTM 2 x 8", trainer), ("flat LSTM 15", flat)):
    print(f"{name:14s} {sum(v.size for v in flat_params(run.agent.parts).values()):5d} weights")
flat.train(128 if FAST else TOTAL, progress=False)
flat_rep = evaluate_agent(flat.agent, flat.predictor, flat_config, 10, 1000, seed=12345)
for name, rep, note in (("M3LSTM 2 x 8", final, ""), ("flat LSTM 15", flat_rep,
                        FAST_NOTE and "  [fast mode: 128 episodes, not 72,000]")):
    print(f"{name:14s} success {rep['success_rate']:.3f}  steps / scripted "
          f"{rep['mean_steps'] / rep['mean_scripted_steps']:.3f}  best unit "
          f"{rep['best_unit_alignment']}{note}")
assert 0.0 <= flat_rep["success_rate"] <= 1.0

# %% [markdown]
# ## What we found
# - The curriculum transfers. On seed 0 (the cells above) the length-6 model reaches 95% on
#   lengths 6-15 much sooner than a fresh agent. Over three seeds, with
#   `tools/transfer_experiment.py --preset default`, it needs 1216 episodes (median) against
#   32672 from scratch, a ratio of 0.037. The curriculum wins even with its length-6 phase
#   counted (median 25824).
# - The flat LSTM of 15 units (1,644 weights against 1,573) also solves the taxi. Over seeds 0-2
#   its steps ratio is 1.000-1.042 against the M3LSTM's 1.000-1.061. Some single unit of either
#   network peaks within one step of the pickup in at least 0.88 of the episodes. The hierarchy
#   adds a named signal, one designated indicator per layer, not a better policy.
# - Every run behind these numbers, and the recipe variants tried for the indicators, are in
#   `docs/experiments/taxi_transfer.md`, `docs/experiments/taxi_flat_baseline.md` and
#   `docs/experiments/taxi_recipe_variants.md`.

# %% [markdown]
# ## Exercises
# 1. Change the first phase's target from 95% to 50%: does a half-trained length-6 model still
#    transfer?
# 2. Make the second phase lengths 10-15 only (`Schedule.parse("6:16000,10-15")`). Which layouts
#    does the agent fail on first?
# 3. Compare `z_penalty=0.02` (a sparsity cost on the indicators) with 0 on the alignment
#    measure.
