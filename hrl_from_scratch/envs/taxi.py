"""Taxi1D: one track of the sparse-observation taxi world of Sec. 3.4.5, with Gymnasium's API.

The cart must find a packet, pick it, carry it to the base and drop it there, seeing only the
4 bits of its own cell (see taxi_rules.py): nothing about distance, nothing about whether it
carries the packet. Rewards: `delivery_reward` (+1) on delivery plus `step_penalty` (-0.05) on
every step, the delivering step included (Algorithm 1 line 2); gamma belongs to the agent.

    env = Taxi1D(length=10)
    obs, info = env.reset(seed=0)                              # obs: (4,) float64 bits
    obs, reward, terminated, truncated, info = env.step(RIGHT)
    env.reset(options={"layout": TABLE2_LAYOUT})               # replay Table 2 exactly

`info` is the oracle's view, for analysis only (an agent must not read it): pos, carrying,
packet (NO_PACKET when carried or absent), base, length, elapsed (steps so far), the
episode's start cart0 and packet0 (as VectorTaxi names them) and its `layout`. Use
`hrl_from_scratch.envs.register_gymnasium()` to reach it through
`gymnasium.make("hrl_from_scratch/Taxi1D-v0")`.
"""

import numbers

import numpy as np

from hrl_from_scratch.core.validate import check_choice, check_float, check_int
from hrl_from_scratch.envs.spaces import Discrete, MultiBinary
from hrl_from_scratch.envs.taxi_rules import (
    MIN_LENGTH,
    NO_PACKET,
    STARTS,
    Layout,
    check_layout,
    observe,
    render_line,
    sample_layout,
    transition,
)


def check_action(name, action, n=4):
    """Return `action` as int after checking it is an integer in 0 .. n-1."""
    if isinstance(action, np.ndarray) and action.shape == () and action.dtype.kind in "iu":
        action = action.item()
    if isinstance(action, bool) or not isinstance(action, numbers.Integral) or not 0 <= action < n:
        raise ValueError(f"{name}: expected an integer in [0, {n - 1}] "
                         f"(0 left, 1 right, 2 pick, 3 drop), got {action!r}")
    return int(action)


def layout_from_options(options, length):
    """The fixed layout asked for by reset(options=...), or None to draw one.

    options may hold "layout": a Layout (or 4-tuple), or the keys "base", "cart" and
    optionally "packet" (None or missing: no packet) on the env's own track.
    """
    if not options:
        return None
    if not isinstance(options, dict):
        raise ValueError(f"options: expected a dict or None, got {type(options).__name__}")
    unknown = set(options) - {"layout", "base", "cart", "packet"}
    if unknown:
        raise ValueError(f"options: expected keys 'layout' or 'base', 'cart', 'packet', "
                         f"got {sorted(unknown)}")
    if "layout" in options:
        return check_layout("options['layout']", tuple(options["layout"]), length)
    if "base" not in options or "cart" not in options:
        raise ValueError(f"options: expected both 'base' and 'cart', got {sorted(options)}")
    fixed = Layout(length, options["base"], options["cart"], options.get("packet"))
    return check_layout("options", fixed, length)


class Taxi1D:
    """One taxi track. See the module docstring for the rules and the API."""

    metadata = {"render_modes": ["ansi"], "render_fps": 4}

    def __init__(self, length=10, start="on_base", p_no_packet=0.0, max_steps=None,
                 delivery_reward=1.0, step_penalty=-0.05, render_mode=None):
        self.length = check_int("length", length, low=MIN_LENGTH)
        self.start = check_choice("start", start, STARTS)
        self.p_no_packet = check_float("p_no_packet", p_no_packet, low=0.0, high=1.0)
        self.max_steps = (4 * self.length if max_steps is None
                          else check_int("max_steps", max_steps, low=1))
        self.delivery_reward = check_float("delivery_reward", delivery_reward)
        self.step_penalty = check_float("step_penalty", step_penalty)
        if render_mode is not None:
            check_choice("render_mode", render_mode, self.metadata["render_modes"])
        self.render_mode = render_mode
        self.observation_space = MultiBinary(4)
        self.action_space = Discrete(4)
        self.np_random = None
        self.layout = None
        self._state = None
        self._finished = True

    # -- Gymnasium API ---------------------------------------------------------------------
    def reset(self, *, seed=None, options=None):
        """Start an episode: (obs, info). seed (int) reseeds the env's generator; options can
        fix the layout (see `layout_from_options`)."""
        if seed is not None:
            self.np_random = np.random.default_rng(check_int("seed", seed, low=0))
        elif self.np_random is None:
            self.np_random = np.random.default_rng()
        layout = layout_from_options(options, self.length)
        if layout is None:
            layout = sample_layout(self.np_random, self.length, self.start, self.p_no_packet)
        self.layout = layout
        packet = NO_PACKET if layout.packet is None else layout.packet
        self._state = dict(pos=layout.cart, carrying=False, packet=packet, elapsed=0)
        self._finished = False
        return self._observe(), self._info()

    def step(self, action):
        """Apply one action: (obs, reward, terminated, truncated, info)."""
        a = check_action("action", action)
        if self._finished:
            raise RuntimeError("step: this episode has ended (terminated, truncated or never "
                               "started); call reset() before stepping again")
        s = self._state
        pos, carrying, packet, delivered = transition(
            np.array([s["pos"]]), np.array([s["carrying"]]), np.array([s["packet"]]),
            self.layout.base, self.length, np.array([a]))
        s.update(pos=int(pos[0]), carrying=bool(carrying[0]), packet=int(packet[0]))
        s["elapsed"] += 1
        terminated = bool(delivered[0])
        truncated = not terminated and s["elapsed"] >= self.max_steps
        reward = self.step_penalty + (self.delivery_reward if terminated else 0.0)
        self._finished = terminated or truncated
        return self._observe(), float(reward), terminated, truncated, self._info()

    def render(self):
        """The one-line picture (render_mode="ansi"), e.g. `| . BC . . . . . P . . |`."""
        if self.render_mode != "ansi":
            raise ValueError(f"render_mode: expected 'ansi' to render, got {self.render_mode!r}")
        if self._state is None:
            raise RuntimeError("render: call reset() first")
        s = self._state
        return render_line(s["pos"], s["carrying"], s["packet"], self.layout.base, self.length)

    def close(self):
        """Nothing to release; present for Gymnasium's API."""

    # -- helpers ---------------------------------------------------------------------------
    @property
    def finished(self):
        """True between the end of an episode and the next reset."""
        return self._finished

    def _observe(self):
        s = self._state
        return observe(s["pos"], s["packet"], self.layout.base, self.length)

    def _info(self):
        s = self._state
        lay = self.layout
        return dict(pos=s["pos"], carrying=s["carrying"], packet=s["packet"], base=lay.base,
                    length=self.length, elapsed=s["elapsed"], cart0=lay.cart,
                    packet0=NO_PACKET if lay.packet is None else lay.packet, layout=lay)

    def __repr__(self):
        return (f"Taxi1D(length={self.length}, start={self.start!r}, "
                f"p_no_packet={self.p_no_packet}, max_steps={self.max_steps})")
