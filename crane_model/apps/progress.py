"""Text progress bars on a stream: one run (simulated time, real-time factor) and a batch of runs (the
sweep's cases, the paper's and the verification's jobs). Used by the command line and the sweep."""

from __future__ import annotations

import math
import sys
import time
from typing import TextIO


class Bar:
    """A text progress bar on a stream.

    On a terminal it redraws one line in place (``\\r``) about ten times a second;
    otherwise (a log file, a pipe) it writes a new line at most every ``log_interval``
    seconds of wall time, plus the final state.
    """

    WIDTH = 30

    def __init__(self, stream: TextIO | None, log_interval: float):
        self.stream = sys.stderr if stream is None else stream
        isatty = getattr(self.stream, "isatty", None)
        self.tty = bool(isatty and isatty())
        self.interval = 0.1 if self.tty else log_interval
        self.start = time.perf_counter()
        self._last = -math.inf
        self._drawn = False

    def elapsed(self) -> float:
        return time.perf_counter() - self.start

    def _due(self, final: bool) -> float | None:
        """The wall time since the start if a redraw is due now, else None."""
        now = time.perf_counter()
        if now - self._last < self.interval and not final:
            return None
        self._last = now
        return now - self.start

    def _write(self, fraction: float, text: str) -> None:
        filled = round(min(1.0, max(0.0, fraction)) * self.WIDTH)
        line = f"[{'#' * filled}{'.' * (self.WIDTH - filled)}] {text}"
        self.stream.write(("\r" + line + "   ") if self.tty else line + "\n")
        self.stream.flush()
        self._drawn = True

    def finish(self) -> None:
        """End the bar's line (on a terminal) so the next output starts on a new one."""
        if self.tty and self._drawn:
            self.stream.write("\n")
            self.stream.flush()


class Progress(Bar):
    """Progress of one run: simulated time / total, wall time, real-time factor."""

    def __init__(self, total: float, stream: TextIO | None = None):
        super().__init__(stream, log_interval=1.0)
        self.total = total

    def __call__(self, t_sim: float) -> None:
        wall = self._due(t_sim >= self.total)
        if wall is None:
            return
        frac = min(1.0, max(0.0, t_sim / self.total)) if self.total > 0 else 1.0
        rtf = t_sim / wall if wall > 0 else math.inf
        self._write(frac, f"{t_sim:7.2f} / {self.total:.2f} s simulated  {frac:4.0%}  "
                          f"wall {wall:6.1f} s  real-time factor {rtf:6.1f}")


class WorkProgress(Bar):
    """Progress of a batch of runs: the estimated fraction of the work, runs finished, wall time
    and the estimated time left."""

    def __init__(self, stream: TextIO | None = None):
        super().__init__(stream, log_interval=2.0)

    def __call__(self, fraction: float, done: int, total: int) -> None:
        wall = self._due(done >= total)
        if wall is None:
            return
        left = wall * (1 - fraction) / fraction if fraction > 0.02 else math.nan
        left_text = f"about {left:4.0f} s left" if math.isfinite(left) else "estimating"
        self._write(fraction, f"{fraction:4.0%}  {done}/{total} runs  wall {wall:6.1f} s  {left_text}")
