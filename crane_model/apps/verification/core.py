"""What a check returns and how it is run: :class:`CheckResult`, :class:`Figure`, :func:`run_check`.

A check is a function without arguments that computes the model's figure(s) and an independent
reference (beam theory, a formula, a second formulation, a balance law), and returns a
:class:`CheckResult` with the verdict.  Its name is the function's name.  Nothing here imports
matplotlib: the figures are data, drawn (when the `plot` extra is installed) by
:mod:`crane_model.apps.verification.report`.
"""

from __future__ import annotations

import time
import traceback
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace

import numpy as np


@dataclass(frozen=True)
class Series:
    """One line of a figure: ``x`` against ``y`` in a matplotlib format: ``"o-"`` points joined, ``"-"`` a
    line, ``"--"`` a reference (a slope, a bound)."""

    label: str
    x: np.ndarray
    y: np.ndarray
    style: str = "o-"


@dataclass(frozen=True)
class Figure:
    """A plot of a check, written as ``<check name>_<stem>.png`` next to the report."""

    stem: str
    title: str
    xlabel: str
    ylabel: str
    series: tuple[Series, ...]
    logx: bool = False
    logy: bool = False


@dataclass(frozen=True)
class CheckResult:
    """The outcome of one check.

    ``checked``: what is compared; ``reference``: the independent result and its source;
    ``tolerance``: the allowed deviation and why; ``measured``: the model's figure(s) in one line;
    ``values``: the numbers behind the verdict by name (the tests assert them); ``details``:
    markdown lines (a table of cases, say) for the check's section of the report.  ``name`` and
    ``wall`` (s) are set by :func:`run_check`; ``error`` is the traceback of a check that raised."""

    title: str
    checked: str
    reference: str
    tolerance: str
    measured: str
    passed: bool
    values: Mapping[str, float] = field(default_factory=dict)
    details: tuple[str, ...] = ()
    figures: tuple[Figure, ...] = ()
    name: str = ""
    wall: float = 0.0
    error: str | None = None

    @property
    def verdict(self) -> str:
        return "pass" if self.passed else "FAIL"

    def failure(self) -> str:
        """A one-paragraph account of the result, for an assertion message."""
        text = f"{self.name}: {self.verdict}: measured {self.measured}; tolerance {self.tolerance}"
        return text + (f"\n{self.error}" if self.error else "")


Check = Callable[[], CheckResult]


def run_check(check: Check) -> CheckResult:
    """Run one check, timed; a check that raises is a failed result carrying the traceback (one
    broken check never stops the others)."""
    start = time.perf_counter()
    try:
        result = check()
        error = None
    except Exception as err:  # noqa: BLE001  (reported, with its traceback, as a failed check)
        result = CheckResult(title=check.__name__.replace("_", " "), checked=(check.__doc__ or "").strip(),
                             reference="-", tolerance="-", measured=f"raised {type(err).__name__}: {err}",
                             passed=False)
        error = traceback.format_exc()
    return replace(result, name=check.__name__, wall=time.perf_counter() - start, error=error)


def rel(measured: float, reference: float) -> float:
    """The relative deviation measured / reference - 1."""
    return float(measured / reference - 1.0)


def table(header: Sequence[str], rows: Sequence[Sequence[object]]) -> tuple[str, ...]:
    """A markdown table as lines."""
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return tuple(lines)
