# %% [markdown]
# # 03 LSTM and backpropagation through time
#
# **Running time**, the notebook kernel's CPU time on a 2-core machine
# (`python tools/time_lessons.py 03`): full mode (without `HRL_FAST`) about 12 s with the default
# threading and about 10 s with one thread (`OMP_NUM_THREADS=1`); fast mode (`HRL_FAST=1`) about 8 s
# and about 7 s respectively. The library runs its training on one BLAS thread whatever the
# threading (`HRL_THREADS=N` asks for more). On an idle machine the wall-clock time is about the CPU
# time. Fast mode gives the RNN 400 updates instead of 1,500, still more than twice what the LSTM
# needs. Every number below is printed by the run in front of you.
#
# **Background.** A recurrent network reuses one set of weights at every step of a sequence.
# Training it by gradient descent means backpropagating through the unrolled computation
# (BPTT). For the plain tanh RNN the gradient that reaches step $t - k$ from step $t$ is a
# product of $k$ Jacobians $\mathrm{diag}(1 - h^2)\, U^\top$, which shrinks (or explodes)
# geometrically in $k$: the network cannot learn dependencies that span many steps. The LSTM
# (Hochreiter & Schmidhuber 1997; Sec. 3.3.1, Fig. 5 of the dissertation) adds a cell $m$ whose
# update is additive and gated, so the gradient along the cell path is multiplied only by forget
# gates, which can stay near 1.

# %% [markdown]
# **Key equations** (gate order f, i, o, g as in Eq. (9); rows are batch entries, so the text's
# $U h$ is `h @ U`):
#
# $s = x_t W + h_{t-1} U + b$, split into $s_f, s_i, s_o, s_g$;
# $f = \sigma(s_f + p_f m_{t-1})$, $i = \sigma(s_i + p_i m_{t-1})$, $g = \tanh(s_g)$,
# $m_t = f m_{t-1} + i g$, $o = \sigma(s_o + p_o m_t)$, $h_t = o \tanh(m_t)$
# (the peepholes $p$ are optional and diagonal; the forget bias starts at 1).
#
# The backward step is derived below, term by term, from the step's computational graph; BPTT
# then sums each parameter's gradient over the steps, $\partial L / \partial W = \sum_t
# x_t^\top \delta s_t$ (likewise $U$, $b$ and the peepholes).

# %%
import os

import numpy as np

from hrl_from_scratch.core.gradcheck import TOL_BPTT, TOL_STEP, check_module, randomize_params
from hrl_from_scratch.rnn import LSTM, RNN, LSTMCell, LSTMState, gate_slice
from hrl_from_scratch.rnn.sequence import SequenceLayer
from hrl_from_scratch.rnn.train import accuracy
from hrl_from_scratch.tasks.delayed_recall import delayed_recall_batch, train_recall
from hrl_from_scratch.viz.findings import Findings
from hrl_from_scratch.viz.lstm_figures import plot_gradient_reach, plot_recall_curves
from hrl_from_scratch.viz.source import show_source
from hrl_from_scratch.viz.style import show_figures_inline

show_figures_inline()
FAST = bool(os.environ.get("HRL_FAST"))
RNN_UPDATES = 400 if FAST else 1500
print(f"fast mode (HRL_FAST=1): the RNN trains for {RNN_UPDATES} updates" if FAST else "full run")

# %% [markdown]
# ## The code that implements them
# The forward step, line for line the equations above: one matrix product for all four gates,
# then the slices named by `gate_slice`, the cell update $m_t = f m_{t-1} + i g$ and the output.
# The cache holds everything the backward step needs; the cell itself holds no activations.

# %%
show_source(LSTMCell.step_forward)

# %% [markdown]
# ## The backward step, derived from the graph
# Draw the forward step as a graph: a box for every value it computes, an arrow for every use
# of a value. Backward runs the arrows in reverse. Write $\delta u = \partial L / \partial u$.
# A value's $\delta$ is the sum, over the arrows leaving it, of the $\delta$ at the arrow's end
# times the arrow's local derivative (the labels). So every arrow gives one term, and a value
# with three arrows out gets three terms.

# %%
from hrl_from_scratch.viz.lstm_graph import plot_lstm_step_graph

plot_lstm_step_graph()

# %% [markdown]
# Products are entry by entry. Two gradients come from outside: $\delta h$ (from the output and
# step $t+1$) and $\delta m_{next}$ (from step $t+1$'s cell). A gate's pre-activation $\hat s_f
# = s_f + p_f m_{t-1}$ has derivative 1 with respect to $s_f$, so $\delta \hat s_f = \delta s_f$.
# Take the values in reverse order:
#
# 1. $h_t = o\, \tanh m_t$, two arrows in: $\delta o = \delta h \tanh m_t$ and
#    $\delta(\tanh m_t) = \delta h\, o$.
# 2. $o = \sigma(\hat s_o)$: $\delta s_o = \delta o\, o (1 - o) = \delta h \tanh m_t\, o(1-o)$.
# 3. $m_t$ has three arrows out: to step $t+1$, to $\tanh m_t$, and the peephole into $\hat s_o
#    = s_o + p_o m_t$. So $\delta m = \delta m_{next} + \delta h\, o (1 - \tanh^2 m_t) +
#    \delta s_o\, p_o$. This needs $\delta s_o$, so $\delta s_o$ comes first.
# 4. $m_t = f m_{t-1} + i g$: $\delta f = \delta m\, m_{t-1}$, $\delta i = \delta m\, g$,
#    $\delta g = \delta m\, i$. Through the nonlinearities:
#    $\delta s_f = \delta m\, m_{t-1} f (1-f)$, $\delta s_i = \delta m\, g\, i(1-i)$,
#    $\delta s_g = \delta m\, i (1 - g^2)$.

# %% [markdown]
# 5. $m_{t-1}$ has three arrows out: into $m_t$ (times $f$) and the peepholes into $\hat s_f$
#    and $\hat s_i$. So $\delta m_{t-1} = \delta m\, f + \delta s_f\, p_f + \delta s_i\, p_i$.
# 6. Each peephole weight is used once per batch row: $\partial L/\partial p_f = \sum_{rows}
#    \delta s_f\, m_{t-1}$, $\partial L/\partial p_i = \sum_{rows} \delta s_i\, m_{t-1}$,
#    $\partial L/\partial p_o = \sum_{rows} \delta s_o\, m_t$.
# 7. $s = x_t W + h_{t-1} U + b$ with $\delta s = [\delta s_f \mid \delta s_i \mid \delta s_o
#    \mid \delta s_g]$ in the columns of `gate_slice`: $\delta x_t = \delta s\, W^\top$,
#    $\delta h_{t-1} = \delta s\, U^\top$, $\partial L/\partial W = x_t^\top \delta s$,
#    $\partial L/\partial U = h_{t-1}^\top \delta s$, $\partial L/\partial b = \sum_{rows}
#    \delta s$.
#
# Without peepholes set $p_f = p_i = p_o = 0$: the terms in $p$ drop out and there are no
# $p$-gradients. The check below runs these equations, as `LSTMCell.step_backward`, on a cell
# *with* peepholes. The exercise at the end asks you to write them.

# %% [markdown]
# BPTT is then a reversed loop over the step caches: add the output gradient $\partial L/\partial
# h_t$ to the state gradient carried from $t + 1$, step back, and sum the parameter gradients
# over steps. (`LSTM` is exactly this loop; its fast twin `fast/lstm.py`, `FastLSTM`, computes
# the same with the products taken out of the loop, and the tests hold it to this one.)

# %%
show_source(SequenceLayer.backward)

# %% [markdown]
# ## Checks
# ### One step forward and back
# `step_forward(x, state)` returns the new `LSTMState(h, m)` and the cache;
# `step_backward(dstate, cache)` returns `dx`, the gradient of the previous state and the
# parameter gradients.

# %%
rng = np.random.default_rng(0)
B, D, H = 3, 4, 5
cell = LSTMCell(D, H, rng, peepholes=True)


def shape(a):
    return " x ".join(map(str, a.shape))


print("parameters:", ", ".join(f"{k} {shape(v)}" for k, v in cell.params.items()))
print("forget-gate bias:", " ".join(f"{b:g}" for b in cell.params["b"][gate_slice("f", H)]))
x = rng.normal(size=(B, D))
state0 = LSTMState(rng.normal(size=(B, H)), rng.normal(size=(B, H)))
state1, cache = cell.step_forward(x, state0)
dx, dstate0, grads = cell.step_backward(LSTMState(np.ones((B, H)), np.zeros((B, H))), cache)
print(f"h1 {shape(state1.h)}, dx {shape(dx)}, dm0 {shape(dstate0.m)}; gradients of "
      f"{', '.join(sorted(grads))}")
assert dx.shape == (B, D) and dstate0.m.shape == (B, H) and set(grads) == set(cell.params)

# %% [markdown]
# ### The backward step against central differences
# Every parameter is randomised first (biases and peepholes included), so no term hides
# behind a zero. One step must agree to $10^{-7}$, a sequence of $T \ge 5$ steps to $10^{-5}$.

# %%
randomize_params(cell, rng)
step_rows = check_module("cell", cell, (x, state0), TOL_STEP, rng, eps=1e-5)
layer = randomize_params(LSTM(D, H, rng, peepholes=True), rng)
seq_rows = check_module("sequence", layer, (rng.normal(size=(6, B, D)), state0), TOL_BPTT, rng,
                        eps=1e-5)
for r in step_rows + seq_rows:
    print(f"{r.case:9s} {r.name:12s} {r.max_rel_error:.1e}")
assert all(r.passed for r in step_rows + seq_rows)

# %% [markdown]
# ### Why the RNN forgets: the gradient that reaches the first step
# At initialisation, feed random inputs for T steps and backpropagate a unit gradient from
# $h_T$ only. The norm of $\partial L / \partial x_1$ shows how much of the first input can
# still be credited after T steps.

# %%
def first_step_gradient(layer, T, rng):
    x = rng.normal(size=(T, 16, 8))
    (hs, _), cache = layer.forward(x)
    dhs = np.zeros_like(hs)
    dhs[-1] = 1.0
    (dx, _), _ = layer.backward((dhs, None), cache)
    return np.linalg.norm(dx[0]) / np.linalg.norm(dx[-1])


delays = [1, 2, 5, 10, 20, 50, 100]
ratio = {name: [first_step_gradient(cls(8, 32, np.random.default_rng(1)), T + 1,
                                    np.random.default_rng(2)) for T in delays]
         for name, cls in (("tanh RNN", RNN), ("LSTM (forget bias 1)", LSTM))}
for name, r in ratio.items():
    print(f"{name:22s} after 10 steps {r[3]:.1e}, after 100 steps {r[-1]:.1e}")
assert ratio["LSTM (forget bias 1)"][-1] > 1e6 * ratio["tanh RNN"][-1]

# %% [markdown]
# ### Delayed recall at a delay of 50 steps
# Step 0 shows one of 4 symbols; 50 steps of random distractor symbols follow; then a cue asks
# for the first symbol. Only the cue step is scored: chance is 25%. Both networks get 32 hidden
# units, Adam (lr 3e-3), batches of 32, and clipping of the gradient's global norm at 1
# (`tasks.delayed_recall.train_recall`). Training stops once 200 validation sequences are all
# recalled; the score is the accuracy on 1,000 other held-out sequences. The LSTM stops by
# itself long before its budget of 1,500 updates. The RNN gets 1,500 updates in full mode and
# 400 in fast mode, still more than twice what the LSTM needs.

# %%
DELAY = 50
FULL_RNN = {"updates": 1500, "held_out": 0.262}   # the full run (tools/lstm_targets.py, seed 0)
test = delayed_recall_batch(np.random.default_rng(20_000), 1000, DELAY)
budget = {"lstm": 1500, "rnn": RNN_UPDATES}
results, held_out = {}, {}
for cell_kind in ("lstm", "rnn"):
    model, hist, timing = train_recall(cell_kind, DELAY, seed=0, steps=budget[cell_kind],
                                       progress=False)
    results[cell_kind.upper()], held_out[cell_kind] = hist, accuracy(model, *test)
    note = ""
    if FAST and cell_kind == "rnn":
        note = (f"  (fast mode: {budget['rnn']} updates; the full run's {FULL_RNN['updates']:,} "
                f"updates give {FULL_RNN['held_out']:.3f})")
    print(f"{cell_kind}: {len(hist['step'])} updates in {timing['wall']:.1f} s, "
          f"held-out accuracy {held_out[cell_kind]:.3f}{note}")
assert held_out["lstm"] >= 0.99   # the LSTM bridges the 50-step delay
assert held_out["rnn"] < 0.40     # the RNN stays near chance
# the RNN had more updates than the LSTM needed
assert len(results["RNN"]["step"]) > len(results["LSTM"]["step"])

# %% [markdown]
# ## Results
# The gradient that reaches the first input, at initialisation:

# %%
plot_gradient_reach(delays, ratio)

# %% [markdown]
# Learning delayed recall (in fast mode the RNN's curve stops after 400 updates):

# %%
plot_recall_curves(results, DELAY, chance=0.25)

# %% [markdown]
# ## What we found

# %%
worst_step = max(r.max_rel_error for r in step_rows)
worst_seq = max(r.max_rel_error for r in seq_rows)
n_lstm, n_rnn = len(results["LSTM"]["step"]), len(results["RNN"]["step"])
found = Findings(f"Measured by this run ({f'fast mode: the RNN gets {n_rnn} updates' if FAST else 'full mode'}).")
found.claim(
    f"The backward step and the BPTT loop agree with central differences to at most "
    f"{worst_step:.0e} (one step) and {worst_seq:.1e} (six steps), inside the tolerances "
    f"1e-7 and 1e-5.",
    {"one step": (worst_step, "<", TOL_STEP), "six steps": (worst_seq, "<", TOL_BPTT)},
    otherwise="A gradient check of the LSTM fails")
rnn_r, lstm_r = ratio["tanh RNN"], ratio["LSTM (forget bias 1)"]
found.claim(
    f"At initialisation the share of the gradient that reaches the first input is similar "
    f"after 10 steps (RNN {rnn_r[3]:.1e}, LSTM {lstm_r[3]:.1e}) but after 100 steps the RNN "
    f"keeps {rnn_r[-1]:.1e} and the LSTM {lstm_r[-1]:.1e}, "
    f"{np.log10(lstm_r[-1] / rnn_r[-1]):.0f} orders of magnitude more.",
    {"LSTM over RNN after 100 steps": (lstm_r[-1] / rnn_r[-1], ">", 1e6)},
    otherwise="The LSTM keeps no clearly larger share of the gradient after 100 steps")
found.claim(
    f"At a delay of 50, the LSTM recalled all 200 validation sequences after {n_lstm} updates "
    f"and {held_out['lstm']:.1%} of the 1,000 held-out ones; the RNN, after {n_rnn:,} updates "
    f"({n_rnn / n_lstm:.1f} times as many), {held_out['rnn']:.1%} (chance 25%).",
    {"LSTM held-out accuracy": (held_out["lstm"], ">=", 0.99),
     "RNN held-out accuracy": (held_out["rnn"], "<", 0.40),
     "RNN updates over the LSTM's": (n_rnn / n_lstm, ">", 2)},
    otherwise="The comparison of the two networks does not show the LSTM's advantage here")
found.show()

# %% [markdown]
# ## Exercises
# 1. Set the forget bias to 0 and redo the gradient plot (`LSTM(8, 32, rng, forget_bias=0.0)`)
#    and the training (`train_recall("lstm", DELAY, forget_bias=0.0)`). How much longer does the
#    LSTM take at delay 50?
# 2. Train the RNN at delays 2, 5, 10, 20. Where does it stop learning?
# 3. Use truncated BPTT, `layer.forward(x, truncate=k)`, with k = 10 and k = 60. Explain the
#    result from the definition of truncation in `rnn/sequence.py`.
# 4. `tests/test_lstm_torch.py` maps our gate order f, i, o, g onto torch's i, f, g, o. Break
#    the mapping on purpose and see which assertion fails first.

# %% [markdown]
# ### Write it yourself: one LSTM step backward
# **Task.** Write the backward step derived above, peepholes included. `step_forward` splits
# $s = x W + h_{t-1} U + b$ into the slices $f, i, o, g$. When `cell.peepholes` is True it adds
# $p_f m_{t-1}$, $p_i m_{t-1}$ and $p_o m_t$ to $s_f, s_i, s_o$. Given $dh = \partial L/\partial h_t$
# and $dm_{next} = \partial L/\partial m_t$ (what step $t+1$ sends back into this cell), return
#
# - $ds_o = dh \odot \tanh(m_t) \odot o(1-o)$
# - $dm = dm_{next} + dh \odot o \odot (1 - \tanh^2 m_t) + ds_o \odot p_o$
# - $ds_f = dm \odot m_{t-1} \odot f(1-f)$, $ds_i = dm \odot g \odot i(1-i)$,
#   $ds_g = dm \odot i \odot (1-g^2)$
# - $dm_{t-1} = dm \odot f + ds_f \odot p_f + ds_i \odot p_i$, $dh_{t-1} = ds\, U^\top$,
#   $dx = ds\, W^\top$
# - $dW = x^\top ds$, $dU = h_{t-1}^\top ds$, $db = \sum_{rows} ds$, and with peepholes
#   $dp_f = \sum_{rows} ds_f \odot m_{t-1}$, $dp_i = \sum_{rows} ds_i \odot m_{t-1}$,
#   $dp_o = \sum_{rows} ds_o \odot m_t$
#
# Without peepholes the $p$ terms are 0 and there are no $p$-gradients. The checker's first
# cases have no peepholes; the last ones have.
#
# **Signature and shapes.** `my_lstm_step_backward(cell, dstate, cache) -> (dx, dstate_prev, grads)`,
# the method `LSTMCell.step_backward(self, dstate, cache)` with the cell for `self`.
# `cell.params`: `W` `(D, 4H)`, `U` `(H, 4H)`, `b` `(4H,)`, and with peepholes `p_f`, `p_i`,
# `p_o` `(H,)`; `gate_slice("f", H)` gives a gate's columns. `dstate = LSTMState(dh, dm_next)`,
# each `(B, H)`; `cache = (x, h_prev, m_prev, f, i, o, g, m, tanh_m)` with `x` `(B, D)` and the
# rest `(B, H)`. Return `dx` `(B, D)`, `LSTMState(dh_prev, dm_prev)` and the gradients of
# `cell.params`, same keys and shapes. The checker also tells you in which gate's slice the worst
# error sits.

# %%
from hrl_from_scratch.exercises import check_lstm_step_backward
from hrl_from_scratch.rnn.lstm import LSTMState, gate_slice


def my_lstm_step_backward(cell, dstate, cache):
    """(LSTMState(dh, dm_next), cache) -> (dx, LSTMState(dh_prev, dm_prev), grads): grads
    {"W", "U", "b"}, and "p_f", "p_i", "p_o" when cell.peepholes."""
    raise NotImplementedError("write my_lstm_step_backward")


check_lstm_step_backward(my_lstm_step_backward)

# %% [markdown]
# ### Solution
# Try the exercise first. The library's answer is `LSTMCell.step_backward`. The BPTT loop of
# `rnn/sequence.py` calls it once per step, in reverse. Open it below, line by line the
# derivation above.

# %%
from hrl_from_scratch.viz.source import show_solution

show_solution("lstm_step_backward")
