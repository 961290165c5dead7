"""VectorTaxi: B independent taxi tracks stepped together as arrays (the dissertation's parallel
agents, Sec. 3.4.4), each with its own length and layout.

    env = VectorTaxi(length=10, num_envs=8, seed=0)         # or length=[6, 6, 10, 15, ...]
    obs, info = env.reset()                                  # obs (B, 4) float64
    obs, reward, terminated, truncated, info = env.step(actions)   # actions (B,) int

Every returned array has the batch axis first: reward (B,) float64, terminated and truncated
(B,) bool. info is a dict of (B,) arrays, the oracle's view for analysis: pos, carrying, packet
(NO_PACKET when carried or absent), base, length, elapsed, done, and each track's current
episode layout as cart0 and packet0 (NO_PACKET for an episode without packet), so that
`env.layouts` (or `layouts_from_info(info)`) gives the Layouts that oracle_steps and the
scripted policy can replay.

Finished tracks (auto_reset=False): a track whose episode has terminated or truncated stays
finished until the next reset(). Stepping it is a no-op: its state and observation stay
frozen, it returns reward 0.0, terminated False and truncated False, and info["done"] is True
for it. So terminated/truncated are True exactly once per episode, at the step that ends it,
and `info["done"]` (or `env.done`) is the mask of finished tracks; collect B episodes in
lockstep until `env.done.all()`. Actions for finished tracks are ignored (but must be valid).

auto_reset=True: a track that ends is reset in the same step. obs then holds its new
episode's first observation; info["final_obs"] (B, 4) and info["final"] (a dict of pos,
carrying, packet, base) hold what the step reached before the reset, and info["reset"] marks the
tracks reset in this step. The other info keys describe the new episode.

Seeding: track i uses its own generator, seeded with `track_seeds(seed, B)[i]`, so track i
reproduces bit for bit a Taxi1D of the same length reset with that seed and stepped with the
same actions (its later episodes included). A step is a handful of whole-batch NumPy calls;
only drawing new layouts loops, over the tracks being reset.
"""

import numpy as np

from hrl_from_scratch.core.validate import check_array, check_choice, check_float, check_int
from hrl_from_scratch.envs.taxi_rules import (
    MIN_LENGTH,
    NO_PACKET,
    STARTS,
    Layout,
    check_layout,
    observe,
    sample_layout,
    transition,
)


def track_seeds(seed, num_envs):
    """The integer seed of each track's generator, derived from one seed by SeedSequence."""
    seed = check_int("seed", seed, low=0)
    return [int(s) for s in np.random.SeedSequence(seed).generate_state(num_envs, np.uint64)]


def layouts_from_info(info):
    """The current episode's Layout of every track, from a VectorTaxi info dict."""
    return [Layout(int(L), int(b), int(c), None if p == NO_PACKET else int(p))
            for L, b, c, p in zip(info["length"], info["base"], info["cart0"], info["packet0"],
                                   strict=True)]


class VectorTaxi:
    """B taxi tracks in lockstep. See the module docstring for the API and its conventions."""

    def __init__(self, length=10, num_envs=None, *, start="on_base", p_no_packet=0.0,
                 max_steps=None, auto_reset=False, delivery_reward=1.0, step_penalty=-0.05,
                 seed=None):
        lengths = self._check_lengths(length, num_envs)
        self.num_envs = len(lengths)
        self.start = check_choice("start", start, STARTS)
        self.p_no_packet = check_float("p_no_packet", p_no_packet, low=0.0, high=1.0)
        self.fixed_max_steps = None if max_steps is None else check_int("max_steps", max_steps,
                                                                         low=1)
        self.auto_reset = check_choice("auto_reset", auto_reset, (False, True))
        self.delivery_reward = check_float("delivery_reward", delivery_reward)
        self.step_penalty = check_float("step_penalty", step_penalty)
        self._set_lengths(lengths)
        self._rngs = None
        if seed is not None:
            self._seed(seed)
        self._state = None

    # -- construction helpers --------------------------------------------------------------
    @staticmethod
    def _check_lengths(length, num_envs):
        if np.ndim(length) == 0:
            L = check_int("length", length, low=MIN_LENGTH)
            B = check_int("num_envs", 8 if num_envs is None else num_envs, low=1)
            return np.full(B, L, dtype=np.int64)
        lengths = [check_int(f"length[{i}]", L, low=MIN_LENGTH) for i, L in enumerate(length)]
        if not lengths:
            raise ValueError("length: expected an int or a non-empty sequence of ints, got []")
        if num_envs is not None and check_int("num_envs", num_envs, low=1) != len(lengths):
            raise ValueError(f"num_envs: expected {len(lengths)} (one per length), got {num_envs}")
        return np.array(lengths, dtype=np.int64)

    def _set_lengths(self, lengths):
        self.lengths = lengths
        self.max_steps = (4 * lengths if self.fixed_max_steps is None
                          else np.full(self.num_envs, self.fixed_max_steps, dtype=np.int64))

    def _seed(self, seed):
        # generators are made on first use: replaying fixed layouts on many tracks needs none
        self._seeds = track_seeds(seed, self.num_envs)
        self._rngs = [None] * self.num_envs

    def _rng(self, i):
        if self._rngs[i] is None:
            self._rngs[i] = np.random.default_rng(self._seeds[i])
        return self._rngs[i]

    # -- Gymnasium-like API ----------------------------------------------------------------
    def reset(self, seed=None, options=None):
        """Start a new episode on every track: (obs (B, 4), info).

        options (all optional): "lengths": (B,) new track lengths (for a curriculum);
        "layouts": a list of B entries, each a Layout to replay or None to draw one.
        """
        options = {} if options is None else dict(options)
        unknown = set(options) - {"lengths", "layouts"}
        if unknown:
            raise ValueError(f"options: expected keys 'lengths', 'layouts', got {sorted(unknown)}")
        if seed is not None:
            self._seed(seed)
        elif self._rngs is None:
            self._seed(int(np.random.SeedSequence().generate_state(1)[0]))   # fresh entropy
        if "lengths" in options:
            self._set_lengths(self._check_lengths(options["lengths"], self.num_envs))
        fixed = options.get("layouts", [None] * self.num_envs)
        if len(fixed) != self.num_envs:
            raise ValueError(f"options['layouts']: expected {self.num_envs} entries, "
                             f"got {len(fixed)}")
        layouts = [self._layout(i, fixed[i]) for i in range(self.num_envs)]
        self._state = self._initial_state(layouts)
        return self._observe(), self._info()

    def step(self, actions):
        """One action per track: (obs, reward, terminated, truncated, info), batch axis first."""
        a = self._check_actions(actions)
        if self._state is None:
            raise RuntimeError("step: call reset() first")
        s = self._state
        active = ~s["done"]
        pos, carrying, packet, delivered = transition(
            s["pos"], s["carrying"], s["packet"], s["base"], self.lengths, a)
        s["pos"] = np.where(active, pos, s["pos"])
        s["carrying"] = np.where(active, carrying, s["carrying"])
        s["packet"] = np.where(active, packet, s["packet"])
        s["elapsed"] = s["elapsed"] + active
        terminated = delivered & active
        truncated = active & ~terminated & (s["elapsed"] >= self.max_steps)
        reward = np.where(active, self.step_penalty + self.delivery_reward * terminated, 0.0)
        s["done"] = s["done"] | terminated | truncated
        obs = self._observe()
        if not self.auto_reset:
            return obs, reward, terminated, truncated, self._info()
        final_obs = obs.copy()
        final = {k: s[k].copy() for k in ("pos", "carrying", "packet", "base")}
        ended = s["done"].copy()
        for i in np.flatnonzero(ended):
            self._reset_track(i, self._layout(i, None))
        info = self._info()
        info.update(final_obs=final_obs, final=final, reset=ended)
        return self._observe(), reward, terminated, truncated, info

    # -- state -----------------------------------------------------------------------------
    @property
    def done(self):
        """(B,) bool: the tracks whose episode has ended (always False with auto_reset)."""
        return self._state["done"].copy()

    @property
    def layouts(self):
        """The current episode's Layout of every track."""
        return layouts_from_info(self._info())

    def _layout(self, i, fixed):
        L = int(self.lengths[i])
        if fixed is None:
            return sample_layout(self._rng(i), L, self.start, self.p_no_packet)
        return check_layout(f"options['layouts'][{i}]", tuple(fixed), L)

    def _initial_state(self, layouts):
        cart = np.array([lay.cart for lay in layouts], dtype=np.int64)
        packet0 = np.array([NO_PACKET if lay.packet is None else lay.packet for lay in layouts],
                           dtype=np.int64)
        return dict(pos=cart.copy(), carrying=np.zeros(self.num_envs, dtype=bool),
                    packet=packet0.copy(), base=np.array([lay.base for lay in layouts]),
                    cart0=cart, packet0=packet0,
                    elapsed=np.zeros(self.num_envs, dtype=np.int64),
                    done=np.zeros(self.num_envs, dtype=bool))

    def _reset_track(self, i, layout):
        s = self._state
        packet = NO_PACKET if layout.packet is None else layout.packet
        s["pos"][i] = s["cart0"][i] = layout.cart
        s["packet"][i] = s["packet0"][i] = packet
        s["base"][i] = layout.base
        s["carrying"][i] = False
        s["elapsed"][i] = 0
        s["done"][i] = False

    def _observe(self):
        s = self._state
        return observe(s["pos"], s["packet"], s["base"], self.lengths)

    def _info(self):
        s = self._state
        info = {k: s[k].copy() for k in ("pos", "carrying", "packet", "base", "cart0",
                                          "packet0", "elapsed", "done")}
        info["length"] = self.lengths.copy()
        return info

    def _check_actions(self, actions):
        a = check_array("actions", actions, shape=(self.num_envs,), dtype_kind="i")
        if np.any((a < 0) | (a > 3)):
            raise ValueError(f"actions: expected integers in [0, 3] (0 left, 1 right, 2 pick, "
                             f"3 drop), got values {np.unique(a[(a < 0) | (a > 3)]).tolist()}")
        return a

    def __repr__(self):
        return (f"VectorTaxi(lengths={self.lengths.tolist()}, start={self.start!r}, "
                f"p_no_packet={self.p_no_packet}, auto_reset={self.auto_reset})")
