"""The best any policy that sees only the 4 bits can do: an exact search over belief states.

An agent that sees only its cell's bits knows no more than which initial layouts are still
consistent with what it has seen and done. Each such layout, replayed under the agent's
actions, sits in a definite oracle state, so the belief is the multiset of those states (the
prior over layouts is uniform, so counts are weights). An action moves every state in the
belief by the env's rules (the tables of OracleMDP); the next observation splits the belief by
the bits each state shows; delivered states leave it. Then, with h steps left,

    C(b, h) = 0                                           if b is empty or h = 0
    C(b, h) = min_a [ |b| + sum_o C(b_{a,o}, h - 1) ]     otherwise

is the least total episode length, summed over the layouts of b, that any observation-history
policy reaches (an undelivered layout counts all its steps, as evaluate does). Actions that leave
every state of b unchanged are skipped: doing nothing cannot lower the cost (following the
rest of the plan one step earlier does at least as well). The search is exact, so
`optimal_mean_steps(all_layouts(L)) == L + 2` proves the scripted policy optimal.
"""

from collections import Counter
from fractions import Fraction

from hrl_from_scratch.agents.tabular import OracleMDP
from hrl_from_scratch.core.validate import check_int
from hrl_from_scratch.envs.taxi_rules import check_layout


class BeliefSearch:
    """Memoised C(b, h) for one track length, on the tables of OracleMDP(length)."""

    def __init__(self, length):
        mdp = OracleMDP(length)
        self.length = mdp.length
        self._mdp = mdp
        self._next = mdp.next_state.tolist()
        self._delivered = mdp.delivered.tolist()
        self._code = mdp.code.tolist()
        self._memo = {}

    def cost(self, belief, h):
        """C(belief, h), belief a tuple of sorted (state index, count) pairs."""
        if not belief or h == 0:
            return 0
        key = (belief, h)
        if key in self._memo:
            return self._memo[key]
        n = sum(count for _, count in belief)
        best = None
        for a in range(4):
            split, moved = self._split(belief, a)
            if not moved:
                continue
            total = n + sum(self.cost(b, h - 1) for b in split)
            best = total if best is None else min(best, total)
        # a belief where no action changes anything cannot occur (moving always changes pos)
        self._memo[key] = best
        return best

    def _split(self, belief, a):
        groups = {}
        moved = False
        for s, count in belief:
            s2 = self._next[s][a]
            moved |= s2 != s or self._delivered[s][a]
            if self._delivered[s][a]:
                continue
            groups.setdefault(self._code[s2], Counter())[s2] += count
        return [tuple(sorted(g.items())) for g in groups.values()], moved

    def initial_beliefs(self, layouts):
        """The layouts' start states, split by the first observation (seen before acting)."""
        groups = {}
        for lay in layouts:
            s = self._mdp.initial_state(lay)
            groups.setdefault(self._code[s], Counter())[s] += 1
        return [tuple(sorted(g.items())) for g in groups.values()]


def optimal_total_steps(layouts, max_steps=None):
    """Least total episode length over `layouts` (one track length, uniform prior) that any
    policy seeing only the 4 bits (and knowing the length) can reach within max_steps
    (default 4 x length) steps per episode."""
    layouts = [check_layout(f"layouts[{i}]", tuple(lay)) for i, lay in enumerate(layouts)]
    lengths = {lay.length for lay in layouts}
    if len(lengths) != 1:
        raise ValueError(f"layouts: expected one track length, got lengths {sorted(lengths)}")
    if any(lay.packet is None for lay in layouts):
        raise ValueError("layouts: expected layouts with a packet (without one nothing ends)")
    length = lengths.pop()
    h = 4 * length if max_steps is None else check_int("max_steps", max_steps, low=1)
    search = BeliefSearch(length)
    return sum(search.cost(b, h) for b in search.initial_beliefs(layouts))


def optimal_mean_steps(layouts, max_steps=None):
    """optimal_total_steps / number of layouts, as an exact Fraction."""
    layouts = list(layouts)
    return Fraction(optimal_total_steps(layouts, max_steps), len(layouts))
