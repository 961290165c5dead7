# %% [markdown]
# # 04 The multidimensional multidirectional LSTM and the modulo counter
#
# **Running time**, the notebook kernel's CPU time on a 2-core machine
# (`python tools/time_lessons.py 04`): full mode (without `HRL_FAST`) about 85 s with the default
# threading and with one thread (`OMP_NUM_THREADS=1`); fast mode (`HRL_FAST=1`) about 10 s and about
# 7 s respectively. The library runs its training on one BLAS thread whatever the threading
# (`HRL_THREADS=N` asks for more). On an idle machine the wall-clock time is about the CPU time.
# Fast mode loads the two counters from the shipped checkpoints `modulo_counter` and
# `modulo_counter_memory` (made by the same training) instead of training them. Every number below
# is printed by the run in front of you.
#
# **Background.** A multidimensional LSTM (Graves, Fernandez & Schmidhuber 2007; Sec. 3.3.1,
# Fig. 7) replaces the time axis by a grid: the cell at $(r, c)$ reads its input and the states
# of the neighbours that precede it in a sweep from one corner. One sweep sees only one
# quadrant, so the multidirectional layer (Figs. 9, 10) runs four sublayers, one from each
# corner, each with its own weights, and sums their outputs. Sec. 3.3.2 tests it on a modulo
# counter whose sublayers have "4 by 4 nodes": for each input number the network predicts the
# next one, including the rollover. A node here is one LSTM cell with a single unit. Here the grid is also recurrent in time: at every input step all four sublayers
# sweep the grid, each cell also reading its own state from the previous step.

# %% [markdown]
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

import numpy as np
from IPython.display import display

from hrl_from_scratch.core.gradcheck import TOL_BPTT, check_module, randomize_params
from hrl_from_scratch.fast import FastMDLSTM2D
from hrl_from_scratch.rnn import MDLSTM2D
from hrl_from_scratch.rnn.mdlstm_cell import MDLSTMCell
from hrl_from_scratch.tasks.modulo_counter import (
    counter_batch,
    evaluate,
    target_settings,
    train_counter,
)
from hrl_from_scratch.viz.findings import Findings
from hrl_from_scratch.viz.mdlstm_figures import (
    counter_activations,
    plot_counter_activations,
    plot_counter_learning,
    plot_sweep_order,
)
from hrl_from_scratch.viz.source import show_source
from hrl_from_scratch.viz.style import show_figures_inline

show_figures_inline()
FAST = bool(os.environ.get("HRL_FAST"))
print("fast mode (HRL_FAST=1): the trained counters are loaded" if FAST else "full run")

# %% [markdown]
# ## The code that implements them
# One step of the averaged-forget cell, for all four sublayers at once (every parameter has a
# leading direction axis). `s_in` is $xW + b$; the recurrent terms $\sum_k h_k U_k$ are added
# here, then the gates, $m = i g + \frac{1}{N}\sum_k f_k m_k$ (`inv_n` is $1/N$) and
# $h = o \tanh(m)$.

# %%
show_source(MDLSTMCell.recurrent_step_forward)

# %% [markdown]
# Its backward step, derived as for the LSTM of lesson 03 (products entry by entry,
# $\delta u = \partial L/\partial u$). Two gradients arrive: $\delta h$, and $\delta m_{in}$ from
# the cells that read this one.
#
# 1. $h = o \tanh m$: $\delta s_o = \delta h \tanh(m)\, o(1-o)$, and $m$ gets
#    $\delta m = \delta m_{in} + \delta h\, o (1 - \tanh^2 m)$ (this cell has no peepholes).
# 2. $m = i g + \frac{1}{N} \sum_k f_k m_k$: $\delta s_i = \delta m\, g\, i(1-i)$,
#    $\delta s_g = \delta m\, i (1 - g^2)$, and for every dimension $k$ (up, left and, here,
#    time) its own forget gate, $\delta s_{f_k} = \delta m \frac{1}{N} m_k f_k (1 - f_k)$.
# 3. Predecessor $k$ reaches $m$ through $\frac{1}{N} f_k m_k$ and $s$ through $h_k U_k$:
#    $\delta m_k = \delta m \frac{1}{N} f_k$ and $\delta h_k = \delta s\, U_k^\top$, with
#    $\delta s$ the slices $\delta s_{f_k} \mid \delta s_i \mid \delta s_o \mid \delta s_g$ in the
#    cell's column order.
# 4. $s = x W + \sum_k h_k U_k + b$: $\delta x = \delta s\, W^\top$,
#    $\partial L/\partial W = x^\top \delta s$, $\partial L/\partial U_k = h_k^\top \delta s$,
#    $\partial L/\partial b = \sum_{rows} \delta s$.
#
# The $1/N$ appears twice, in $\delta s_{f_k}$ and in $\delta m_k$. A predecessor that does not
# exist (off the grid) passes nothing back. You write this step in the exercise at the end.

# %% [markdown]
# The sweep as a reader would write it, `MDLSTM2D.forward`: for each sublayer, visit the cells
# row by row from its corner, each reading the neighbours it has already computed. Its backward
# visits the same cells in reverse. Training uses the twin `FastMDLSTM2D` (`fast/mdlstm.py`),
# which computes the same thing one anti-diagonal at a time; this loop is the reference it is
# tested against.

# %%
show_source(MDLSTM2D.forward)

# %% [markdown]
# ## Checks: exact agreement with the loop reference, and gradients
# The vectorised sweep must give the same bits as the loop. Then the gradient of a whole
# four-direction sweep on a non-square 3 x 4 grid is checked by central differences.

# %%
rng = np.random.default_rng(0)
layer = randomize_params(MDLSTM2D(3, 2, (3, 4), rng), rng)
fast_layer = FastMDLSTM2D(3, 2, (3, 4), np.random.default_rng(1))   # weights copied below
fast_layer.params = {k: v.copy() for k, v in layer.params.items()}
xg = rng.normal(size=(2, 3, 4, 3))
(y, state), _ = fast_layer.forward(xg)
(y_ref, state_ref), _ = layer.forward(xg)
assert np.array_equal(y, y_ref) and np.array_equal(state.m, state_ref.m)
rows = check_module("sweep 3x4", layer, (xg,), TOL_BPTT, rng, eps=1e-5)
for r in rows:
    print(f"{r.name:10s} {r.max_rel_error:.1e}")
assert all(r.passed for r in rows)
sweep_rows = rows

# %% [markdown]
# ## The two counters
# A 4 x 4 grid, four sublayers, and a linear readout of the summed grid gives K = 8 logits per
# step (`tasks.modulo_counter`). Adam with clipping at global norm 1; each stage of training runs
# until its validation sequences are counted perfectly. The score is on 1,000 fresh sequences
# of length 4K = 32: every literal sequence holds four rollovers, and the memory sequences hold
# a rollover wherever the count wraps.
#
# * literal variant (the text's): input the one-hot current number, target the next number;
#   1 unit per cell, sequences of length 4K from the start;
# * memory variant (not in the text): input only a random tick bit, target the running count
#   mod K, so the network must keep the count itself; 4 units per cell (with 1 unit it counted
#   only 0.708 of the held-out steps, `tasks/modulo_counter.py` records the run), and a
#   curriculum over the sequence length: K, 2K, then 4K (at most 600 updates each), then two
#   annealing stages at 4K with smaller learning rates.
#
# `target_settings(variant, K)` holds these settings; the full run trains with them, the fast
# mode loads the models that the same settings produced.

# %%
K = 8
CHECKPOINTS = {"literal": "modulo_counter", "memory": "modulo_counter_memory"}
runs = {}
for variant in ("literal", "memory"):
    if FAST:
        from hrl_from_scratch.pretrained import load
        pre = load(CHECKPOINTS[variant])
        assert pre.info["K"] == K and pre.info["variant"] == variant
        model, hist = pre.model, pre.history
        how = (f"loaded '{CHECKPOINTS[variant]}' (made by `{pre.info['command']}`: "
               f"{pre.info['updates']} updates)")
        updates, cpu = pre.info["updates"], pre.info["cpu_seconds"]
    else:
        model, hist, timing = train_counter(variant, K, seed=0, progress=False,
                                            **target_settings(variant, K))
        how = f"trained here in {len(hist['step'])} updates, {timing['wall']:.1f} s"
        updates, cpu = len(hist["step"]), timing["cpu"]
    test = counter_batch(np.random.default_rng(30_000), 1000, K, variant=variant)
    res = evaluate(model, test[0], test[1], test[3])
    runs[variant] = {"model": model, "hist": hist, "test": test, "res": res,
                     "updates": updates, "cpu": cpu}
    print(f"{variant}: {how}; held-out accuracy {res['accuracy']:.4f} of {res['n_steps']:,} "
          f"steps, at the {res['n_rollovers']:,} rollovers {res['rollover_accuracy']:.4f}")

# %% [markdown]
# ## Checks
# Both counters are exact on all 1,000 held-out sequences, rollovers included.

# %%
for variant, run in runs.items():
    assert run["res"]["accuracy"] == 1.0, variant
    assert run["res"]["rollover_accuracy"] == 1.0, variant

# %% [markdown]
# ## Results
# The sweep order (Figs. 9 and 10). Each panel is one sublayer; the number in a cell is the
# vectorised step at which it is computed (its anti-diagonal in that sublayer's sweep), and the
# arrows show which neighbours it reads.

# %%
plot_sweep_order(4, 4)

# %% [markdown]
# The activations while counting (Fig. 14), over two cycles of the count. Columns are input
# steps. Top: the predicted distribution over the next number, with the target as dots.
# Middle: the four sublayers' 4 x 4 grids of cell outputs $h$ at the end of each
# step's sweep, before they are summed (the literal counter's cells have one unit each; the
# memory counter's four, of which the first is drawn). Bottom: the input.

# %%
for variant, run in runs.items():
    x, targets = run["test"][0][:2 * K, :1], run["test"][1][:2 * K, 0]
    probs, grids = counter_activations(run["model"], x)
    literal = variant == "literal"
    display(plot_counter_activations(
        probs, grids, x[:, 0], targets, title=f"The {variant} modulo counter, K = {K} (Fig. 14)",
        output_label="output: predicted " + ("next number" if literal else f"count mod {K}"),
        input_label="input: " + ("one-hot current number" if literal else "tick bit")))

# %% [markdown]
# The learning curve (Fig. 15), from the training histories:

# %%
plot_counter_learning({variant: run["hist"] for variant, run in runs.items()})

# %% [markdown]
# ## What we found

# %%
found = Findings("Measured by this run, K = 8, on the shipped counters `modulo_counter` and "
                 "`modulo_counter_memory` (made by the full run's training, seed 0)" if FAST
                 else "Measured by this run, K = 8, on the counters it trained (seed 0)")
where = "when exported" if FAST else "here"
for variant, what in (("literal", "at the text's 4 x 4 one-unit cells per sublayer"),
                      ("memory", "through its curriculum")):
    run, res = runs[variant], runs[variant]["res"]
    found.claim(
        f"The {variant} counter, {what}, needed {run['updates']:,} updates ({run['cpu']:.1f} s "
        f"of CPU time {where}) and counts {res['accuracy']:.1%} of the {res['n_steps']:,} "
        f"held-out steps right, {res['rollover_accuracy']:.1%} of its "
        f"{res['n_rollovers']:,} rollovers.",
        {"accuracy": (res["accuracy"], "==", 1.0),
         "rollover accuracy": (res["rollover_accuracy"], "==", 1.0)},
        otherwise=f"The {variant} counter is not exact in this run")
worst_sweep = max(r.max_rel_error for r in sweep_rows)
found.claim(
    f"The vectorised sweep gives exactly the loop's bits, and the loop's gradient agrees with "
    f"central differences to {worst_sweep:.0e} on a 3 x 4 grid, inside 1e-5.",
    {"largest relative error": (worst_sweep, "<", TOL_BPTT)},
    otherwise="The sweep's gradient check fails")
found.show()

# %% [markdown]
# ## Exercises
# 1. Replace the averaged forget sum by Graves' plain sum (drop `inv_n` in `mdlstm_cell.py`) and
#    look at `state.m` after one sweep of an 8 x 8 grid with forget biases of 1.
# 2. Train the literal counter with only one sublayer (`train_counter("literal",
#    **target_settings("literal"), directions=("tl",))`). Does it still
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
# ### Solution
# Try the exercise first. The library's answer is `MDLSTMCell.step_backward`. It calls
# `recurrent_step_backward` for everything but $W$, $b$ and $dx$. `MDLSTM2D.backward` runs the
# same step over the cells of the sweep in reverse. Open both below.

# %%
from hrl_from_scratch.viz.source import show_solution

show_solution("mdlstm_step_backward")
