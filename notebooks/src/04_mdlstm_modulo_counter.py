# %% [markdown]
# # 04 The multidimensional multidirectional LSTM and the modulo counter
#
# **Background.** A multidimensional LSTM (Graves, Fernandez & Schmidhuber 2007; Sec. 3.3.1,
# Fig. 7) replaces the time axis by a grid: the cell at $(r, c)$ reads its input and the states
# of the neighbours that precede it in a sweep from one corner. One sweep sees only one
# quadrant, so the multidirectional layer (Figs. 9, 10) runs four sublayers, one from each
# corner, each with its own weights, and sums their outputs. Sec. 3.3.2 tests it on a modulo
# counter with a 4 x 4 grid: for each input number the network predicts the next one, including
# the rollover. Here the grid is also recurrent in time: at every input step all four sublayers
# sweep the grid, each cell also reading its own state from the previous step.
#
# **Key equations** (the *averaged-forget* cell, `rnn/mdlstm_cell.py`): with one forget gate per
# incoming dimension $k$ (up, left, time) and $N(r, c)$ the number of predecessors that exist,
#
# $s = x W + \sum_k h_k U_k + b$, $f_k = \sigma(s_{f_k})$, $i = \sigma(s_i)$, $o = \sigma(s_o)$,
# $g = \tanh(s_g)$,
# $m = i g + \frac{1}{N} \sum_k f_k m_k$, $h = o \tanh(m)$.
#
# Graves' cell has no $1/N$: with forget gates near 1 the sum $\sum_k f_k$ approaches 2 or 3
# and the cell grows geometrically along the diagonals. Averaging keeps the total weight on the
# past at most 1 (a cell with one predecessor is exactly the 1-D LSTM), so each $f_k$ can start
# at the usual forget bias of 1.
#
# Cells on one anti-diagonal $r + c = k$ are independent, so a sweep is $R + C - 1$ vectorised
# steps, and flipping each sublayer's grid to start at $(0, 0)$ lets all four run in one call.

# %%
import os

import matplotlib.pyplot as plt
import numpy as np

from hrl_from_scratch.core.functional import softmax
from hrl_from_scratch.core.gradcheck import TOL_BPTT, check_module, randomize_params
from hrl_from_scratch.rnn import MDLSTM2D, sweep_reference
from hrl_from_scratch.rnn.mdlstm import DIRECTIONS, anti_diagonals, flip
from hrl_from_scratch.tasks.modulo_counter import (
    counter_batch,
    evaluate,
    target_settings,
    train_counter,
)

FAST = bool(os.environ.get("HRL_FAST"))
print("fast mode" if FAST else "full run")

# %% [markdown]
# ## The sweep order (Figs. 9 and 10)
# Each panel is one sublayer. The number in a cell is the vectorised step at which it is
# computed (its anti-diagonal in that sublayer's sweep); arrows show which neighbours it reads.

# %%
R = C = 4
fig, axes = plt.subplots(1, 4, figsize=(14, 3.6))
for ax, name in zip(axes, DIRECTIONS):
    step = np.zeros((R, C), int)
    for k, (rs, cs) in enumerate(anti_diagonals(R, C)):
        step[rs, cs] = k
    step = flip(step, name, 0, 1)  # back to this sublayer's original orientation
    ax.imshow(step, cmap="viridis", alpha=0.6)
    dr = 1 if DIRECTIONS[name][0] else -1
    dc = 1 if DIRECTIONS[name][1] else -1
    for r in range(R):
        for c in range(C):
            ax.text(c, r, str(step[r, c]), ha="center", va="center", fontsize=12)
            for pr, pc in ((r + dr, c), (r, c + dc)):
                if 0 <= pr < R and 0 <= pc < C:
                    ax.annotate("", xy=(c, r), xytext=(pc, pr),
                                arrowprops={"arrowstyle": "->", "color": "k", "shrinkA": 9, "shrinkB": 9})
    ax.set_title(f"sublayer '{name}'"); ax.set_xticks([]); ax.set_yticks([])
fig.suptitle("sweep order of the four directional sublayers (step = anti-diagonal)"); plt.show()

# %% [markdown]
# ## Checks: exact agreement with the loop reference, and gradients
# `sweep_reference` is the plain double loop over rows and columns, one sublayer at a time. The
# vectorised sweep must give the same bits. Then the gradient of a whole four-direction sweep
# on a non-square 3 x 4 grid is checked by central differences.

# %%
rng = np.random.default_rng(0)
layer = randomize_params(MDLSTM2D(3, 2, (3, 4), rng), rng)
xg = rng.normal(size=(2, 3, 4, 3))
(y, state), _ = layer.forward(xg)
y_ref, state_ref = sweep_reference(layer, xg)
assert np.array_equal(y, y_ref) and np.array_equal(state.m, state_ref.m)
rows = check_module("sweep 3x4", layer, (xg,), TOL_BPTT, rng, eps=1e-5)
for r in rows:
    print(f"{r.name:10s} {r.max_rel_error:.1e}")
assert all(r.passed for r in rows)

# %% [markdown]
# ## Training both counters
# A 4 x 4 grid, four sublayers, and a linear readout of the summed grid gives K logits per step
# (`tasks.modulo_counter`). Adam with clipping at global norm 1; each stage of training runs
# until its validation sequences are counted perfectly. The score is on 1,000 fresh sequences
# of length 4K: every literal sequence holds four rollovers, and the memory sequences hold a
# rollover wherever the count wraps.
#
# * literal variant: input the one-hot current number, target the next number; 2 units per
#   cell, sequences of length 4K from the start;
# * memory variant: input only a random tick bit, target the running count mod K; 4 units per
#   cell, and a curriculum over the sequence length: K, 2K, then 4K (at most 400 updates each),
#   then two annealing stages at 4K with smaller learning rates.
#
# `target_settings(variant, K)` holds these settings. With HRL_FAST=1 the counters count to
# K = 4 and the memory variant gets only 60 updates.
#
# Measured for K = 8 with `OMP_NUM_THREADS=1 python tools/lstm_targets.py` (seed 0, on the
# shared 2-core machine while it was nearly idle, load average 1 to 2): the literal counter
# needed 40 updates, 6.8 s, and counted all 32,000 held-out steps right, its 4,000 rollovers
# included; the memory counter needed 1,700 updates, 233 s, and also counted all 32,000
# held-out steps right, its 1,569 rollovers included. Earlier runs (`--only literal`,
# `--only memory`) at a load average of 7 to 10 took 38 s and 576 s of wall time (7.6 s and
# 252 s of CPU time), with the same updates and results.
# With smaller validation sets (200 or 500 sequences) the memory counter stopped a little
# early and missed between 1 and 11 of the 32,000 held-out steps.

# %%
K = 4 if FAST else 8
runs = {}
for variant in ("literal", "memory"):
    cfg = target_settings(variant, K)
    if FAST and variant == "memory":
        cfg.update(steps=60, n_val=100)
    model, hist, timing = train_counter(variant, K, seed=0, progress=False, **cfg)
    test = counter_batch(np.random.default_rng(30_000), 1000, K, variant=variant)
    res = evaluate(model, test[0], test[1], test[3])
    runs[variant] = {"model": model, "hist": hist, "timing": timing, "test": test, "res": res}
    print(f"{variant}: {len(hist['step'])} updates in {timing['wall']:.1f} s; held-out accuracy "
          f"{res['accuracy']:.4f}, at the {res['n_rollovers']} rollovers "
          f"{res['rollover_accuracy']:.4f}")

# %% [markdown]
# ## Checks
# The literal counter is exact on all 1,000 held-out sequences, rollovers included. So is the
# memory counter after a full run; with HRL_FAST=1 it only gets a short start, and the check
# is that it beats always guessing the most frequent target.

# %%
assert runs["literal"]["res"]["accuracy"] == 1.0
assert runs["literal"]["res"]["rollover_accuracy"] == 1.0
if FAST:
    targets = runs["memory"]["test"][1]
    majority = np.bincount(targets.ravel()).max() / targets.size
    assert runs["memory"]["res"]["accuracy"] > majority
else:
    assert runs["memory"]["res"]["accuracy"] == 1.0
    assert runs["memory"]["res"]["rollover_accuracy"] == 1.0

# %% [markdown]
# ## Results: the activations while counting (Fig. 14)
# Columns are input steps. Bottom: the one-hot input. Middle: the four sublayers' 4 x 4 grids
# (first hidden unit of each cell) at the end of each step's sweep, before they are summed.
# Top: the predicted distribution over the next number.

# %%
def activation_figure(run, variant, n_steps=2 * K):
    model = run["model"]
    x, targets = run["test"][0][:n_steps, :1], run["test"][1][:n_steps, :1]
    logits, _ = model.forward(x)  # (this also points the sublayers at the trained weights)
    (_, _), cache = model.layers["rnn"].forward(x, return_states=True)
    grids = np.stack([s.h[:, 0, :, :, 0] for s in cache[3]])  # (T, n_dir, R, C)
    probs = softmax(logits[:, 0], axis=-1)
    gap = np.full((R, 1), np.nan)
    fig, ax = plt.subplots(6, 1, figsize=(13, 8), gridspec_kw={"hspace": 0.5})
    ax[0].imshow(probs.T, aspect="auto", cmap="magma", origin="lower")
    ax[0].plot(range(n_steps), targets[:, 0], "c.", label="target")
    what = "next number" if variant == "literal" else f"count mod {K}"
    ax[0].set_title(f"output: predicted {what} (dots: target)")
    for d, name in enumerate(DIRECTIONS):
        img = np.concatenate([np.concatenate([grids[t, d], gap], axis=1) for t in range(n_steps)],
                             axis=1)
        ax[1 + d].imshow(img, cmap="coolwarm", vmin=-1, vmax=1, aspect="auto")
        ax[1 + d].set_title(f"sublayer '{name}' (4 x 4 grid per step)", fontsize=9)
    inp = x[:, 0].T
    ax[5].imshow(inp, aspect="auto", cmap="Greys", origin="lower")
    ax[5].set_title("input: " + ("one-hot current number" if variant == "literal" else "tick bit"))
    for a in ax:
        a.set_xticks([]); a.set_yticks([])
    fig.suptitle(f"{variant} modulo counter, K = {K}"); plt.show()


for variant, run in runs.items():
    activation_figure(run, variant)

# %% [markdown]
# ## Results: the learning curve (Fig. 15)

# %%
fig, ax = plt.subplots(1, 2, figsize=(12, 3.6))
for variant, run in runs.items():
    h = run["hist"]
    line, = ax[0].semilogy(h["step"], h["loss"], label=variant, alpha=0.8)
    ax[1].plot(h["eval_step"], 1.0 - np.array(h["eval"]), "o-", label=variant, ms=3)
    for start, length in zip(h["stage_start"][1:], h["lengths"][1:]):
        for a in ax:
            a.axvline(start, color=line.get_color(), ls=":", lw=1)
        ax[1].text(start, 0.5, f" T={length}", color=line.get_color(), fontsize=8)
ax[0].set_xlabel("update"); ax[0].set_ylabel("training cross-entropy"); ax[0].legend()
ax[1].set_xlabel("update"); ax[1].set_ylabel("validation error rate (per step)"); ax[1].legend()
ax[1].set_title("dotted: the curriculum moves to longer sequences", fontsize=9)
fig.suptitle("training error over iterations"); plt.show()

# %% [markdown]
# ## Exercises
# 1. Replace the averaged forget sum by Graves' plain sum (drop `inv_n` in `mdlstm_cell.py`) and
#    look at `state.m` after one sweep of an 8 x 8 grid with forget biases of 1.
# 2. Train the literal counter with only one sublayer (`directions=("tl",)`). Does it still
#    learn? Why might it, for this task, and why would an image task need all four?
# 3. Make the memory variant harder with `p_tick=0.9` or K = 12. What breaks first?

# %% [markdown]
# ### Write it yourself: one MDLSTM direction's cell step backward
# **Task.** Each directional sublayer runs the averaged-forget cell at every grid position: one
# forget gate per incoming dimension $k$ (`up`, `left`, and `time` when the grid is recurrent in
# time), $N$ predecessors, $s = x W + \sum_k h_k U_k + b$ sliced into $f_k \mid i \mid o \mid g$, and
# $m = i \odot g + \frac{1}{N} \sum_k f_k \odot m_k$, $h = o \odot \tanh(m)$.
# Given $dh$ and $dm_{in}$ (from the cells that read this one), return
#
# - $dm = dm_{in} + dh \odot o \odot (1 - \tanh^2 m)$
# - $ds_o = dh \odot \tanh(m) \odot o(1-o)$, $ds_i = dm \odot g \odot i(1-i)$, $ds_g = dm \odot i \odot (1-g^2)$,
#   $ds_{f_k} = dm \odot \frac{1}{N} m_k \odot f_k(1-f_k)$
# - $dm_k = dm \odot \frac{1}{N} f_k$, $dh_k = ds\, U_k^\top$, $dx = ds\, W^\top$
# - $dW = x^\top ds$, $dU_k = h_k^\top ds$, $db = \sum_{rows} ds$
#
# **Signature and shapes.** `my_mdlstm_step_backward(cell, dstate, cache) -> (dx, dpreds, grads)`,
# the method `MDLSTMCell.step_backward(self, dstate, cache)` for a cell of one direction. Arrays
# carry a leading direction axis of size 1; `M` rows are batch x cells; `G = (len(cell.dims) + 3) H`.
# `cell.params`: `W` `(1, D, G)`, `U_<dim>` `(1, H, G)`, `b` `(1, G)`; `cell.gate_slice("f_up")` gives
# a gate's columns. `dstate = LSTMState(dh, dm_in)`, each `(1, M, H)`;
# `cache = (x, (preds, inv_n, f, i, o, g, tanh_m))`: `x` `(1, M, D)`, `preds` a dict
# `{dim: LSTMState(h_k, m_k)}`, `inv_n` `(M, 1)`, `f` a dict `{dim: f_k}`, the rest `(1, M, H)`.
# Return `dx` `(1, M, D)`, `{dim: LSTMState(dh_k, dm_k)}` and `{"W", "U_<dim>", "b"}`. Transpose
# stacks with `np.swapaxes(a, -1, -2)` (`a.T` reverses all three axes).

# %%
from hrl_from_scratch.exercises import check_mdlstm_direction_backward
from hrl_from_scratch.rnn.lstm import LSTMState  # noqa: F401  (for your dpreds)


def my_mdlstm_step_backward(cell, dstate, cache):
    """(LSTMState(dh, dm_in), cache) -> (dx, {dim: LSTMState(dh_k, dm_k)}, grads)."""
    raise NotImplementedError("write my_mdlstm_step_backward")


check_mdlstm_direction_backward(my_mdlstm_step_backward)

# %% [markdown]
# **Solution.** `hrl_from_scratch.rnn.mdlstm_cell.MDLSTMCell.step_backward`, which calls
# `recurrent_step_backward` for everything but $W$, $b$ and $dx$. `MDLSTM2D.backward` runs the
# same step over the anti-diagonals of the sweep in reverse.
