"""The cart-delivery domain of Sec. 3.2.1, and a scripted hierarchical expert that labels its
traces.

A cart moves on a 1-D track of `length` cells, 0 (left edge) .. length - 1 (right edge). It sees
only three bits, obs = [at left edge, packet lying here, at right edge]; it does not see whether
it carries the packet. Actions: LEFT, RIGHT (blocked at the edges), PICK (takes a packet lying
here), DROP (at an edge while carrying: a delivery, reward 1, and a new packet appears at a
random cell other than the cart's; elsewhere it puts the packet down).

Policies of the expert, by level:
    level 1: GO_RIGHT, GO_LEFT, PICK, DROP          (extended actions; label = the action here)
    level 2: RIGHT_DELIVERY, LEFT_DELIVERY          (find the packet, carry it to that edge)
    level 3: RIGHT_THEN_LEFT, LEFT_THEN_RIGHT       (alternate deliveries, starting with ...)
An episode of RIGHT_THEN_LEFT starts at the left edge, LEFT_THEN_RIGHT at the right edge, so the
packet always lies ahead of the cart. reward[t] is the reward of action[t].
"""

from typing import NamedTuple

import numpy as np

from hrl_from_scratch.core.validate import check_choice, check_int, check_rng
from hrl_from_scratch.envs.taxi import check_action

LEFT, RIGHT, PICK, DROP = 0, 1, 2, 3
ACTIONS = ("left", "right", "pick", "drop")
LEVEL1 = ("go-right", "go-left", "pick", "drop")
LEVEL2 = ("right-delivery", "left-delivery")
LEVEL3 = ("right-then-left", "left-then-right")
GO_RIGHT, GO_LEFT = 0, 1
RIGHT_DELIVERY, LEFT_DELIVERY = 0, 1
RIGHT_THEN_LEFT, LEFT_THEN_RIGHT = 0, 1


class Trace(NamedTuple):
    """One expert episode, all arrays of length T (time-major)."""

    obs: np.ndarray      # (T, 3) float
    action: np.ndarray   # (T,) int
    label1: np.ndarray   # (T,) int, level-1 policy
    label2: np.ndarray   # (T,) int, level-2 policy
    label3: np.ndarray   # (T,) int, level-3 policy (constant)
    reward: np.ndarray   # (T,) float, reward of action[t]
    length: int


class CartDelivery:
    """The track. reset(start, rng) -> obs; step(action) -> (obs, reward)."""

    def __init__(self, length):
        self.length = check_int("length", length, low=3)
        self.pos, self.packet, self.carrying, self.deliveries = 0, None, False, []

    def observe(self):
        here = self.packet is not None and not self.carrying and self.packet == self.pos
        return np.array([self.pos == 0, here, self.pos == self.length - 1], dtype=np.float64)

    def reset(self, start, rng):
        """Put the cart at cell `start` and a packet at a random other cell."""
        self.pos = check_int("start", start, low=0, high=self.length - 1)
        self.rng = check_rng("rng", rng)
        self.carrying, self.deliveries = False, []
        self._new_packet()
        return self.observe()

    def _new_packet(self):
        cells = [c for c in range(self.length) if c != self.pos]
        self.packet = int(self.rng.choice(cells))

    def step(self, action):
        action = check_action("action", action)
        reward = 0.0
        if action == LEFT:
            self.pos = max(0, self.pos - 1)
        elif action == RIGHT:
            self.pos = min(self.length - 1, self.pos + 1)
        elif action == PICK and not self.carrying and self.packet == self.pos:
            self.carrying = True
        elif action == DROP and self.carrying:
            self.carrying = False
            if self.pos in (0, self.length - 1):
                reward = 1.0
                self.deliveries.append("right" if self.pos == self.length - 1 else "left")
                self._new_packet()
            else:
                self.packet = self.pos
        return self.observe(), reward


def expert_action(env, label2):
    """The level-1 choice of a level-2 policy: pick a packet lying here, drop at the target edge,
    else move toward the target edge. Returns (action, label1)."""
    target = env.length - 1 if label2 == RIGHT_DELIVERY else 0
    if not env.carrying and env.packet == env.pos:
        return PICK, PICK
    if env.carrying and env.pos == target:
        return DROP, DROP
    return (RIGHT, GO_RIGHT) if target > env.pos else (LEFT, GO_LEFT)


def start_cell(length, label3):
    """RIGHT_THEN_LEFT starts at the left edge, LEFT_THEN_RIGHT at the right edge."""
    return 0 if label3 == RIGHT_THEN_LEFT else length - 1


def expert_trace(length, label3, rng, n_deliveries=4):
    """Run the scripted expert for n_deliveries alternating deliveries; return a labelled Trace."""
    check_choice("label3", label3, (RIGHT_THEN_LEFT, LEFT_THEN_RIGHT))
    check_int("n_deliveries", n_deliveries, low=1)
    env = CartDelivery(length)
    obs = env.reset(start_cell(length, label3), rng)
    label2 = RIGHT_DELIVERY if label3 == RIGHT_THEN_LEFT else LEFT_DELIVERY
    rows = []
    while len(env.deliveries) < n_deliveries:
        action, label1 = expert_action(env, label2)
        next_obs, reward = env.step(action)
        rows.append((obs, action, label1, label2, label3, reward))
        if reward > 0:
            label2 = 1 - label2
        obs = next_obs
    cols = list(zip(*rows))
    return Trace(np.array(cols[0]), np.array(cols[1]), np.array(cols[2]), np.array(cols[3]),
                 np.array(cols[4]), np.array(cols[5], dtype=np.float64), length)


def expert_traces(lengths, n_per_length, rng, n_deliveries=4):
    """Traces for every track length in `lengths`, both level-3 policies, n_per_length each."""
    return [expert_trace(L, top, rng, n_deliveries)
            for L in lengths for top in (RIGHT_THEN_LEFT, LEFT_THEN_RIGHT)
            for _ in range(n_per_length)]
