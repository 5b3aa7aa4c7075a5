"""A whole run in slices of about a second of simulated time, so its log can be written as it goes.

``crane-sim run`` hands each slice to its run-log writers (the ``ros`` extra's MCAP log) before the
next starts, so a killed run loses at most the slice in progress, and it can stop between slices on
SIGINT or SIGTERM.  This is core code, with no adapter behind it: the command runs the same way
with no extra installed.  The slices are those of :meth:`Simulator.run` (``SLICE`` s on the run's
one output grid), so a run in slices, a run in one piece, ``crane-sim replay --resimulate`` and
:meth:`Simulator.advance` at the output times all give the same rows to the bit.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from ..errors import InputError
from .simulate import Simulator, check_time

MAX_ROWS = 1_000_000  # recorded rows of one run: ~0.3 GB of history in memory, ~1 GB of log


def plan_rows(t_start: float, t_end: float, output_step: float) -> int:
    """The number of rows after the first that a run from ``t_start`` to ``t_end`` records
    (as ``Simulator.run`` counts them); raises InputError when that is not a number this tool can
    hold (``MAX_ROWS``)."""
    t_end = check_time("t_end", t_end)  # the core's own check: finite, within its time range
    if isinstance(output_step, bool) or not isinstance(output_step, (int, float)) or not math.isfinite(output_step):
        raise InputError(f"`output_step`: not a finite number, got {output_step!r}; expected a time in s")
    if output_step <= 0:
        raise InputError(f"`output_step`: not positive, got {output_step!r}; expected a time > 0")
    rows = (t_end - t_start) / output_step
    if rows > MAX_ROWS:
        raise InputError(f"`t_end` / `output_step`: {t_end - t_start:.6g} s every {output_step:.6g} s is "
                            f"{rows:.3g} rows; expected at most {MAX_ROWS} (a shorter run or a longer output step)")
    return max(0, round(rows))


def run_in_slices(sim: Simulator, t_end: float, output_step: float,
                  schedule: list[tuple[float, dict[str, float]]],
                  on_slice: Callable[[dict[str, np.ndarray], int], None] | None = None,
                  progress: Callable[[float], None] | None = None,
                  stop: Callable[[], bool] | None = None,
                  record_state: bool = False, keep_state: bool = False) -> tuple[dict[str, np.ndarray], bool]:
    """Run ``sim`` to ``t_end`` recording every ``output_step``, one slice of ``SLICE`` s at a time.

    After each slice ``on_slice(history, first)`` gets the slice's rows (``first`` = 1 when row 0
    repeats the previous slice's last row); ``stop()``, asked between slices, ends the run early.
    Returns the whole history (with ``"state"`` only given ``record_state`` and ``keep_state``:
    ``crane-sim run``'s pictures of the lift) and whether it reached ``t_end``.  On a
    StepError ``on_slice`` gets the rows computed, and the error's ``history`` is the whole one.
    """
    total = plan_rows(sim.t, t_end, output_step)
    stopped = []

    def asked_to_stop() -> bool:
        if stop is not None and stop():
            stopped.append(True)
            return True
        return False

    history = sim.run(sim.t + total * output_step if total else sim.t, output_step=output_step, schedule=schedule,
                      progress=progress, record_state=record_state, on_slice=on_slice, stop=asked_to_stop)
    if not keep_state:
        history.pop("state", None)
    return history, not stopped


