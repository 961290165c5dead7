# %% [markdown]
# # 06 The M3LSTM actor-critic on the sparse taxi (Algorithm 1)
#
# **Running time**, the notebook kernel's CPU time on a 2-core machine
# (`python tools/time_lessons.py 06`): full mode (without `HRL_FAST`) about 110 s with the default
# threading and with one thread (`OMP_NUM_THREADS=1`); fast mode (`HRL_FAST=1`) about 10 s both
# ways. The library runs its training on one BLAS thread whatever the threading (`HRL_THREADS=N`
# asks for more). On an idle machine the wall-clock time is about the CPU time. Full mode trains the
# `default` agent exactly as `hrl-from-scratch demo` does (72,000 episodes); fast mode loads the
# shipped agent `taxi_agent`, that training run (seed 0) as made on the machine that exported it,
# with its training history. Every number below is printed by the run in front of you.

# %%
import os

import numpy as np
from IPython.display import Markdown, display

from hrl_from_scratch.agents import (
    agent_cases,  # noqa: F401  (registers the gradcheck cases)
    losses,
    targets,
)
from hrl_from_scratch.agents.actor_critic import segment_value_grads
from hrl_from_scratch.agents.config import Config
from hrl_from_scratch.agents.curriculum import Schedule
from hrl_from_scratch.agents.evaluate import evaluate_agent
from hrl_from_scratch.agents.networks import CompositionalCritic
from hrl_from_scratch.agents.patrol import (
    packet_free_layouts,
    patrol_rows,
    patrol_summary,
    patrol_table,
)
from hrl_from_scratch.agents.trainer import Trainer
from hrl_from_scratch.core.gradcheck import run_case
from hrl_from_scratch.demo import FULL, phase_history, table_traces
from hrl_from_scratch.envs.taxi_rules import DROP, TABLE2_LAYOUT, TABLE4_LAYOUT
from hrl_from_scratch.pretrained import load
from hrl_from_scratch.viz.agent_figures import (
    plot_discrete_indicators,
    plot_indicators,
    plot_predictor,
    plot_q_values,
)
from hrl_from_scratch.viz.findings import Findings
from hrl_from_scratch.viz.source import show_source
from hrl_from_scratch.viz.style import show_figures_inline
from hrl_from_scratch.viz.tables import trace_table, trace_table_figure
from hrl_from_scratch.viz.taxi import plot_track
from hrl_from_scratch.viz.training_figures import (
    plot_critic_error,
    plot_length_ratio,
    scripted_ratio,
)

show_figures_inline()
FAST = bool(os.environ.get("HRL_FAST"))


# %% [markdown]
# ## Background
# Sec. 3.4.5's taxi lives on a 1-D track. The cart sees 4 bits of its own cell (left edge,
# packet here, base here, right edge) and nothing else. It does not see where the packet is,
# and it does not even see whether it is carrying it. To deliver, it has to search, remember
# the pickup, turn, find the base and drop. Sec. 3.4.2 solves this with one M3LSTM base (notebook
# 05). A critic and an actor share that base (Fig. 23), and a separate predictor of the next
# observation supplies an intrinsic reward (Fig. 22). The claim to test: the indicators of the
# M3LSTM mark the subgoal, the pickup, without being told (Table 3, Fig. 27).
#
# Table 2's layout (Fig. 24): the base and the cart at cell 1, the packet at 7. Above each cell
# are its code and the 4 bits the cart reads there. Most cells read 0000.

# %%
fig, _ = plot_track(TABLE2_LAYOUT, title="Fig. 24: Table 2's layout (oracle view)")
fig

# %% [markdown]
# ## Key equations
# - Eq. (12), the dueling critic: $Q(s, a) = V(s) + A(s, a) - \mathrm{mean}_{a'} A(s, a')$. The
#   mean is subtracted because otherwise $V$ and $A$ cannot be identified from $Q$.
# - Eq. (13), the compositional critic: the state value is a sum of one part per layer,
#   $V(s) = \sum_l V_l(s)$, each read from its own layer's hidden state (the telescoping
#   reading below says what each part predicts). The `default` preset uses this critic.
# - Algorithm 1 line 11: $r' = r + c \cdot \mathrm{error}(s' - S(s, a))$, the predictor's
#   novelty. The default keeps $c = 0$.
# - Lines 13-14, in reverse: $q^*(t) = r(t) + \gamma \max_a Q(s_{t+1}, a)$. The default preset
#   departs to the $\lambda$-return computed by GAE (below), with $V = \sum_a \pi(a) Q(s, a)$.
# - Lines 15-17: the critic's loss is $\frac12 (q^*_t - Q(s_t, a_t))^2$. The actor's loss
#   (default) is $-A_t \log\pi(a_t) - \beta H(\pi)$; the literal line 16 is the cross-entropy
#   against $\arg\max_a A$. The predictor's loss is the cross-entropy of the next bits plus
#   $\frac12 (\hat r - r)^2$.

# %% [markdown]
# **The $\lambda$-return and GAE.** The one-step target $r_t + \gamma V_{t+1}$ leans on the
# critic's own guess $V_{t+1}$ (biased while the critic is wrong); the full return
# $\sum_k \gamma^k r_{t+k}$ uses only rewards (unbiased, but noisy). The $\lambda$-return
# mixes them: $G^\lambda_t = r_t + \gamma\,[(1 - \lambda) V_{t+1} + \lambda G^\lambda_{t+1}]$,
# so $\lambda = 0$ is the one-step target and $\lambda = 1$ the full return. Generalised
# advantage estimation (GAE) computes the same thing in reverse from the one-step errors
# $\delta_t = r_t + \gamma V_{t+1} - V_t$: $A_t = \delta_t + \gamma\lambda A_{t+1}$, and then
# $G^\lambda_t = A_t + V_t$. $A_t$ is the actor's advantage, $q^*_t = A_t + V_t$ the critic's
# target.

# %% [markdown]
# **The telescoping reading of Eq. (13).** Let $e_l(t)$ be the step at which the layer-$l$
# segment holding $t$ closes (a layer's segment closes at $t$ when $z^l_t = 1$), and
# $C^l_t = \sum_{u=t}^{e_l(t)} \gamma^{u-t} r_u$ the discounted reward up to there, with
# $C^0_t = 0$. Part $l$ is trained on $y^l_t = C^l_t - C^{l-1}_t$, the reward between the end of
# the layer-$(l-1)$ segment and the end of the layer-$l$ segment; the top part gets the rest,
# $y^L_t = q^*_t - C^{L-1}_t$. Summed over the layers the differences cancel pairwise (they
# telescope): $\sum_l y^l_t = q^*_t$, so every reward is counted once and the parts add up to
# the return that $Q$ is regressed on. The lower parts' targets are rewards actually received,
# while $q^*_t$ bootstraps from the critic's own values (the default's $\lambda$-return, the
# literal max-Q target), so the top part $V_L$ also absorbs the error of that bootstrap.

# %% [markdown]
# **The oracle MDP.** The agent sees 4 bits; an oracle sees the whole state (cart cell, packet
# cell or "on the cart", base cell). On that fully observed, deterministic MDP value iteration
# solves Eq. (11) exactly: $Q^*(s, a) = R(s, a) + \gamma \max_{a'} Q^*(s', a')$, with no
# successor after a delivery. $Q^*$ is the yardstick of Fig. 33. The agent cannot reach it
# while it does not know where the packet is: its critic can only be right on average over
# the places the packet might be.

# %% [markdown]
# ## Algorithm 1, line by line
# The dissertation's pseudocode (Sec. 3.4.3), quoted, with the code that implements each line.
# Lines 1-12 set up and collect the episodes:
#
# | line | Algorithm 1 | implemented by |
# |---|---|---|
# | 1 | Initialize networks, actor, critic, predictor, replay store, Adam optimizers | `Trainer.__init__`: `build_networks`, `Adam`, `TrajectoryStore` |
# | 2 | Initialize learning rate 0.001, gamma 0.95, penalty -0.05, max num of steps, experience replay max size and mixing ratio | `Config.preset(...)` in `agents/config.py` |
# | 3 | For trail in trails | `Trainer.train`, one `Trainer.update` per batch of $B$ trails |
# | 4 | Initialize world to length of track, random positions of cart and packet and base ... initial state $s_0$ | `envs.taxi_rules.sample_layout` |
# | 5 | For steps until goal or max steps | the loop of `agents.rollout.collect` |
# | 6 | $s$ = get observable features of external part of factored state | `VectorTaxi` observations, `rollout.make_input` |
# | 7 | $q = \max(Q(s, [a]) = V + A)$ with some noise added in $[q]$ | `agent.heads` (the critic) in `collect`; literally `action_choice.noisy_argmax_q`, the default's noise is `eps` in `rollout.choose` |
# | 8 | $a = \mathrm{argmax}(A(s))$ or $a$ = good trajectories$(s_0, s)$ | `rollout.choose` (the actor's policy) or `noisy_argmax_q`; `TrajectoryStore.choose` and `collect(..., follow=...)` |
# | 9 | $s'$ = world$(a)$ | `VectorTaxi.step` |
# | 10 | $s'', r = S(s, a)$ predictor | `actor_critic.predictor_step` |
# | 11 | $r' = r + c \cdot \mathrm{error}(s - s')$ | `r_prime = ro.rewards + c.intrinsic_c * err` in `Trainer.update` |
# | 12 | If goal, break, record trajectory $(s_0, [a])$ | `collect` stops when every track is done; `TrajectoryStore.record` |

# %% [markdown]
# Lines 13-19 learn from them:
#
# | line | Algorithm 1 | implemented by |
# |---|---|---|
# | 13 | For reverse steps | the reversed loops of `agents/targets.py` |
# | 14 | $q(s,a,t)^* = r(t) + \gamma \max(q(s,a,t+1))$ | `targets.max_q_targets` (literal), `targets.lambda_returns` (default) |
# | 15 | $\mathrm{error}(q, t) = q(s,a,t)^* - Q(s,a,t)$ | `losses.critic_loss` |
# | 16 | $\mathrm{error}(a, t) = a(t) - \mathrm{argmax}(A(t))$ | `losses.argmax_advantage_loss` (literal), `losses.policy_gradient_loss` (default) |
# | 17 | $\mathrm{error}(s, t) = s(t) - S(t)$ | `losses.predictor_loss` |
# | 18 | Gradient descent Q, A, S, with errors above | `actor_critic.gradients` (BPTT through the base), `Adam.step` |
# | 19 | Adjust exploration noise, mixing of experience replay | `Trainer.exploration`, `replay.decayed` |
#
# ## The code
# One update is lines 4-19 for $B$ episodes in lockstep. The comments carry the line numbers:

# %%
show_source(Trainer.update)

# %% [markdown]
# Lines 13-14: the targets in reverse. The literal one-step max-Q backup:

# %%
show_source(targets.max_q_targets)

# %% [markdown]
# The default's $\lambda$-return, with GAE (Schulman et al. 2016). The one-step error is
# $\delta_t = r_t + \gamma (1 - term_t) V_{t+1} - V_t$. The advantage is its discounted sum up to
# the end of the episode, $A_t = \sum_{l \ge 0} (\gamma \lambda)^l \delta_{t+l}$. Split off the
# first term: $A_t = \delta_t + \gamma\lambda \sum_{l \ge 0} (\gamma\lambda)^l \delta_{t+1+l} =
# \delta_t + \gamma \lambda A_{t+1}$. So one loop from the last step down computes all of them,
# with $A_T = 0$, and $(1 - end_t)$ stops the sum at an episode's end:
# $A_t = \delta_t + \gamma\lambda (1 - end_t) A_{t+1}$. The critic's target is $y_t = A_t + V_t$;
# both are 0 where a track has already finished (`mask` False). You write it in the exercise at
# the end; its code is shown after it.

# %% [markdown]
# Lines 15-17: the three errors as losses, each with its gradient:

# %%
show_source(losses.critic_loss)
show_source(losses.policy_gradient_loss)
show_source(losses.predictor_loss)

# %% [markdown]
# Eq. (13): the compositional critic sums one value per layer.

# %%
show_source(CompositionalCritic.forward)

# %% [markdown]
# The telescoping targets of its parts, $y^l_t = C^l_t - C^{l-1}_t$ and
# $y^L_t = q^*_t - C^{L-1}_t$:

# %%
show_source(targets.telescoping_targets)

# %% [markdown]
# Each layer's value $V_l$ is regressed on its part $y^l$:

# %%
show_source(segment_value_grads)

# %% [markdown]
# ## The presets
# `dissertation` is the literal reading: a 2 x 5 M3LSTM, 4 inputs, max-Q targets from a target
# network refreshed every 10 updates, and the argmax-advantage actor. `default` is what learns
# here: 2 x 8, the advantage actor-critic with the compositional critic of Eq. (13), an
# annealed lr, packet-free episodes and replay. Every difference is a config field with a
# `Departure:` line in `agents/config.py`.

# %%
for name in ("dissertation", "default"):
    c = Config.preset(name)
    print(f"{name:12s} layers {', '.join(map(str, c.hidden_sizes))} inputs {c.input_size} critic {c.critic} target "
          f"{c.critic_target} actor {c.actor_loss} agents {c.num_agents} lr {c.lr} -> {c.lr_end}")

# %% [markdown]
# ## Checks: every network piece has a gradient check
# The whole loss (critic + actor + entropy) through the heads and BPTT over a masked batch of
# episodes, against central differences; and the predictor.

# %%
worst = {name: max(r.max_rel_error for r in run_case(name))
         for name in ("agent_m3lstm_dueling_pg", "agent_predictor_m3lstm")}
for name, err in worst.items():
    print(f"{name:26s} worst relative error {err:.1e}")
assert all(v < 1e-5 for v in worst.values())

# %% [markdown]
# ## Train with the curriculum (length 6, then random lengths 6-15)
# Full mode trains 16,000 episodes on length 6, then lengths 6-15 up to 72,000 episodes, the
# budget of `hrl-from-scratch demo`. Fast mode loads the checkpoint of that run.

# %%
config, NOTE = Config.preset("default"), ""
if FAST:
    shipped = load("taxi_agent")
    trainer, history = shipped.model, shipped.history
    WHO = "the shipped agent `taxi_agent` (training seed 0)"
    print("loaded the shipped agent, made by:", shipped.info["training_command"])
    changed = sorted(k for k, v in config.to_dict().items() if trainer.config.to_dict()[k] != v)
    if changed:  # the package's checkpoint predates a change of the default preset
        NOTE = f"  [fast mode: the shipped agent's preset differs from today's in {changed}]"
        config = trainer.config
else:
    trainer = Trainer(config, Schedule.curriculum(FULL["first"], 6, 15), seed=0)
    trainer.train(FULL["total"])
    history = trainer.history
    WHO = "the agent this run trained (training seed 0)"
assert trainer.config == config and trainer.episodes == FULL["total"]
recent_success, recent_ratio = trainer.recent()
print(f"{trainer.episodes:,} episodes; over the last 200: success {recent_success:.3f}, length "
      f"over oracle length {recent_ratio:.3f}{NOTE}")

# %% [markdown]
# ## Results: Table 3 and Table 5
# These are the greedy traces on Table 2's layout (base and cart at 1, packet at 7) and on
# Table 4's (base at 7, cart at 1, no packet). The optimal trace walks right 6 cells, picks,
# walks back and drops: 14 steps. Without a packet the agent should patrol, turning at both
# edges and never dropping.

# %%
t3, t5 = table_traces(trainer)
print(trace_table(t3, action_names=True))
print(f"{'delivered' if t3.success else 'not delivered'} in {t3.T} steps (optimal 14){NOTE}")
assert t3.layout == TABLE2_LAYOUT and t3.z.shape == (t3.T, 2)
assert t3.success
trace_table_figure(t3, "Table 3: greedy trace on Table 2's layout")

# %%
print(f"edge turns at steps {', '.join(map(str, t5.edge_turn_steps.tolist())) or 'none'}; "
      f"drops: {int(np.sum(t5.actions == DROP))}{NOTE}")
assert t5.layout == TABLE4_LAYOUT
trace_table_figure(t5, "Table 5: greedy trace on Table 4's layout (no packet)")

# %% [markdown]
# One layout says little. The same greedy run on every packet-free layout of lengths 6-15 with
# base and cart on the cells training starts them from (112 layouts) counts, per length, how
# many patrol: turn at both edges and press neither pick nor drop in the whole capped episode.

# %%
patrol = patrol_rows(trainer.agent, trainer.predictor, config,
                     packet_free_layouts(range(6, 16), "start"))
print(patrol_table(patrol) + NOTE)

# %% [markdown]
# ## Results: Q values, indicators and the predictor (Figs. 26-29)
# Fig. 29 draws the indicators as levels, one panel per layer, as the dissertation draws its
# discrete gates. The `default` agent's gates are soft, so these levels are soft values; runs
# with discrete gating are in `docs/experiments/curriculum_transfer_variants.md`.

# %%
plot_q_values(t3)

# %%
pick = int(np.argmax(t3.has_packet)) - 1            # the step whose action picked the packet
q_taken = t3.Q[np.arange(t3.T), t3.actions]
spread = t3.Q[:pick].max(axis=1) - t3.Q[:pick].min(axis=1)
display(Markdown(
    f"**Reading Fig. 26.** Before the pickup (steps 0-{pick - 1}) the four actions' values lie "
    f"within {spread.max():.2f} of each other and stay near {q_taken[:pick].mean():.2f}: "
    f"searching, the critic cannot tell where the packet is. Once the packet is on the cart, "
    f"the taken action's Q rises step by step, from {q_taken[pick + 1]:.2f} to "
    f"{q_taken[-1]:.2f} at the drop, as the delivery comes closer."))

# %%
plot_indicators(t3)

# %%
plot_predictor(t3)

# %%
seen = t3.observations[1:, 1]
p_seen = t3.p_next_obs[:-1, 1]
display(Markdown(
    f"**Reading Fig. 28.** While searching, the predictor gives the packet at most "
    f"{p_seen[:pick].max():.2f} probability of appearing at the next step, and "
    f"{p_seen[pick - 1]:.2f} just before it appears: it has learnt that the packet can be "
    f"anywhere, not where it is. Its reward prediction stays near the step penalty "
    f"({np.median(t3.p_reward[:-1]):.2f} median) and rises to {t3.p_reward[-1]:.2f} at the "
    f"drop, against the {t3.rewards[-1]:.2f} received."))

# %%
plot_discrete_indicators(t3)

# %% [markdown]
# ## Results: training curves (Figs. 32-34)
# The critic's error over training, against its own targets and against $Q^*$ of the oracle
# MDP (value iteration), and the length ratio during the first phase. Notebook 07 shows the
# second phase (Fig. 35). In Fig. 34 the dashed line is the Bayes-optimal scripted policy's
# ratio on length 6, the best a policy that has to search can do on average; the oracle's
# 1 is out of reach.

# %%
plot_critic_error({"episodes": history["update_episodes"],
                   "q_error_targets": history["q_error_targets"],
                   "q_error_qstar": history["q_error_qstar"]})

# %%
ep_u = np.asarray(history["update_episodes"])
err_t, err_q = np.asarray(history["q_error_targets"]), np.asarray(history["q_error_qstar"])
last = ep_u > ep_u[-1] - 5000
display(Markdown(
    f"**Reading Figs. 32-33.** The error against Q* peaks at {err_q.max():.2f} (episode "
    f"{int(ep_u[np.argmax(err_q)]):,}), while the first deliveries are learnt and the values move "
    f"fast, and falls to {err_q[last].mean():.2f} over the last 5,000 episodes. Against its "
    f"own reverse targets the critic ends at {err_t[last].mean():.2f}. The targets are "
    f"noisy samples of the return, and Q* knows where the packet is, so neither error can "
    f"reach 0."))

# %%
plot_length_ratio(phase_history(history, 0, FULL["first"]),
                  "Fig. 34: length over oracle length on length 6",
                  labels=("default agent", ""), window=400,
                  reference=("scripted policy\n(Bayes-optimal)", scripted_ratio([6])))

# %% [markdown]
# ## Results: greedy evaluation on fresh episodes
# The agent is compared with the scripted policy, which is Bayes-optimal under the default
# start, on the same 1,000 length-10 episodes (evaluation seed 12345). Does an indicator mark
# the subgoal? Count every step where a layer's indicator fires ($z > 0.5$) as a predicted
# boundary, match each to a pickup within one step (one to one), and score precision, recall
# and F1 over all episodes (`boundary_prf`). F1 is 1 only if the indicator fires at the pickup
# and nowhere else. A weaker measure, `boundary_alignment`, asks only whether the indicator's
# largest departure from its median lies within one step of the pickup.

# %%
report = evaluate_agent(trainer.agent, trainer.predictor, config, 10, 1000, seed=12345)
print(f"success {report['success_rate']:.3f}, mean steps {report['mean_steps']:.3f} against "
      f"the scripted {report['mean_scripted_steps']:.3f} "
      f"({report['mean_steps'] / report['mean_scripted_steps']:.3f} x){NOTE}")
prf, best = report["boundary_prf"], report["best_f1_layer"]


def fmt(v):
    return "-" if v is None else f"{v:.3f}"  # None: the indicator never fires


print(f"best indicator: layer {best + 1}, F1 {fmt(report['best_f1'])} against the pickup{NOTE}")
for layer, (score, align) in enumerate(zip(prf, report["boundary_alignment"])):
    print(f"  layer {layer + 1}: precision {fmt(score['precision'])}, recall "
          f"{fmt(score['recall'])}, F1 {fmt(score['f1'])}; alignment {fmt(align)}")
unit = report["best_unit_alignment"]
if unit is not None:
    print(f"best single hidden unit on the alignment measure: unit {unit['unit']}, alignment "
          f"{unit['alignment']:.3f}")
assert report["success_rate"] == 1.0

# %% [markdown]
# ## What we found

# %%
ratio = report["mean_steps"] / report["mean_scripted_steps"]
found = Findings(f"Measured by this run, on {WHO}.")
found.claim(
    f"It delivers in {report['success_rate']:.1%} of the 1,000 length-10 episodes, at "
    f"{report['mean_steps']:.2f} steps on average against the scripted policy's "
    f"{report['mean_scripted_steps']:.2f} ({ratio:.3f} x).",
    {"success": (report["success_rate"], ">=", 0.99), "steps / scripted": (ratio, "<=", 1.05)},
    otherwise="It does not solve the length-10 taxi at the scripted policy's pace")
optimal = [int(a) for a in t3.actions] == [1] * 6 + [2] + [0] * 6 + [3]
found.claim(
    f"Its Table 3 trace is the optimum: right x6, pick, left x6, drop, {t3.T} steps. The "
    f"indicators reach {t3.z[pick, 0]:.2f} and {t3.z[pick, 1]:.2f} at the pick.",
    {"the optimal 14-step trace": (optimal, "==", True)},
    otherwise=f"Its Table 3 trace is not the optimum ({t3.T} steps against 14)")
best_score = prf[best]
found.claim(
    f"The layer-{best + 1} indicator marks the pickup best: F1 {fmt(best_score['f1'])} "
    f"(precision {fmt(best_score['precision'])}, recall {fmt(best_score['recall'])}). "
    + " ".join(f"Layer {l + 1}: precision {fmt(sc['precision'])}, recall {fmt(sc['recall'])}."
               for l, sc in enumerate(prf) if l != best),
    {"best F1": (report["best_f1"], ">=", 0.8)},
    otherwise="No indicator marks the pickup well in this run")
drops = int(np.sum(t5.actions == DROP))
patrolling = patrol_summary(patrol)
found.claim(
    f"Without a packet the agent patrols: on Table 4's layout it turns at steps "
    f"{', '.join(map(str, t5.edge_turn_steps.tolist())) or 'none'} and presses drop {drops} "
    f"times; over the 112 packet-free start layouts {patrolling['patrol']} patrol, "
    f"{patrolling['with_drop']} press drop and {patrolling['with_pick']} press pick.",
    {"drops on Table 4's layout": (drops, "==", 0),
     "patrolling start layouts": (patrolling["patrol"], "==", patrolling["layouts"])},
    otherwise="Without a packet the agent does not patrol everywhere")
found.show()

# %% [markdown]
# **Other training seeds and other machines.** Not measured by this notebook: the demo's training
# with seeds 0-2 (`hrl-from-scratch train --schedule 6:16000,6-15 --episodes 72000 --seed S`,
# then `hrl-from-scratch evaluate ... --length 10 --episodes 1000 --seed 12345`, as listed in
# `docs/reproducing.md`):
#
# | training seed | success | mean steps / scripted | best layer: precision / recall / F1 |
# |---|---|---|---|
# | 0 | 1.000 | 1.019 | layer 2: 1.000 / 1.000 / 1.000 |
# | 1 | 1.000 | 1.019 | layer 2: 1.000 / 0.872 / 0.932 |
# | 2 | 1.000 | 1.019 | layer 2: 0.273 / 0.729 / 0.397 |
#
# Seed 2's upper indicator also fires at edge turns, so whether the indicator marks the
# subgoal depends on the seed. Seed 0 on another CPU can differ in detail: floating-point
# results differ in the last bit between CPUs and BLAS builds, and 72,000 episodes of training
# amplify that (two machines' training histories of the same run first differed at entry 2, by
# 2.2e-16, and their agents differed in Table 5 and in the indicator's precision).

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
from hrl_from_scratch.agents.baselines import scripted_steps  # for exercise 4

print("scripted steps on Table 2's layout:", scripted_steps([TABLE2_LAYOUT])[0])

# %% [markdown]
# ### Write it yourself: the dueling head's backward
# **Task.** Eq. (12) with the mean advantage subtracted: $V = h\, w_V + b_V$,
# $A = h\, W_A + b_A$, $Q = V + (A - \mathrm{mean}_a A)$. Given $dQ$, return (lesson 00 derives
# each term)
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
# ### Solution
# Try the exercise first. The library's answer is `core.layers.DuelingHead.backward`. Open it
# below.

# %%
from hrl_from_scratch.viz.source import show_solution

show_solution("dueling_head_backward")

# %% [markdown]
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
# ### Solution
# Try the exercise first. The library's answer is `agents.targets.lambda_returns`. The
# actor-critic update calls it for the critic's targets. Open it below.

# %%
show_solution("lambda_returns")
