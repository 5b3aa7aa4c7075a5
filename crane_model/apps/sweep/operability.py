"""Operability of a sweep: per sea-state cell the statistics over its seeds and a verdict that the
seeds decide at a stated confidence, or say they cannot (``U``).

A cell is one (hs, tp, heading_deg, load_mass, hook_speed); its rows are one lift each (one seed).  Every
criterion is a gate with three outcomes: **pass**, **fail** (a failure decided at ``confidence``) or
**undecided** (the seeds so far cannot tell; more seeds may, see ``[sweep] seeds = { min, max }``):

====  =========================================================================================
F     a case of the cell failed (a row has an ``error``): fail
N     the load did not lift off in some seed (``lift_off_time`` null/NaN): fail
E     characteristic peak eta: the Gumbel (MLE) ``characteristic_quantile`` of the per-lift peak eta,
      its one-sided bounds at ``confidence``: pass iff upper <= design_dynamic_coefficient / alpha,
      fail iff lower > that limit
C     P(re-contact after lift-off) (``recontacted``; else ``recontacts`` > 0)
S     P(slack or low tension): ``slacked`` (else ``slack_events`` > 0) or ``min_tension_fraction``
      < [criteria] min_tension_fraction
H     hook speed below the required one of ``hook_speed_rule`` (the rows' ``v_hook_required_<rule>``,
      the largest over the seeds): fail; a missing value is undecided; rule ``none`` passes
O     P(|offlead| > max_offlead_deg) (``max_offlead_deg``: the lift's largest absolute offlead, deg)
L     P(|sidelead| > max_sidelead_deg) (``max_sidelead_deg``, likewise)
====  =========================================================================================

The events C, S, O and L are counted ``k`` of ``n`` lifts (the rows without an error that carry the
value) and bounded by one-sided Clopper-Pearson bounds at ``confidence``: pass iff upper <=
``max_event_probability``, fail iff lower > ``max_event_probability``, else undecided.  Offlead and
sidelead are decided like the other events (a lift whose lead exceeds the limit is an event), not by
the single largest lead: the largest over the seeds is reported beside them (``max_offlead_deg``) and
an undecided lead gives ``U``, never operable.

The verdict: ``failed`` lists the decided failures, ``undecided`` the undecided letters, in the order
F N E C S H O L; ``limiting`` is the first failure, else ``U`` when a criterion is undecided, else ""
(``operable``).  ``decided`` is true when the verdict is (operable, or a decided failure), even with
other letters undecided.  See :data:`METHOD` (the text report.md quotes) and
:mod:`crane_model.apps.sweep.statistics` for the characteristic value's bootstrap and the Clopper-Pearson
bounds.

The standard library at module level, scipy (the ``sweep`` extra) inside
:mod:`~crane_model.apps.sweep.statistics`.  The heat map, report.md and README's table:
:mod:`crane_model.apps.sweep.report`.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

from .statistics import BOOTSTRAP_SAMPLES, characteristic_value, clopper_pearson
from .sweep_file import Criteria

CELL_COLUMNS = ("hs", "tp", "heading_deg", "load_mass", "hook_speed")
ORDER = "FNECSHOL"  # the letters in the order they are checked; `limiting` is the first decided failure
LETTERS = {"F": "a case failed", "N": "no lift-off", "E": "characteristic eta above design / alpha",
           "C": "re-contact after lift-off", "S": "slack rope or low tension after lift-off",
           "H": "hook slower than the required speed", "O": "offlead above limit", "L": "sidelead above limit",
           "U": "undecided at the confidence (more seeds needed)"}
PASS, FAIL, UNDECIDED = "pass", "fail", "undecided"

METHOD = f"""\
**Method.** Each cell (Hs, Tp, heading, load mass, hook speed) is decided from its lifts (one per seed);
every criterion passes, fails (decided at the stated confidence) or is undecided (`U`: never operable).

- *Characteristic eta (E).* The per-lift peak eta is fitted with a Gumbel (type I largest) distribution
  by maximum likelihood (scipy.stats.gumbel_r.fit); the characteristic value is its
  `characteristic_quantile` (a lift exceeds it with probability 1 - q). Its one-sided upper and lower
  confidence bounds at `confidence` come from a parametric bootstrap of the pivot
  (x_q_hat - x_q) / beta_hat, whose distribution for a location-scale family depends only on the number
  of lifts n: {BOOTSTRAP_SAMPLES} Gumbel samples of size n, each refitted by maximum likelihood, drawn
  with a random generator seeded from (n, q, confidence), so the bounds are deterministic; their
  coverage is exact for Gumbel peaks up to a Monte Carlo error of about 0.3 %. E passes when the upper
  bound is at most design_dynamic_coefficient / alpha and fails when the lower bound is above it.
  Beside it: the mean, the MPM (the fitted Gumbel's mode) and the largest peak.
- *Events (C re-contact, S slack or low tension, O offlead, L sidelead).* k events in n lifts; the
  probability's one-sided Clopper-Pearson (exact binomial) bounds at `confidence`: pass when the upper
  bound is at most `max_event_probability`, fail when the lower bound is above it. Low tension: the
  lowest hook load after lift-off below `min_tension_fraction` of the static hook load. A lead event:
  the lift's largest absolute offlead (sidelead) above its limit in degrees. With no event in n lifts the
  upper bound is 1 - (1 - confidence)^(1/n): at confidence 0.9 and max_event_probability 0.1 a cell
  needs at least 22 lifts to pass these criteria.
- *Cases (F) and lift-off (N).* A case that failed (its row has an error) or a lift whose load did not
  lift off fails the cell outright.
- *Hook speed (H).* The hook speed must be at least the required speed of `hook_speed_rule` (the
  largest over the cell's lifts); a required speed that is missing leaves H undecided.
- *Seeds.* A fixed count runs those seeds; `seeds = {{ min, max }}` runs `min` seeds per cell and adds
  `batch` more (the next integers) to each cell not yet decided, until every criterion is decided (or,
  with `until = "verdict"`, the verdict) or `max` is reached. `seeds` in the table is the number a cell
  used.
- *Verdict.* `limiting` is the first decided failure in the order F, N, E, C, S, H, O, L; else `U` if
  any criterion is undecided; else the cell is operable.
"""


def method(criteria: Criteria | None = None) -> str:
    """:data:`METHOD`, followed (with ``criteria``) by the values this sweep used."""
    if criteria is None:
        return METHOD
    c = criteria
    return METHOD + (f"\nValues: characteristic_quantile {c.characteristic_quantile:g}, confidence "
                     f"{c.confidence:g}, design_dynamic_coefficient / alpha = {c.design_dynamic_coefficient:g} / "
                     f"{c.alpha:g}, max_event_probability {c.max_event_probability:g}, min_tension_fraction "
                     f"{c.min_tension_fraction:g}, hook_speed_rule {c.hook_speed_rule}, max_offlead_deg "
                     f"{c.max_offlead_deg:g}, max_sidelead_deg {c.max_sidelead_deg:g}.\n")


def _num(row: Mapping[str, Any], name: str) -> float:
    value = row.get(name)
    return math.nan if value is None else float(value)


def _flag(row: Mapping[str, Any], flag: str, count: str) -> bool | None:
    """The boolean ``flag`` column, else ``count`` > 0, else None (not known)."""
    value = row.get(flag)
    if value is not None and not (isinstance(value, float) and math.isnan(value)):
        return bool(value)
    n = _num(row, count)
    return None if math.isnan(n) else n > 0


def _event(known: Iterable[bool | None], criteria: Criteria) -> dict[str, Any]:
    """k of n (the None entries, not known, left out), the fraction, its Clopper-Pearson bounds and the
    gate's outcome."""
    flags = [f for f in known if f is not None]
    n, k = len(flags), sum(flags)
    lower, upper = clopper_pearson(k, n, criteria.confidence)
    if n and upper <= criteria.max_event_probability:
        state = PASS
    elif n and lower > criteria.max_event_probability:
        state = FAIL
    else:
        state = UNDECIDED
    return {"k": k, "n": n, "p": k / n if n else math.nan, "lower": lower, "upper": upper, "state": state}


def _gate_eta(stats: Mapping[str, float], limit: float) -> str:
    if stats["upper"] <= limit:
        return PASS
    if stats["lower"] > limit:
        return FAIL
    return UNDECIDED  # includes NaN bounds (fewer than two peaks)


def _gate_hook(members: Sequence[Mapping[str, Any]], hook_speed: float, rule: str) -> tuple[str, float]:
    if rule == "none":
        return PASS, math.nan
    values = [_num(r, f"v_hook_required_{rule}") for r in members]
    required = max((v for v in values if not math.isnan(v)), default=math.nan)
    if hook_speed < required:  # one lift's requirement above the hook speed decides, whatever is missing
        return FAIL, required
    if not values or any(math.isnan(v) for v in values):
        return UNDECIDED, required  # a missing requirement is not a pass
    return PASS, required


def _lead(members: Sequence[Mapping[str, Any]], name: str, limit: float,
          criteria: Criteria) -> tuple[dict[str, Any], float]:
    values = [abs(v) for v in (_num(r, name) for r in members) if not math.isnan(v)]  # abs: a signed row too
    return _event((v > limit for v in values), criteria), max(values, default=math.nan)


def cell_verdict(cell: tuple, members: Sequence[Mapping[str, Any]], criteria: Criteria) -> dict[str, Any]:
    """The row of one cell (``operability.csv``'s columns) from its lifts' rows."""
    limit_eta = criteria.design_dynamic_coefficient / criteria.alpha
    good = [r for r in members if not r.get("error")]
    states: dict[str, str] = {"F": FAIL if len(good) < len(members) else PASS,
                              "N": FAIL if any(math.isnan(_num(r, "lift_off_time")) for r in good) else PASS}
    eta = characteristic_value([_num(r, "peak_eta") for r in good], criteria.characteristic_quantile,
                               criteria.confidence)
    states["E"] = _gate_eta(eta, limit_eta)
    recontact = _event((_flag(r, "recontacted", "recontacts") for r in good), criteria)
    slack_flags = [_flag(r, "slacked", "slack_events") for r in good]
    low_flags = [None if math.isnan(f) else f < criteria.min_tension_fraction
                 for f in (_num(r, "min_tension_fraction") for r in good)]
    slack = _event(slack_flags, criteria)
    low = _event(low_flags, criteria)
    either = _event((True if (s or lt) else (None if s is None or lt is None else False)
                     for s, lt in zip(slack_flags, low_flags, strict=True)), criteria)
    states["C"], states["S"] = recontact["state"], either["state"]
    states["H"], v_required = _gate_hook(good, cell[4], criteria.hook_speed_rule)
    offlead, max_offlead = _lead(good, "max_offlead_deg", criteria.max_offlead_deg, criteria)
    sidelead, max_sidelead = _lead(good, "max_sidelead_deg", criteria.max_sidelead_deg, criteria)
    states["O"], states["L"] = offlead["state"], sidelead["state"]
    failed = "".join(x for x in ORDER if states[x] == FAIL)
    undecided = "".join(x for x in ORDER if states[x] == UNDECIDED)
    limiting = failed[:1] or ("U" if undecided else "")
    return {**dict(zip(CELL_COLUMNS, cell, strict=True)), "seeds": len(members),
            "eta_mean": eta["mean"], "eta_mpm": eta["mpm"], "eta_max": eta["max"],
            "eta_characteristic": eta["value"], "eta_characteristic_upper": eta["upper"],
            "p_recontact": recontact["p"], "p_recontact_upper": recontact["upper"],
            "p_slack": slack["p"], "p_slack_upper": slack["upper"],
            "p_low_tension": low["p"], "p_low_tension_upper": low["upper"],
            "v_hook_required": v_required, "max_offlead_deg": max_offlead, "max_sidelead_deg": max_sidelead,
            "psi_en13852": _mean(_num(r, "psi_en13852") for r in good),
            "dnv_dynamic_factor": _mean(_num(r, "dnv_dynamic_factor") for r in good),
            "operable": limiting == "", "limiting": limiting,
            # the verdict helper's extra columns
            "failed": failed, "undecided": undecided, "decided": limiting != "U",
            "eta_characteristic_lower": eta["lower"], "eta_limit": limit_eta,
            "utilisation": eta["upper"] / limit_eta, "eta_gumbel_beta": eta["beta"], "n_eta": eta["n"],
            "n_recontact": recontact["k"], "n_recontact_lifts": recontact["n"],
            "p_recontact_lower": recontact["lower"],
            "n_slack": slack["k"], "n_slack_lifts": slack["n"], "p_slack_lower": slack["lower"],
            "n_low_tension": low["k"], "n_low_tension_lifts": low["n"], "p_low_tension_lower": low["lower"],
            "n_slack_or_low_tension": either["k"], "p_slack_or_low_tension": either["p"],
            "p_slack_or_low_tension_upper": either["upper"], "p_slack_or_low_tension_lower": either["lower"],
            "n_offlead": offlead["k"], "p_offlead": offlead["p"], "p_offlead_upper": offlead["upper"],
            "p_offlead_lower": offlead["lower"],
            "n_sidelead": sidelead["k"], "p_sidelead": sidelead["p"], "p_sidelead_upper": sidelead["upper"],
            "p_sidelead_lower": sidelead["lower"]}


def cell_of(row: Mapping[str, Any]) -> tuple:
    """The cell a row belongs to: its (hs, tp, heading_deg, load_mass, hook_speed)."""
    return tuple(row.get(c, math.nan) for c in CELL_COLUMNS)


def operability(rows: Sequence[Mapping[str, Any]], criteria: Criteria) -> list[dict[str, Any]]:
    """One dict per cell, in the order the cells first appear in ``rows`` (module docstring)."""
    cells: dict[tuple, list[Mapping[str, Any]]] = {}
    for row in rows:
        cells.setdefault(cell_of(row), []).append(row)
    return [cell_verdict(cell, members, criteria) for cell, members in cells.items()]


def write_operability_csv(cells: Sequence[Mapping[str, Any]], path: Path) -> Path:
    with open(path, "w", newline="") as f:
        writer = csv.writer(f)
        names = list(cells[0]) if cells else []
        writer.writerow(names)
        for cell in cells:
            writer.writerow([_text(cell[n]) for n in names])
    return path


def _text(value: Any) -> str:
    return repr(float(value)) if isinstance(value, float) else str(value)


def _mean(values: Iterable[float]) -> float:
    finite = [v for v in values if math.isfinite(v)]
    return sum(finite) / len(finite) if finite else math.nan
