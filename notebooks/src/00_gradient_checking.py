# %% [markdown]
# # 00 Gradient checking
#
# **Running time**, the notebook kernel's CPU time on a 2-core machine
# (`python tools/time_lessons.py 00`): full mode (without `HRL_FAST`) about 2 s with the default
# threading and with one thread (`OMP_NUM_THREADS=1`); fast mode (`HRL_FAST=1`) about 2 s both ways.
# The library runs its training on one BLAS thread whatever the threading (`HRL_THREADS=N` asks for
# more). On an idle machine the wall-clock time is about the CPU time. `HRL_FAST=1` changes nothing
# in this lesson. Every number below is printed by the run in front of you.
#
# **Background.** Every network in this project has a backward pass written by hand. A hand-written
# backward pass is a derivation, and derivations have typos. The cheapest proof that a backward
# pass is right is to compare it with the definition of a derivative, evaluated numerically.
#
# **Key equations.**
#
# - Central difference: $\frac{\partial L}{\partial u} \approx \frac{L(u+\epsilon) - L(u-\epsilon)}{2\epsilon}$,
#   with error $O(\epsilon^2)$ (a one-sided difference has error $O(\epsilon)$).
# - A vector output is turned into a scalar with a fixed random projection: $L = \sum out \odot R$.
#   Then backward, fed $R$ as the upstream gradient, must return exactly $\partial L / \partial \theta$.
# - Relative error: $\frac{|a - n|}{\max(10^{-8}, |a| + |n|)}$; about $10^{-7}$ or less for one
#   smooth step, $10^{-5}$ or less after backpropagation through time.
# - The dueling head of Eq. (12): $Q = V + (A - \mathrm{mean}_a A)$.

# %%
import numpy as np

from hrl_from_scratch.core.gradcheck import (
    TOL_STEP,
    check_module,
    numerical_grad,
    randomize_params,
    rel_error,
)
from hrl_from_scratch.core.layers import DuelingHead, Linear
from hrl_from_scratch.viz.findings import Findings
from hrl_from_scratch.viz.gradcheck_figures import plot_step_size_error
from hrl_from_scratch.viz.source import show_source
from hrl_from_scratch.viz.style import show_figures_inline

show_figures_inline()

# %% [markdown]
# ## The code that implements them
# The central difference is the function every check of the project is built on,
# `core.gradcheck.numerical_grad(f, x, eps)`. For each entry $x_k$ in turn: set it to $x_k +
# \epsilon$ and evaluate $f$; set it to $x_k - \epsilon$ and evaluate again; put $x_k$ back
# exactly; divide the difference by $2\epsilon$. Why the error is $O(\epsilon^2)$: by Taylor,
# $f(x \pm \epsilon) = f \pm \epsilon f' + \frac{\epsilon^2}{2} f'' \pm \frac{\epsilon^3}{6}
# f^{(3)} + \dots$, so the even terms cancel in the difference and
# $\frac{f(x+\epsilon) - f(x-\epsilon)}{2\epsilon} = f' + \frac{\epsilon^2}{6} f^{(3)} + \dots$.
# The one-sided $\frac{f(x+\epsilon) - f(x)}{\epsilon} = f' + \frac{\epsilon}{2} f'' + \dots$
# keeps a term in $\epsilon$. You write `numerical_grad` yourself in the exercise at the end;
# its code is shown after the exercise.

# %% [markdown]
# The relative error. The floor of $10^{-8}$ in the denominator keeps an entry whose true
# gradient is zero from dividing by zero.

# %%
show_source(rel_error)

# %% [markdown]
# `check_module` ties them together for any Module: a fixed random $R$ shaped like the output,
# $L = \sum out \odot R$, backward fed $R$, and a central difference for every entry of every
# parameter and input.

# %%
show_source(check_module)

# %% [markdown]
# A layer to check: `Linear` computes $y = xW + b$; its backward is the three lines of the
# chain rule, $\partial L/\partial x = \delta W^\top$, $\partial L/\partial W = x^\top \delta$,
# $\partial L/\partial b = \sum_{batch} \delta$.

# %%
show_source(Linear.backward)

# %% [markdown]
# Eq. (12), the dueling head. Its forward pass:

# %%
show_source(DuelingHead.forward)

# %% [markdown]
# Its backward, derived (you write it in lesson 06's exercise). With $n$ actions, $Q_a = V +
# A_a - \frac{1}{n} \sum_b A_b$, and $\delta u = \partial L / \partial u$:
#
# - $V$ is added to every action's $Q$: $\delta V = \sum_a \delta Q_a$.
# - $\partial Q_a / \partial A_b = [a = b] - \frac{1}{n}$. The mean subtraction's Jacobian $I -
#   \frac{1}{n}\mathbf{1}\mathbf{1}^\top$ is symmetric, so $\delta A_b = \sum_a \delta Q_a ([a = b] -
#   \frac{1}{n}) = \delta Q_b - \mathrm{mean}_a\, \delta Q_a$.
# - The two streams are linear layers, as above: $\partial L/\partial w_V = h^\top \delta V$,
#   $\partial L/\partial b_V = \sum_{rows} \delta V$, $\partial L/\partial W_A = h^\top \delta A$,
#   $\partial L/\partial b_A = \sum_{rows} \delta A$.
# - $h$ feeds both streams, so it gets both terms: $\delta h = \delta V\, w_V^\top + \delta A\,
#   W_A^\top$.

# %% [markdown]
# ## Checks
# ### Finite differences on a function we can differentiate by hand
# $f(x) = \sum \sin(x)^2$ has $f'(x) = 2 \sin x \cos x$. The error of the central difference
# falls as $\epsilon^2$ until rounding takes over; then it grows again as $1/\epsilon$.
# That is why every check runs in float64: in float32 rounding dominates before $\epsilon$ is
# small enough to be accurate.

# %%
x = np.random.default_rng(0).normal(size=5)
exact = 2 * np.sin(x) * np.cos(x)
epsilons = np.logspace(-12, -1, 23)
errors = {}
for dtype in (np.float64, np.float32):
    xd = x.astype(dtype)
    errors[dtype.__name__] = [
        rel_error(exact, numerical_grad(lambda: float(np.sum(np.sin(xd) ** 2, dtype=dtype)), xd,
                                        eps=dtype(e))).max()
        for e in epsilons
    ]
best64, best32 = min(errors["float64"]), min(errors["float32"])
eps64 = epsilons[int(np.argmin(errors["float64"]))]
print(f"best float64: {best64:.1e} at eps = {eps64:.0e}   best float32: {best32:.1e}")
assert best64 < 1e-9 < best32

# %% [markdown]
# ### Checking modules of the library
# `check_module` perturbs every entry of every parameter and every input. Every parameter is
# randomised first, biases included: with a zero bias, a missing bias term in backward is invisible.

# %%
rng = np.random.default_rng(1)
checked = []
for module in (Linear(4, 3, rng), DuelingHead(6, 4, rng)):
    randomize_params(module, rng)
    results = check_module(type(module).__name__, module, (rng.normal(size=(5, module.n_in)),),
                           TOL_STEP, rng)
    for r in results:
        print(f"{r.case:12s} {r.name:10s} {r.max_rel_error:.2e} {'pass' if r.passed else 'FAIL'}")
    assert all(r.passed for r in results)
    checked += results

# %% [markdown]
# ### A wrong backward is caught
# Here the bias gradient forgets to sum over the batch, a common slip.

# %%
class BuggyLinear(Linear):
    def backward(self, dy, cache):
        dinputs, grads = super().backward(dy, cache)
        grads["b"] = dy.mean(axis=0)  # should be dy.sum(axis=0)
        return dinputs, grads

buggy = randomize_params(BuggyLinear(4, 3, rng), rng)
bad = {r.name: r for r in check_module("buggy", buggy, (rng.normal(size=(5, 4)),), TOL_STEP, rng)}
for name, r in bad.items():
    print(f"{name:10s} {r.max_rel_error:.1e} {'pass' if r.passed else 'FAIL'}")
assert not bad["b"].passed and bad["W"].passed

# %% [markdown]
# ### The dueling head's V is the mean of Q over actions
# The identifiable form of Eq. (12):

# %%
head = DuelingHead(6, 4, rng)
h = rng.normal(size=(3, 6))
Q, _ = head.forward(h)
V, A = head.value_and_advantage(h)
print("Q =\n", Q.round(3), "\nV =", V.ravel().round(3))
assert np.allclose(Q.mean(axis=1, keepdims=True), V)

# %% [markdown]
# ## Results: the error of a central difference against its step

# %%
plot_step_size_error(epsilons, errors)

# %% [markdown]
# ## What we found

# %%
worst = max(checked, key=lambda r: r.max_rel_error)
worst_param = max(r.max_rel_error for r in checked if not r.name.startswith("input"))
found = Findings("Measured by this run (HRL_FAST changes nothing in this lesson).")
found.claim(
    f"In float64 the central difference is best at {best64:.1e} relative error, near "
    f"eps = {eps64:.0e} (the default `EPS` is 1e-6); float32 never gets below "
    f"{best32:.1e}, because its rounding error, divided by eps, swamps the difference.",
    {"best float64 error": (best64, "<", 1e-9), "best float32 error": (best32, ">", 1e-9)},
    otherwise=f"This run's best errors are {best64:.1e} (float64) and {best32:.1e} (float32)")
found.claim(
    f"`Linear` and the dueling head agree with central differences to at most "
    f"{worst.max_rel_error:.0e} ({worst.case}'s {worst.name}; every parameter at most "
    f"{worst_param:.0e}), inside the one-step tolerance 1e-7.",
    {"largest relative error": (worst.max_rel_error, "<", TOL_STEP)},
    otherwise="A check of `Linear` or the dueling head fails")
found.claim(
    f"A bias gradient averaged instead of summed fails its check at once (relative error "
    f"{bad['b'].max_rel_error:.2f}) while `W` still passes ({bad['W'].max_rel_error:.0e}): a "
    f"check per parameter tells you *which* gradient is wrong.",
    {"b's error": (bad["b"].max_rel_error, ">", TOL_STEP),
     "W's error": (bad["W"].max_rel_error, "<", TOL_STEP)},
    otherwise="The check per parameter does not single out the wrong bias gradient")
found.show()

# %% [markdown]
# ## Exercises
# 1. Replace the central difference by a one-sided one in `numerical_grad` and redo the
#    epsilon plot: where is the best epsilon now, and why?
# 2. Put a kink inside the checked region (a relu at 0) and see the check fail at that entry.
# 3. Run `hrl-from-scratch gradcheck` and read the table for every cell of the project.

# %% [markdown]
# ### Write it yourself: the central difference
# **Task.** `f` is a scalar function of no arguments that reads the array `x`. Estimate its
# gradient entry by entry,
# $\frac{\partial f}{\partial x_k} \approx \frac{f(x + \epsilon e_k) - f(x - \epsilon e_k)}{2\epsilon}$,
# with $e_k$ the unit vector of entry $k$. Perturb `x` in place (that is what `f` reads), one
# entry at a time, and put the old value back exactly before moving on.
#
# **Signature and shapes.** `my_numerical_grad(f, x, eps=1e-6) -> grad`: `x` is a float64 array
# of any shape (a vector, a matrix, shape `(1,)`); `grad` has the shape of `x`.
#
# Replace the `raise` with your code and run the cell. `check_numerical_gradient` tries your
# function on four functions with known derivatives and at two step sizes. It compares it with
# the library's central differences and with the exact derivative, and says what is wrong if
# it recognises the mistake (a one-sided difference, a missing factor 2, `eps` ignored, `x` not
# put back, only the rows of a matrix visited).

# %%
from hrl_from_scratch.exercises import check_numerical_gradient


def my_numerical_grad(f, x, eps=1e-6):
    """Central differences: grad[k] = (f at x_k + eps - f at x_k - eps) / (2 eps), for every k."""
    raise NotImplementedError("write my_numerical_grad")


check_numerical_gradient(my_numerical_grad)

# %% [markdown]
# ### Solution
# Try the exercise first. The library's answer is `core.gradcheck.numerical_grad`. Every
# gradient check of the library is built on it, and `hrl-from-scratch gradcheck` runs it on every
# cell. Open it below.

# %%
from hrl_from_scratch.viz.source import show_solution

show_solution("numerical_grad")
