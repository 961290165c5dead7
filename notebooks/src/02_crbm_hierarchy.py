# %% [markdown]
# # 02 A CRBM hierarchy for the cart-delivery domain (Sec. 3.2)
#
# **Background.** A conditional RBM adds the last n visible frames u as a history that shifts
# the biases. Three CRBMs are stacked: level 1 sees the cart's 3 observation bits, the action,
# the level-1 policy label and the reward; levels 2 and 3 see the hidden probabilities of the
# level below plus their own policy label. Pinning units and letting the rest settle gives a
# policy (pin the top label), a recogniser (pin the trajectory) and a predictor.
#
# **Key equations.** $\hat a = a + uA$, $\hat b = b + uB$;
# $F(v|u) = -\hat a\cdot v - \sum_j \mathrm{softplus}(\hat b_j + (vW)_j)$ (Eq. 5);
# Eq. (3): $P(a|s) = \prod_k p_k(s,a) / \sum_{a'} \prod_k p_k(s,a')$.

# %%
import os

import matplotlib.pyplot as plt
import numpy as np

from hrl_from_scratch.envs.cart_delivery import ACTIONS, expert_traces
from hrl_from_scratch.rbm import cart_eval
from hrl_from_scratch.rbm.cd import CDConfig
from hrl_from_scratch.rbm.stack import CRBMStack, StackConfig

FAST = bool(os.environ.get("HRL_FAST"))

# %% [markdown]
# ## The domain and an expert trace

# %%
rng = np.random.default_rng(0)
trace = expert_traces([6], 1, rng)[0]
print("obs     ", trace.obs.astype(int).T.tolist())
print("actions ", [ACTIONS[a] for a in trace.action])
print("level 2 ", trace.label2.tolist())

# %% [markdown]
# ## Training the three-level stack (greedy, level by level)
# Levels 2 and 3 learn by CD-1. Level 1 has only 256 visible configurations, so it learns by the
# exact gradient of log p(v | u) (`rbm/crbm_exact.py`, CD with the chain run to equilibrium);
# `StackConfig(level1_exact=None)` trains it by CD-1 as well, for comparison.

# %%
lengths = range(4, 8) if FAST else range(4, 11)
config = StackConfig(cd=CDConfig(k=1, lr=0.05, epochs=100, batch_size=100))
stack = CRBMStack(rng, config)
stack.fit(expert_traces(lengths, 12 if FAST else 20, rng), rng)

# %% [markdown]
# ## Pin the top label and execute; transfer to a track twice as long

# %%
train_len, long_len = max(lengths), 2 * max(lengths)
short = cart_eval.closed_loop(stack, train_len, 0, 10, rng)
long = cart_eval.closed_loop(stack, long_len, 0, 10, rng)
print(f"success on length {train_len}: {short.success.mean():.2f}, on length {long_len}: "
      f"{long.success.mean():.2f}")
assert short.success.mean() >= 0.8

# %% [markdown]
# ## Infer labels from trajectories; predict the next observation and the reward

# %%
held_out = expert_traces([6], 4, np.random.default_rng(5))
rep = cart_eval.replay(stack, held_out)
acc2, acc3 = cart_eval.label_accuracy(rep, held_out)
bits, auc = cart_eval.prediction_scores(rep, held_out)
print(f"label accuracy: level 2 {acc2:.3f}, level 3 {acc3:.3f}; bits {bits:.3f}; AUC {auc:.3f}")
assert acc2 >= 0.9 and auc >= 0.9

# %% [markdown]
# ## How good can next-observation prediction be?
# The packet reappears at a random cell, and the cart cannot see how long the track is, so some
# bits cannot be predicted by anything. `envs/cart_bayes.py` puts two baselines (copy the last
# observation; each bit's majority value) and two Bayes ceilings beside the CRBM, on the same
# traces: a lookup table keyed by the last n frames (what level 1 of the stack sees), counted
# over many expert traces, and an exact filter over the hidden state given the whole past (its
# prior: track lengths uniform over the training range). On the held-out lengths of
# tools/rbm_targets.py the 3-frame table misses exactly 9 bits of every trace: the start edge
# (two tied bits, one expected miss), and per delivery the step that finds the packet and the
# step that reaches the far edge; the whole past removes most of the latter once the cart has
# crossed the track and knows its length.

# %%
sample = expert_traces(lengths, 20 if FAST else 500, np.random.default_rng(6))
s = cart_eval.obs_scores(rep, held_out, sample, list(lengths), stack.levels[0].order)
n = stack.levels[0].order
print(f"CRBM {s.crbm:.3f} | copy {s.copy_previous:.3f}, majority {s.majority:.3f} | "
      f"ceilings: last {n} frames {s.window:.3f}, whole past {s.full_past:.3f}")
print(f"CRBM on the bits the last {n} frames determine ({s.window_predictable:.2f} of all): "
      f"{s.crbm_window_predictable:.3f}")

# %% [markdown]
# Measured with `OMP_NUM_THREADS=1 python tools/rbm_targets.py` (held-out lengths 5, 7, 9 and
# 20, 20 traces each, the stack trained on lengths 4..10, mean over the lengths; the filter's
# prior is uniform over 5, 7, 9 and 20): the stack gets 0.918 of the bits right (per length
# 0.875, 0.906, 0.925, 0.964), exactly the Bayes ceiling of its 3-frame history (0.918), against
# 0.844 for copying the last observation and 0.885 for the per-bit majority; it is right on all
# the bits the 3 frames determine (0.614 of the bits). The whole past would allow 0.952, so the
# issue's target of 0.95 is out of reach for any predictor that sees 3 frames; the stack reaches
# 0.964 of the whole-past ceiling (0.961 on the 0.823 of bits the whole past determines).
# With level 1 trained by CD-1 (`python tools/rbm_targets.py --level1-cd`) the stack got 0.912:
# after a pick and one step left it gave the left edge p = 0.59, where the 3-frame table has 0.21.
#
# **A longer level-1 history.** Measured with `OMP_NUM_THREADS=1 python tools/cart_ceilings.py`
# (tables counted on 16000 expert traces; per length 5, 7, 9, 20): the window ceiling is 0.918
# (0.875, 0.906, 0.925, 0.964) for every window of 1 to 6 frames, rises from 7 frames on
# (0.934 at 10, 0.946 at 15) and equals the whole-past ceiling 0.952 (0.927, 0.942, 0.960,
# 0.979) from 19 frames on: a 19-frame window spans two crossings of a length-9 track, so it
# holds the track length and the distance travelled. A CRBM with a 19-frame level-1 history
# (`StackConfig(order=(19, 3, 3))`, exact training as above) gets on validation traces 0.931
# (0.923, 0.937, 0.950, 0.914): better on the training-range lengths, worse on length 20, where
# it meets long edge-free windows it never saw in training; the pinned top label then completes
# no episode on length 20. On the test traces (`OMP_NUM_THREADS=1 python tools/rbm_targets.py
# --level1-order 19`): bits 0.932 (0.926, 0.939, 0.955, 0.909) against a 19-frame ceiling of
# 0.951, reward AUC 0.916, labels 1.000 and 1.000, closed loop 1.000 on training lengths and
# 0.000 on length 20. So the default stays at 3 frames; the 0.95 target needs a memory that
# transfers to longer tracks, which neither a fixed window nor these upper levels provide.
#
# **What the training lengths allow.** On the training lengths themselves no predictor reaches
# 0.95: `OMP_NUM_THREADS=1 python tools/cart_ceilings.py --lengths 4 5 6 7 8 9 10 --max-window 0`
# gives the whole-past ceiling 0.942 (0.915 on length 4 up to 0.961 on length 9), and 0.953 even
# when the exact length is told. The packet bit is what cannot be known: a new packet appears
# at a random cell, so on short tracks a large share of the steps are guesses. On the held-out
# mix (5, 7, 9, 20) the target is 0.002 below the whole-past ceiling (0.952; told the length,
# 0.960): it asks for 99.8% of the Bayes optimum, counting included, on a length never trained.

# %% [markdown]
# ## Results: the figure of Sec. 3.2.1 (action brightness and policy-node activations)

# %%
fig, ax = plt.subplots(3, 1, figsize=(12, 5), sharex=True)
ax[0].imshow(long.actions[:, 0].T, aspect="auto", cmap="gray"); ax[0].set_yticks(range(4), ACTIONS)
ax[1].imshow(long.label1[:, 0].T, aspect="auto", cmap="gray"); ax[1].set_ylabel("level 1")
ax[2].imshow(long.label2[:, 0].T, aspect="auto", cmap="gray"); ax[2].set_ylabel("level 2")
ax[2].set_xlabel("step"); plt.show()

# %% [markdown]
# ## Exercises
# 1. Set `top_down=0` in `closed_loop`: does the top-down message matter here?
# 2. Reduce the history order to 1 and see which decisions break (hint: after a pick).
# 3. Train on lengths 4..6 only and test on 30.
