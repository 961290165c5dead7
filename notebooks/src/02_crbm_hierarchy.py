# %% [markdown]
# # 02 A CRBM hierarchy for the cart-delivery domain (Sec. 3.2)
#
# **Running time**, the notebook kernel's CPU time on a 2-core machine
# (`python tools/time_lessons.py 02`): full mode (without `HRL_FAST`) about 50 s with the default
# threading and about 45 s with one thread (`OMP_NUM_THREADS=1`); fast mode (`HRL_FAST=1`) about 10
# s and about 16 s respectively. The library runs its training on one BLAS thread whatever the
# threading (`HRL_THREADS=N` asks for more). On an idle machine the wall-clock time is about the CPU
# time. Fast mode loads the stack from the shipped checkpoint `crbm_stack` (made by the same
# training, `python tools/export_pretrained.py crbm_stack`) instead of training it. Every number
# below is printed by the run in front of you.

# %% [markdown]
# **Background.** A conditional RBM (Taylor, Hinton & Roweis 2006; Sec. 3.1.1.2) is an RBM whose
# biases depend on a history $u$, the last $n$ visible frames. Three CRBMs are stacked (Fig. 2):
# level 1 sees the cart's 3 observation bits, the action, the level-1 policy label and the
# reward; levels 2 and 3 see the hidden probabilities of the level below plus their own policy
# label. (Sec. 3.2 presents the policy label and the reward to the hidden layer instead;
# `StackConfig(level1_labels="hidden")` does that, and the docstring of `rbm/stack.py` records
# why the default keeps them visible: beside the hidden layer, $h_1$ no longer carries them up,
# and level-3 label inference falls to chance. The observation units are Bernoulli, not the
# text's "usually Gaussian": three bits, and Bernoulli units keep level 1 enumerable.)
# The stack is trained greedily, level by level, on expert traces. Afterwards, pinning
# some units and letting the rest settle turns the one model into three tools: pin the top
# label and read the action (a policy), pin a trajectory and read the labels (a recogniser), pin
# the history and read the next observation (a predictor).

# %% [markdown]
# **Key equations.**
# - Dynamic biases: $\hat a = a + uA$, $\hat b = b + uB$ ($A$ autoregressive, $B$ past-to-hidden).
# - Eq. (5) given the history: $F(v|u) = -\hat a\cdot v - \sum_j \mathrm{softplus}(\hat b_j + (vW)_j)$,
#   and $p(v|u) = e^{-F(v|u)} / \sum_{v'} e^{-F(v'|u)}$.
# - Eq. (2) with $u$ clamped: $\Delta W \propto \langle v h^\top\rangle_0 - \langle v h^\top\rangle_k$,
#   $\Delta A \propto u^\top(\langle v\rangle_0 - \langle v\rangle_k)$,
#   $\Delta B \propto u^\top(\langle h\rangle_0 - \langle h\rangle_k)$.
# - Eq. (3), a policy from the product of experts:
#   $P(a|s) = \prod_k p_k(s,a) / \sum_{a'} \prod_k p_k(s,a')$, i.e. a softmax of $-F$ over the
#   alternatives of the pinned-free units.

# %%
import os

import numpy as np

import hrl_from_scratch.rbm.rbm_cases  # noqa: F401  (registers the RBM gradient checks)
from hrl_from_scratch.core.gradcheck import run_case
from hrl_from_scratch.envs.cart_delivery import ACTIONS, LEVEL1, LEVEL2, expert_traces
from hrl_from_scratch.rbm import cart_eval
from hrl_from_scratch.rbm.clamped import exact_clamped
from hrl_from_scratch.rbm.crbm import CRBM
from hrl_from_scratch.rbm.crbm_cd import crbm_cd_gradient
from hrl_from_scratch.rbm.crbm_exact import exact_conditional_gradient
from hrl_from_scratch.rbm.stack import CRBMStack, StackConfig
from hrl_from_scratch.viz.findings import Findings
from hrl_from_scratch.viz.rbm_figures import plot_crbm_activations, plot_stack_training
from hrl_from_scratch.viz.source import show_source
from hrl_from_scratch.viz.style import show_figures_inline

show_figures_inline()
FAST = bool(os.environ.get("HRL_FAST"))
print("fast mode (HRL_FAST=1): the trained stack is loaded" if FAST else "full run")

# %% [markdown]
# ## The code that implements them
# The history's effect on every bias, and the free energy given the history (the optional
# `hidden_field` is the top-down input a hidden unit receives from the level above).

# %%
show_source(CRBM.dynamic_biases)
show_source(CRBM.free_energy)

# %% [markdown]
# Eq. (2) for the CRBM: the Gibbs chain runs with the history held fixed, and the statistics of
# the data and of the chain's end give every parameter's update, $A$ and $B$ included.

# %%
show_source(crbm_cd_gradient)

# %% [markdown]
# Level 1 has only $2^3 \cdot 4 \cdot 4 \cdot 2 = 256$ visible configurations, so it is trained
# with the exact gradient of $\log p(v|u)$ instead: the same data-minus-model statistics, with
# the model term an exact expectation over all 256 configurations (CD with the chain run to
# equilibrium).

# %%
show_source(exact_conditional_gradient)

# %% [markdown]
# Pinning units and letting the others settle, exactly, by enumerating the free
# configurations: this is Eq. (3) for any subset of free units. With the observation and the
# top label pinned, the posterior over the action group is the policy.

# %%
show_source(exact_clamped)

# %% [markdown]
# ## Checks
# ### The gradients, against central differences
# Contrastive divergence is not the gradient of anything computable, but the free energy is,
# and so is level 1's exact conditional log-likelihood. The library's registered gradient checks
# (`hrl-from-scratch gradcheck` runs the same ones) compare the CRBM's backward pass for every
# parameter and both inputs $v$, $u$, and the exact gradient above, with central differences.

# %%
rows = run_case("crbm_free_energy") + run_case("crbm_exact_conditional_log_likelihood")
for r in rows:
    print(f"{r.case:40s} {r.name:9s} {r.max_rel_error:.1e}")
assert all(r.passed for r in rows)

# %% [markdown]
# ### The domain and an expert trace
# A cart on a track sees three bits, [at left edge, packet here, at right edge] (the `obs`
# column: 100 is the left edge without a packet); the expert alternates deliveries to the two
# edges.

# %%
trace = expert_traces([4], 1, np.random.default_rng(3))[0]
print("step  obs  action  level 1   level 2")
for t, (o, a, k1, k2) in enumerate(zip(trace.obs.astype(int), trace.action, trace.label1,
                                       trace.label2)):
    print(f"{t:4d}  {''.join(map(str, o))}  {ACTIONS[a]:7s} {LEVEL1[k1]:9s} {LEVEL2[k2]}")

# %% [markdown]
# ### Training the three-level stack (greedy, level by level)
# `StackConfig()`: 32, 16 and 8 hidden units, 3 frames of history per level; level 1 by the
# exact gradient (60 epochs), levels 2 and 3 by CD-1 (100 epochs); 20 expert traces for each
# track length 4 to 10, seed 0. The full run trains exactly this; fast mode loads the result.

# %%
TRAIN_LENGTHS = range(4, 11)
if FAST:
    from hrl_from_scratch.pretrained import load
    pre = load("crbm_stack")
    stack = pre.model
    free_energy = {f"level {l}": pre.history[f"level{l}_free_energy"] for l in (1, 2, 3)}
    print(f"loaded 'crbm_stack' (made by `{pre.info['command']}`, seed {pre.info['seed']})")
else:
    train_rng = np.random.default_rng(0)
    stack = CRBMStack(train_rng, StackConfig())
    records = stack.fit(expert_traces(TRAIN_LENGTHS, 20, train_rng), train_rng, progress=False)
    free_energy = {f"level {l + 1}": [r["free_energy"] for r in rec]
                   for l, rec in enumerate(records)}

# %% [markdown]
# ### Pin the top label and act; then on a track twice as long
# Success: four alternating deliveries within $4(L + 4)$ steps.

# %%
eval_rng = np.random.default_rng(1)
runs = {L: cart_eval.closed_loop(stack, L, 0, 10, eval_rng) for L in (10, 20)}
for L, run in runs.items():
    print(f"top label pinned, track length {L}: {run.success.mean():.2f} of 10 episodes succeed")
assert runs[10].success.mean() >= 0.8

# %% [markdown]
# ### Infer labels from trajectories; predict the reward and the next observation
# Held-out expert traces of lengths 5, 7, 9 and 20 (10 each). The labels are read after a
# 3-step burn-in. Next-observation bits are put beside two baselines, copying the last
# observation and each bit's most frequent value, and beside the Bayes ceiling of a predictor
# that sees the last 3 frames, as level 1 does (a lookup table counted on 4,000 other expert
# traces).

# %%
HELD_OUT = (5, 7, 9, 20)
sample = expert_traces(HELD_OUT, 1000, np.random.default_rng(1))
acc, aucs, scores = [], [], []
for L in HELD_OUT:
    traces = expert_traces([L], 10, np.random.default_rng(100 + L))
    rep = cart_eval.replay(stack, traces)
    acc.append(cart_eval.label_accuracy(rep, traces))
    aucs.append(cart_eval.prediction_scores(rep, traces)[1])
    scores.append(cart_eval.obs_scores(rep, traces, sample, HELD_OUT, stack.levels[0].order))
acc2, acc3 = np.mean(acc, axis=0)
mean = {k: float(np.mean([getattr(s, k) for s in scores])) for k in ("crbm", "copy_previous",
                                                                      "majority", "window")}
print(f"label accuracy: level 2 {acc2:.3f}, level 3 {acc3:.3f}; reward ROC AUC "
      f"{np.mean(aucs):.3f}")
print(f"next-observation bits right: CRBM {mean['crbm']:.3f} | baselines: copy "
      f"{mean['copy_previous']:.3f}, majority {mean['majority']:.3f} | 3-frame Bayes ceiling "
      f"{mean['window']:.3f}")
assert acc2 >= 0.9 and np.mean(aucs) >= 0.9
assert mean["crbm"] > mean["majority"] and mean["crbm"] > mean["copy_previous"]
assert mean["crbm"] <= mean["window"] + 1e-9   # nothing that sees 3 frames beats the ceiling

# %% [markdown]
# ## Results
# The figure of Sec. 3.2.1 on the length-20 track: the brightness of each action unit and the
# activations of the level-1 and level-2 policy units while the stack acts with its top label
# pinned (right, then left).

# %%
run = runs[20]
plot_crbm_activations(run.actions[:, 0], run.label1[:, 0], run.label2[:, 0], ACTIONS, LEVEL1,
                      LEVEL2, title="The stack acting on a track of length 20, top label pinned "
                      "(Sec. 3.2.1)")

# %% [markdown]
# The greedy training, level by level:

# %%
plot_stack_training(free_energy)

# %% [markdown]
# ## What we found

# %%
found = Findings("Measured by this run, on the shipped stack `crbm_stack` (made by the full "
                 "run's training)" if FAST else "Measured by this run, on the stack it trained")
ok10, ok20 = runs[10].success.mean(), runs[20].success.mean()
found.claim(
    f"With its top label pinned the stack completes four alternating deliveries in "
    f"{ok10:.0%} of 10 episodes on a track of length 10, and in {ok20:.0%} on length 20, twice "
    f"the longest track it was trained on.",
    {"success on length 10": (ok10, ">=", 0.8)},
    otherwise=f"With its top label pinned the stack succeeds in only {ok10:.0%} of episodes")
found.claim(
    f"From held-out trajectories it infers the level-2 and level-3 labels right at "
    f"{acc2:.3f} and {acc3:.3f} of the steps after the burn-in, and predicts the reward with "
    f"ROC AUC {np.mean(aucs):.3f}.",
    {"level-2 label accuracy": (acc2, ">=", 0.9), "reward ROC AUC": (np.mean(aucs), ">=", 0.9)},
    otherwise="Label inference or reward prediction falls short in this run")
gap = mean["window"] - mean["crbm"]
found.claim(
    f"It predicts {mean['crbm']:.3f} of the next-observation bits (copying the last "
    f"observation: {mean['copy_previous']:.3f}; each bit's majority: {mean['majority']:.3f}), "
    f"{'at' if gap < 5e-4 else f'{gap:.3f} below'} the Bayes ceiling of a 3-frame history "
    f"({mean['window']:.3f}): no "
    f"predictor that sees what level 1 sees does better. The unpredictable part is where a new "
    f"packet appears.",
    {"CRBM over the majority baseline": (mean["crbm"] - mean["majority"], ">", 0),
     "CRBM over copying": (mean["crbm"] - mean["copy_previous"], ">", 0)},
    otherwise="The stack does not beat the simple baselines on the next observation")
found.note("`docs/experiments/crbm_next_observation_ceiling.md` records the ceilings of longer "
           "histories and a stack with a longer history.")
found.show()

# %% [markdown]
# ## Exercises
# 1. Set `top_down=0` in `closed_loop`: does the top-down message matter here?
# 2. Reduce the history order to 1 and see which decisions break (hint: after a pick).
# 3. Train on lengths 4..6 only and test on 30.
