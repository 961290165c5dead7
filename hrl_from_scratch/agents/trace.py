"""One greedy episode on the taxi track, recorded for the tables and figures of Sec. 3.4.5.

A Trace holds, for each of the T actions the agent took, what it saw, what it chose and what its
networks computed at that moment: the rows of Tables 3 and 5 and the curves of Figs. 26-29.
Everything is a plain array, so a trainer fills one in without importing anything else, and
`to_dict` / `from_dict` move it through JSON or an .npz file.

Observation bits are [left edge, packet here, base here, right edge], the order the dissertation
prints them in ("edge, packet, base, edge"). Actions: 0 left, 1 right, 2 pick, 3 drop.
"""

from dataclasses import dataclass

import numpy as np

from hrl_from_scratch.core.validate import check_array
from hrl_from_scratch.envs.taxi_rules import (
    DROP,
    LEFT,
    NO_PACKET,
    PICK,
    RIGHT,
    Layout,
    check_layout,
)

_OPTIONAL = ("z", "p_next_obs", "p_reward")


@dataclass
class Trace:
    """One greedy episode (Tables 3 and 5); row t is the moment action t was chosen.

    z, p_next_obs and p_reward may be None for a network without indicators or predictor.
    """

    layout: Layout
    positions: np.ndarray  # (T,) int, cart cell when action t was chosen
    observations: np.ndarray  # (T, 4) bits seen then
    actions: np.ndarray  # (T,) int in 0..3
    has_packet: np.ndarray  # (T,) bool, carrying when action t was chosen
    z: np.ndarray | None  # (T, L) indicator value of each M3LSTM layer
    Q: np.ndarray  # (T, 4) critic's Q per action
    V: np.ndarray  # (T,) critic's state value
    p_next_obs: np.ndarray | None  # (T, 4) predictor's probability of each next bit
    p_reward: np.ndarray | None  # (T,) predictor's reward prediction
    rewards: np.ndarray  # (T,) reward received after action t
    terminated: bool
    truncated: bool

    def __post_init__(self):
        self.layout = _as_layout(self.layout)
        T = check_array("actions", self.actions, ndim=1, dtype_kind="i").shape[0]
        check_array("positions", self.positions, shape=(T,), dtype_kind="i")
        check_array("observations", self.observations, shape=(T, 4), dtype_kind=None)
        check_array("has_packet", self.has_packet, shape=(T,), dtype_kind=None)
        check_array("Q", self.Q, shape=(T, 4))
        check_array("V", self.V, shape=(T,))
        check_array("rewards", self.rewards, shape=(T,))
        if self.z is not None:
            check_array("z", self.z, shape=(T, None))
        if self.p_next_obs is not None:
            check_array("p_next_obs", self.p_next_obs, shape=(T, 4))
        if self.p_reward is not None:
            check_array("p_reward", self.p_reward, shape=(T,))
        _check_values("actions", self.actions, 0, 3)
        _check_values("positions", self.positions, 0, self.layout.length - 1)
        _check_values("observations", self.observations, 0, 1, binary=True)
        _check_values("has_packet", self.has_packet, 0, 1, binary=True)
        self.has_packet = self.has_packet.astype(bool)
        for name in ("terminated", "truncated"):
            value = getattr(self, name)
            if not isinstance(value, (bool, np.bool_)):
                raise ValueError(f"{name}: expected a bool, got {value!r}")
            setattr(self, name, bool(value))

    @property
    def T(self):
        """Number of actions taken."""
        return int(self.actions.shape[0])

    @property
    def n_layers(self):
        """Number of indicator layers L (0 when z is None)."""
        return 0 if self.z is None else int(self.z.shape[1])

    @property
    def success(self):
        """True when the episode ended by dropping the carried packet on the base."""
        last = self.T - 1
        return bool(
            self.terminated
            and self.actions[last] == DROP
            and self.has_packet[last]
            and self.positions[last] == self.layout.base
        )

    @property
    def pickup_step(self):
        """Index of the first pick that took the packet (packet seen, not yet carried), or None."""
        took = (self.actions == PICK) & (self.observations[:, 1] == 1) & ~self.has_packet
        steps = np.flatnonzero(took)
        return int(steps[0]) if steps.size else None

    @property
    def turn_steps(self):
        """Steps whose move (left/right) is opposite to the previous move, pick/drop skipped."""
        turns, last_move = [], None
        for t, a in enumerate(self.actions):
            if a in (LEFT, RIGHT):
                if last_move is not None and a != last_move:
                    turns.append(t)
                last_move = a
        return np.array(turns, dtype=int)

    @property
    def edge_turn_steps(self):
        """The turn steps taken on an edge cell (0 or length - 1): the turns of Table 5."""
        turns = self.turn_steps
        at = self.positions[turns]
        return turns[(at == 0) | (at == self.layout.length - 1)]

    @property
    def base_pass_steps(self):
        """Steps t >= 1 with the cart on the base and an action other than drop.

        The start step is left out: standing on the base at t = 0 is not passing over it.
        """
        t = np.arange(self.T)
        on_base = (self.positions == self.layout.base) & (self.actions != DROP)
        return t[on_base & (t >= 1)]

    def to_dict(self, as_lists=False):
        """Plain arrays (np.savez(path, **d)); as_lists=True gives JSON-ready lists and scalars.

        layout becomes an int array [length, base, cart, packet] with packet = -1 for None;
        a None field (z, p_next_obs, p_reward) is left out.
        """
        layout = self.layout
        packet = NO_PACKET if layout.packet is None else layout.packet
        d = {"layout": np.array([layout.length, layout.base, layout.cart, packet])}
        for name in ("positions", "observations", "actions", "has_packet", "z", "Q", "V",
                     "p_next_obs", "p_reward", "rewards"):
            value = getattr(self, name)
            if value is not None:
                d[name] = np.array(value)
        d["terminated"] = np.array(self.terminated)
        d["truncated"] = np.array(self.truncated)
        if as_lists:
            d = {k: v.tolist() for k, v in d.items()}
        return d

    @classmethod
    def from_dict(cls, d):
        """Inverse of `to_dict`, from its arrays, from an np.load archive, or from JSON lists."""
        missing = [k for k in ("layout", "positions", "observations", "actions", "has_packet",
                               "Q", "V", "rewards", "terminated", "truncated") if k not in d]
        if missing:
            raise ValueError(f"trace dict: missing keys {missing}, got keys {sorted(d)}")
        layout = _as_layout([int(v) for v in np.asarray(d["layout"])])
        arrays = {
            "positions": np.asarray(d["positions"], dtype=int),
            "observations": np.asarray(d["observations"]),
            "actions": np.asarray(d["actions"], dtype=int),
            "has_packet": np.asarray(d["has_packet"], dtype=bool),
        }
        for name in ("Q", "V", "rewards") + _OPTIONAL:
            arrays[name] = np.asarray(d[name], dtype=float) if name in d else None
        return cls(layout=layout, terminated=bool(np.asarray(d["terminated"])),
                   truncated=bool(np.asarray(d["truncated"])), **arrays)


def _as_layout(layout):
    """Accept a Layout, any object with the four named fields, or a 4-sequence in that order."""
    if all(hasattr(layout, k) for k in Layout._fields):
        layout = tuple(getattr(layout, k) for k in Layout._fields)
    layout = tuple(layout)
    if len(layout) == 4 and layout[3] == NO_PACKET:
        layout = (*layout[:3], None)
    return check_layout("layout", layout)


def _check_values(name, x, low, high, binary=False):
    bad = (x != 0) & (x != 1) if binary else (x < low) | (x > high)
    if np.any(bad):
        want = "values in {0, 1}" if binary else f"integers in [{low}, {high}]"
        raise ValueError(f"{name}: expected {want}, got {x[bad][0]!r} at index "
                         f"{np.argwhere(bad)[0].tolist()}")
