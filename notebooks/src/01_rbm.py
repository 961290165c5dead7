# %% [markdown]
# # 01 Restricted Boltzmann machines
#
# **Background.** An RBM (Sec. 3.1.1.1) is a product of experts: each binary hidden unit is one
# expert, and the bipartite graph makes the hidden units independent given the visibles. Exact
# maximum likelihood needs the partition function Z; contrastive divergence replaces the model
# expectation by a short Gibbs chain started at the data.
#
# **Key equations.**
# - Eq. (5): $F(v) = -\log \sum_h e^{-E(v,h)} = -a\cdot v - \sum_j \mathrm{softplus}(b_j + (vW)_j)$
# - Eq. (4): $P(v) = e^{-F(v)} / \sum_{v'} e^{-F(v')}$
# - Eq. (1): the same probability as a normalised product of experts
# - Eq. (2): $\Delta w \propto \langle v_i h_j\rangle_0 - \langle v_i h_j\rangle_k$

# %%
import os

import matplotlib.pyplot as plt
import numpy as np

from hrl_from_scratch.core.gradcheck import randomize_params
from hrl_from_scratch.rbm import RBM, exact
from hrl_from_scratch.rbm.ais import ais_log_z
from hrl_from_scratch.rbm.cd import CDConfig, cd_gradient, train_rbm
from hrl_from_scratch.rbm.datasets import bars_and_stripes

FAST = bool(os.environ.get("HRL_FAST"))

# %% [markdown]
# ## Energy, free energy and the product of experts
# The free energy sums out the hidden units; the experts' log-factors add up to $-F(v)$.

# %%
rng = np.random.default_rng(0)
tiny = randomize_params(RBM(5, 4, rng), rng, scale=1.0)
V = exact.binary_states(5)
log_z = exact.log_partition(tiny)
print("log Z by enumerating v:", exact.log_z_by_visible(tiny), " by h:", exact.log_z_by_hidden(tiny))
assert abs(exact.log_z_by_visible(tiny) - exact.log_z_by_hidden(tiny)) < 1e-10
assert np.allclose(exact.log_experts(tiny, V).sum(1), -tiny.free_energy(V))
assert np.allclose(exact.poe_probability(tiny, V), np.exp(-tiny.free_energy(V) - log_z))

# %% [markdown]
# ## CD as an approximation of the exact gradient
# Many chains per data vector average away the noise; what remains is CD-k's bias.

# %%
data = (rng.random((8, 5)) < 0.5).astype(float)
g = exact.log_likelihood_grad(tiny, data)


def flat(d):
    return np.concatenate([d[k].ravel() for k in ("W", "a", "b")])


ks = [1, 2, 5, 10, 20]
errs = []
for k in ks:
    est = cd_gradient(tiny, np.repeat(data, 300 if FAST else 3000, 0), k, rng).grads
    errs.append(np.linalg.norm(flat(est) - flat(g)) / np.linalg.norm(flat(g)))
print(dict(zip(ks, np.round(errs, 3))))
assert errs[-1] < errs[0]

# %% [markdown]
# ## Learning bars-and-stripes (3x3, 14 patterns, 16 hidden, the default recipe)

# %%
bas = bars_and_stripes(3)
config = CDConfig(epochs=300) if FAST else CDConfig()
rbm = RBM(9, 16, np.random.default_rng(0)).init_visible_bias(bas)
history = train_rbm(rbm, bas, np.random.default_rng(0), config)
ll = exact.log_likelihood(rbm, bas)
print(f"exact mean log-likelihood {ll:.3f} nats (optimum {-np.log(14):.3f}); "
      "tools/rbm_targets.py reports the median over 5 seeds")

# %% [markdown]
# ## Exact vs AIS log Z

# %%
ais = ais_log_z(rbm, np.random.default_rng(1), n_runs=100, n_betas=500 if FAST else 5000)
print(f"exact log Z {exact.log_partition(rbm):.4f}   AIS {ais.log_z:.4f} +- {ais.log_z_std:.4f}")
assert abs(ais.log_z - exact.log_partition(rbm)) < 0.5

# %% [markdown]
# ## Results: CD bias, training curve and filters

# %%
fig, ax = plt.subplots(1, 3, figsize=(12, 3))
ax[0].semilogy(ks, errs, "o-"); ax[0].set_xlabel("k"); ax[0].set_ylabel("relative error")
ax[1].plot([h["epoch"] for h in history], [h["free_energy"] for h in history])
ax[1].set_xlabel("epoch"); ax[1].set_ylabel("mean free energy")
ax[2].imshow(np.concatenate([rbm.params["W"][:, j].reshape(3, 3) for j in range(16)], 1),
             cmap="gray"); ax[2].set_title("filters (columns of W)")
plt.show()

# %% [markdown]
# ## Exercises
# 1. Train with PCD-1 (`CDConfig(persistent=True, k=1)`) and compare the log-likelihood.
# 2. Increase the weights' scale of `tiny` and watch CD-1's bias grow.
# 3. Run AIS with 50 and 5000 temperatures: how does the error scale?

# %% [markdown]
# ### Write it yourself: the CD-k gradient
# **Task.** Eq. (2): start a Gibbs chain at the data, $v_0 \to h_0 \to v_1 \to \dots \to v_k$, and
# return the data statistics minus the chain statistics, averaged over the rows of the batch:
# $\Delta W = \langle v\, p(h|v)^\top \rangle_0 - \langle v\, p(h|v)^\top \rangle_k$,
# $\Delta a = \langle v \rangle_0 - \langle v \rangle_k$,
# $\Delta b = \langle p(h|v) \rangle_0 - \langle p(h|v) \rangle_k$.
# The chain runs on binary samples; the statistics use the probabilities
# $p(h_j = 1 | v) = \mathrm{sigm}(b_j + (v W)_j)$ (`rbm.p_h_given_v`). One step of the chain is
# `h, _ = rbm.sample_h(v, rng)` then `v = rbm.sample_v(h, rng)`: draw in exactly this order, k
# times. The checker gives your function a generator seeded like the one it gives the library,
# so the same draws give the same chain and the answers can be compared number for number.
#
# **Signature and shapes.** `my_cd_gradient(rbm, v0, k, rng) -> grads`: `v0` binary float
# `(B, D)`; `rbm.params` holds `W` `(D, H)`, `a` `(D,)`, `b` `(H,)`; return the dict
# `{"W": (D, H), "a": (D,), "b": (H,)}`.

# %%
from hrl_from_scratch.exercises import check_cd_gradient


def my_cd_gradient(rbm, v0, k, rng):
    """Eq. (2): data statistics minus the statistics after k Gibbs steps, as {"W", "a", "b"}."""
    raise NotImplementedError("write my_cd_gradient")


check_cd_gradient(my_cd_gradient)

# %% [markdown]
# **Solution.** `hrl_from_scratch.rbm.cd.cd_gradient` (with `rbm.cd.statistics`), the function
# `train_rbm` calls for every minibatch; `inspect.getsource(cd_gradient)` shows it.
