# %% [markdown]
# # 05 The M3LSTM: boundary indicators that gate UPDATE, COPY and FLUSH
#
# **Running time**, the notebook kernel's CPU time on a 2-core machine
# (`python tools/time_lessons.py 05`): full mode (without `HRL_FAST`) about 55 s with the default
# threading and about 50 s with one thread (`OMP_NUM_THREADS=1`); fast mode (`HRL_FAST=1`) about 5 s
# and about 6 s respectively. The library runs its training on one BLAS thread whatever the
# threading (`HRL_THREADS=N` asks for more). On an idle machine the wall-clock time is about the CPU
# time. Full mode trains the boundary-toy model (1,500 updates), its soft-gated twin and a
# lone-layer baseline, and runs seven gradient checks of the cell; fast mode loads the shipped
# models of those same runs and runs three of the checks. Every number below is printed by the run
# in front of you.
#
# **Background.** Sec. 3.4.1.1 of the dissertation stacks LSTM layers and gives each layer one
# scalar *indicator* $z$ per step. The indicator of the layer below decides whether a layer hears
# from below at all. A layer's own previous indicator decides whether it starts afresh. Higher
# layers then tick at an irregular, learned, slower pace (Fig. 18): "event-driven rather than
# time-driven". The same cell is the HM-LSTM of Chung, Ahn and Bengio (ICLR 2017). A discrete
# indicator has no gradient, so it is trained with the *straight-through estimator*. The last
# part of this notebook measures what that estimator gets wrong.

# %% [markdown]
# **Key equations** (layer $l$, step $t$; $h^0_t = x_t$, $z^0_t = 1$):
#
# - Eq. (10): $s = U^l h^l_{t-1} + z^l_{t-1} U^l_{td} h^{l+1}_{t-1} + z^{l-1}_t W^l h^{l-1}_t + b^l$.
#   The recurrent term is ungated. The top-down term is gated by the layer's own previous
#   indicator, and the bottom-up term by the indicator of the layer below.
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

import numpy as np

from hrl_from_scratch.core.gradcheck import run_case
from hrl_from_scratch.pretrained import load
from hrl_from_scratch.rnn import m3lstm_cases  # noqa: F401  (registers the cases)
from hrl_from_scratch.rnn.m3lstm import M3LSTM, M3State
from hrl_from_scratch.rnn.m3lstm_step import cell_update, selectors
from hrl_from_scratch.rnn.slope import SlopeSchedule
from hrl_from_scratch.tasks import boundary_toy
from hrl_from_scratch.tasks.boundary_switch_off import loss_and_backward, switch_off_view
from hrl_from_scratch.viz.findings import Findings
from hrl_from_scratch.viz.m3lstm_figures import (
    operations,
    plot_indicator_vs_ends,
    plot_operations,
    plot_soft_update,
    plot_straight_through,
    plot_switch_off,
)
from hrl_from_scratch.viz.source import show_source
from hrl_from_scratch.viz.style import show_figures_inline

show_figures_inline()
FAST = bool(os.environ.get("HRL_FAST"))


# %% [markdown]
# ## The cell and its parameters
# Two layers of five units, as in Fig. 23. Each layer's matrices have $4H + 1$ columns:
# f | i | o | g | z. The top layer has no top-down matrix. With the default `top_indicator=True`
# it keeps an indicator (the dissertation's two indicators), which can only make it FLUSH.

# %%
model = M3LSTM(4, (5, 5), np.random.default_rng(0), gating="discrete")
print(f"{len(model.params)} parameter arrays, {sum(p.size for p in model.params.values())} "
      f"numbers in all:")
for name, p in model.params.items():
    print(f"  {name:6s} {' x '.join(map(str, p.shape))}")

# %% [markdown]
# ## The code: Eq. (7) as one product
# The selectors are the three weights of the product form. With binary $z$ exactly one of them
# is 1:

# %%
show_source(selectors)

# %% [markdown]
# The cell update is the product form itself,
# $m_t = z_F (i g) + z_U (f m_{t-1} + i g) + z_C m_{t-1}$. Check it against Eq. (7) at the
# corners. FLUSH, $z^l_{t-1} = 1$: $z_F = 1$ and $z_U = z_C = 0$, so $m_t = i g$. UPDATE,
# $z^l_{t-1} = 0, z^{l-1}_t = 1$: $z_U = 1$, so $m_t = f m_{t-1} + i g$. COPY, both 0: $z_C = 1$,
# so $m_t = m_{t-1}$. You write `cell_update` in the exercise at the end; its code is shown
# after it.

# %% [markdown]
# ## The three operations, drawn as in Figs. 17-19
# Run the discrete cell on random input and draw which operation every layer performed at every
# step. Black arrows: the recurrent path (always on, Fig. 17). Red arrows: the gated connections
# of Fig. 18, bottom-up when the layer below fired this step, and top-down into a layer that
# flushes.

# %%
rng = np.random.default_rng(3)
T = 14
out, _ = model.forward(rng.normal(size=(T, 1, 4)))
ops = operations(out.z)  # (T, L)
plot_operations(ops, out.z, title="The operations of a random discrete M3LSTM (Figs. 17-19)")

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
# Written as a product, $m_t$ is a polynomial in $z_{t-1}$ and $z^{l-1}_t$. At the corners of
# the unit square it is exactly one of the three cases of Eq. (7); in between it blends them
# smoothly. With soft indicators ($z = \tilde z \in [0, 1]$, the "gradual" indicators of the
# dissertation's taxi experiment) the whole cell has an exact gradient.

# %%
f, i, g, m_prev = np.array([[0.9]]), np.array([[0.6]]), np.array([[0.8]]), np.array([[-0.7]])
grid = np.linspace(0, 1, 41)
M = np.array([[cell_update(f, i, g, m_prev, *selectors(np.array([[zp]]), np.array([[zb]])))[0, 0]
               for zb in grid] for zp in grid])
assert np.isclose(M[0, -1], 0.9 * -0.7 + 0.6 * 0.8) and np.isclose(M[0, 0], -0.7)
assert np.allclose(M[-1], 0.6 * 0.8)
plot_soft_update(grid, M)

# %% [markdown]
# ## Checks: gradients
# Gradient checks of the soft cell over BPTT (T = 5, all parameters, biases and the initial
# state randomised), and of the discrete cell with z frozen (its gradient into z included). The
# full set (L = 2 and 3, with and without peepholes and the top indicator) runs in
# `hrl-from-scratch gradcheck`. Under HRL_FAST this notebook runs only the soft L = 2 case.

# %%
cases = ["m3lstm_soft_L2"]
if not FAST:
    cases += ["m3lstm_discrete_frozen_L2", "m3lstm_soft_L3_peep", "m3lstm_soft_L3_notop",
              "m3lstm_discrete_frozen_L3_peep_notop"]
checked = {}   # every gradient check of the lesson: case -> (worst error, all passed)
for name in cases:
    rows = run_case(name)
    checked[name] = (max(r.max_rel_error for r in rows), all(r.passed for r in rows))
    print(f"{name:40s} worst rel. error {checked[name][0]:.1e}")
    assert checked[name][1]

# %% [markdown]
# ## The straight-through estimator
# The discrete indicator is a step of the hard sigmoid, so its true derivative is zero almost
# everywhere. Straight-through passes the gradient through the step unchanged, then multiplies
# by the hard sigmoid's slope $a/2$ inside $|s_z| < 1/a$. Annealing $a$ upward (HM-LSTM:
# $a = \min(5, 1 + 0.04\,\mathrm{epoch})$) makes the hard sigmoid closer to the step. The
# estimator's bias then shrinks, while the window that passes gradient narrows. The forward
# decision $\tilde z > 0.5$ is $s_z > 0$ whatever $a$ is: the slope changes only the gradient.

# %% [markdown]
# The backward, derived. Inside the window $|s_z| < 1/a$ the hard sigmoid is the line $(a s_z +
# 1)/2$; outside it is flat at 0 or 1. So $\partial \tilde z / \partial s_z = \frac{a}{2}$ inside
# and 0 outside (the kinks at $\pm 1/a$ excluded). The step $z = 1[\tilde z > 0.5]$ has derivative
# 0 wherever it has one. Straight-through uses $\partial z / \partial \tilde z = 1$ in its place.
# The chain rule then gives $\frac{\partial L}{\partial s_z} = \frac{\partial L}{\partial z}
# \cdot 1 \cdot \frac{a}{2}$ inside the window and 0 outside. In soft gating $z = \tilde z$, and
# the same line is the exact derivative. You write this backward in the exercise at the end.

# %%
sched = SlopeSchedule(a_max=5.0, rate=0.04)
assert sched(0) == 1.0 and sched(100) == 5.0 and np.isclose(sched(50), 3.0)
plot_straight_through(np.linspace(-2, 2, 401), (1.0, 2.5, 5.0))

# %% [markdown]
# **Checking an estimator.** Straight-through is not the gradient of the discrete cell (that is
# zero or undefined). It *is* the exact gradient of a surrogate, $z = \tilde z + c$, with the
# constant $c = \mathrm{step}(\tilde z_0) - \tilde z_0$ frozen at the point being checked. At
# that point the surrogate's forward values are the discrete cell's, and $dz/ds_z$ is the hard
# sigmoid's derivative. So the check is the discrete cell's whole backward (every step and
# layer, every parameter and the initial state) against central differences of the surrogate
# (`m3lstm_cases.Surrogate`). Part one checks the rule itself against differences of the hard
# sigmoid; part two checks the whole cell. A backward that forgot the $a/2$ factor fails part
# two.

# %%
for name in ("m3lstm_straight_through", "m3lstm_straight_through_L2"):
    rows = run_case(name)
    checked[name] = (max(r.max_rel_error for r in rows), all(r.passed for r in rows))
    print(f"{name:40s} worst rel. error {checked[name][0]:.1e}")
    assert checked[name][1]

# %% [markdown]
# ## The boundary toy
# Four fixed words over five symbols, (0 1 2), (0 1 3), (2 3 4 0), (2 3 4 1), are concatenated
# without separators, and the model predicts the next symbol. Words come in pairs that share all
# but their last symbol: A = (0 1 .) and B = (2 3 4 .). With probability 0.8 the next word is
# $w_n = (w_{n-1} + w_{n-2}) \bmod 4$ (word index = 2 pair + variant), else random. The next
# word is predictable only from the two previous words, so the model has to carry them.
#
# *Why $z^1$ should fire at the ends.* The readout reads $[h^1; h^2]$. Layer 2 copies its
# state exactly between two firings of $z^1$, and it hears layer 1 only where $z^1_t = 1$ (the
# bottom-up term of Eq. 10). So it can hold the word history, if layer 1 fires once per word,
# at the word's last symbol. Layer 1 has 3 units: enough to follow a word, too few to carry two
# words itself. A lone 3-unit LSTM is the baseline the hierarchy must beat. A cost on firing,
# $0.05 \cdot \mathrm{mean}(z^1)$, rules out firing everywhere. Nothing in the loss names the
# boundaries.
#
# The recipe: layers (3, 16), discrete gating, a slope annealed from $a = 0.2$, 1,500 updates of
# 32 sequences x 40 symbols, seed 0; the lone layer and a soft-gated twin with the same recipe.
# Fast mode loads the shipped models of exactly these runs.

# %%
show_source(boundary_toy.make_batch)

# %%
start = time.perf_counter()
if FAST:
    shipped, shipped_lone = load("boundary_toy"), load("boundary_toy_lstm")
    shipped_soft = load("boundary_toy_soft")
    toy_model, head, hist = shipped.model, shipped.parts["head"], shipped.history
    lone, lone_head = shipped_lone.model, shipped_lone.parts["head"]
    soft, soft_head = shipped_soft.model, shipped_soft.parts["head"]
    slope, lone_slope = shipped.info["slope"], shipped_lone.info["slope"]
    soft_slope = shipped_soft.info["slope"]
    print("loaded the shipped models, made by:", shipped.info["command"])
else:
    toy_model, head, hist = boundary_toy.train(seed=0, progress=False)
    lone, lone_head, lone_hist = boundary_toy.train(seed=0, hidden_sizes=(3,), progress=False)
    soft, soft_head, soft_hist = boundary_toy.train(seed=0, gating="soft", progress=False)
    slope, lone_slope, soft_slope = hist["slope"], lone_hist["slope"], soft_hist["slope"]
p, r, f1, loss = boundary_toy.evaluate(toy_model, head, slope)
lone_loss = boundary_toy.evaluate(lone, lone_head, lone_slope)[3]
print(f"M3LSTM, layers of 3 and 16 units: z^1 against the word ends: precision {p:.3f} recall {r:.3f} F1 {f1:.3f}"
      f"; next-symbol loss {loss:.3f} nats per symbol")
soft_loss = boundary_toy.evaluate(soft, soft_head, soft_slope)[3]
print(f"lone 3-unit LSTM: next-symbol loss {lone_loss:.3f}")
print(f"the same M3LSTM with soft gates: next-symbol loss {soft_loss:.3f}  "
      f"({time.perf_counter() - start:.0f} s)")
assert np.mean(hist["loss"][-50:]) < np.mean(hist["loss"][:5]) - 0.3
assert toy_model.hidden_sizes == (3, 16) and not toy_model.has_z(2) and loss < lone_loss

# %% [markdown]
# ## Results: where $z^1$ fires
# One fresh sequence: $z^1$ against the true word ends, then every layer's operation. Layer 2
# has no indicator in the toy (`top_indicator=False`), so it never flushes; it updates exactly
# where $z^1$ fired and copies in between.

# %%
data = boundary_toy.make_batch(np.random.default_rng(7), 1, 40)
o, _ = toy_model.forward(data.x, slope=slope)
symbols, ends = data.x[:, 0].argmax(-1), data.ends[:, 0]
plot_indicator_vs_ends(o.z[0][:, 0, 0], ends, symbols,
                       title=r"Where the trained $z^1$ fires, against the true word ends")

# %% [markdown]
# The same sequence through the soft-gated model (the contrast of Figs. 27 and 29). A soft
# indicator takes any value in $[0, 1]$ and blends the three operations at every step; the
# discrete one is a clean on/off event.

# %%
o_soft, _ = soft.forward(data.x, slope=soft_slope)
plot_indicator_vs_ends(o_soft.z[0][:, 0, 0], ends, symbols,
                       title=r"The soft-gated model's $z^1$ on the same sequence")

# %% [markdown]
# Back to the discrete model: its operations on that sequence.

# %%
ops2 = operations(o.z)
assert np.all((ops2[:, 1] == "UPDATE") == (o.z[0][:, 0, 0] > 0.5))
plot_operations(ops2, o.z, xticklabels=symbols, ends=np.flatnonzero(ends), arrows=False,
                title="The trained model's operations on that sequence")

# %%
word_ends = {(w[0], len(w) - 1) for w in boundary_toy.WORDS}  # (0, 2) and (2, 3)
where = boundary_toy.firing_by_position(toy_model, slope)
print("fraction of steps where z^1 fires, by word (A or B) and position in the word:")
for (a, k), v in where.items():
    print(f"  {'A' if a == 0 else 'B'}, position {k}{' (the end)' if (a, k) in word_ends else ''}"
          f": {v:.2f}")

# %% [markdown]
# ## What the straight-through estimator gets wrong
# The trained indicator fires at some ends but also elsewhere (the firing pattern above). Is
# that the estimator's fault? The estimator trains $z$ along $-\partial L/\partial z$, as if
# the loss were smooth in $z$. Read as a prediction, its gradient says that switching the
# firings off at a set $S$ of steps (moving $z_t$ from 1 to 0 for $t \in S$) changes the loss by
#
# $$\Delta L \approx -\sum_{t \in S} \frac{\partial L}{\partial z_t} \quad \text{(first order: the estimator's view)},$$
#
# while the true change is $L(z \text{ with } z_t = 0 \text{ on } S) - L(z)$, two forward passes
# with $z^1$ given. Here $S$ is one *class* of steps: every step with a given (word's first
# symbol, position in the word) where the trained $z^1$ fires. The firing cost it would save is
# $0.05 \cdot |S| / (T B)$.

# %%
show_source(switch_off_view)

# %% [markdown]
# **Check first.** The gap measured below is not a bug in backward. The first-order term is
# the directional derivative of the loss along "switch these firings off", and a small finite
# step along that direction reproduces it.

# %%
sdata = boundary_toy.make_batch(np.random.default_rng(123), 64, 60)
z = (toy_model.forward(sdata.x)[0].z[0][..., 0] > 0.5).astype(float)
first, pos = boundary_toy.word_positions(sdata)
off = (first == 0) & (pos == 2) & (z > 0)  # A's end where it fires
base, _, dz = loss_and_backward(toy_model, head, sdata, z)
eps = 1e-6
moved = loss_and_backward(toy_model, head, sdata, z - eps * off)[0]
print(f"finite step {(moved - base) / eps:+.6f}, first-order term {-dz[off].sum():+.6f}")
assert np.isclose((moved - base) / eps, -dz[off].sum(), rtol=1e-4, atol=1e-8)

# %% [markdown]
# **The measurement.** Every class that fires, switched off in turn:

# %%
view = switch_off_view(toy_model, head, sdata, z_penalty=0.05)
names = {(a, k): f"{'A' if a == 0 else 'B'}, position {k}" for a, k in view}
print("class               fires  true change  straight-through  cost saved")
for key, (fired, true, predicted, saved) in view.items():
    print(f"{names[key] + (' (end)' if key in word_ends else ''):18s}  {fired:5.2f}  "
          f"{true:+11.4f}  {predicted:+16.4f}  {saved:10.4f}")
plot_switch_off(view, word_ends, names)

# %%
true = np.array([v[1] for v in view.values()])
predicted = np.array([v[2] for v in view.values()])
wrong = [names[k] for k, v in view.items() if np.sign(v[2]) != np.sign(v[1])]
shrink = np.abs(true) / np.abs(predicted)
switch = Findings("What the measurement shows, on this run's model:")
switch.claim(
    f"Switching off any class of firings raises the loss by {true.min():.2f}-{true.max():.2f} "
    f"nats per symbol: layer 2 relies on every update it gets.",
    {"smallest true change": (true.min(), ">", 0)},
    otherwise="Switching off some class of firings does not raise the loss")
switch.claim(
    f"The estimator predicts changes {shrink.min():.0f} to {shrink.max():.0f} times smaller. "
    + (f"For {len(wrong)} of the {len(view)} classes ({'; '.join(wrong)}) it predicts the wrong "
       f"sign: it says the loss would *fall* if they stopped firing, so its gradient pushes the "
       f"indicator off, the same way as the firing cost." if wrong else
       "Its sign is right for every class."),
    {"smallest true / predicted": (shrink.min(), ">", 1)},
    otherwise="The estimator's predictions are not smaller than the true changes here")
switch.show()

# %% [markdown]
# The derivative of the product form at $z = 1$ is a first-order view of a jump from UPDATE to
# COPY. At a model whose layer 2 depends on each update it receives, that view is nearly blind:
# the estimator is biased, and the table above says how far.

# %% [markdown]
# ## What we found

# %%
found = Findings("Measured by this run, on the shipped models `boundary_toy`, "
                 "`boundary_toy_soft` and `boundary_toy_lstm` (made by the full run's training)"
                 if FAST else "Measured by this run, on the models it trained")
found.claim(
    f"The cell's three operations hold exactly (COPY is bit-identical), and every backward "
    f"pass checked here ({len(checked)} cases, the straight-through rule included) passes its "
    f"gradient check (worst relative error {max(w for w, _ in checked.values()):.0e}).",
    {"cases failing": (sum(not ok for _, ok in checked.values()), "==", 0)},
    otherwise="A gradient check of the M3LSTM fails")
found.claim(
    f"On the boundary toy the 2-layer model needs its second layer: next-symbol loss "
    f"{loss:.3f} against {lone_loss:.3f} for a lone 3-unit layer (seed 0). But z¹ matches "
    f"the word ends with F1 {f1:.3f} only.",
    {"loss below the lone layer's": (lone_loss - loss, ">", 0)},
    otherwise="The second layer does not lower the loss in this run")
found.note(f"Switching a class of firings off costs {true.min():.2f}-{true.max():.2f} nats per "
           f"symbol; the straight-through estimator predicts {shrink.min():.0f}-"
           f"{shrink.max():.0f} times less, with the wrong sign for {len(wrong)} of "
           f"{len(view)} classes.")
found.note("Not measured by this notebook: over training seeds 0-2 the F1 has median 0.200 "
           "(target 0.9; `python tools/m3lstm_targets.py`), and on a toy built so that only "
           "the ends pay the estimator is 10-700 times off, with the wrong sign at three of "
           "four ends (`python tools/boundary_oracle.py --switch-off --seeds 10 12`; "
           "`docs/experiments/straight_through_oracle.md`).")
found.show()

# %% [markdown]
# ## Exercises
# 1. Train the toy with `top_indicator=True` (layer 2 gets an indicator, which can only make it
#    flush). What does a flush of layer 2 do to the word history it holds?
# 2. Train with `z_penalty=0`. Where does $z^1$ fire now, and why is that as good for the loss?
# 3. Train with the rule "iid" (words independent). Does $z^1$ still find the ends? Why would
#    a model that fires never do just as well there?
# 4. Replace straight-through by the plain identity (no a/2 factor, no window) and compare.
# 5. Derive $\partial m_t / \partial z_{t-1}$ from the product form and find it in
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
# ### Solution
# Try the exercise first. The library's answer is `rnn.slope.straight_through_backward`, with
# `core.functional.hard_sigmoid_deriv`. Open it below.

# %%
from hrl_from_scratch.viz.source import show_solution

show_solution("straight_through_backward")

# %% [markdown]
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
# ### Solution
# Try the exercise first. The library's answer is `rnn.m3lstm_step.cell_update`.
# `m3lstm_step.selectors` makes $z_F, z_U, z_C$, and `layer_step_forward` composes Eqs. (10),
# (9), (7) and (8) into the step of Eq. (6). Open it below.

# %%
show_solution("cell_update")
