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
