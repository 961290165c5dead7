"""Supervised demo tasks: delayed recall (for notebook 03) and the modulo counter of Sec. 3.3.2."""

from hrl_from_scratch.tasks.delayed_recall import delayed_recall_batch

__all__ = ["delayed_recall_batch"]
