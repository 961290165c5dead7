"""Supervised demo tasks: delayed recall (notebook 03), the modulo counter of Sec. 3.3.2
(notebook 04) and the boundary toy of the M3LSTM (notebook 05)."""

from hrl_from_scratch.tasks.delayed_recall import delayed_recall_batch

__all__ = ["delayed_recall_batch"]
