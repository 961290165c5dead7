"""Sec. 3.4.5's transfer claim, measured: episodes (all agents) until the training success rate
on random lengths 6-15 reaches a target, starting from the length-6 model (the curriculum)
against starting from scratch, on the same budget.

Success is counted over the last `window` training episodes of the 6-15 phase (with the
exploration of that moment); the transferred run's count starts when its 6-15 phase starts.
"""

from hrl_from_scratch.agents.curriculum import Schedule
from hrl_from_scratch.agents.trainer import Trainer
from hrl_from_scratch.core.threads import limit_threads


@limit_threads   # once around the loop: the Trainer.train calls inside keep the count
def episodes_to_success(trainer, budget, target=0.95, window=400, progress=False):
    """Train `trainer` for at most `budget` more episodes; return the number of those episodes
    after which the last `window` reached `target` success, or None if the budget ran out."""
    start, n0 = trainer.episodes, len(trainer.history["success"])
    while trainer.episodes < start + budget:
        trainer.train(trainer.episodes + trainer.config.num_agents, progress=progress)
        done = len(trainer.history["success"]) - n0
        if done >= window and trainer.recent(window)[0] >= target:
            return trainer.episodes - start
    return None


def transfer_experiment(config, seed, first_budget, budget, min_length=6, max_length=15,
                        target=0.95, window=400):
    """One seed: episodes to `target` on random lengths min..max_length (a) after training on
    length `min_length` until the same target (at most `first_budget` episodes, not counted),
    and (b) from scratch. Returns a dict; None marks a budget that ran out."""
    moved = Trainer(config, Schedule.fixed(min_length), seed)
    first = episodes_to_success(moved, first_budget, target, window)
    moved.schedule = Schedule.fixed(min_length, max_length)   # same weights, longer tracks
    switch = moved.episodes
    transferred = episodes_to_success(moved, budget, target, window)
    scratch = Trainer(config, Schedule.fixed(min_length, max_length), seed)
    from_scratch = episodes_to_success(scratch, budget, target, window)
    return {"seed": seed, "first_phase": first, "switch": switch, "transferred": transferred,
            "scratch": from_scratch, "history_transferred": moved.history,
            "history_scratch": scratch.history}
