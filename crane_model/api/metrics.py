"""Figures of merit of a run read from its history: when the rope tightened, when the load left the
deck, when a drive reached a limit.

A history is what :meth:`crane_model.Simulator.run` returns (``{"time": ..., <output>: ...}``);
everything here is computed from the recorded rows alone.  The paper's own metrics
(``crane_model.apps.paper.metrics``) build on these.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from ..signals import LIMIT_MESSAGES

__all__ = ["History", "limit_events", "lift_off_time", "rope_taut_time"]

History = Mapping[str, np.ndarray]


def rope_taut_time(history: History) -> float:
    """Time of the first row with a hoist rope force above 0 (NaN if the rope never tightens)."""
    taut = np.nonzero(np.asarray(history["hoist_rope_force"]) > 0.0)[0]
    return float(history["time"][taut[0]]) if taut.size else math.nan


def lift_off_time(history: History) -> float:
    """Time of the first row where ``load_on_deck`` goes from 1 to 0 (NaN if it never does)."""
    on = np.asarray(history["load_on_deck"]) >= 0.5
    leaves = np.nonzero(on[:-1] & ~on[1:])[0]
    return float(history["time"][leaves[0] + 1]) if leaves.size else math.nan


def limit_events(history: History) -> list[tuple[float, str]]:
    """``(time, message)`` for each time a drive reached one of its limits in ``history``
    (``signals.LIMIT_MESSAGES``)."""
    events = []
    for (name, value), message in LIMIT_MESSAGES.items():
        if name not in history:
            continue  # a history of an older version, without the limit outputs
        at = np.asarray(history[name]) == value
        starts = np.flatnonzero(at & ~np.concatenate([[False], at[:-1]]))
        events += [(float(history["time"][i]), message) for i in starts]
    return sorted(events)
