"""Figures of merit of one lift off a supply-vessel deck, read from a run's history.

A history is what :meth:`crane_model.Simulator.run` returns (``{"time": ..., <output>: ...}``).
Everything here is a pure function of its rows (and of the deck velocity the caller gives), so the
same numbers come from a live run, a log read back, or a synthetic history in a test.

Definitions (times are the history's own times, s):

* **rope taut**: the first row at or after ``hoist_start`` with a hoist rope force above 0
  (:func:`crane_model.api.metrics.rope_taut_time` on the rows from ``hoist_start`` on).
* **lift-off**: the first row where ``load_on_deck`` goes from true to false once the rope is taut
  (:func:`crane_model.api.metrics.lift_off_time` on the rows from the one before the taut row on), or the
  taut row itself when the load is already off the deck there (in a sea the deck can fall away under
  a load whose rope is taut before the hoist starts: the rope has it from then on).  A
  load that later lands again has still lifted off here; the landings count as re-contacts.
* **peak eta**: the largest ``dynamic_coefficient`` at or after ``hoist_start``.
* **snatch eta**: the first local maximum of eta at or after lift-off (eta is followed upwards from
  the lift-off row while it does not decrease; if it falls at once, the lift-off value itself).
* **re-contacts**: false -> true transitions of ``load_on_deck`` after the lift-off row.  The impact
  velocity of one is the closing speed ``v_deck,z - v_load,z`` (m/s, positive when the load comes
  down onto the deck) on the last row before the contact (the load still free); the largest over
  the re-contacts is reported.
* **slack events**: rows after lift-off where the rope force goes from above 0 to 0 while the load
  is off the deck; ``slacked`` is whether there was one (``recontacted`` likewise for the
  re-contacts: a per-lift event whose mean over seeds is a probability, where a count's is not).
* **lowest tension fraction** (``min_tension_fraction``): the smallest ``dynamic_coefficient``
  eta = S_L / (m_L g) (paper eq. (34): the hoist load over the static hook load) on the rows from
  lift-off on where the load is off the deck, so the slack-rope margin of issue 22 item 6: a rope
  that dips to 0.05 m g and snatches has no slack event but a fraction of 0.05.  The rows where the
  load sits on the deck again are left out (the deck carries it there, the rope may rest).
* **offlead / sidelead**: angles from the vertical of the falls, the vector ``d`` from the boom head
  to the hook (the load point).  With the slew angle ``s`` (counter-clockwise from x, seen from
  above) the boom plane's outward radial direction is ``e_r = (cos s, sin s, 0)`` and its normal
  ``e_t = (-sin s, cos s, 0)``; ``offlead = atan2(d . e_r, -d_z)`` (positive: the hook further out
  than the boom head) and ``sidelead = atan2(d . e_t, -d_z)`` (positive: the hook ahead of the head
  in the positive, counter-clockwise slew direction); :func:`fall_angles` gives them signed, in rad.
  ``max_offlead_deg`` / ``max_sidelead_deg`` are the largest ABSOLUTE values, in degrees (the unit
  of ``[criteria] max_offlead_deg``), over the rows from rope taut on where the rope is taut (a slack
  rope has no direction): a -28.6 deg lead beside +0.6 deg is 28.6 (the side a lead swings to does
  not make it safer; issue 22 defect 1).
* **relative velocity at lift-off**: the load (hook) velocity minus the deck velocity on the
  lift-off row, vertical component and magnitude.

``deck_velocity(t) -> (3,)`` is the supply-vessel deck's velocity at the landing spot (from its
motion); ``None`` means a still deck (zero), so the relative velocities are the load's own.

Things that did not happen are None (times, eta at the snatch, the lowest tension fraction,
velocities, angles: a Parquet null in the sweep's tables, never NaN) or 0 / False (counts, flags):
without a lift-off within the run ``lifted`` is False, ``lift_off_time`` is None and there are no
re-contacts or slack events to count.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..api.metrics import lift_off_time, rope_taut_time
from ..errors import InputError
from ..signals import INPUT_NAMES

__all__ = ["LiftMetrics", "lift_metrics", "run_lift", "fall_angles"]

History = Mapping[str, np.ndarray]
DeckVelocity = Callable[[float], Any]


@dataclass(frozen=True)
class LiftMetrics:
    """What one lift did (module docstring: the definitions; None/0/False = did not happen)."""

    hoist_start: float
    rope_taut_time: float | None
    lift_off_time: float | None
    lifted: bool
    peak_eta: float | None
    peak_eta_time: float | None
    snatch_eta: float | None
    snatch_time: float | None
    recontacts: int
    recontacted: bool
    max_impact_velocity: float | None  # m/s, closing speed deck - load at the worst re-contact
    slack_events: int
    slacked: bool
    min_tension_fraction: float | None  # -, lowest eta = S_L / (m_L g) after lift-off, off the deck
    max_offlead_deg: float | None  # deg, largest |offlead| while taut
    max_sidelead_deg: float | None  # deg, largest |sidelead| while taut
    liftoff_relative_vz: float | None  # m/s, load minus deck, vertical
    liftoff_relative_speed: float | None  # m/s, |load - deck|


def _rows_from(history: History, start: int) -> dict[str, np.ndarray]:
    n = len(history["time"])
    return {k: np.asarray(v)[start:] for k, v in history.items()
            if isinstance(v, np.ndarray) and v.ndim >= 1 and len(v) == n}


def _row_at(time: np.ndarray, t: float) -> int:
    return int(np.searchsorted(time, t - 1e-9 * max(1.0, abs(t))))


def _deck_v(deck_velocity: DeckVelocity | None, t: float) -> np.ndarray:
    if deck_velocity is None:
        return np.zeros(3)
    v = np.asarray(deck_velocity(float(t)), dtype=float).reshape(-1)
    if v.shape != (3,):
        raise InputError(f"`deck_velocity`: returned shape {v.shape}; expected a (3,) velocity (m/s)")
    return v


def fall_angles(history: History) -> tuple[np.ndarray, np.ndarray]:
    """(offlead, sidelead) of every row, rad (module docstring: the definitions and signs)."""
    d = np.stack([np.asarray(history[f"load_{c}"]) - np.asarray(history[f"boom_head_{c}"]) for c in "xyz"])
    s = np.asarray(history["slew_angle"])
    radial = d[0] * np.cos(s) + d[1] * np.sin(s)
    tangential = -d[0] * np.sin(s) + d[1] * np.cos(s)
    return np.arctan2(radial, -d[2]), np.arctan2(tangential, -d[2])


def _largest_deg(angles: np.ndarray) -> float | None:
    """The largest absolute angle (rad in, deg out); None without a finite one."""
    finite = np.abs(angles[np.isfinite(angles)])
    return math.degrees(float(finite.max())) if finite.size else None


def _or_none(value: float) -> float | None:
    return None if math.isnan(value) else value


def lift_metrics(history: History, *, hoist_start: float,
                 deck_velocity: DeckVelocity | None = None) -> LiftMetrics:
    """The :class:`LiftMetrics` of ``history`` for a hoist that starts at ``hoist_start`` (s)."""
    time = np.asarray(history["time"], dtype=float)
    force = np.asarray(history["hoist_rope_force"], dtype=float)
    eta = np.asarray(history["dynamic_coefficient"], dtype=float)
    on = np.asarray(history["load_on_deck"]) >= 0.5
    n = len(time)
    i_start = _row_at(time, hoist_start)

    nan = math.nan
    peak_eta = peak_eta_time = nan
    if i_start < n:
        k = i_start + int(np.nanargmax(eta[i_start:])) if np.isfinite(eta[i_start:]).any() else -1
        if k >= 0:
            peak_eta, peak_eta_time = float(eta[k]), float(time[k])

    taut = rope_taut_time(_rows_from(history, i_start)) if i_start < n else nan
    off = nan
    if not math.isnan(taut):
        i_taut = _row_at(time, taut)
        if not bool(history["load_on_deck"][i_taut]):
            off = taut  # free already as the rope comes taut: the deck fell away under it before the hoist
        else:
            off = lift_off_time(_rows_from(history, max(i_taut - 1, 0)))

    offlead = sidelead = None
    if not math.isnan(taut):
        i_taut = _row_at(time, taut)
        ol, sl = fall_angles(history)
        taut_rows = np.arange(n) >= i_taut
        taut_rows &= force > 0.0
        offlead, sidelead = _largest_deg(ol[taut_rows]), _largest_deg(sl[taut_rows])

    common = {"hoist_start": hoist_start, "rope_taut_time": _or_none(taut), "peak_eta": _or_none(peak_eta),
              "peak_eta_time": _or_none(peak_eta_time), "max_offlead_deg": offlead, "max_sidelead_deg": sidelead}
    if math.isnan(off):
        return LiftMetrics(**common, lift_off_time=None, lifted=False, snatch_eta=None, snatch_time=None,
                           recontacts=0, recontacted=False, max_impact_velocity=None, slack_events=0,
                           slacked=False, min_tension_fraction=None, liftoff_relative_vz=None,
                           liftoff_relative_speed=None)

    j = _row_at(time, off)
    # the snatch: climb eta from the lift-off row while it does not decrease
    k = j
    while k + 1 < n and eta[k + 1] >= eta[k]:
        k += 1
    snatch_eta, snatch_time = float(eta[k]), float(time[k])

    load_v = np.stack([np.asarray(history[f"load_v{c}"], dtype=float) for c in "xyz"], axis=1)
    rel = load_v[j] - _deck_v(deck_velocity, time[j])

    contacts = [r for r in range(j + 1, n) if on[r] and not on[r - 1]]
    impacts = [float(_deck_v(deck_velocity, time[r - 1])[2] - load_v[r - 1, 2]) for r in contacts]
    slack = sum(1 for r in range(j + 1, n) if force[r] <= 0.0 < force[r - 1] and not on[r])
    airborne = eta[j:][~on[j:]]  # the lift-off row is the first off the deck
    airborne = airborne[np.isfinite(airborne)]
    min_fraction = float(airborne.min()) if airborne.size else None

    return LiftMetrics(**common, lift_off_time=off, lifted=True, snatch_eta=snatch_eta, snatch_time=snatch_time,
                       recontacts=len(contacts), recontacted=bool(contacts),
                       max_impact_velocity=max(impacts) if impacts else None, slack_events=slack,
                       slacked=slack > 0, min_tension_fraction=min_fraction, liftoff_relative_vz=float(rel[2]),
                       liftoff_relative_speed=float(np.linalg.norm(rel)))


def run_lift(sim: Any, *, hoist_start: float, hook_speed: float, duration: float, output_step: float = 0.01,
             deck_velocity: DeckVelocity | None = None) -> tuple[dict[str, np.ndarray], LiftMetrics]:
    """Lift the load off the deck: every command 0 until ``hoist_start``, then
    ``hoist_speed_cmd = hook_speed`` (m/s) for the rest, run for ``duration`` s; returns
    ``(history, lift_metrics(history, ...))``.

    ``sim`` is any :class:`crane_model.Simulator` built with ``load_start = "deck"`` (the load
    resting on the deck).  ``hoist_start`` and ``duration`` count from the simulator's current time
    ``sim.t``; the history and the metrics carry the simulator's own times (the same when it starts
    at 0).  ``deck_velocity`` as for :func:`lift_metrics`."""
    if sim.params.get("load_start") != "deck":
        raise InputError(f"`sim`: load_start = {sim.params.get('load_start')!r}; expected a simulator built "
                         f"with load_start = 'deck' (the load resting on the deck)")
    for name, value in (("hoist_start", hoist_start), ("duration", duration)):
        if not isinstance(value, (int, float)) or not math.isfinite(value) or value < 0:
            raise InputError(f"`{name}`: not a time >= 0, got {value!r}")
    if not hoist_start <= duration:
        raise InputError(f"`hoist_start`: after the end of the run, got {hoist_start!r}; expected at most "
                         f"duration = {duration!r}")
    t0 = sim.t
    schedule = [(t0, {name: 0.0 for name in INPUT_NAMES}), (t0 + hoist_start, {"hoist_speed_cmd": hook_speed})]
    history = sim.run(t0 + duration, output_step=output_step, schedule=schedule, record_state=False)
    return history, lift_metrics(history, hoist_start=t0 + hoist_start, deck_velocity=deck_velocity)
