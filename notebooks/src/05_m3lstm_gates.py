# %% [markdown]
# # 05 The M3LSTM: boundary indicators that gate UPDATE, COPY and FLUSH
#
# **Background.** Sec. 3.4.1.1 of the dissertation stacks LSTM layers and gives each layer one
# scalar *indicator* $z$ per step. The indicator of the layer below decides whether a layer hears
# from below at all, and a layer's own previous indicator decides whether it starts afresh.
# Higher layers then tick at an irregular, learned, slower pace (Fig. 18): "event-driven rather
# than time-driven". The same cell is the HM-LSTM of Chung, Ahn and Bengio (ICLR 2017).
#
# **Key equations** (layer $l$, step $t$; $h^0_t = x_t$, $z^0_t = 1$):
#
# - Eq. (10): $s = U^l h^l_{t-1} + z^l_{t-1} U^l_{td} h^{l+1}_{t-1} + z^{l-1}_t W^l h^{l-1}_t + b^l$
#   (recurrent ungated; top-down gated by the layer's own previous indicator; bottom-up gated by
#   the indicator of the layer below).
# - Eq. (9): $(f, i, o, g, \tilde z) = (\mathrm{sigm}, \mathrm{sigm}, \mathrm{sigm}, \tanh,
#   \mathrm{hard\_sigm}_a)(s)$ with $\mathrm{hard\_sigm}_a(x) = \max(0, \min(1, (a x + 1)/2))$.
# - Eq. (7)-(8): UPDATE ($z^l_{t-1}=0, z^{l-1}_t=1$): $m = f m_{t-1} + i g$;
#   COPY ($z^l_{t-1}=0, z^{l-1}_t=0$): $m = m_{t-1}, h = h_{t-1}$;
#   FLUSH ($z^l_{t-1}=1$): $m = i g$. Except in COPY, $h = o \tanh m$.
# - Product form (one set of lines for both gating modes):
#   $m_t = z_{t-1}(i g) + (1 - z_{t-1}) z^{l-1}_t (f m_{t-1} + i g) + (1 - z_{t-1})(1 - z^{l-1}_t) m_{t-1}$.
# - Straight-through: forward $z = 1[\tilde z > 0.5]$; backward $\partial L/\partial s_z =
#   \partial L/\partial z \cdot a/2$ inside $|s_z| < 1/a$, else 0.

# %%
import os
import time

import matplotlib.pyplot as plt
import numpy as np

from hrl_from_scratch.core.functional import hard_sigmoid
from hrl_from_scratch.core.gradcheck import run_case
from hrl_from_scratch.rnn import m3lstm_cases  # noqa: F401  (registers the cases)
from hrl_from_scratch.rnn.m3lstm import M3LSTM, M3State
from hrl_from_scratch.rnn.m3lstm_step import cell_update, selectors
from hrl_from_scratch.rnn.slope import SlopeSchedule, binarize, straight_through_backward
from hrl_from_scratch.tasks import boundary_toy

FAST = bool(os.environ.get("HRL_FAST"))

# %% [markdown]
# ## The cell and its parameters
# Two layers of five units, as in Fig. 23. Each layer's matrices have $4H + 1$ columns:
# f | i | o | g | z. The top layer has no top-down matrix; with the default `top_indicator=True`
# it keeps an indicator (the dissertation's two indicators), which can only make it FLUSH.

# %%
model = M3LSTM(4, (5, 5), np.random.default_rng(0), gating="discrete")
print(model)

# %% [markdown]
# ## The three operations, drawn as in Figs. 17-19
# Run the discrete cell on random input and draw which operation every layer performed at every
# step. Black arrows: the recurrent path (always on, Fig. 17). Red arrows: the gated connections
# of Fig. 18, bottom-up when the layer below fired this step, top-down into a layer that flushes.

# %%
rng = np.random.default_rng(3)
T = 14
out, cache = model.forward(rng.normal(size=(T, 1, 4)))
ops = np.array([[("FLUSH" if c.zF[0, 0] else "UPDATE" if c.zU[0, 0] else "COPY")
                 for c in step] for step in cache["steps"]])           # (T, L)
colour = {"UPDATE": "tab:blue", "COPY": "lightgrey", "FLUSH": "tab:orange"}
fig, ax = plt.subplots(figsize=(11, 3))
for t in range(T):
    for k in range(model.L):
        ax.scatter(t, k + 1, s=300, c=colour[ops[t, k]], edgecolors="k", zorder=3)
        if t > 0:
            ax.annotate("", (t - 0.2, k + 1), (t - 0.8, k + 1), arrowprops={"arrowstyle": "->"})
        z_below = 1.0 if k == 0 else out.z[k - 1][t, 0, 0]
        if k > 0 and z_below:
            ax.annotate("", (t, k + 0.8), (t, k + 0.2), arrowprops={"arrowstyle": "->", "color": "r"})
        if k + 1 < model.L and ops[t, k] == "FLUSH" and t > 0:
            ax.annotate("", (t - 0.1, k + 1.1), (t - 0.9, k + 1.9),
                        arrowprops={"arrowstyle": "->", "color": "r", "ls": "--"})
for name, c in colour.items():
    ax.scatter([], [], c=c, edgecolors="k", label=name)
ax.set_yticks([1, 2], ["layer 1", "layer 2"]); ax.set_xlabel("t"); ax.set_ylim(0.5, 2.6)
ax.legend(ncol=3, loc="upper right"); ax.set_title("operations of a random discrete M3LSTM")
plt.show()

# %% [markdown]
# ## Checks: the operations' invariants
# Layer 1 never copies ($z^0 = 1$). Across a COPY step a layer's h and m are bit-identical.

# %%
assert not np.any(ops[:, 0] == "COPY")
state = M3State(tuple(rng.normal(size=(2, 5)) for _ in range(2)),
                tuple(rng.normal(size=(2, 5)) for _ in range(2)),
                (np.zeros((2, 1)), np.zeros((2, 1))))
frozen = (np.zeros((1, 2, 1)), np.zeros((1, 2, 1)))             # layer 1 does not fire
out1, _ = model.forward(rng.normal(size=(1, 2, 4)), state, z_given=frozen)
assert np.array_equal(out1.final.h[1], state.h[1]) and np.array_equal(out1.final.m[1], state.m[1])
print("COPY is exact; layer 1 never copies")

# %% [markdown]
# ## The product form and why soft gating is differentiable
# Written as a product, $m_t$ is a polynomial in $z_{t-1}$ and $z^{l-1}_t$: at the corners of the
# unit square it is exactly one of the three cases of Eq. (7), in between it blends them
# smoothly. With soft indicators ($z = \tilde z \in [0, 1]$, the "gradual" indicators of the
# dissertation's taxi experiment) the whole cell has an exact gradient.

# %%
f, i, g, m_prev = np.array([[0.9]]), np.array([[0.6]]), np.array([[0.8]]), np.array([[-0.7]])
grid = np.linspace(0, 1, 41)
M = np.array([[cell_update(f, i, g, m_prev, *selectors(np.array([[zp]]), np.array([[zb]])))[0, 0]
               for zb in grid] for zp in grid])
plt.imshow(M, origin="lower", extent=(0, 1, 0, 1), cmap="coolwarm")
plt.colorbar(label="m_t")
for (zb, zp, name) in ((1, 0, "UPDATE"), (0, 0, "COPY"), (0.5, 1, "FLUSH")):
    plt.annotate(name, (zb, zp), ha="center", va="center", fontsize=12)
plt.xlabel("z_t^{l-1} (below, now)"); plt.ylabel("z_{t-1}^l (own, previous)")
plt.title("m_t over soft indicators"); plt.show()
assert np.isclose(M[0, -1], 0.9 * -0.7 + 0.6 * 0.8) and np.isclose(M[0, 0], -0.7)
assert np.allclose(M[-1], 0.6 * 0.8)

# %% [markdown]
# ## Checks: gradients
# Gradient checks of the soft cell over BPTT (T = 5, all parameters, biases and the initial
# state randomised) and of the discrete cell with z frozen (its gradient into z included). The
# full set (L = 2 and 3, with and without peepholes and top indicator) runs in
# `hrl-from-scratch gradcheck`; under HRL_FAST this notebook runs only the soft L = 2 case.

# %%
names = ["m3lstm_soft_L2"]
if not FAST:
    names += ["m3lstm_discrete_frozen_L2", "m3lstm_soft_L3_peep", "m3lstm_soft_L3_notop",
              "m3lstm_discrete_frozen_L3_peep_notop"]
for name in names:
    rows = run_case(name)
    print(f"{name:40s} worst rel. error {max(r.max_rel_error for r in rows):.1e}")
    assert all(r.passed for r in rows)

# %% [markdown]
# ## The straight-through estimator
# The discrete indicator is a step of the hard sigmoid: its true derivative is zero almost
# everywhere. Straight-through passes the gradient through the step unchanged and then
# multiplies by the hard sigmoid's slope a/2 inside |s_z| < 1/a. Annealing a upward
# (HM-LSTM: $a = \min(5, 1 + 0.04\,\mathrm{epoch})$) makes the hard sigmoid closer to the step,
# so the estimator's bias shrinks while the window that passes gradient narrows. (The forward
# decision $\tilde z > 0.5$ is $s_z > 0$ whatever a is: the slope changes only the gradient.)

# %%
s = np.linspace(-2, 2, 401)
fig, axes = plt.subplots(1, 2, figsize=(10, 3))
for a in (1.0, 2.5, 5.0):
    axes[0].plot(s, hard_sigmoid(s, a), label=f"hard_sigm, a={a}")
    axes[1].plot(s, straight_through_backward(np.ones_like(s), s, a), label=f"a={a}")
axes[0].plot(s, binarize(hard_sigmoid(s, 1.0)), "k--", label="step (forward)")
axes[0].legend(); axes[0].set_xlabel("s_z"); axes[0].set_title("forward")
axes[1].legend(); axes[1].set_xlabel("s_z"); axes[1].set_title("straight-through dL/ds_z for dL/dz = 1")
plt.show()
sched = SlopeSchedule(a_max=5.0, rate=0.04)
assert sched(0) == 1.0 and sched(100) == 5.0 and np.isclose(sched(50), 3.0)

# %% [markdown]
# **Checking an estimator.** Straight-through is not the gradient of the discrete cell (that is
# zero or undefined), but it *is* the exact gradient of a surrogate: $z = \tilde z + c$ with the
# constant $c = \mathrm{step}(\tilde z_0) - \tilde z_0$ frozen at the point being checked. At that
# point the surrogate's forward values are the discrete cell's, and $dz/ds_z$ is the hard
# sigmoid's derivative. So the check is: the discrete cell's whole backward (every step and layer,
# every parameter and the initial state) against central differences of the surrogate
# (`m3lstm_cases.Surrogate`). Part one, the rule itself against differences of the hard sigmoid;
# part two, the whole cell. A backward that forgot the a/2 factor fails part two.

# %%
for name in ("m3lstm_straight_through", "m3lstm_straight_through_L2"):
    rows = run_case(name)
    print(f"{name:40s} worst rel. error {max(r.max_rel_error for r in rows):.1e}")
    assert all(r.passed for r in rows)

# %% [markdown]
# ## The boundary toy
# Four fixed words over five symbols, (0 1 2), (0 1 3), (2 3 4 0), (2 3 4 1), concatenated
# without separators; the model predicts the next symbol. Words come in pairs that share all but
# their last symbol. With probability 0.8 the next word is $w_n = (w_{n-1} + w_{n-2}) \bmod 4$
# (word index = 2 pair + variant), else random.
#
# *Where the boundaries show.* Inside a word only its last symbol is uncertain (which variant);
# after an end, which pair starts. Both are predictable from the two previous words, and the
# last word is needed complete: its variant carries into the next word's pair. No single symbol
# marks an end (every last symbol also occurs inside or at the start of another word); the symbol
# before it does.
#
# *Why z^1 should fire there* (the intent; the runs measured below show it does not suffice).
# The readout reads $[h^1; h^2]$ through one tanh layer. Layer 2
# copies its state exactly between two firings of $z^1$ and hears layer 1 only where $z^1_t = 1$
# (bottom-up term of Eq. 10), so it can hold the word history; firing at a word's last symbol
# hands it the completed word at the step where the next word's first symbol is predicted. One
# step early, the word lacks its identifying symbol; one step late is too late for that
# prediction. Layer 1 has 3 units, enough to follow a word, too few to carry two words itself:
# a lone 3-unit LSTM is the baseline the hierarchy must beat. A cost on firing,
# $0.05 \cdot \mathrm{mean}(z^1)$, rules out firing everywhere. Nothing in the loss names the
# boundaries. Metric: F1 of $z^1$ against the true word ends, exact to the step (words are 3-4
# symbols long, so a +-1 window would be nearly vacuous).
#
# *Slope.* The discrete $z = 1[s_z > 0]$ does not depend on $a$; $a$ only sets the
# straight-through window $|s_z| < 1/a$, outside which an indicator gets no gradient and stays as
# it is. The toy's schedule starts wide and anneals slowly, $a = \min(5, 0.2 + 0.04\,u/300)$
# over update u (0.2 to 0.4 in 1,500 updates).
#
# Here both gating modes with the default recipe, and the lone layer 1, shortened under HRL_FAST.

# %%
train_kw = {"updates": 40, "batch": 16, "T": 20} if FAST else {}
start = time.perf_counter()
runs = {}
for gating in ("discrete", "soft"):
    m, head, hist = boundary_toy.train(seed=0, gating=gating, progress=False, **train_kw)
    runs[gating] = (m, hist)
    p, r, f1, loss = boundary_toy.evaluate(m, head, hist["slope"])
    print(f"{gating:8s} z^1: precision {p:.3f} recall {r:.3f} F1 {f1:.3f}  "
          f"firing rate {hist['rate'][-1]:.3f}  eval loss {loss:.3f}")
lone, head, hist = boundary_toy.train(seed=0, hidden_sizes=(3,), progress=False, **train_kw)
runs["lone"] = (lone, hist)
print(f"lone 3-unit LSTM: eval loss {boundary_toy.evaluate(lone, head, hist['slope'])[3]:.3f}")
print(f"trained 3 models in {time.perf_counter() - start:.1f} s")
for gating, (_, hist) in runs.items():
    assert np.mean(hist["loss"][-5:]) < np.mean(hist["loss"][:5]) - 0.3, gating

# %% [markdown]
# ## Results: the indicator against the true word ends, soft vs discrete
# The contrast of Figs. 27 and 29: soft indicators take any value in [0, 1] and blend the three
# operations; discrete ones are clean on/off events. Dotted lines: the true word ends.

# %%
data = boundary_toy.make_batch(np.random.default_rng(7), 1, 40)
fig, axes = plt.subplots(2, 1, figsize=(11, 5), sharex=True)
for ax, gating in zip(axes, ("discrete", "soft")):
    m, hist = runs[gating]
    o, _ = m.forward(data.x, slope=hist["slope"])
    ax.step(range(40), o.z[0][:, 0, 0], where="mid", label="z^1")
    ax.step(range(40), o.z[1][:, 0, 0] * 0.5, where="mid", label="z^2 (x0.5)", alpha=0.6)
    for t in np.flatnonzero(data.ends[:, 0]):
        ax.axvline(t, color="k", ls=":", lw=1)
    ax.set_ylim(-0.05, 1.05)
    ax.set_title(f"{gating} gating (dotted: true word ends)"); ax.legend(loc="upper right")
axes[1].set_xticks(range(40), data.x[:, 0].argmax(-1))
axes[1].set_xlabel("input symbol")
plt.show()

# %% [markdown]
# The same discrete model's operations on that sequence (as in the first figure): where $z^1$
# fires at word ends, layer 2 updates once per word and copies in between, and layer 1 flushes
# on every word's first symbol, reading layer 2 top-down. (Layer 2 has no indicator in the toy,
# `top_indicator=False`: it never flushes.)

# %%
m, hist = runs["discrete"]
o, c = m.forward(data.x, slope=hist["slope"])
ops2 = np.array([[("FLUSH" if s.zF[0, 0] else "UPDATE" if s.zU[0, 0] else "COPY") for s in step]
                 for step in c["steps"]])
fig, ax = plt.subplots(figsize=(11, 2.5))
for k in range(m.L):
    ax.scatter(range(40), [k + 1] * 40, s=120, c=[colour[op] for op in ops2[:, k]],
               edgecolors="k")
for t in np.flatnonzero(data.ends[:, 0]):
    ax.axvline(t, color="k", ls=":", lw=1)
ax.set_yticks([1, 2], ["layer 1", "layer 2"]); ax.set_ylim(0.5, 2.5)
ax.set_xticks(range(40), data.x[:, 0].argmax(-1)); ax.set_xlabel("input symbol")
plt.show()

# %% [markdown]
# **Measured** (the default recipe: layers (3, 16), discrete gating, slope annealing on,
# $a = 0.2 + 0.04\,u/300$, firing cost 0.05, 1,500 updates of 32 sequences x 40 symbols; F1 on
# 64 fresh sequences of 60 symbols; the lone layer 1 is a 3-unit LSTM with the same readout and
# recipe, its loss on the same sequences), seeds 0, 1, 2, measured with
# `OMP_NUM_THREADS=1 python tools/m3lstm_targets.py 0` (and `1`, `2`, run side by side on the
# shared, heavily loaded 2-core machine, 250-320 s each, of which 170-215 s for the M3LSTM and
# 75-110 s for the lone LSTM; two runs gave identical numbers, and a third after the second
# search below added its options, under `nice -n 10`: 195, 195, 150 s per seed):
#
# | seed | precision | recall | F1 | firing rate | loss, M3LSTM | loss, lone layer 1 |
# |---|---|---|---|---|---|---|
# | 0 | 0.484 | 0.647 | 0.554 | 0.40 | 0.214 | 0.307 |
# | 1 | 0.177 | 0.229 | 0.200 | 0.40 | 0.243 | 0.302 |
# | 2 | 0.153 | 0.176 | 0.164 | 0.36 | 0.279 | 0.299 |
#
# Scored with a window of one step instead (`boundary_f1(..., tolerance=1)`: a firing up to
# one step from an end counts for it, one firing per end; printed by the same command, not the
# target's metric): 0.851, 0.683, 0.700, median 0.700, still below 0.9.
#
# Median F1 0.200, **far below the target of 0.9** (the earlier toy, words told apart by their
# first two symbols and the rule "successor of the word two back", gave 0.934, 0.000, 0.412 on
# the same seeds). What the new toy does show: it needs the hierarchy. The 2-layer loss
# (0.21-0.28 nats per symbol; floor with the rule known about 0.17, without any cross-word memory
# 0.40) is below what a lone 3-unit layer 1 reaches (0.30 on every seed), whereas on the earlier
# toy a model whose $z^1$ never fired did as well as one that fired. What it does not show: that
# layer 2 is fed at the word ends. The indicators settle within the first ~100 updates on a
# pattern of positions, mostly by position within a word pair (the firing rate is flat after
# that), and keep it: fire at the end of one pair but at an inner symbol of the other, or one step
# before the end. Such patterns are nearly as good for the loss, because what layer 2 does not
# get at the end it can get at the next firing, or layer 1 gets it top-down when it flushes one
# step after firing (the flush still reads the recurrent $h^1_{t-1}$, so a firing one step
# early loses nothing for good). The firing cost only sets how many positions fire, not which.
# Where $z^1$ fires (fraction of the steps at that position; A = words (0 1 .), B = (2 3 4 .);
# printed by the same command): seed 0, A first symbol 0.70 and end 0.76, B first symbol 0.70
# and end 0.54; seed 1, A first symbol 0.63 and end 0.46, B second and third symbols 0.72 and
# 0.78, B end 0.00; seed 2, A second symbol (one before the end) 1.00 and end 0.35, B first
# symbol (one after the end of the word before) 0.95, B end 0.00.
#
# *How the design was chosen* (seeds 10, 11, 12 only, never 0-2; 1,000-1,500 updates, one
# thread, 100-240 s per run on the loaded machine; F1 per seed, "lone" = a lone layer 1 of the
# same size; runs with the words above repeatable with `python -m
# hrl_from_scratch.tasks.boundary_toy --first-seed 10` and the options named; `--a0 1
# --updates-per-epoch 30` where no slope is named; the first rows with `--z-penalty 0.02`):
# - the words and rule above, linear readout of $[h^1; h^2]$ (`--readout-hidden 0`), layers
#   (4, 16): 0.255 (seed 10), lone 4 units loss 0.27-0.33; a scratch variant in which every word
#   starts with one shared symbol, with a linear readout of $h^1$: 0.10, 0.29, indicators fire
#   one step before the end (a flush at the end then marks "a new word comes"), lone 4 units
#   0.40; there with cost 0.1: $z^1$ dies;
# - a tanh readout of $[h^1; h^2]$, cost 0.05, layers (4, 16): 0.00, 0.25 (lone 4 units: loss 0.226,
#   as good: a 4-unit layer carries the rule alone); (2, 16): 0.21, 0.54; (3, 16): 0.33, 0.67;
# - (3, 16) with a wide first window (`--a0 0.2`) and an epoch of 30 updates: 0.45, 0.85, 0.00;
#   150 updates: 0.61, 0.79, 0.12; **300 updates: 0.62, 0.91, 0.00 (median 0.62, chosen)**;
#   lone 3 units: loss 0.244, 0.296, 0.264 against 0.21, 0.22, 0.24;
# - variants of the 150-update recipe: soft gating for the first 300 updates (`--soft-warmup
#   300`): 0.39, 0.42, 0.50; the cost 0.1 ramped in over 600 updates: 0.00, -, 0.02 (fires one
#   step before every end); $z$ bias -1 (start silent): 0.13, 0.00, 0.00; layers (2, 16): 0.00,
#   -, 0.61; `--a0 0.05 --updates-per-epoch 30`: 0.39 (seed 10), with `--lags 1 3`: 0.46; the
#   rule fixing only the pair (`--rule pair`, variant random): 0.00, 0.56, 0.00 with losses
#   0.31-0.32 also where $z^1$ is dead (then the model is a lone layer 1; floor 0.29); longer
#   words (4-5 symbols, a scratch variant not kept): 0.37, 0.16 although the loss gap to the lone
#   layer was the largest (0.15-0.16 against 0.23).
#
# *A second search: a toy whose unique optimum is the ends* (seeds 10-12 only, 1,500 updates
# unless named, cost 0.05 and the slope above unless named; the runs were made with a scratch
# script calling `boundary_toy.train` and `evaluate` with the keyword arguments named, which is
# what `python -m hrl_from_scratch.tasks.boundary_toy --first-seed 10 --seeds 1` does with the
# flags of the same names (checked on one run: `--first-seed 10 --seeds 1 --readout-hidden 0`
# gives the same F1 0.582 and loss 0.232); 120-220 s per run on the loaded machine, under
# `nice -n 10`). The argument first. In
# Eq. (10) layer 2 hears $h^1_t$ at a step where $z^1_t = 1$, and layer 1 hears $h^2$ back one
# step later, at its flush; the recurrent $h^1_{t-1}$ is never gated. So a firing one step off the
# end costs only what layer 1 must then carry itself:
# - readout of $[h^1; h^2]$ through a tanh layer (the recipe above): firing at the next word's
#   first symbol loses nothing. At the end step the readout has the finished word in $h^1$ and
#   the older words in $h^2$; from the next step on $h^2$ has everything. The F1 is then 0 at the
#   same loss (seed 2 above does this on word pair B).
# - readout of $h^1$ alone: firing one step early makes layer 1 flush exactly at the last
#   symbol, with the history top-down, so layer 1 has everything at the end step; the last symbol
#   must then be carried by layer 1 to the next firing (one word), and only where it is not
#   predictable from the history anyway (the rule holds 80 % of the time on this toy).
# - linear readout of $[h^1; h^2]$: firing at the first symbol now needs a product of an $h^1$
#   feature and an $h^2$ feature, which a linear readout cannot form, but firing one step early
#   still works as for $h^1$ alone.
#
# So the end wins only by what layer 1 would carry over about one word. Toys built to make that
# margin large either let a lone 3-unit layer 1 do the job or left layer 2 unlearned:
# - rule "head" (words (h, c[, 4], e): random head h, random end e, second symbol
#   $c = 2 + (h + e_{n-2}) \bmod 2$, `p_rule=1`, `readout="h1"`): $z^1$ falls silent on seeds
#   10 and 11, loss 0.420, 0.418, at the floor (0.40; no cross-word memory 0.59): a lone layer 1
#   carries the two 1-bit ends itself; so it does with layers (2, 16) (seed 10: loss 0.419);
#   `lags=(3,)` (seed 10): silent, loss 0.593 (no memory learned); there with cost 0: F1
#   0.00, rate 0.59, loss 0.593; with `z_bias=1`: silent after 400 updates, loss 0.593;
# - rule "head4" (4 ends, 2 bits each, `lags=(2,)`, `readout="h1"`): F1 0.00, 0.00, loss 0.71,
#   0.79 (floor 0.59, no memory 0.99), $z^1$ fires at the second symbol;
# - rule "fresh" (words (0 2 e), (1 3 2 e), a fresh 2-bit end, the next first symbol
#   $((e_{n-1} + e_{n-2}) \bmod 4) // 2$, `p_rule=1`): silent, loss 0.59 (no memory) on seeds 10
#   and 11 with the tanh readout and with a linear one; cost 0 (seed 10): F1 0.56, loss 0.457
#   (memory learned only after 1,300 updates); no cost before update 500: F1 **0.998** on seed
#   11, but at loss 0.607, no better than no memory (it fires everywhere until update 1,400,
#   then at the ends, and layer 2 is not used); 2,500 updates with no cost before update
#   1,000: seed 10 silent at loss 0.422 (a lone layer 1 learned the rule), seed 12 F1 0.35 at
#   loss 0.412.
#
# And the toy above with the variants of training (F1 on seeds 10, 11, 12 in that order, - where
# not run; `readout_hidden=0` is the linear readout):
# - linear readout: F1 0.58, 0.73, 0.00 (seed 12 fires one step before every end), losses 0.232,
#   0.220, 0.266; with cost 0.1: silent (seed 11); cost 0.15 from update 500, ramped over 300:
#   0.45 (fires everywhere), 0.00 (all firing stops at once near update 1,000); z^1 drawn at
#   random for the first 300 updates (`random_z_warmup=300`): 0.00, 0.49; with `p_rule=0.5`:
#   silent (seed 12);
# - noise of std 1 on $s_z^1$ in training (`z_noise=1`, linear readout): 0.31, -, 0.12;
# - the indicator's weights moving at a tenth of Adam's step (`z_lr_scale=0.1`): linear readout
#   0.49 (fires on 87 % of the steps), -, 0.26; tanh readout, seed 12: 0.05 (one step before
#   every end, at loss 0.210, below the default recipe's losses: the early firing is as good);
# - fire everywhere first (`z_bias=2`, no cost before update 500): the toy above keeps firing
#   at every step (seed 10: F1 0.45, loss 0.209); rule "fresh", 2,000 updates, no cost before
#   update 600: all firing stops near update 1,800 (seed 10: F1 0.00, loss 0.488);
#   the toy above with `z_bias=2`, cost 0.15 from update 500: pruned from every step to 0.34
#   of the steps, F1 0.35 at loss 0.219 (seed 10), or to none (seed 12: F1 0.00, loss 0.383);
#   rule "fresh" with layers (2, 16), `z_bias=2`, no cost before update 500: F1 0.15 at loss
#   0.752 (seed 10, still pruning when training ends), 0.00 at loss 0.595 (seed 11).
#
# None beats the recipe above (median 0.62 on seeds 10-12), so it stays the default.
#
# ## Which pattern does the toy reward, and where does straight-through point?
# The searches above asked whether the indicator learns the ends. A prior question: is firing
# at the ends what the toy rewards at all? `tools/boundary_oracle.py` trains the same model and
# readout with $z^1$ *given* (the indicator's weights play no part) by a fixed pattern of the
# true ends: the ends, one step early, one step late, every step, never; then it reads the
# next-symbol loss on the evaluation sequences, and, for the ends, the gradient
# $\partial L/\partial z^1_t$ (times $T B$, so that it reads against the per-step firing cost)
# that the straight-through rule would follow. Seeds 10, 11, 12, 1,500 updates each, measured
# with `OMP_NUM_THREADS=1 python tools/boundary_oracle.py --design default` and
# `--design no-top-down` (550 s and 495 s, the two side by side):
#
# | $z^1$ given | default toy (top-down, tanh readout) | $U_{td}$ held at 0, linear readout |
# |---|---|---|
# | the ends | 0.203 / 0.204 / 0.204 | 0.202 / 0.207 / 0.205 |
# | one step early | 0.209 / 0.207 / 0.207 | 0.257 / 0.260 / 0.231 |
# | one step late | 0.208 / 0.204 / 0.207 | 0.221 / 0.213 / 0.222 |
# | every step | 0.208 / 0.201 / 0.205 | 0.199 / 0.199 / 0.200 |
# | never | 0.317 / 0.305 / 0.256 | 0.326 / 0.345 / 0.346 |
#
# On the default toy every pattern that feeds layer 2 about once a word is within 0.006 nats of
# the ends: the toy does not single them out, which is the diagnosis above, now measured with
# the indicator out of the way. Holding the top-down weights at 0 (`top_down=False`: layer 1
# never hears layer 2, so a flush cannot hand it the history) and reading $[h^1; h^2]$
# linearly (so that two words are combined inside layer 2, at its update, not by the readout)
# makes the ends the best sparse pattern: one step early costs 0.026-0.055 nats per symbol,
# one step late 0.006-0.019. Firing at every step is 0.003-0.008 better still for the loss,
# but with the firing cost of 0.05 it pays 0.05 x 0.71 = 0.036 more than the ends, so with the
# cost the ends are the best of these patterns.
#
# The straight-through view at the ends (no-top-down toy, $\partial L/\partial z \cdot TB$ by
# A = words (0 1 .), B = (2 3 4 .) and position; negative: firing more would lower the loss):
# seed 10, A end +0.136, B end -0.366; seed 11, A end -0.013, B end +0.113; seed 12, A end
# +0.078, B end -0.123. At one word class per seed the estimator's gradient says the loss would
# *fall* if that end stopped firing, while switching all ends off costs 0.12-0.14 nats per
# symbol (the "never" row). Inside the word the signs scatter the same way (-0.095 to +0.112).
# The derivative of the product form at z = 1 is the first-order change, and for a switch from
# UPDATE to COPY (with the layer-1 flush that goes with it) that is a poor guide; on the
# default toy the values scatter likewise (-0.365 to +0.255). So even where the ends are the
# optimum, the straight-through gradient does not point there.
#
# Training the indicator on the no-top-down toy (`--no-top-down --readout-hidden 0` with
# `python -m hrl_from_scratch.tasks.boundary_toy --first-seed 10`, the options named; F1 on
# seeds 10, 11, 12, 1,500 updates unless said, 35-300 s per seed, two runs side by side):
# - the default recipe otherwise: 0.20 (fires at B's inner symbols), 0.00, 0.00 (silent: the
#   cost wins before layer 2 is of use); with the tanh readout: 0.26, 0.00, 0.00;
# - no cost before update 500: 0.28, 0.47, 0.39 (fires on 72-94% of the steps, recall 0.50,
#   1.00, 0.73); 4,000 updates: 0.33, 0.67, 0.39; 4,000 updates with the cost ramped to 0.1
#   over 2,000: 0.28, 0.67, 0.19; 4,000 updates with lr 5e-3: 0.38, 0.45, 0.47;
# - fire everywhere first (`z_bias=2`): 0.45, 0.27, 0.45 (every step on seeds 10 and 12);
# - z^1 drawn at random for 800 updates and no cost before then, 3,000 updates: cost 0.05,
#   0.00 and 0.00 (all firing dies, the loss rising from 0.22 to 0.34: the estimator does not
#   defend the ends against the cost); cost 0.02: 0.00, 0.47, 0.36; cost 0.01: 0.53, 0.70, 0.46;
# - soft gating throughout (F1 of z > 0.5), cost 0.05, 3,000 updates: 0.41, 0.43, 0.46; soft
#   for 1,500 updates, then discrete: 0.48, 0.65, 0.27;
# - the indicator's weights moving at a tenth of Adam's step, no cost before update 500, 3,000
#   updates: 0.23, **0.76** (recall 1.00, precision 0.62), 0.23; 6,000 updates: 0.28, 0.42, 0.23;
# - random for 800 updates as above, cost 0.02, with a decoupled weight decay on the
#   indicator's weights (0.3 or 1.0 times the lr per update, to keep $s_z$ inside the window;
#   a scratch change, not kept): F1 0.00 on five of the six runs, 0.14 on the sixth.
#
# On every run the pattern is set within the first few hundred updates and then frozen: for
# the random-first, cost-0.01 run of seed 11, which fires at every A word's last two symbols,
# $s_z$ is +6.2 on average one step before the end (a wrong firing) and +3.6 at the end, both
# far outside the window $|s_z| < 1/a = 1.67$, where the estimator gives no gradient, the
# firing cost's included. None reaches the target; none replaces the default recipe.
#
# For comparison, words drawn independently (`--rule iid`, the "concatenated at random"
# read literally; the default recipe otherwise, seeds 10-12): with cost 0.01, F1 0.29, 0.26,
# 0.20; with no cost, 0.58, 0.45, 0.35 (recall 1.00 on two seeds, at firing rates 0.71 and
# 1.00). Every run ends at the loss of a model without cross-word memory (0.39-0.40, the
# 0.40 of the intent above): with nothing to carry from one word to the next, no firing
# pattern is worth more than another.
#
# A deterministic rule (`p_rule=1`) on the no-top-down toy is the one case found where the
# straight-through view agrees with the loss at the ends: measured with `OMP_NUM_THREADS=1
# python tools/boundary_oracle.py --design no-top-down --p-rule 1 --seeds 10 11` (319 s), the
# ends, one step early, one step late, every step and never reach 0.043 / 0.040, 0.107 /
# 0.058, 0.047 / 0.050, 0.036 / 0.035 and 0.229 / 0.236, and $\partial L/\partial z \cdot TB$ at
# the ends is -0.053 and -0.176 (A, B; seed 10), -0.054 and -0.044 (seed 11), the most negative
# of each word's positions (the others -0.030 to +0.028). But it is small against the firing
# cost, and the indicators trained there (`--no-top-down --readout-hidden 0 --p-rule 1`) still
# freeze on a pattern within a few hundred updates: cost 0.02, F1 0.39, 0.54, 0.00 (silent); cost
# 0.01, 0.38, 0.51, 0.45; with `--z-lr-scale 0.1` and 3,000 updates, 0.31, 0.51, 0.34 (cost
# 0.02) and 0.41, 0.51, 0.44 (cost 0.01), firing on 67-86% of the steps on seeds 10 and 11;
# $z^1$ drawn at random for the first 800 updates, no cost before then, 3,000 updates: 0.37,
# 0.48, 0.34 (cost 0.01) and 0.46, 0.43, 0.32 (cost 0.005).
#
# Where the frozen patterns come from: the initial weights. After a single update (`train(seed,
# updates=1)`, then `firing_by_position`), seed 10 fires at A's first symbol (1.00) and end
# (0.46) and at B's second and third symbols (1.00) and end (0.50); seed 12 at A's second symbol
# (1.00) and B's third (0.97) and end (0.46); seed 11 everywhere. The trained indicators of the
# runs above keep these positions, seed by seed, whatever the toy or recipe (in nearly every
# run that fires at all, seed 10 fires at B's second symbol, in most also at A's first and B's
# third; seed 12 at A's second symbol), and differ mostly in what the firing cost has pruned. Start from no pattern (the
# indicator's weight columns of W1, U1 and U_td1 set to 0, `z_bias=0.5`, so every step fires;
# a scratch change), and cost 0.01 keeps every step firing on all three seeds, with the rule of
# `p_rule=1` and with the default 0.8 (F1 0.45 each, the precision of firing everywhere). So
# within these budgets the straight-through gradient mostly decides how much of the initial
# pattern survives, not where the indicator fires.
#
# ## A third search: a toy where one step off the ends is as bad as no memory
# The oracle's lesson: on the default toy a pattern one step off the ends is nearly as good,
# because what layer 2 misses at the end it hears a step later, or layer 1 hears it top-down.
# Rule "fresh" closes both escapes. Its words (0 2 e) and (1 3 2 e) end in a fresh symbol e,
# uniform over 0..3, and the next word's first symbol is the high bit of
# $(e_{n-1} + e_{n-2}) \bmod 4$ (`p_rule=1`). With $U_{td}$ held at 0 and a linear readout of
# $[h^1; h^2]$, that bit, an XOR-like function of the end just read (in $h^1$) and the end
# before (which only layer 2 can hold), must be formed inside layer 2 by an update that has
# seen the last end: the update at the end step itself. One step early, layer 2 has not seen
# $e_{n-1}$; one step late is too late for the first symbol. Floor $\ln 4 / 3.5 = 0.396$ nats
# per symbol; without cross-word memory 0.594.
#
# The oracle on this toy, measured with `OMP_NUM_THREADS=1 python tools/boundary_oracle.py
# --design no-top-down --rule fresh --p-rule 1 --seeds 10 11` (6 min): the ends 0.441 / 0.488,
# one step early 0.587 / 0.588, one step late 0.587 / 0.587, every step 0.407 / 0.410, never
# 0.587 / 0.588. One step off the ends is worth nothing, 0.10-0.15 nats per symbol worse than
# the ends: the margin the default toy lacked. The straight-through view at the ends of seed
# 10: $-0.617$ (A end) and $-1.339$ (B end), against $-0.114$ to $+0.118$ at the other
# positions (seed 11, whose ends model learned less: $-0.252$ and $+0.002$). At every-step
# firing the view does not single out the ends ($-0.186$ to $+0.160$ on seed 10, $-0.153$ to
# $+0.453$ on seed 11).
#
# Training the indicator there (seeds 10, 11, 12 in that order; `python -m
# hrl_from_scratch.tasks.boundary_toy --first-seed 10 --rule fresh --p-rule 1 --no-top-down
# --readout-hidden 0` with the flags named, or a scratch script calling `train` with the same
# keywords that also printed where $z^1$ fires every 500-2,000 updates; 70-480 s per seed,
# two runs side by side):
# - `--a0 0.02 --z-penalty 0.03 --penalty-start 500 --updates 3000`: F1 0.22, 0.44 (every
#   step), 0.64;
# - the cost ramped to 0.1 or 0.2 over 2,000 updates from update 500 (`--a0 0.02
#   --updates-per-epoch 1000 --penalty-warmup 2000 --updates 6000`, seeds 10 and 11): 0.37,
#   0.00 and 0.00, 0.00 (silent; seed 10 silent at loss 0.455 with cost 0.2: a lone layer 1
#   learned part of the rule);
# - $z^1$ drawn at random for the first 1,500 updates, then cost 0.02 or 0.05: silent on every
#   seed, at the no-memory loss (fed at random, layer 2 never learns the rule);
# - `--lr 0.003 --z-penalty 0.03 --penalty-start 500 --updates-per-epoch 1000 --updates
#   6000` (seeds 10 and 12): by update 1,000 both fire on one pattern and keep it: both ends,
#   both words' first symbols and B's second symbol, 5 of the 7 positions (F1 0.57, 0.69; loss
#   0.409, 0.415, near the floor). Seed 11, whose initial weights fire at every step, is pruned
#   down to the same pattern in the runs below;
# - the same with the cost ramped to 0.15 over 4,000 updates from update 500, 8,000 updates:
#   0.78 (seed 10; its ends thin out to 0.69 and 0.74 at the end, the loss rising from 0.41 to
#   0.58), seed 11 near silence by update 7,000 (not finished); to 0.3: silent on seeds 10 and
#   11; to 0.1 with `--updates-per-epoch 300` (the window closing sooner): 0.07, 0.58; to 0.15
#   with the learning rate decaying to 3e-4 (`--lr-final 0.0003`): 0.59, 0.58;
# - the cost ramped over 6,000 updates while the learning rate decays from 3e-3 to 3e-4,
#   16,000 updates, `--updates-per-epoch 2000` (`--recipe ends`, which is
#   `boundary_toy.ENDS_RECIPE`; 450-480 s per seed; seeds 10 and 12): cost 0.12, seed 10
#   prunes the extra firings down to B's first symbol (0.88) and keeps every end, **F1
#   0.816**; seed 12 loses the ends first (A end 0.70, B end 0.77 at update 8,000, while both
#   first symbols still fire at every step), then everything: F1 0.00 at the no-memory loss
#   0.586. Cost 0.08 (seed 10): F1 0.70.
#
# Why the cost prunes the ends as readily: at the pattern the seeds settle on, the estimator
# barely sees what a firing is worth. Measured with `OMP_NUM_THREADS=1 python
# tools/boundary_oracle.py --switch-off --seeds 10 12` (153 s per seed; the model is trained by
# `train` with the cost-0.03 recipe above, then each class of firings is switched off with
# $z^1$ given), per class: the fraction of its steps that fire, the true change of the loss
# when they are all switched off, the straight-through prediction of that change
# ($-\sum \partial L/\partial z$ over those steps), and the firing cost it would save:
#
# | class (first symbol, position) | seed 10 | seed 12 |
# |---|---|---|
# | (0, 0), A's first symbol | 1.00, +1.714, +0.008, 0.004 | 0.45, +0.676, +0.031, 0.002 |
# | (0, 2), A's end | 1.00, +1.316, **-0.004**, 0.004 | 1.00, +0.967, **-0.001**, 0.004 |
# | (1, 0), B's first symbol | 1.00, +0.971, +0.029, 0.004 | 0.49, +0.459, -0.043, 0.002 |
# | (1, 1), B's second symbol | 1.00, +1.640, +0.030, 0.004 | 0.82, +0.313, -0.007, 0.004 |
# | (1, 3), B's end | 1.00, +1.695, +0.011, 0.004 | 1.00, +1.231, **-0.015**, 0.004 |
#
# Switching any class off costs 0.3-1.7 nats per symbol (layer 2 has learned to rely on every
# update it gets), but the estimator predicts changes 10 to 700 times smaller, of the size of
# the cost saved, and at three of the four ends with the wrong sign: it predicts that the loss
# would *fall* if the ends stopped firing. There the firing cost and the estimator push the same
# way, and the ends go first (seed 12 above). The derivative of the product form at z = 1 is a
# first-order view of a switch between UPDATE and COPY; at a model whose layer 2 depends on
# every update it receives, that view is nearly blind.
#
# So even where the ends beat every other sparse pattern by 0.1 nats per symbol, and the
# estimator's gradient at a model trained on the ends points at them, the indicator trained
# from scratch first settles on a denser pattern, and the firing cost that should prune it back
# to the ends prunes the ends as readily as the rest. On the seeds, measured with
# `OMP_NUM_THREADS=1 python tools/m3lstm_targets.py --recipe ends 0` (and `1`, `2`; 402-413 s
# for the M3LSTM and 167 s for the lone layer 1 per seed, two seeds side by side): seed 0, F1
# 0.212, firing one step before every end (A's second symbol 1.00, B's third 1.00, the ends
# 0.24 and 0.23), loss 0.545 against 0.565 for a lone 3-unit layer 1; seed 1, silent (F1
# 0.000), loss 0.541, worse than the lone layer 1's 0.469, which learned the rule by itself;
# seed 2, silent, 0.587 for both (no cross-word memory learned). Median 0.000, below the
# default recipe's 0.200, which therefore stays the recipe the target is measured with.
#
# The recipe's run on design seed 10, its best (shortened under HRL_FAST), and where its $z^1$
# fires; it shows what the indicator does when it works, not what it usually does:

# %%
ends_kw = dict(boundary_toy.ENDS_RECIPE)
if FAST:
    ends_kw.update(updates=40, batch=16, T=20)
start = time.perf_counter()
m, head, hist = boundary_toy.train(seed=10, progress=False, **ends_kw)
toy = {k: ends_kw[k] for k in ("rule", "p_rule")}  # evaluate on the recipe's toy
p, r, f1, loss = boundary_toy.evaluate(m, head, hist["slope"], **toy)
print(f"ENDS_RECIPE, seed 10: precision {p:.3f} recall {r:.3f} F1 {f1:.3f}  eval loss "
      f"{loss:.3f}  ({time.perf_counter() - start:.0f} s)")
where = boundary_toy.firing_by_position(m, hist["slope"], **toy)
print("z^1 fires at (first symbol, position): "
      + ", ".join(f"{k} {v:.2f}" for k, v in where.items()) + "   (ends: (0, 2), (1, 3))")
data = boundary_toy.make_batch(np.random.default_rng(7), 1, 40, **toy)
o, _ = m.forward(data.x, slope=hist["slope"])
fig, ax = plt.subplots(figsize=(11, 2.5))
ax.step(range(40), o.z[0][:, 0, 0], where="mid", label="z^1")
for t in np.flatnonzero(data.ends[:, 0]):
    ax.axvline(t, color="k", ls=":", lw=1)
ax.set_xticks(range(40), data.x[:, 0].argmax(-1)); ax.set_xlabel("input symbol")
ax.set_ylim(-0.05, 1.05); ax.set_title("rule fresh, ENDS_RECIPE (dotted: true word ends)")
ax.legend(loc="upper right")
plt.show()

# %% [markdown]
# ## Exercises
# 1. Train the toy with `top_indicator=True` (layer 2 gets an indicator, which can only make it
#    flush). What does a flush of layer 2 do to the word history it holds?
# 2. Train with `z_penalty=0`. Where does $z^1$ fire now, and why is that as good for the loss?
# 3. Train with the rule "iid" (words independent). Does $z^1$ still find the ends? Why would
#    a model that fires never do just as well there?
# 4. Train with `readout="h1"` (the readout sees layer 2 only top-down, one step after $z^1$
#    fires). Why does firing one step before the end then serve the next word's first symbol?
# 5. Replace straight-through by the plain identity (no a/2 factor, no window) and compare.
# 6. Derive $\partial m_t / \partial z_{t-1}$ from the product form and find it in
#    `layer_step_backward`.

# %% [markdown]
# ### Write it yourself: the straight-through backward of the indicator
# **Task.** The indicator is $\tilde z = \mathrm{hard\_sigm}(s_z; a) = \max(0, \min(1, (a s_z + 1)/2))$
# and, with discrete gating, $z = 1[\tilde z > 0.5]$. Straight-through passes the gradient through
# the step as the identity and then applies the hard sigmoid's derivative:
# $\frac{\partial L}{\partial s_z} = \frac{\partial L}{\partial z} \cdot \frac{a}{2}$ inside the
# window $|s_z| < 1/a$, and $0$ outside.
#
# **Signature and shapes.** `my_straight_through_backward(dz, s_z, slope) -> ds_z`: `dz` and `s_z` of
# one shape (`(B, 1)` in the M3LSTM), `slope` the float $a > 0$; `ds_z` has the shape of `s_z`.

# %%
from hrl_from_scratch.exercises import check_cell_update, check_straight_through_backward


def my_straight_through_backward(dz, s_z, slope):
    """dL/ds_z = dL/dz * a/2 inside |s_z| < 1/a, 0 outside."""
    raise NotImplementedError("write my_straight_through_backward")


check_straight_through_backward(my_straight_through_backward)

# %% [markdown]
# **Solution.** `hrl_from_scratch.rnn.slope.straight_through_backward` (with
# `core.functional.hard_sigmoid_deriv`).
#
# ### Write it yourself: the product-form cell update
# **Task.** Eq. (7) as one product. With the selectors $z_F = z^l_{t-1}$,
# $z_U = (1 - z^l_{t-1}) z^{l-1}_t$, $z_C = (1 - z^l_{t-1})(1 - z^{l-1}_t)$ (FLUSH, UPDATE, COPY;
# they sum to 1),
# $m_t = z_F\, (i \odot g) + z_U\, (f \odot m_{t-1} + i \odot g) + z_C\, m_{t-1}$.
# For binary $z$ this is Eq. (7) case by case; for soft $z$ it blends the cases and stays
# differentiable in $z$. (Eq. (8) does the same for $h$: $h_t = (1 - z_C)\, o \odot \tanh(m_t) + z_C\, h_{t-1}$.)
#
# **Signature and shapes.** `my_cell_update(f, i, g, m_prev, zF, zU, zC) -> m`: `f, i, g, m_prev`
# `(B, H)`; `zF, zU, zC` `(B, 1)`, broadcast over the `H` cells; `m` `(B, H)`.

# %%
def my_cell_update(f, i, g, m_prev, zF, zU, zC):
    """Eq. (7): m = zF (i g) + zU (f m_prev + i g) + zC m_prev."""
    raise NotImplementedError("write my_cell_update")


check_cell_update(my_cell_update)

# %% [markdown]
# **Solution.** `hrl_from_scratch.rnn.m3lstm_step.cell_update`; `m3lstm_step.selectors` makes
# $z_F, z_U, z_C$ and `layer_step_forward` composes Eqs. (10), (9), (7) and (8) into the step of
# Eq. (6).
