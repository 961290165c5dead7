# %% [markdown]
# # 01 Restricted Boltzmann machines
#
# **Running time**, the notebook kernel's CPU time on a 2-core machine
# (`python tools/time_lessons.py 01`): full mode (without `HRL_FAST`) about 7 s with the default
# threading and about 8 s with one thread (`OMP_NUM_THREADS=1`); fast mode (`HRL_FAST=1`) about 7 s
# both ways. The library runs its training on one BLAS thread whatever the threading
# (`HRL_THREADS=N` asks for more). On an idle machine the wall-clock time is about the CPU time.
# `HRL_FAST=1` changes nothing in this lesson. Every number below is printed by the run in front of
# you.
#
# **Background.** An RBM (Sec. 3.1.1.1) is a product of experts: each binary hidden unit is one
# expert, and the bipartite graph makes the hidden units independent given the visibles, and the
# visibles independent given the hiddens. Exact maximum likelihood needs the partition function
# $Z$, a sum over every joint state; contrastive divergence replaces the model expectation in the
# gradient by a short Gibbs chain started at the data. An RBM with 16 hidden units is small
# enough to enumerate, so in this lesson every approximation can be held against the exact value.

# %% [markdown]
# **Key equations.**
# - Energy (Bernoulli units): $E(v,h) = -a\cdot v - b\cdot h - v^\top W h$.
# - Eq. (5): $F(v) = -\log \sum_h e^{-E(v,h)} = -a\cdot v - \sum_j \mathrm{softplus}(b_j + (vW)_j)$
# - Eq. (4): $P(v) = e^{-F(v)} / Z$, $Z = \sum_{v'} e^{-F(v')}$
# - Eq. (1): the same probability as a normalised product of experts, $P(v) \propto
#   e^{a\cdot v} \prod_j (1 + e^{b_j + (vW)_j})$
# - The exact gradient: $\partial \log P(v)/\partial W_{ij} = \langle v_i h_j\rangle_{data} -
#   \langle v_i h_j\rangle_{model}$
# - Eq. (2), CD-k: $\Delta W_{ij} \propto \langle v_i h_j\rangle_0 - \langle v_i h_j\rangle_k$, the
#   model term taken after $k$ Gibbs steps $v_0 \to h_0 \to v_1 \to \dots \to v_k$.

# %%
import numpy as np

from hrl_from_scratch.core.gradcheck import randomize_params
from hrl_from_scratch.rbm import RBM, exact
from hrl_from_scratch.rbm.ais import ais_log_z
from hrl_from_scratch.rbm.cd import CDConfig, cd_gradient, train_rbm
from hrl_from_scratch.rbm.datasets import bars_and_stripes
from hrl_from_scratch.viz.findings import Findings
from hrl_from_scratch.viz.rbm_figures import plot_cd_bias, plot_rbm_filters, plot_training_curve
from hrl_from_scratch.viz.source import show_source
from hrl_from_scratch.viz.style import show_figures_inline

show_figures_inline()

# %% [markdown]
# ## The code that implements them
# Eq. (5), the free energy. The sum over $2^H$ hidden states factorises into one softplus per
# hidden unit (`softplus` is `logaddexp(0, x)`, which never overflows).

# %%
show_source(RBM.free_energy)

# %% [markdown]
# The exact gradient, for a model small enough to enumerate: the data term is $-\partial F/\partial
# \theta$ from the RBM's backward pass, the model term an exact expectation over all $2^H$
# hidden states.

# %%
show_source(exact.log_likelihood_grad)

# %% [markdown]
# One step of the Gibbs chain: $h \sim p(h|v)$, then $v \sim p(v|h)$, each unit an independent
# Bernoulli draw given the other layer.

# %%
show_source(RBM.sample_h)
show_source(RBM.gibbs_step)

# %% [markdown]
# Eq. (2), CD-k, derived from the exact gradient. For one data vector $v$,
# $\partial \log P(v) / \partial W = -\partial F(v)/\partial W - \langle -\partial F/\partial W
# \rangle_{model}$, and $-\partial F(v)/\partial W_{ij} = v_i\, p(h_j = 1|v)$ from Eq. (5). So
# the data term of a batch is $\langle v\, p(h|v)^\top \rangle_0$, averaged over its $B$ rows.
# The model term needs samples from $P(v)$. CD-k takes instead the chain $v_0 \to h_0 \to v_1
# \to \dots \to v_k$ started at the data, with $h_j \sim p(h_j|v)$ and $v_i \sim p(v_i|h)$, and
# uses its last state $v_k$:
# $\Delta W = \langle v\, p(h|v)^\top \rangle_0 - \langle v\, p(h|v)^\top \rangle_k$.
# $p(h|v)$ takes the place of a sampled $h$ in both terms: it is the expectation of $h$ given $v$,
# so the estimate keeps its mean and loses the noise of the draw. The biases in the same way:
# $-\partial F/\partial a = v$ gives $\Delta a = \langle v \rangle_0 - \langle v \rangle_k$, and
# $-\partial F/\partial b = p(h|v)$ gives $\Delta b = \langle p(h|v) \rangle_0 - \langle p(h|v)
# \rangle_k$. The chain itself still runs on the binary samples. You write CD-k in the exercise
# at the end; the library's code is shown after it.

# %% [markdown]
# ## Checks
# ### Energy, free energy and the product of experts
# On a random 5 x 4 RBM: $\log Z$ by enumerating the visibles equals $\log Z$ by enumerating the
# hiddens, the experts' log-factors add up to $-F(v)$, and the product of experts normalised is
# $P(v)$ of Eq. (4).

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
# ### CD as an approximation of the exact gradient
# 3,000 chains per data vector average away most of the sampling noise; what remains is CD-k's
# bias (plus a small floor of sampling noise). How fast does the bias fall as $k$ grows?

# %%
data = (rng.random((8, 5)) < 0.5).astype(float)
g = exact.log_likelihood_grad(tiny, data)


def flat(d):
    return np.concatenate([d[k].ravel() for k in ("W", "a", "b")])


ks = [1, 2, 5, 10, 20]
errs = []
for k in ks:
    est = cd_gradient(tiny, np.repeat(data, 3000, 0), k, rng).grads
    errs.append(np.linalg.norm(flat(est) - flat(g)) / np.linalg.norm(flat(g)))
print("relative error of CD-k against the exact gradient:",
      ", ".join(f"k = {k}: {e:.3f}" for k, e in zip(ks, errs)))
assert errs[0] > 2 * min(errs[2:])

# %% [markdown]
# ### Learning bars-and-stripes
# The 14 patterns of 3 x 3 bars-and-stripes, 16 hidden units, the library's default recipe
# (`CDConfig()`: CD-5, 3,000 epochs, momentum, weight decay, the rate annealed to zero). The
# exact log-likelihood can be at most $-\log 14$ (every pattern equally likely, nothing else).
# The model is small enough to compute it exactly at every recorded epoch (`monitor`).

# %%
bas = bars_and_stripes(3)
rbm = RBM(9, 16, np.random.default_rng(0)).init_visible_bias(bas)
history = train_rbm(rbm, bas, np.random.default_rng(0), CDConfig(), progress=False,
                    monitor=lambda m: {"log_likelihood": exact.log_likelihood(m, bas)})
ll = exact.log_likelihood(rbm, bas)
print(f"exact mean log-likelihood {ll:.3f} nats (optimum {-np.log(14):.3f})")
assert ll > -3.0

# %% [markdown]
# ### Exact vs AIS log Z
# Annealed importance sampling estimates $\log Z$ where enumeration is impossible; here we can
# check it.

# %%
ais = ais_log_z(rbm, np.random.default_rng(1), n_runs=100, n_betas=5000)
print(f"exact log Z {exact.log_partition(rbm):.4f}   AIS {ais.log_z:.4f} +- {ais.log_z_std:.4f}")
assert abs(ais.log_z - exact.log_partition(rbm)) < 0.5

# %% [markdown]
# ## Results
# CD's bias against the number of Gibbs steps:

# %%
plot_cd_bias(ks, errs)

# %% [markdown]
# The training curve: the exact mean log-likelihood of the 14 patterns per epoch, against its
# optimum. (The free energy of the data alone is not a probability: it leaves out $\log Z$,
# which grows as the model sharpens.)

# %%
plot_training_curve(history, log_likelihood=ll, optimum=-np.log(14))

# %% [markdown]
# The filters: column $j$ of $W$ is what hidden unit $h_j$ responds to, drawn in the 3 x 3
# layout of the image (red: positive weights, blue: negative). Look for filters that weigh a
# whole row against a whole column rather than being a single clean bar.

# %%
plot_rbm_filters(rbm.params["W"], (3, 3), title="Filters of the bars-and-stripes RBM "
                 "(columns of $W$ as 3 x 3 images)")

# %% [markdown]
# ## What we found

# %%
found = Findings("Measured by this run (HRL_FAST changes nothing in this lesson).")
found.claim(
    f"CD-k's relative error against the exact gradient falls from {errs[0]:.3f} (k = 1) to "
    f"{min(errs[2:]):.3f}-{max(errs[2:]):.3f} for k >= 5, where sampling noise takes over.",
    {"CD-1 error over the best k >= 5": (errs[0] / min(errs[2:]), ">", 2)},
    otherwise=f"CD-1's error ({errs[0]:.3f}) is not clearly above that of k >= 5 in this run")
found.claim(
    f"The default recipe reaches an exact mean log-likelihood of {ll:.3f} nats on "
    f"bars-and-stripes, {-np.log(14) - ll:.2f} nats from the optimum -log 14 = "
    f"{-np.log(14):.3f}.",
    {"log-likelihood": (ll, ">", -3.0)},
    otherwise=f"The default recipe reaches only {ll:.3f} nats")
found.claim(
    f"AIS (100 runs, 5,000 temperatures) gives log Z = {ais.log_z:.2f} +- "
    f"{ais.log_z_std:.2f} against the exact {exact.log_partition(rbm):.2f}.",
    {"|AIS - exact|": (abs(ais.log_z - exact.log_partition(rbm)), "<", 0.5)},
    otherwise="AIS misses the exact log Z by more than 0.5")
found.show()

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
# ### Solution
# Try the exercise first. The library's answer is `rbm.cd.cd_gradient`, with `rbm.cd.statistics`
# for the terms of Eq. (2). `train_rbm` calls it for every minibatch. Open it below.

# %%
from hrl_from_scratch.viz.source import show_solution

show_solution("cd_gradient")
