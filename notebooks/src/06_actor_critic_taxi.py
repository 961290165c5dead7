# %% [markdown]
# # 06 The M3LSTM actor-critic on the sparse taxi (Algorithm 1)
#
# **Background.** Sec. 3.4.5's taxi lives on a 1-D track. The cart sees 4 bits of its own cell
# (left edge, packet here, base here, right edge) and nothing else: not where the packet is, not
# even whether it is carrying it. To deliver it has to search, remember the pickup, turn, find
# the base and drop. Sec. 3.4.2 solves it with one M3LSTM base shared by a dueling critic and an
# actor (Fig. 23), plus a separate predictor of the next observation whose error is an intrinsic
# reward (Fig. 22). The claim: the indicators of the M3LSTM mark the subgoal (the pickup)
# without being told (Table 3, Fig. 27).
#
# **Key equations.**
# - Eq. (12), the dueling critic: $Q(s, a) = V(s) + A(s, a) - \mathrm{mean}_a A(s, a)$.
# - Algorithm 1 line 11: $r' = r + c \cdot \mathrm{error}(s' - S(s, a))$ (the predictor's
#   novelty; $c = 0$ turns it off).
# - Lines 13-14, in reverse: $q^*(t) = r(t) + \gamma \max_a Q(s_{t+1}, a)$; the default preset
#   departs to the $\lambda$-return of GAE, $A_t = \delta_t + \gamma\lambda A_{t+1}$,
#   $\delta_t = r_t + \gamma V_{t+1} - V_t$, $V = \sum_a \pi(a) Q(s, a)$.
# - Lines 15-17: critic $\frac12 (q^* - Q(s_t, a_t))^2$; actor (default) $-A_t \log\pi(a_t) -
#   \beta H(\pi)$ (the literal line 16 is the cross-entropy against $\arg\max_a A$); predictor
#   cross-entropy of the next bits plus $\frac12 (\hat r - r)^2$.

# %%
import os

from hrl_from_scratch.agents import agent_cases  # noqa: F401  (registers the gradcheck cases)
from hrl_from_scratch.agents.baselines import scripted_steps
from hrl_from_scratch.agents.config import DUELING, Config
from hrl_from_scratch.agents.curriculum import Schedule
from hrl_from_scratch.agents.evaluate import evaluate_agent, greedy_traces
from hrl_from_scratch.agents.trainer import Trainer
from hrl_from_scratch.core.gradcheck import run_case
from hrl_from_scratch.demo import FULL
from hrl_from_scratch.envs.taxi_rules import TABLE2_LAYOUT, TABLE4_LAYOUT
from hrl_from_scratch.viz.agent_figures import plot_indicators, plot_predictor, plot_q_values
from hrl_from_scratch.viz.tables import trace_table
from hrl_from_scratch.viz.training_figures import plot_critic_error, plot_length_ratio

FAST = bool(os.environ.get("HRL_FAST"))

# %% [markdown]
# ## The presets
# `dissertation` is the literal reading: 2 x 5 M3LSTM, 4 inputs, max-Q targets from a target network
# refreshed every 10 updates, the argmax-advantage actor. `default` is what learns here (2 x 8, the
# advantage actor-critic with the compositional critic of Eq. 13, an annealed lr, packet-free
# episodes and replay; `Config(**DUELING)` is the same without Eq. 13, the annealing, the
# packet-free episodes and replay); every difference is a config
# field with a `Departure:` line in `agents/config.py`.

# %%
for name, c in (("dissertation", Config.preset("dissertation")), ("DUELING", Config(**DUELING)),
                ("default", Config.preset("default"))):
    print(f"{name:12s} hidden {c.hidden_sizes} inputs {c.input_size} critic {c.critic} target "
          f"{c.critic_target} actor {c.actor_loss} agents {c.num_agents} lr {c.lr} -> {c.lr_end}")

# %% [markdown]
# ## Every new network piece has a gradient check
# The whole loss (critic + actor + entropy) through the heads and BPTT over a masked batch of
# episodes, against central differences.

# %%
worst = {name: max(r.max_rel_error for r in run_case(name))
         for name in ("agent_m3lstm_dueling_pg", "agent_predictor_m3lstm")}
print(worst)
assert all(v < 1e-5 for v in worst.values())

# %% [markdown]
# ## Train with the curriculum (length 6, then random lengths 6-15)
# Under `HRL_FAST=1` this is a few updates only; the full run is the budget of
# `hrl-from-scratch demo` (16,000 episodes on length 6, then lengths 6-15 to 72,000).

# %%
first, total = (64, 128) if FAST else (FULL["first"], FULL["total"])
config = Config.preset("default")
trainer = Trainer(config, Schedule.curriculum(first, 6, 15), seed=0)
trainer.train(total)
print(trainer.recent())

# %% [markdown]
# ## Table 3 and Table 5
# The greedy trace on Table 2's layout (base and cart at 1, packet at 7) and on Table 4's (base
# at 7, cart at 1, no packet). A trained agent walks right 6 cells, picks, walks back and drops
# (14 steps); without a packet it patrols, turning at both edges and never dropping.

# %%
(t3, t5), _ = greedy_traces(trainer.agent, trainer.predictor, config,
                            [TABLE2_LAYOUT, TABLE4_LAYOUT])
print(trace_table(t3))
print()
print(trace_table(t5))
assert t3.layout == TABLE2_LAYOUT and t3.z.shape == (t3.T, 2)
if not FAST:
    assert t3.success and t3.T == 14

# %% [markdown]
# ## Q values, indicators and the predictor (Figs. 26-28)

# %%
plot_q_values(t3)

# %%
plot_indicators(t3)

# %%
plot_predictor(t3)

# %% [markdown]
# ## Training curves (Figs. 32-34)

# %%
h = trainer.history
plot_critic_error({"episodes": h["update_episodes"], "q_error_targets": h["q_error_targets"],
                   "q_error_qstar": h["q_error_qstar"]})

# %%
plot_length_ratio({k: h[k] for k in ("episodes", "steps", "oracle_steps")},
                  "Length over oracle length during training", labels=("default agent", ""))

# %% [markdown]
# ## Greedy evaluation on fresh episodes
# Against the scripted policy (Bayes-optimal under the default start) on the same episodes, and
# the boundary alignment of each layer's indicator (the fraction of successful episodes whose
# indicator peak lies within one step of the pickup). Measured with `hrl-from-scratch demo`
# (72,000 episodes, 272 s wall on the idle 2-core machine), whose summary.json evaluates on
# seed 1: success 1.000, mean steps 11.774 against the scripted 11.774 (1.000 x), layer
# alignments 1.00 / 0.52 (best single hidden unit 0.91). `hrl-from-scratch evaluate
# runs/demo/checkpoint.npz --length 10 --episodes 1000 --seed 12345` gives 1.000 x and 1.00 /
# 0.555. Other training seeds mark the pickup less well or take more steps (notebook 07's last
# table: 1.056 x and 1.00, 1.061 x and 0.54 on seeds 1 and 2); the DUELING configuration on
# the old 28,000-episode demo reached 1.052 x with alignments 0.108 / 0.108.

# %%
report = evaluate_agent(trainer.agent, trainer.predictor, config, 10, 40 if FAST else 1000, 1)
print({k: report[k] for k in ("success_rate", "mean_steps", "mean_scripted_steps",
                              "boundary_alignment", "best_unit_alignment")})
assert 0.0 <= report["success_rate"] <= 1.0
assert len(report["boundary_alignment"]) == 2

# %% [markdown]
# ## Exercises
# 1. **Behaviour-cloning warm start.** Roll out `agents.baselines.ScriptedPolicy` on random
#    layouts, feed its actions to `agents.rollout.collect(..., follow=plans)` so the network sees
#    exactly those episodes, and train the actor's head with the cross-entropy
#    `agents.losses.argmax_advantage_loss`-style gradient against the scripted action for a few
#    hundred updates before `Trainer.train`. How many episodes to 95% does it save?
# 2. Train the `dissertation` preset (`hrl-from-scratch train --preset dissertation`). Which
#    departure (`--set actor_loss="policy_gradient"`, `--set critic_target="lambda_return"`,
#    `--set prev_action_input=true`) makes the biggest difference?
# 3. Set `intrinsic_c` to 0.05: does the predictor's novelty speed up the first deliveries?
# 4. `scripted_steps` gives the scripted policy's length on any layout: find the layouts where
#    the trained agent is slower than it (`report["steps"]` is not kept; use `greedy_traces`).

# %%
print(scripted_steps([TABLE2_LAYOUT]))

# %% [markdown]
# ### Write it yourself: the dueling head's backward
# **Task.** Eq. (12) with the mean advantage subtracted: $V = h\, w_V + b_V$,
# $A = h\, W_A + b_A$, $Q = V + (A - \mathrm{mean}_a A)$. Given $dQ$, return
# $dV = \sum_a dQ$, $dA = dQ - \mathrm{mean}_a\, dQ$, $dw_V = h^\top dV$, $db_V = \sum_{rows} dV$,
# $dW_A = h^\top dA$, $db_A = \sum_{rows} dA$, and $dh = dV\, w_V^\top + dA\, W_A^\top$.
#
# **Signature and shapes.** `my_dueling_head_backward(head, dQ, cache) -> ((dh,), grads)`, the
# method `DuelingHead.backward(self, dQ, cache)` with the head for `self`: `dQ` `(B, n_actions)`,
# `cache` is `h` `(B, n_in)`; `head.params`: `w_V` `(n_in, 1)`, `b_V` `(1,)`, `W_A`
# `(n_in, n_actions)`, `b_A` `(n_actions,)`; `grads` has the same keys and shapes.

# %%
from hrl_from_scratch.exercises import check_dueling_head_backward, check_gae


def my_dueling_head_backward(head, dQ, cache):
    """Eq. (12) backward: dV = sum_a dQ, dA = dQ - mean_a dQ; returns ((dh,), grads)."""
    raise NotImplementedError("write my_dueling_head_backward")


check_dueling_head_backward(my_dueling_head_backward)

# %% [markdown]
# **Solution.** `hrl_from_scratch.core.layers.DuelingHead.backward`.
#
# ### Write it yourself: the GAE targets
# **Task.** In reverse over each track: $\delta_t = r_t + \gamma (1 - term_t) V_{t+1} - V_t$,
# $A_t = \delta_t + \gamma \lambda (1 - end_t) A_{t+1}$ with $A_T = 0$, and the critic's target
# $y_t = A_t + V_t$; both are 0 where `mask` is False. `term` marks a delivery (no value after
# it), `end` the last step of an episode (a delivery or max steps).
#
# **Signature and shapes.** `my_lambda_returns(r, V, term, end, mask, gamma, lam) -> (A, y)`:
# `r, term, end` float `(T, B)`, `mask` bool `(T, B)`, `V` `(T + 1, B)` (the last row bootstraps
# the window's cut), `gamma, lam` floats; `A, y` `(T, B)`.

# %%
def my_lambda_returns(r, V, term, end, mask, gamma, lam):
    """GAE in reverse: delta_t = r_t + gamma (1 - term_t) V_{t+1} - V_t,
    A_t = delta_t + gamma lam (1 - end_t) A_{t+1}; returns (A, y = A + V), zero off the mask."""
    raise NotImplementedError("write my_lambda_returns")


check_gae(my_lambda_returns)

# %% [markdown]
# **Solution.** `hrl_from_scratch.agents.targets.lambda_returns`, which the actor-critic update
# calls for the critic's targets.
