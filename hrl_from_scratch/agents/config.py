"""Every hyperparameter of the taxi actor-critic (Algorithm 1, Sec. 3.4.2-3.4.5) in one dataclass.

Values the dissertation gives are the defaults of the `dissertation` preset: gamma 0.95, step
penalty -0.05, Adam at lr 1e-3 (Algorithm 1 line 2), 8 agents (Sec. 3.4.4), 2 layers of 5 units
with peepholes (Sec. 3.4.4), one indicator per layer and 4 inputs (Sec. 3.4.2, Fig. 23), the
predictor with 8 inputs. Read literally, the action is the argmax of the critic's noisy Q values
(lines 7-8, agents/action_choice.py), the critic is trained on the reverse max-Q targets of line
14 from a target network, the actor on "a(t) - argmax A(t)" (line 16), and the replay store has
a maximum size (line 2).

The `default` preset is the M3LSTM agent that came closest to the subgoal-discovery targets
within the demo's budget (2 x 8 soft gates, the compositional critic of Eq. 13, packet-free
episodes and replay); docs/experiments/subgoal_discovery.md has the measurements. Each of its
differences from the literal reading is a field below with a `Departure:` line.
"""

import dataclasses
from dataclasses import dataclass

from hrl_from_scratch.core.validate import check_choice, check_float, check_int

ARCHS = ("m3lstm", "lstm")
ACTOR_LOSSES = ("policy_gradient", "argmax_advantage")
CRITIC_TARGETS = ("lambda_return", "max_q")
CRITICS = ("dueling", "compositional")
ACTION_CHOICES = ("noisy_argmax_q", "actor")


@dataclass
class Config:
    """Hyperparameters; `Config.preset(name, **overrides)` builds a named set."""

    # ---- network (Figs. 22, 23)
    arch: str = "m3lstm"              # "lstm": the flat baseline (one LSTM layer, no indicators)
    hidden_sizes: tuple = (5, 5)      # M3LSTM units per layer; for "lstm" one entry
    gating: str = "soft"              # Sec. 3.4.5: the taxi results use gradual (soft) gates
    slope: float = 1.0                # hard sigmoid slope of z
    # The text is silent on the slope; slope_end > slope anneals it linearly up to slope_end
    # (HM-LSTM's slope annealing, rnn/slope.py), off by default.
    slope_end: float = 0.0
    slope_anneal_episodes: int = 50_000   # episodes (all agents) over which it rises
    peepholes: bool = False           # Sec. 3.4.4: "two layers with peepholes" (dissertation)
    z_bias: float = 0.0               # initial bias of every indicator's pre-activation
    # Fig. 23 gives every layer an indicator; False drops the top layer's (the HM-LSTM's choice:
    # the top layer then only updates when the layer below fires, or copies).
    top_indicator: bool = True
    z_penalty: float = 0.0            # Departure when > 0: L1 cost on the indicators (sparsity)
    z_penalty_start: int = 0          # episodes (all agents) before which the cost is off
    prev_action_input: bool = False   # Departure (default preset): feed a_{t-1} one-hot, see below
    prev_reward_input: bool = False   # Departure (default preset): feed r_{t-1}
    critic: str = "dueling"           # "compositional": Eq. (13), one value head per layer
    # (for arch "lstm", which has no indicator, Eq. 13 with one layer and one segment per episode)
    # ---- rewards and targets (Algorithm 1 lines 2, 11, 13-14)
    gamma: float = 0.95
    step_penalty: float = -0.05
    delivery_reward: float = 1.0
    max_steps_factor: int = 4          # an episode ends after max_steps_factor * length steps
    intrinsic_c: float = 0.0           # r' = r + c * error (line 11); 0 turns it off
    critic_target: str = "max_q"       # line 14 literally; "lambda_return": Departure
    gae_lambda: float = 0.95
    target_every: int = 10             # refresh the target network every K updates (Sec. 3.3.3)
    # ---- losses (lines 15-18)
    actor_loss: str = "argmax_advantage"   # line 16 literally; "policy_gradient": Departure
    entropy_coef: float = 0.0
    value_coef: float = 0.5
    lr: float = 1e-3
    lr_end: float = 0.0               # > 0: lr decays linearly to lr_end (Departure, see below)
    lr_decay_start: int = 0           # episodes (all agents) at which the lr decay begins
    lr_decay_episodes: int = 1        # episodes over which lr falls from lr to lr_end
    clip_norm: float = 1.0
    # ---- batch, exploration, replay (lines 3, 7, 8, 19)
    num_agents: int = 8
    # lines 7-8 "noisy_argmax_q": a = argmax_a (Q + tau Gumbel), tau the eps schedule below;
    # "actor" (Departure, the value older checkpoints were trained with): sample the actor's
    # softmax, eps of the actions uniformly random
    action_choice: str = "actor"
    eps_start: float = 0.5            # exploration: noise temperature or uniform share (line 7)
    eps_end: float = 0.0              # 0: 1 / (length + 2), about one random action an episode
    eps_decay_episodes: int = 50_000  # episodes (all agents) over which eps decays to eps_end
    replay_start: float = 0.0         # share of tracks replaying a good trajectory (line 8)
    replay_decay_episodes: int = 20_000
    replay_max_size: int = 0          # line 2's maximum size, initial states kept (0: no limit)
    # ---- world (line 4)
    start: str = "default"
    p_no_packet: float = 0.0
    # ---- trainer
    checkpoint_every: int = 50        # updates between checkpoints
    history_every: int = 1            # updates between logged critic errors

    def __post_init__(self):
        self.hidden_sizes = tuple(int(h) for h in self.hidden_sizes)
        check_choice("arch", self.arch, ARCHS)
        check_choice("gating", self.gating, ("soft", "discrete"))
        check_choice("critic", self.critic, CRITICS)
        check_choice("critic_target", self.critic_target, CRITIC_TARGETS)
        check_choice("actor_loss", self.actor_loss, ACTOR_LOSSES)
        check_choice("action_choice", self.action_choice, ACTION_CHOICES)
        check_int("replay_max_size", self.replay_max_size, low=0)
        check_int("z_penalty_start", self.z_penalty_start, low=0)
        check_choice("start", self.start, ("default", "random"))
        for h in self.hidden_sizes:
            check_int("hidden_sizes", h, low=1)
        if self.arch == "lstm" and len(self.hidden_sizes) != 1:
            raise ValueError(f"hidden_sizes: expected one size for arch 'lstm', got "
                             f"{self.hidden_sizes}")
        check_int("num_agents", self.num_agents, low=1)
        check_int("target_every", self.target_every, low=1)
        check_int("max_steps_factor", self.max_steps_factor, low=1)
        check_float("gamma", self.gamma, low=0.0, high=1.0)
        check_float("gae_lambda", self.gae_lambda, low=0.0, high=1.0)
        check_float("lr", self.lr, low=0.0, low_open=True)
        check_float("lr_end", self.lr_end, low=0.0)
        check_int("lr_decay_start", self.lr_decay_start, low=0)
        check_int("lr_decay_episodes", self.lr_decay_episodes, low=1)
        check_float("slope", self.slope, low=0.0, low_open=True)
        check_float("slope_end", self.slope_end, low=0.0)
        check_int("slope_anneal_episodes", self.slope_anneal_episodes, low=1)
        check_float("clip_norm", self.clip_norm, low=0.0, low_open=True)
        check_float("eps_start", self.eps_start, low=0.0, high=1.0)
        check_float("eps_end", self.eps_end, low=0.0, high=1.0)
        check_float("replay_start", self.replay_start, low=0.0, high=1.0)
        check_float("p_no_packet", self.p_no_packet, low=0.0, high=1.0)

    @property
    def input_size(self):
        """4 observation bits (+ 4 for a_{t-1} one-hot, + 1 for r_{t-1})."""
        return 4 + 4 * self.prev_action_input + self.prev_reward_input

    def to_dict(self):
        d = dataclasses.asdict(self)
        d["hidden_sizes"] = list(self.hidden_sizes)
        return d

    @classmethod
    def from_dict(cls, d):
        names = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(d) - names)
        if unknown:
            raise ValueError(f"config: unknown keys {unknown}")
        return cls(**d)

    def replace(self, **changes):
        return dataclasses.replace(self, **changes)

    @classmethod
    def preset(cls, name, **overrides):
        """'dissertation' (literal 2x5 M3LSTM), 'default', 'dueling' (the default up to the
        28k-episode demo), 'compositional' or 'subgoal' (see the dicts below); overrides win."""
        check_choice("preset", name, tuple(PRESETS))
        return cls.from_dict({**PRESETS[name], **overrides})   # unknown keys: ValueError


# The text names a replay mixing ratio, a replay maximum size and an intrinsic-reward weight c
# but gives no values; the dissertation preset turns them on with these choices (1,000 initial
# states is about a fifth of the layouts of lengths 6-15).
DISSERTATION = dict(peepholes=True, action_choice="noisy_argmax_q", replay_start=0.25,
                    replay_max_size=1000, intrinsic_c=0.05)

# DUELING: the default agent up to the 28,000-episode demo (dueling critic, fixed lr,
# exploration down to 0 by 40k episodes); each entry below differs from the literal reading.
# Departure: prev_action_input / prev_reward_input. With exploration noise the network cannot
# know which action was taken unless it is told; the 4-input actor of Fig. 23 then learns from
# actions it cannot see. Feeding a_{t-1} and r_{t-1} (as most recurrent agents do) fixes it.
# Departure: actor_loss "policy_gradient" with an entropy bonus and critic_target "lambda_return"
# (GAE, lambda 0.95) bootstrapped from the online network (target_every 1): the literal
# argmax-advantage actor and one-step max-Q targets of lines 14 and 16 did not learn in
# calibration; an advantage actor-critic does.
# Departure: action_choice "actor": the action is sampled from the actor's softmax (its argmax
# in evaluation), mixed with eps of uniformly random actions, in place of lines 7-8's noisy argmax
# of the critic's Q; the policy-gradient actor needs actions drawn from its own policy.
# Departure: the policy-gradient loss treats every action as drawn from pi, with no importance
# correction: the eps-uniform actions (behaviour (1 - eps) pi + eps / 4) and the replayed actions
# of line 8 (behaviour: the stored sequence, probability 1) bias the gradient towards them, so
# replay acts as an imitation term for the shortest trajectories found; both decay to (almost)
# nothing during training.
# Departure: replay_max_size 0 (no limit; line 2 sets one but gives no value).
# Departure: hidden_sizes (8, 8): 2 x 5 stayed below the targets in calibration.
# Departure: num_agents 32 (the text's 8): the loop over time costs nearly the same for 8 or 32
# tracks (measured on length 6: 96 episodes/s with 16 tracks, 230 with 32; loaded machine).
# Departure: lr 3e-3 (Algorithm 1 line 2: 1e-3) and eps from 0.1: faster on this task.
# Departure: replay_start 0 and intrinsic_c 0 (fields left at their off values): the advantage
# actor-critic learns without them; the dissertation preset has them on.
# With the demo's old budget (6:16000,6-15 to 28,000 episodes, seed 0) it reached 100% success
# on length 10 at 1.054 x the scripted mean steps, layer alignments 0.11 / 0.11.
DUELING = dict(hidden_sizes=(8, 8), prev_action_input=True, prev_reward_input=True,
               critic_target="lambda_return", actor_loss="policy_gradient", target_every=1,
               entropy_coef=0.01, num_agents=32, eps_start=0.1, eps_end=0.0,
               eps_decay_episodes=40_000, clip_norm=1.0, lr=3e-3, action_choice="actor")

# The compositional preset (an earlier default, 6:16000,6-15 to 72,000
# episodes): DUELING with the Eq. (13) compositional critic, exploration decayed to 0.01 by 30k
# episodes and the lr annealed from 3e-3 to 3e-4 over episodes 30k-72k.
# Measured with `hrl-from-scratch train --preset compositional --schedule 6:16000,6-15
# --episodes 72000 --seed S --out DIR` and `hrl-from-scratch evaluate DIR/checkpoint.npz
# --length 10 --episodes 1000 --seed 12345 --json` (100% success on every seed): mean steps over
# the scripted policy's 1.036 / 1.027 / 1.033 / 1.018 / 1.000 on training seeds 0-4, best
# layer's pickup alignment 0.88 / 1.00 / 0.23 / 0.32 / 0.55; 191-286 s of CPU each (loaded
# machine). Table 4's layout: no drop on seeds 1 and 3, 1-2 drops at the base on seeds 0, 2, 4.
# Departure: lr_end 3e-4 (the text keeps lr fixed): annealing let the steps ratio keep falling
# while the layer-1 indicator stayed on the pickup (an earlier subgoal search).
COMPOSITIONAL = dict(DUELING, critic="compositional", eps_end=0.01, eps_decay_episodes=30_000,
                     lr_end=3e-4, lr_decay_start=30_000, lr_decay_episodes=42_000)

# The default preset (what `hrl-from-scratch demo` trains, 6:16000,6-15 to 72,000 episodes):
# COMPOSITIONAL with a tenth of the episodes packet-free and Algorithm 1 line 8's replay.
# Measured as above with the earlier per-layer segment critic and without z_bias and slope
# annealing, training seeds 0 / 1 / 2, evaluation seed 12345 (777 within 0.002): 100% success;
# mean steps over the scripted 1.000 / 1.056 / 1.061; layer-1 pickup alignment 1.00 / 1.00 /
# 0.54; no drop on Table 4's layout on any of them; 274-281 s of
# CPU each (loaded machine). With replay decayed over 40k episodes instead: 1.000 / 1.031 /
# 1.064, alignment 1.00 / 0.88 / 0.66, 19 drops on seed 0.
# Departure: p_no_packet 0.1 (the text's training episodes always have a packet): Table 5's
# layout has none, and an agent that never met an empty track drops at the base when its search
# fails (COMPOSITIONAL's seeds 0, 2, 4); with empty tracks in training it patrols.
# Departure: replay_start 0.25, decayed over 60k episodes (the text gives no ratio): it keeps
# seed 2 off the plateau where the packet lies behind the base (p_no_packet alone: 79% success).
# Departure: z_bias -0.5 and the hard-sigmoid slope annealed from 1 to 5 over 64,000 episodes
# (the text gives neither): indicators that start mostly shut and sharpen as training goes on.
# Peepholes on, as Sec. 3.4.4 states: the better median of the best layer's F1 against the pickup
# (training seeds 0 / 1 / 2: 0.749 / 1.000 / 0.721 with them, 0.433 / 0.613 / 1.000 without).
# Departure: z_penalty 0.003, an L1 cost on the indicators, switched on at 48,000 episodes once
# the task is learnt: it removes the second firing next to the pickup. Measured as above
# (`--preset default`), training seeds 0 / 1 / 2: 100% greedy success on length 10, mean steps
# over the scripted 1.024 / 1.024 / 1.000, best layer's F1 against the pickup 0.834 / 1.000 /
# 1.000; length 30 (never trained): success 0.997 / 1.000 / 0.966.
# docs/experiments/subgoal_discovery.md has every run.
DEFAULT = dict(COMPOSITIONAL, p_no_packet=0.1, replay_start=0.25, replay_decay_episodes=60_000,
               z_bias=-0.5, slope_end=5.0, slope_anneal_episodes=64_000, peepholes=True,
               z_penalty=0.003, z_penalty_start=48_000)

# The subgoal preset: the compositional recipe on a longer budget, the lr annealed over episodes
# 36k-90k (schedule 6:16000,6-15 to 90,000 episodes, 280 s on one idle core).
# With training seed 1 it met both length-10 targets of that search (1.03 x the scripted steps,
# layer-1 pickup alignment 1.0); seed 0 gave 1.02 x but alignment 0.79 and seed 2 1.036 x but
# 0.34 (evaluation seed 12345): whether the subgoal is marked still depends on the training seed.
# Variants tried on seeds 0 and 2 (intrinsic_c 0.05, z_penalty 0.003, lr 1e-2 or 6e-3 decayed
# from 16k, lr 1e-2 -> 1e-3 over 8k-32k, 64 agents with lr 1e-2 decayed from 16k) did not make
# it robust (notebook 07 has the numbers).
SUBGOAL = dict(COMPOSITIONAL, lr_decay_start=36_000, lr_decay_episodes=54_000)

PRESETS = {"dissertation": DISSERTATION, "default": DEFAULT, "dueling": DUELING,
           "compositional": COMPOSITIONAL, "subgoal": SUBGOAL}
