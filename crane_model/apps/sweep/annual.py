"""The answer for a year (issue 22, item 11): the sweep's cell verdicts (``operability.csv``) against a
site's Hs-Tp occurrence table (percentage of time a lift is operable) and against a metocean time
series (weather windows with DNV-ST-N001's alpha factor). numpy and the standard library only.

Mapping rule (conservative; the same rule is printed by ``crane-sim operability``)
---------------------------------------------------------------------------------
A scatter bin (hs, tp), taken at its centre, is operable for a panel (heading_deg, load_mass,
hook_speed, and control when the sweep ran a controller) only when the sweep shows it operable:

* Hs: take the next grid Hs at or above the bin's Hs (H_i), and require every grid Hs up to and
  including H_i to be operable (a verdict need not be monotonic in Hs, so a failure below is not
  stepped over). A bin below the smallest grid Hs takes the smallest: that assumes a lift is no worse
  in lower waves than in the lowest swept (sweep a lower Hs to check it);
* Tp: take the grid Tp on both sides of the bin's Tp (the same grid Tp when the bin lies on it) and
  require both columns to be operable at all those Hs;
* a bin above the largest grid Hs, or outside the grid's Tp range, is NOT operable; a grid point the
  sweep did not run, an ``operable = False`` cell and an undecided cell (``limiting = U`` or a
  non-empty ``undecided``) are not operable, so a bin next to one is not operable either.

The operable Hs limit OP_LIM(tp) of a panel is the largest grid Hs for which that rule holds at tp
(no limit, i.e. never workable, when there is none), so a bin is operable exactly when its Hs <=
OP_LIM(tp) and it lies inside the grid.

Weather windows
---------------
OP_LIM is taken for one load, hook speed and control (each to be chosen when the sweep has several)
and one heading: ``--heading``, else the series' ``heading_deg`` (the smaller limit of the two swept
headings beside it on the circle; a heading that is not swept, with fewer than two swept, is not
workable), else the most restrictive swept heading. For a planned operation of T_POP h
(``--duration``) with T_C h of contingency (``--contingency``) the operation reference period is
T_R = T_POP + T_C. The forecast limit is OP_WF = alpha x OP_LIM, with
alpha from :data:`ALPHA_TABLE` (row: the smallest T_POP row >= T_POP, no interpolation between rows;
columns: linear in OP_LIM between 1, 2, 4 and >= 6 m) or a user's ``--alpha``. A sample is workable
when its hs <= OP_WF(tp, heading); the sea between two samples is workable only when both samples
are and they are no more than ``max_gap_h`` apart (default 1.5 x the median step): a longer gap, or
a missing value, is not workable and no window spans it. A window opens at a sample time t when the
sea is workable over all of [t, t + T_R] and t + T_R is not after the last sample (a window that
would run past the end of the series is not counted: unknown, so not open). Start times are the
sample times; a start time's month is its UTC calendar month.

Per month: ``p_window`` = windows opening / start times in that month; ``mean_wait_h`` = the mean time
from a start time to the next window opening (0 when one opens at the start). A wait that runs past
the end of the series is censored: it is unknown and unbounded, so a month with any censored wait
has ``mean_wait_h = inf`` (conservative); ``censored`` counts them and ``mean_wait_h_lower`` is the
mean with each censored wait counted as the time to the end of what the series can decide (a lower
bound, never a value to plan on).

The alpha factor: source and what could not be checked
------------------------------------------------------
:data:`ALPHA_TABLE` holds DNV-ST-N001 *Marine operations and marine warranty* (edition December
2023), **Table 2-4** (alpha factor for waves, LRFD, forecast level A2 or B, no environmental
monitoring; level B is the level DNV-ST-N001's Table 2-16 gives for offshore lifting). The numbers
were NOT read from the standard's own text (licensed, not available here): they are a public
transcription found with the project's search tool (a data-sources log in a public GitHub
repository citing "DNV-ST-N001 (Dec. 2023) Table 2-4"; the tool did not name the repository), and
they equal, number for number, a second, independent public transcription of the predecessor
DNV-OS-H101 (October 2011) Sec.4 B700, **Table 4-2** ("Level B: the highest forecast of at least two
recognised sources"; repository carlostoledo1891/cert-machine, apps/janela/scenario/rules/dnv-alpha.json).
Check them against your copy of the standard before signing; ``--alpha`` overrides the table. The
table has no column below OP_LIM = 1 m (the standard: case by case): without ``--alpha`` such a limit
is not workable.
Weather-restricted operations need T_POP <= 72 h and T_R < 96 h ([2.6.7.2] per the transcription);
longer ones are refused with the table (with ``--alpha`` they run, with a note).
"""

from __future__ import annotations

import csv
import io
import math
import os
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np

from crane_model.api import files
from crane_model.errors import InputError
from crane_model.sea.vessel import strict_float

MAX_FILE_BYTES = 128 * 1024 * 1024  # a 30-year hourly series is ~10 MB; refuse anything far larger
PANEL_COLUMNS = ("heading_deg", "load_mass", "hook_speed")
CELL_COLUMNS = ("hs", "tp", *PANEL_COLUMNS, "operable", "limiting")
SCATTER_COLUMNS = ("hs", "tp")  # plus exactly one of SCATTER_WEIGHTS
SCATTER_WEIGHTS = ("probability", "count")
DATA_DIR = Path(__file__).resolve().parents[2] / "sea" / "data"  # the sea's tables: crane_model/sea/data
# Shipped scatter diagrams, by name (``--scatter NAME``); each file's header says its source and conversion.
BUILTIN_SCATTERS = {"iacs_rec34_north_atlantic": DATA_DIR / "iacs_rec34_north_atlantic.csv"}
METOCEAN_COLUMNS = ("time", "hs", "tp")
METOCEAN_OPTIONAL = ("heading_deg",)
# Probabilities printed to 3-4 digits rarely sum to 1 exactly; beyond this the file is wrong.
PROBABILITY_SUM_TOLERANCE = 1e-3
_EPOCH = datetime(1970, 1, 1, tzinfo=UTC)
_GRID_TOL = 1e-9  # grid values compare equal within this (absolute, m and s)

ALPHA_SOURCE = ("DNV-ST-N001 (December 2023) Table 2-4, alpha factor for waves, LRFD, forecast level A2 or B, "
                "no environmental monitoring; = DNV-OS-H101 (October 2011) Table 4-2 (level B). Public "
                "transcriptions, NOT checked against the standard's own text: check before signing, or "
                "give --alpha")
ALPHA_HS_COLUMNS = (1.0, 2.0, 4.0, 6.0)  # OP_LIM Hs (m); the last column is "Hs >= 6 m"
ALPHA_TABLE: dict[float, tuple[float, float, float, float]] = {  # T_POP <= row (h) -> alpha per column
    12.0: (0.68, 0.80, 0.83, 0.84),
    24.0: (0.66, 0.77, 0.80, 0.82),
    36.0: (0.65, 0.75, 0.77, 0.80),
    48.0: (0.63, 0.71, 0.75, 0.78),
    72.0: (0.58, 0.66, 0.71, 0.76),
}
MAX_T_POP_H = 72.0  # weather-restricted: T_POP <= 72 h ...
MAX_T_R_H = 96.0  # ... and T_R < 96 h
MIN_CONTINGENCY_H = 6.0  # [2.6.4.3]: T_C < 6 h normally not acceptable (a note, not a refusal)

MAPPING_RULE = (
    "a scatter bin (at its centre) counts as operable only when the sweep shows it operable: every grid "
    "Hs up to the next grid Hs at or above the bin's, at the grid Tp on both sides of the bin's Tp, is "
    "operable; a bin outside the swept grid, or next to a cell that is not operable, undecided (U) or "
    "missing, is not operable")


# --------------------------------------------------------------------------- reading files


def _read_table(path: str | os.PathLike, what: str, required: Sequence[str], optional: Sequence[str] = (),
                allow_other: bool = False) -> tuple[list[str], list[list[str]]]:
    """Header and rows of a CSV file (``#`` comment lines and blank lines skipped); a regular file of at
    most :data:`MAX_FILE_BYTES`; missing columns and (unless ``allow_other``) unknown ones named."""
    p = Path(path)
    text = files.read_text(p, what=what, limit=MAX_FILE_BYTES).removeprefix("\ufeff")  # a BOM is not a column
    lines = [line for line in text.splitlines() if line.strip() and not line.lstrip().startswith("#")]
    try:
        rows = list(csv.reader(io.StringIO("\n".join(lines))))
    except csv.Error as err:
        raise InputError(f"{what} {str(p)!r}: not a CSV file: {err}") from None
    if not rows:
        raise InputError(f"{what} {str(p)!r}: no header row; expected columns {', '.join(required)}")
    header = [h.strip() for h in rows[0]]
    duplicated = sorted({h for h in header if header.count(h) > 1})
    if duplicated:
        raise InputError(f"{what} {str(p)!r}: column(s) {', '.join(duplicated)} given twice")
    missing = [c for c in required if c not in header]
    if missing:
        raise InputError(f"{what} {str(p)!r}: missing column(s) {', '.join(missing)}; got {', '.join(header)}")
    unknown = [h for h in header if h not in required and h not in optional]
    if unknown and not allow_other:
        known = ", ".join([*required, *optional])
        raise InputError(f"{what} {str(p)!r}: unknown column(s) {', '.join(unknown)}; expected {known}")
    body = rows[1:]
    for n, row in enumerate(body, start=2):
        if len(row) != len(header):
            raise InputError(f"{what} {str(p)!r}: data row {n - 1} has {len(row)} fields; expected {len(header)}")
    if not body:
        raise InputError(f"{what} {str(p)!r}: no data rows")
    return header, [[v.strip() for v in row] for row in body]


def _number(text: str, what: str, column: str, row: int) -> float:
    value = strict_float(text, finite=False)  # inf and nan are numbers, refused below as not finite
    if value is None:
        raise InputError(f"{what}: `{column}` of data row {row}: not a number, got {text!r}")
    if not math.isfinite(value):
        raise InputError(f"{what}: `{column}` of data row {row}: not finite, got {text!r}")
    return value


@dataclass(frozen=True)
class Cell:
    """One row of ``operability.csv`` as this module uses it."""

    hs: float
    tp: float
    heading_deg: float
    load_mass: float
    hook_speed: float
    operable: bool  # False for an undecided cell, whatever its `operable` column says
    limiting: str
    control: str = ""  # the `control` column when the sweep ran a controller (docs/interfaces.md), else ""


_TRUE = {"true": True, "1": True, "false": False, "0": False}


def load_cells(path: str | os.PathLike) -> list[Cell]:
    """The cells of an ``operability.csv``. Only ``hs, tp, heading_deg, load_mass, hook_speed, operable,
    limiting`` (and ``undecided`` and ``control`` when present) are read; the verdict's other columns
    are ignored. With a ``control`` column a cell is one per (hs, tp, heading, load, hook speed, control)."""
    what = "operability table"
    header, body = _read_table(path, what, CELL_COLUMNS, allow_other=True)
    col = {h: i for i, h in enumerate(header)}
    cells: list[Cell] = []
    seen: set[tuple[Any, ...]] = set()
    for n, row in enumerate(body, start=1):
        values = [_number(row[col[c]], what, c, n) for c in ("hs", "tp", *PANEL_COLUMNS)]
        flag = _TRUE.get(row[col["operable"]].lower())
        if flag is None:
            raise InputError(f"{what}: `operable` of data row {n}: expected True or False, got "
                             f"{row[col['operable']]!r}")
        limiting = row[col["limiting"]]
        undecided = row[col["undecided"]] if "undecided" in col else ""
        if limiting == "U" or undecided:
            flag = False  # an undecided criterion is never operable
        control = row[col["control"]] if "control" in col else ""
        key = (*values, control)
        if key in seen:
            raise InputError(f"{what}: cell hs={values[0]:g}, tp={values[1]:g}, heading_deg={values[2]:g}, "
                             f"load_mass={values[3]:g}, hook_speed={values[4]:g}"
                             f"{f', control={control}' if control else ''} given twice")
        seen.add(key)
        cells.append(Cell(*values, operable=flag, limiting=limiting, control=control))
    return cells


@dataclass(frozen=True)
class Scatter:
    """A site's Hs-Tp occurrence table: bin centres and probabilities (summing to 1)."""

    hs: np.ndarray
    tp: np.ndarray
    probability: np.ndarray
    source_sum: float  # the file's sum of `probability` or of `count`
    weight_column: str


def load_scatter(path: str | os.PathLike) -> Scatter:
    """A scatter diagram: CSV with ``hs`` (m), ``tp`` (s) and ``probability`` or ``count``, one row per
    bin at its centre. Probabilities must be >= 0 and sum to 1 within
    :data:`PROBABILITY_SUM_TOLERANCE` (then rescaled to 1 exactly); counts >= 0 with a positive sum
    are normalised. Non-finite values, Hs < 0, Tp <= 0 and duplicate bins are refused. ``path`` may
    also be the name of a shipped table (:data:`BUILTIN_SCATTERS`) when no such file exists."""
    if not Path(path).exists() and str(path) in BUILTIN_SCATTERS:
        path = BUILTIN_SCATTERS[str(path)]
    what = f"scatter diagram {str(path)!r}"
    header, body = _read_table(path, "scatter diagram", SCATTER_COLUMNS, SCATTER_WEIGHTS)
    weights = [c for c in SCATTER_WEIGHTS if c in header]
    if len(weights) != 1:
        raise InputError(f"{what}: give exactly one of the columns probability, count; got "
                         f"{', '.join(weights) or 'neither'}")
    weight = weights[0]
    col = {h: i for i, h in enumerate(header)}
    hs = np.array([_number(r[col["hs"]], what, "hs", n) for n, r in enumerate(body, 1)])
    tp = np.array([_number(r[col["tp"]], what, "tp", n) for n, r in enumerate(body, 1)])
    w = np.array([_number(r[col[weight]], what, weight, n) for n, r in enumerate(body, 1)])
    for name, values, ok, expected in (("hs", hs, hs >= 0, ">= 0 m"), ("tp", tp, tp > 0, "> 0 s"),
                                       (weight, w, w >= 0, ">= 0")):
        if not ok.all():
            n = int(np.argmin(ok))
            raise InputError(f"{what}: `{name}` of data row {n + 1}: got {values[n]:g}; expected {expected}")
    seen: dict[tuple[float, float], int] = {}
    for n, key in enumerate(zip(hs.tolist(), tp.tolist(), strict=True), start=1):
        if key in seen:
            raise InputError(f"{what}: bin hs={key[0]:g}, tp={key[1]:g} in data rows {seen[key]} and {n}")
        seen[key] = n
    total = float(w.sum())
    if weight == "probability" and abs(total - 1.0) > PROBABILITY_SUM_TOLERANCE:
        raise InputError(f"{what}: the probabilities sum to {total:.6g}; expected 1 within "
                         f"{PROBABILITY_SUM_TOLERANCE:g} (or give `count` to have them normalised)")
    if total <= 0:
        raise InputError(f"{what}: the counts sum to {total:g}; expected a positive total")
    return Scatter(hs, tp, w / total, total, weight)


@dataclass(frozen=True)
class Metocean:
    """A metocean time series: hours since 1970-01-01T00:00Z, UTC month (1-12), hs, tp, heading."""

    time_h: np.ndarray
    month: np.ndarray
    hs: np.ndarray  # NaN where the file leaves it empty (a missing value: not workable)
    tp: np.ndarray
    heading_deg: np.ndarray | None


def _time_hours(text: str, what: str, row: int) -> float:
    """ISO 8601 (``Z`` or an offset; without one it is read as UTC) or a number of hours since
    1970-01-01T00:00:00Z."""
    value = strict_float(text, finite=False)
    if value is not None:
        if not math.isfinite(value):
            raise InputError(f"{what}: `time` of data row {row}: not finite, got {text!r}")
        return value
    try:
        stamp = datetime.fromisoformat(text)
    except ValueError:
        raise InputError(f"{what}: `time` of data row {row}: expected ISO 8601 (2024-01-31T06:00Z) or hours, "
                         f"got {text!r}") from None
    if stamp.tzinfo is None:
        stamp = stamp.replace(tzinfo=UTC)
    return (stamp - _EPOCH).total_seconds() / 3600.0


def _month(time_h: float) -> int:
    return datetime.fromtimestamp(time_h * 3600.0, tz=UTC).month


def load_metocean(path: str | os.PathLike) -> Metocean:
    """A metocean series: CSV with ``time`` (ISO 8601 UTC, or hours since 1970-01-01T00:00Z), ``hs`` (m),
    ``tp`` (s) and optionally ``heading_deg`` (the sweep's convention: the direction the waves travel
    toward, in the crane's frame {0}, docs/sea.md). Times strictly increasing; steps may be irregular.
    An empty hs/tp field is a missing value (not workable); any other bad value is refused."""
    what = f"metocean series {str(path)!r}"
    header, body = _read_table(path, "metocean series", METOCEAN_COLUMNS, METOCEAN_OPTIONAL)
    col = {h: i for i, h in enumerate(header)}
    t = np.array([_time_hours(r[col["time"]], what, n) for n, r in enumerate(body, 1)])

    def column(name: str, lower: float, strict: bool) -> np.ndarray:
        out = np.empty(len(body))
        for n, r in enumerate(body, 1):
            text = r[col[name]]
            if text == "":
                out[n - 1] = np.nan
                continue
            value = _number(text, what, name, n)
            if value < lower or (strict and value == lower):
                raise InputError(f"{what}: `{name}` of data row {n}: got {value:g}; expected "
                                 f"{'>' if strict else '>='} {lower:g}")
            out[n - 1] = value
        return out

    hs, tp = column("hs", 0.0, False), column("tp", 0.0, True)
    heading = column("heading_deg", -math.inf, False) if "heading_deg" in col else None
    steps = np.diff(t)
    if (steps <= 0).any():
        n = int(np.argmax(steps <= 0)) + 2
        raise InputError(f"{what}: `time` of data row {n} is not after the row before; expected strictly "
                         f"increasing times")
    month = np.array([_month(x) for x in t], dtype=int)
    return Metocean(t, month, hs, tp, heading)


# --------------------------------------------------------------------------- the sweep's grid per panel


@dataclass(frozen=True)
class Panel:
    """The sweep's cells of one (heading_deg, load_mass, hook_speed[, control]) as a grid: ``ok[i, j]``
    is True when the cell (hs_grid[i], tp_grid[j]) ran and is operable (missing cells are not)."""

    heading_deg: float
    load_mass: float
    hook_speed: float
    hs_grid: np.ndarray
    tp_grid: np.ndarray
    ok: np.ndarray
    control: str = ""

    def _tp_columns(self, tp: float) -> list[int] | None:
        lo = np.nonzero(self.tp_grid <= tp + _GRID_TOL)[0]
        hi = np.nonzero(self.tp_grid >= tp - _GRID_TOL)[0]
        if lo.size == 0 or hi.size == 0:
            return None  # outside the swept Tp range
        return [int(lo[-1]), int(hi[0])]

    def operable(self, hs: float, tp: float) -> bool:
        """The mapping rule (module docstring) for one bin centre."""
        cols = self._tp_columns(tp)
        rows = np.nonzero(self.hs_grid >= hs - _GRID_TOL)[0]
        if cols is None or rows.size == 0:
            return False
        return bool(self.ok[: rows[0] + 1][:, cols].all())

    def hs_limit(self, tp: float) -> float:
        """OP_LIM(tp): the largest grid Hs at which a bin at tp is operable; NaN when there is none."""
        cols = self._tp_columns(tp)
        if cols is None:
            return math.nan
        good = np.logical_and.accumulate(self.ok[:, cols].all(axis=1))
        return float(self.hs_grid[good][-1]) if good.any() else math.nan

    def hs_limits(self, tp: np.ndarray) -> np.ndarray:
        """:meth:`hs_limit` for an array of tp (NaN for a non-finite tp), vectorised for long series:
        the limit of every pair of bracketing grid columns is computed once."""
        tp = np.asarray(tp, dtype=float)
        n = self.tp_grid.size
        finite = np.isfinite(tp)
        x = np.where(finite, tp, 0.0)
        lo = np.searchsorted(self.tp_grid, x + _GRID_TOL, side="right") - 1  # the last grid Tp <= tp
        hi = np.searchsorted(self.tp_grid, x - _GRID_TOL, side="left")  # the first grid Tp >= tp
        valid = finite & (lo >= 0) & (hi < n)
        table = np.full((n, n), math.nan)
        for a, b in {(int(i), int(j)) for i, j in zip(lo[valid], hi[valid], strict=True)}:
            good = np.logical_and.accumulate(self.ok[:, [a, b]].all(axis=1))
            if good.any():
                table[a, b] = self.hs_grid[good][-1]
        out = np.full(tp.shape, math.nan)
        out[valid] = table[lo[valid], hi[valid]]
        return out


def panels(cells: Iterable[Cell]) -> list[Panel]:
    """The cells grouped by (heading_deg, load_mass, hook_speed, control), sorted."""
    groups: dict[tuple[float, float, float, str], list[Cell]] = {}
    for c in cells:
        groups.setdefault((c.heading_deg, c.load_mass, c.hook_speed, c.control), []).append(c)
    out = []
    for key in sorted(groups):
        group = groups[key]
        hs_grid = np.array(sorted({c.hs for c in group}))
        tp_grid = np.array(sorted({c.tp for c in group}))
        ok = np.zeros((hs_grid.size, tp_grid.size), dtype=bool)
        for c in group:
            ok[np.searchsorted(hs_grid, c.hs), np.searchsorted(tp_grid, c.tp)] = c.operable
        out.append(Panel(key[0], key[1], key[2], hs_grid, tp_grid, ok, control=key[3]))
    return out


# --------------------------------------------------------------------------- percentage of time operable


def annual_operability(panel_list: Sequence[Panel], scatter: Scatter) -> list[dict[str, Any]]:
    """One row per panel: ``heading_deg, load_mass, hook_speed, percent_operable`` (100 x the
    probability of the bins the mapping rule finds operable), and ``percent_outside_grid`` (the bins
    above the largest grid Hs or outside the grid's Tp range: counted as not operable)."""
    rows = []
    for p in panel_list:
        operable = np.array([p.operable(h, t) for h, t in zip(scatter.hs, scatter.tp, strict=True)], dtype=bool)
        outside = np.array([h > p.hs_grid[-1] + _GRID_TOL or t < p.tp_grid[0] - _GRID_TOL
                            or t > p.tp_grid[-1] + _GRID_TOL for h, t in zip(scatter.hs, scatter.tp, strict=True)])
        rows.append({"heading_deg": p.heading_deg, "load_mass": p.load_mass, "hook_speed": p.hook_speed,
                     "control": p.control, "percent_operable": 100.0 * float(scatter.probability[operable].sum()),
                     "percent_outside_grid": 100.0 * float(scatter.probability[outside].sum())})
    return rows


# --------------------------------------------------------------------------- weather windows


def alpha_factor(t_pop_h: float, op_lim_hs: float) -> float:
    """DNV-ST-N001 Table 2-4's alpha (see :data:`ALPHA_SOURCE`): the row of the smallest tabulated T_POP
    >= ``t_pop_h``, linear in OP_LIM between the 1, 2, 4 and 6 m columns and the 6 m value above.
    NaN below OP_LIM = 1 m (the table has no value: case by case)."""
    if not 0 < t_pop_h <= MAX_T_POP_H:
        raise InputError(f"`--duration`: T_POP = {t_pop_h:g} h; expected 0 < T_POP <= {MAX_T_POP_H:g} h for a "
                         f"weather-restricted operation (DNV-ST-N001 [2.6.7.2])")
    row = ALPHA_TABLE[min(r for r in ALPHA_TABLE if r >= t_pop_h)]
    if not op_lim_hs >= ALPHA_HS_COLUMNS[0]:
        return math.nan
    return float(np.interp(op_lim_hs, ALPHA_HS_COLUMNS, row))


def select_panels(panel_list: Sequence[Panel], heading_deg: float | None = None, load_mass: float | None = None,
                  hook_speed: float | None = None, control: str | None = None) -> list[Panel]:
    """The panels of one load, hook speed and control (each must be chosen when the sweep has several)
    and of ``heading_deg`` when given (it must be a swept heading); otherwise every heading."""
    chosen = list(panel_list)
    for name, flag, value in (("load_mass", "--load-mass", load_mass), ("hook_speed", "--hook-speed", hook_speed),
                              ("control", "--control", control), ("heading_deg", "--heading", heading_deg)):
        values = sorted({getattr(p, name) for p in chosen})
        shown = ", ".join(f"{v:g}" if isinstance(v, float) else (v or "(none)") for v in values)
        if value is None:
            if name != "heading_deg" and len(values) > 1:
                raise InputError(f"`{flag}`: the sweep has several, {shown}; choose one")
            continue
        if isinstance(value, str):
            match = [v for v in values if v == value]
        else:
            match = [v for v in values if abs(v - value) <= 1e-9 * max(1.0, abs(v))]
        if not match:
            raise InputError(f"`{flag}`: got {value:g}; expected one of the sweep's: {shown}"
                             if not isinstance(value, str) else
                             f"`{flag}`: got {value!r}; expected one of the sweep's: {shown}")
        chosen = [p for p in chosen if getattr(p, name) == match[0]]
    return chosen


def _heading_neighbours(headings: np.ndarray, heading: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For each of ``heading`` (deg): the indices of the swept ``headings`` on both sides of it on the
    circle (the same index twice when it is swept) and whether that is defined (a finite heading that
    is swept, or one between two of at least two swept headings)."""
    h = np.mod(headings, 360.0)
    finite = np.isfinite(heading)
    x = np.mod(np.where(finite, heading, 0.0), 360.0)
    order = np.argsort(h)
    hs_sorted = h[order]
    m = h.size
    k = np.searchsorted(hs_sorted, x)
    left, right = order[(k - 1) % m], order[k % m]
    gap_left = np.abs((h[left] - x + 180.0) % 360.0 - 180.0)
    gap_right = np.abs((h[right] - x + 180.0) % 360.0 - 180.0)
    on_left, on_right = gap_left <= 1e-9, gap_right <= 1e-9
    left = np.where(on_right, right, left)
    right = np.where(on_left, left, right)
    defined = finite & (on_left | on_right | (m >= 2))
    return left, right, defined


def operational_limits(selected: Sequence[Panel], series: Metocean, use_series_heading: bool = True
                       ) -> np.ndarray:
    """OP_LIM per sample (m; NaN = no limit, never workable). With the series' ``heading_deg`` (and
    ``use_series_heading``, i.e. no ``--heading``): the smaller limit of the selected headings on both
    sides of it on the circle, the one limit when it is a swept heading, NaN when it is not and fewer
    than two headings were swept (outside the grid); otherwise the most restrictive (smallest) limit
    over the selected headings."""
    limits = np.array([p.hs_limits(series.tp) for p in selected])
    if series.heading_deg is None or not use_series_heading:
        return limits.min(axis=0)  # NaN (no limit) in any selected heading propagates: not workable
    left, right, defined = _heading_neighbours(np.array([p.heading_deg for p in selected]), series.heading_deg)
    k = np.arange(series.tp.size)
    out = np.minimum(limits[left, k], limits[right, k])  # NaN in either: NaN
    return np.where(defined, out, math.nan)


@dataclass(frozen=True)
class WindowResult:
    rows: list[dict[str, Any]]  # one per calendar month
    t_r: float
    alpha: np.ndarray  # per sample (NaN where no limit)
    max_gap_h: float
    notes: list[str]


def weather_windows(series: Metocean, op_lim: np.ndarray, t_pop_h: float, t_c_h: float,
                    alpha: float | None = None, max_gap_h: float | None = None) -> WindowResult:
    """Weather windows per calendar month (module docstring): ``month, p_window, mean_wait_h`` and
    ``starts, windows, censored, mean_wait_h_lower``."""
    if not (t_pop_h > 0 and math.isfinite(t_pop_h)):
        raise InputError(f"`--duration`: got {t_pop_h:g} h; expected > 0")
    if not (t_c_h >= 0 and math.isfinite(t_c_h)):
        raise InputError(f"`--contingency`: got {t_c_h:g} h; expected >= 0")
    t_r = t_pop_h + t_c_h
    notes = []
    if alpha is None:
        if t_pop_h > MAX_T_POP_H or t_r >= MAX_T_R_H:
            raise InputError(f"T_POP = {t_pop_h:g} h, T_R = {t_r:g} h: a weather-restricted operation needs "
                             f"T_POP <= {MAX_T_POP_H:g} h and T_R < {MAX_T_R_H:g} h (DNV-ST-N001 [2.6.7.2])")
        alphas = np.array([alpha_factor(t_pop_h, x) if math.isfinite(x) else math.nan for x in op_lim])
        below = int(np.sum(np.isfinite(op_lim) & ~np.isfinite(alphas)))
        if below:
            notes.append(f"{below} sample(s) have OP_LIM < 1 m, where the alpha table has no value (case by "
                         f"case): not workable; give --alpha to decide them")
    else:
        if not 0 < alpha <= 1:
            raise InputError(f"`--alpha`: got {alpha:g}; expected 0 < alpha <= 1")
        alphas = np.where(np.isfinite(op_lim), alpha, math.nan)
        if t_pop_h > MAX_T_POP_H or t_r >= MAX_T_R_H:
            notes.append(f"T_POP = {t_pop_h:g} h, T_R = {t_r:g} h: not a weather-restricted operation by "
                         f"DNV-ST-N001 [2.6.7.2] (T_POP <= {MAX_T_POP_H:g} h, T_R < {MAX_T_R_H:g} h); the windows "
                         f"use your --alpha")
    if t_c_h < MIN_CONTINGENCY_H:
        notes.append(f"T_C = {t_c_h:g} h < {MIN_CONTINGENCY_H:g} h: normally not acceptable (DNV-ST-N001 [2.6.4.3])")
    if t_r < 2 * t_pop_h:
        notes.append(f"T_R = {t_r:g} h < 2 x T_POP: acceptable only when T_POP's uncertainty and the contingency "
                     f"time are assessed in detail (DNV-ST-N001 [2.6.4.2])")
    t = series.time_h
    steps = np.diff(t)
    if max_gap_h is None:
        max_gap_h = 1.5 * float(np.median(steps)) if steps.size else 0.0
    elif not (max_gap_h > 0 and math.isfinite(max_gap_h)):
        raise InputError(f"`--max-gap`: got {max_gap_h:g} h; expected > 0")
    op_wf = alphas * op_lim
    with np.errstate(invalid="ignore"):
        good = np.isfinite(op_wf) & np.isfinite(series.hs) & (series.hs <= op_wf)
    # interval k = [t_k, t_k+1]: workable when both ends are and the gap is short enough
    workable = good[:-1] & good[1:] & (steps <= max_gap_h)
    bad = np.concatenate([[0], np.cumsum(~workable)])
    end = np.searchsorted(t, t + t_r - 1e-9, side="left")  # first sample at or after t + T_R
    decided = end < t.size  # the window fits inside the series
    end_c = np.minimum(end, t.size - 1)
    opens = decided & (bad[end_c] - bad[np.arange(t.size)] == 0)
    # the next opening at or after each start (index; n = none): a backward running minimum
    n = t.size
    next_open = np.minimum.accumulate(np.where(opens, np.arange(n), n)[::-1])[::-1]
    wait = np.where(next_open < n, t[np.minimum(next_open, n - 1)] - t, math.nan)
    undecided_from = int(np.argmin(decided)) if not decided.all() else n  # first start the series cannot decide
    horizon = t[undecided_from] if undecided_from < n else t[-1]
    rows = []
    for m in range(1, 13):
        idx = np.nonzero(series.month == m)[0]
        if idx.size == 0:
            rows.append({"month": m, "p_window": None, "mean_wait_h": None, "starts": 0, "windows": 0,
                         "censored": 0, "mean_wait_h_lower": None})
            continue
        waits = wait[idx]
        censored = ~np.isfinite(waits)
        lower = np.where(censored, np.maximum(horizon - t[idx], 0.0), waits)
        rows.append({"month": m, "p_window": float(opens[idx].mean()),
                     "mean_wait_h": math.inf if censored.any() else float(waits.mean()),
                     "starts": int(idx.size), "windows": int(opens[idx].sum()), "censored": int(censored.sum()),
                     "mean_wait_h_lower": float(lower.mean())})
    return WindowResult(rows, t_r, alphas, max_gap_h, notes)


# --------------------------------------------------------------------------- writing


def format_value(value: Any) -> str:
    """CSV text: floats in round-trip form, ``inf`` as inf, None as an empty field."""
    if value is None:
        return ""
    if isinstance(value, float):
        return "inf" if value == math.inf else repr(value)
    return str(value)


def write_csv(rows: Sequence[Mapping[str, Any]], path: str | os.PathLike, columns: Sequence[str]) -> Path:
    out = Path(path)
    with open(out, "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(columns)
        for row in rows:
            writer.writerow([format_value(row[c]) for c in columns])
    return out


ANNUAL_COLUMNS = ("heading_deg", "load_mass", "hook_speed", "percent_operable", "percent_outside_grid")


def annual_columns(rows: Sequence[Mapping[str, Any]]) -> tuple[str, ...]:
    """:data:`ANNUAL_COLUMNS`, with ``control`` after ``hook_speed`` when the sweep ran a controller."""
    if any(row.get("control") for row in rows):
        return (*ANNUAL_COLUMNS[:3], "control", *ANNUAL_COLUMNS[3:])
    return ANNUAL_COLUMNS
WINDOW_COLUMNS = ("month", "p_window", "mean_wait_h", "starts", "windows", "censored", "mean_wait_h_lower")
