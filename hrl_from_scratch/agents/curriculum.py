"""Sec. 3.4.5's curriculum: train on short tracks first, then go on with the same weights on
longer ones (Figs. 34-35). A Schedule is a list of phases, each (episodes, min_length,
max_length); the track lengths of a batch are drawn uniformly from the current phase's range.

    Schedule.parse("6")             length 6 throughout
    Schedule.parse("6:2000,6-15")   2000 episodes on length 6, then random lengths 6-15
"""

from dataclasses import dataclass

from hrl_from_scratch.core.validate import check_int
from hrl_from_scratch.envs.taxi_rules import MIN_LENGTH


@dataclass(frozen=True)
class Phase:
    episodes: int | None   # None: until the end of training
    min_length: int
    max_length: int


class Schedule:
    """Phases run in order; the last phase runs for the rest of training."""

    def __init__(self, phases):
        if not phases:
            raise ValueError("phases: expected at least one phase, got none")
        out = []
        for k, (episodes, lo, hi) in enumerate(phases):
            lo = check_int(f"phases[{k}].min_length", lo, low=MIN_LENGTH)
            hi = check_int(f"phases[{k}].max_length", hi, low=lo)
            if episodes is not None:
                episodes = check_int(f"phases[{k}].episodes", episodes, low=1)
            out.append(Phase(episodes, lo, hi))
        self.phases = tuple(out)

    @classmethod
    def fixed(cls, length, max_length=None):
        return cls([(None, length, length if max_length is None else max_length)])

    @classmethod
    def curriculum(cls, first_episodes, length=6, max_length=15):
        """Sec. 3.4.5: `first_episodes` on `length`, then random lengths length..max_length."""
        return cls([(first_episodes, length, length), (None, length, max_length)])

    @classmethod
    def parse(cls, text):
        phases = []
        for part in str(text).split(","):
            span, _, n = part.partition(":")
            lo, _, hi = span.partition("-")
            try:
                phases.append((int(n) if n else None, int(lo), int(hi or lo)))
            except ValueError:
                raise ValueError(f"schedule: expected 'L[-M][:episodes],...', got {text!r}") \
                    from None
        return cls(phases)

    def phase(self, episodes_done):
        start = 0
        for ph in self.phases:
            if ph.episodes is None or episodes_done < start + ph.episodes:
                return ph
            start += ph.episodes
        return self.phases[-1]

    def lengths(self, episodes_done, B, rng):
        """B track lengths for the next batch (uniform over the phase's range)."""
        ph = self.phase(episodes_done)
        return rng.integers(ph.min_length, ph.max_length + 1, size=B)

    def max_length(self):
        return max(ph.max_length for ph in self.phases)

    def to_text(self):
        return ",".join(f"{p.min_length}" + (f"-{p.max_length}" if p.max_length != p.min_length
                                             else "") + (f":{p.episodes}" if p.episodes else "")
                        for p in self.phases)

    def __repr__(self):
        return f"Schedule({self.to_text()!r})"



