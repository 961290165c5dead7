"""Every hyperparameter of the taxi actor-critic (Algorithm 1, Sec. 3.4.2-3.4.5) in one dataclass.

`Config()` is the default recipe: the M3LSTM agent `hrl-from-scratch train` and `demo` train
(2 x 8 soft gates with peepholes, the compositional critic of Eq. 13, an advantage
actor-critic, line 4's random starts, packet-free episodes, a cost for idle actions and
replay). Each of its differences from the literal reading is a field below with a
`Departure:` line.

`Config.preset("dissertation")` is the literal reading: gamma 0.95, step penalty -0.05, Adam at
lr 1e-3 (Algorithm 1 line 2), 8 agents (Sec. 3.4.4), 2 layers of 5 units with peepholes (Sec.
3.4.4), one indicator per layer and 4 inputs (Sec. 3.4.2, Fig. 23); the action is the argmax of
the critic's noisy Q values (lines 7-8, agents/action_choice.py), the critic learns the reverse
max-Q targets of line 14 from a target network, the actor "a(t) - argmax A(t)" (line 16), and
the replay store has a maximum size (line 2). It does not learn the taxi.

`Config.preset("dissertation_learns")` is the text's 2 x 5 network with the default recipe's
departures, less those the text's own choices can replace: it solves the taxi.

Every value is checked once, here, when a Config is made (`check`): a wrong type, a non-finite
number or a value out of its range raises ValueError naming the field. The caps on sizes and
counts (MAX_*) keep a run within what one machine can hold; cli_checks.estimate_bytes turns a
Config into the memory a run needs.
"""

import dataclasses
from contextlib import contextmanager
from dataclasses import dataclass

from hrl_from_scratch.core.validate import check_choice, check_float, check_int
from hrl_from_scratch.envs.taxi_rules import STARTS

ARCHS = ("m3lstm", "lstm")
ACTOR_LOSSES = ("policy_gradient", "argmax_advantage")
CRITIC_TARGETS = ("lambda_return", "max_q")
CRITICS = ("dueling", "compositional")
ACTION_CHOICES = ("noisy_argmax_q", "actor")

FLAT_HIDDEN_SIZES = (16,)  # the flat LSTM baseline's one layer, when no width is given
MAX_AGENTS = 1024          # parallel tracks
MAX_HIDDEN = 512           # units per layer
MAX_LAYERS = 8
MAX_STEPS_FACTOR = 100     # an episode ends after at most 100 x length steps
MAX_EPISODES = 10_000_000  # any count of episodes (decays, starts)
MAX_UPDATES = 10_000_000   # any count of updates (checkpoint and target intervals)
MAX_REPLAY = 10_000_000    # trajectories kept by the replay store

class ConfigError(ValueError):
    """A config value that is refused; `field` names the field (the message says why)."""

    def __init__(self, field, message):
        super().__init__(message)
        self.field = field


@contextmanager
def _field(name):
    """Turn a check's ValueError into a ConfigError of field `name`."""
    try:
        yield
    except ConfigError:
        raise
    except ValueError as e:
        raise ConfigError(name, str(e)) from None


def _check_sizes(sizes, arch):
    if isinstance(sizes, (str, bytes)) or not hasattr(sizes, "__len__"):
        raise ValueError(f"hidden_sizes: expected a list of layer widths such as [8, 8], got "
                         f"{sizes!r}")
    layers = 1 if arch == "lstm" else MAX_LAYERS
    if not 1 <= len(sizes) <= layers:
        want = "one width (one layer)" if arch == "lstm" else f"1 to {MAX_LAYERS} widths"
        raise ValueError(f"hidden_sizes: expected {want} for arch {arch!r}, got {list(sizes)}")
    return tuple(check_int("hidden_sizes", h, low=1, high=MAX_HIDDEN) for h in sizes)


# Fields that existed up to an earlier version, with the value the code now always uses; an older
# checkpoint that stored one of them loads if it holds that value (docs/experiments/
# removed_config_fields.md says what each did).
REMOVED = {"top_indicator": True, "history_every": 1}
# Fields added since, with the value the code used before they existed: a stored config without
# one was trained so. And a value renamed since (start "default" is now "on_base").
ADDED = {"start": "on_base", "noop_penalty": 0.0}
RENAMED = {("start", "default"): "on_base"}


@dataclass
class Config:
    """Hyperparameters; `Config()` is the default recipe, `Config.preset("dissertation")` the
    literal reading, and `Config.preset(name, **overrides)` either with some fields changed."""

    # ---- network (Figs. 22, 23)
    arch: str = "m3lstm"              # "lstm": the flat baseline (one LSTM layer, no indicators)
    # Departure: 2 x 8 units (Sec. 3.4.4: 2 x 5); for "lstm" one entry
    hidden_sizes: tuple = (8, 8)
    gating: str = "soft"              # Sec. 3.4.5: the taxi results use gradual (soft) gates
    slope: float = 1.0                # hard sigmoid slope of z (the text is silent on it)
    # Departure: slope_end > slope anneals the slope linearly up to slope_end over
    # slope_anneal_episodes episodes (all agents), HM-LSTM's slope annealing (rnn/slope.py);
    # slope_end <= slope keeps it fixed.
    slope_end: float = 5.0
    slope_anneal_episodes: int = 64_000
    peepholes: bool = True            # Sec. 3.4.4: "two layers with peepholes"
    z_bias: float = -0.5              # Departure: initial bias of every indicator's pre-activation
    # Departure: an L1 cost z_penalty on the indicators, on from z_penalty_start episodes (all
    # agents); 0 turns it off.
    z_penalty: float = 0.003
    z_penalty_start: int = 48_000
    # Departure: feed a_{t-1} one-hot and r_{t-1} as inputs; without them the network cannot
    # know which action exploration took.
    prev_action_input: bool = True
    prev_reward_input: bool = True
    # Departure: "compositional", Eq. (13) with one value head per layer (for arch "lstm" one
    # layer and one segment per episode); "dueling": Eq. (12) alone.
    critic: str = "compositional"
    # ---- rewards and targets (Algorithm 1 lines 2, 11, 13-14)
    gamma: float = 0.95
    step_penalty: float = -0.05
    delivery_reward: float = 1.0
    max_steps_factor: int = 4          # an episode ends after max_steps_factor * length steps
    intrinsic_c: float = 0.0           # r' = r + c * error (line 11); 0 turns it off
    # Departure: r' also loses noop_penalty for every action that changes nothing (pick where no
    # packet lies, drop with nothing carried, a move into an edge); 0 turns it off. On an empty
    # track every action sequence earns the same return, so without it nothing prefers Table 5's
    # patrol; the Bayes-optimal policy never idles, so the optimum is unchanged. Measured over
    # training seeds 0-4: the greedy agent patrols on all 112 packet-free start layouts on every
    # seed (without it: none on seed 0), at 1.019-1.054 x the scripted policy's mean steps
    # (docs/experiments/idle_action_cost.md).
    noop_penalty: float = 0.05
    # Departure: "lambda_return" (GAE) bootstrapped from the online network; "max_q": line 14
    critic_target: str = "lambda_return"
    gae_lambda: float = 0.95
    target_every: int = 1              # refresh the target network every K updates (Sec. 3.3.3)
    # ---- losses (lines 15-18)
    # Departure: "policy_gradient" with an entropy bonus; "argmax_advantage": line 16. The
    # policy-gradient loss treats replayed and eps-uniform actions as drawn from pi (no
    # importance correction), so replay acts as imitation of the shortest trajectories found.
    actor_loss: str = "policy_gradient"
    entropy_coef: float = 0.01
    value_coef: float = 0.5
    lr: float = 3e-3                   # Departure: Algorithm 1 line 2 gives 1e-3
    # Departure: lr_end > 0 decays the lr linearly from lr at lr_decay_start episodes to lr_end
    # lr_decay_episodes later (the text keeps it fixed); 0 keeps it fixed.
    lr_end: float = 3e-4
    lr_decay_start: int = 30_000
    lr_decay_episodes: int = 42_000
    clip_norm: float = 1.0
    # ---- batch, exploration, replay (lines 3, 7, 8, 19)
    num_agents: int = 32               # Departure: the text's 8
    # "actor" (Departure): sample the actor's softmax, eps of the actions uniformly random;
    # "noisy_argmax_q": lines 7-8, a = argmax_a (Q + tau Gumbel) with tau the eps schedule
    action_choice: str = "actor"
    eps_start: float = 0.1             # exploration: uniform share or noise temperature (line 7)
    eps_end: float = 0.01              # 0: 1 / (length + 2), about one random action an episode
    eps_decay_episodes: int = 30_000   # episodes (all agents) over which eps decays to eps_end
    replay_start: float = 0.25         # share of tracks replaying a good trajectory (line 8)
    replay_decay_episodes: int = 60_000
    replay_max_size: int = 0           # line 2's maximum size (0: no limit; the text gives none)
    # ---- world (line 4)
    p_no_packet: float = 0.1           # Departure: a tenth of the training tracks hold no packet
    # "random": line 4, base and cart independently towards the beginning of the track (cells
    # 1 .. length // 3); "on_base": the cart starts on the base (Table 2's layout)
    start: str = "random"
    # ---- trainer
    checkpoint_every: int = 50         # updates between checkpoints

    def __post_init__(self):
        self.check()

    def check(self):
        """Every field's type and range; ConfigError naming the first wrong field."""
        with _field("arch"):
            check_choice("arch", self.arch, ARCHS)
        with _field("hidden_sizes"):
            self.hidden_sizes = _check_sizes(self.hidden_sizes, self.arch)
        for name, choices in CHOICES.items():
            with _field(name):
                check_choice(name, getattr(self, name), choices)
        for name in ("peepholes", "prev_action_input", "prev_reward_input"):
            if not isinstance(getattr(self, name), bool):
                raise ConfigError(name, f"{name}: expected true or false, got "
                                        f"{getattr(self, name)!r}")
        for name, (low, high) in INT_RANGES.items():
            with _field(name):
                check_int(name, getattr(self, name), low=low, high=high)
        for name, (low, high, low_open) in FLOAT_RANGES.items():
            with _field(name):
                setattr(self, name, check_float(name, getattr(self, name), low=low, high=high,
                                                low_open=low_open))
        return self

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
        """The Config of a stored dict. A field removed since (REMOVED) is accepted if it holds
        the value the code now always uses, and refused otherwise."""
        if not isinstance(d, dict):
            raise ValueError(f"config: expected a dict of fields, got {type(d).__name__}")
        d = dict(d)
        for name, now in REMOVED.items():
            if name in d:
                value = d.pop(name)
                if value != now:
                    raise ConfigError(name, f"config: field {name!r} = {value!r} is no longer "
                                     f"supported (it was removed; the code always uses "
                                     f"{now!r}; docs/experiments/removed_config_fields.md)")
        names = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(d) - names)
        if unknown:
            raise ConfigError(unknown[0], f"config: unknown keys {unknown}")
        return cls(**d)

    @classmethod
    def from_stored(cls, d):
        """The Config of a checkpoint's stored dict: from_dict, with the fields added since it
        was written (ADDED) at the values its training used and renamed values (RENAMED)
        mapped."""
        if not isinstance(d, dict):
            raise ValueError(f"config: expected a dict of fields, got {type(d).__name__}")
        d = {**ADDED, **d}
        for (name, old), new in RENAMED.items():
            if d.get(name) == old:
                d[name] = new
        return cls.from_dict(d)

    def replace(self, **changes):
        return dataclasses.replace(self, **changes)

    @classmethod
    def preset(cls, name, **overrides):
        """'default' (Config() itself), 'dissertation' (the literal reading) or
        'dissertation_learns' (the text's size, learning); overrides win.
        arch 'lstm' without hidden_sizes takes FLAT_HIDDEN_SIZES (one layer)."""
        with _field("preset"):
            check_choice("preset", name, tuple(PRESETS))
        d = {**PRESETS[name], **overrides}
        if d.get("arch") == "lstm" and "hidden_sizes" not in overrides:
            d["hidden_sizes"] = FLAT_HIDDEN_SIZES
        return cls.from_dict(d)   # unknown keys: ConfigError


CHOICES = {"arch": ARCHS, "gating": ("soft", "discrete"), "critic": CRITICS,
           "critic_target": CRITIC_TARGETS, "actor_loss": ACTOR_LOSSES,
           "action_choice": ACTION_CHOICES, "start": STARTS}

# (low, high) of every integer field
INT_RANGES = {
    "num_agents": (1, MAX_AGENTS),
    "max_steps_factor": (1, MAX_STEPS_FACTOR),
    "target_every": (1, MAX_UPDATES),
    "checkpoint_every": (1, MAX_UPDATES),
    "slope_anneal_episodes": (1, MAX_EPISODES),
    "z_penalty_start": (0, MAX_EPISODES),
    "lr_decay_start": (0, MAX_EPISODES),
    "lr_decay_episodes": (1, MAX_EPISODES),
    "eps_decay_episodes": (1, MAX_EPISODES),
    "replay_decay_episodes": (1, MAX_EPISODES),
    "replay_max_size": (0, MAX_REPLAY),
}

# (low, high, low_open) of every float field; rewards are bounded so that returns stay finite
FLOAT_RANGES = {
    "slope": (0.0, 1e3, True),
    "slope_end": (0.0, 1e3, False),
    "z_bias": (-1e3, 1e3, False),
    "z_penalty": (0.0, 1e3, False),
    "gamma": (0.0, 1.0, False),
    "step_penalty": (-1e3, 1e3, False),
    "delivery_reward": (-1e3, 1e3, False),
    "intrinsic_c": (0.0, 1e3, False),
    "noop_penalty": (0.0, 1e3, False),
    "gae_lambda": (0.0, 1.0, False),
    "entropy_coef": (0.0, 1e3, False),
    "value_coef": (0.0, 1e3, False),
    "lr": (0.0, 1.0, True),
    "lr_end": (0.0, 1.0, False),
    "clip_norm": (0.0, 1e6, True),
    "eps_start": (0.0, 1.0, False),
    "eps_end": (0.0, 1.0, False),
    "replay_start": (0.0, 1.0, False),
    "p_no_packet": (0.0, 1.0, False),
}

# The literal reading: every field where it differs from the default recipe. The text names a
# replay mixing ratio, a replay maximum size and an intrinsic-reward weight c but gives no
# values; these are this preset's choices (1,000 initial states is about a fifth of the layouts
# of lengths 6-15).
DISSERTATION = dict(
    hidden_sizes=(5, 5), slope_end=0.0, z_bias=0.0, z_penalty=0.0, z_penalty_start=0,
    prev_action_input=False, prev_reward_input=False, critic="dueling",
    intrinsic_c=0.05, critic_target="max_q", target_every=10,
    actor_loss="argmax_advantage", entropy_coef=0.0, lr=1e-3, lr_end=0.0, num_agents=8,
    action_choice="noisy_argmax_q", eps_start=0.5, eps_end=0.0, eps_decay_episodes=50_000,
    replay_decay_episodes=20_000, replay_max_size=1000, p_no_packet=0.0,
    noop_penalty=0.0)

# The text's size (2 x 5) with the default recipe's departures, less the literal readings that
# cost nothing when switched on one at a time (the dueling critic of Eq. 12 and no packet-free
# episodes). Each reading it keeps departing from (line 14's max-Q targets, line 2's lr, lines
# 7-8's noisy argmax Q, line 16's argmax actor, the 4-bit input, line 2's replay store) stopped
# or degraded learning at 2 x 5 when switched on alone; the other departures were not measured
# one at a time. Seeds 0-2 on the demo's budget: success 1.000 on all, 1.019 / 1.029 / 1.054 x
# the scripted policy's mean steps, best-layer indicator F1 0.135 / 1.000 / 0.347
# (docs/experiments/idle_action_cost.md).
DISSERTATION_LEARNS = dict(hidden_sizes=(5, 5), critic="dueling", p_no_packet=0.0)

PRESETS = {"default": {}, "dissertation": DISSERTATION, "dissertation_learns": DISSERTATION_LEARNS}
