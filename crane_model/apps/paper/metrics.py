"""Figures of merit of one run, read from its history (the paper's section 3 table).

Every function takes a history as :func:`crane_model.run_scenario` returns it
(``{"time": ..., <output>: ...}``) and computes from the recorded rows only.
"""

from __future__ import annotations

import math

import numpy as np

from ...api.metrics import History, lift_off_time, rope_taut_time

__all__ = [
    "HOOK_SPEED_DELAY",
    "hook_speed",
    "lift_off_time",
    "rope_taut_time",
    "section3_metrics",
    "section4_metrics",
]

# The hook speed is fitted from this long after lift-off on: the snatch and the
# motor's recovery from it are over by then (about 1.5 s in every case).
HOOK_SPEED_DELAY = 3.0  # s



def hook_speed(history: History, after: float) -> float:
    """Mean hoisting speed of the hook relative to the boom head from ``after`` to the end [m/s].

    The least-squares slope of ``load_z - boom_head_z`` over time: the heave of the
    base moves the boom head and the hook alike and drops out.
    """
    t = np.asarray(history["time"])
    sel = t >= after
    if np.count_nonzero(sel) < 2:
        return math.nan
    rel = np.asarray(history["load_z"])[sel] - np.asarray(history["boom_head_z"])[sel]
    slope, _ = np.polyfit(t[sel], rel, 1)
    return float(slope)


def _peak(values: np.ndarray, time: np.ndarray) -> tuple[float, float]:
    i = int(np.nanargmax(values))
    return float(values[i]), float(time[i])


def section3_metrics(history: History) -> dict[str, float]:
    """The section-3 lift's figures: rope taut / lift-off times, peak eta (and when), peak |z''|,
    peak luffing rope force, largest pedestal top tilt, hook speed after lift-off, and
    eta's mean and range over the last 10 s."""
    t = np.asarray(history["time"])
    eta = np.asarray(history["dynamic_coefficient"])
    peak_eta, t_peak_eta = _peak(eta, t)
    peak_az, t_peak_az = _peak(np.abs(np.asarray(history["load_az"])), t)
    lift = lift_off_time(history)
    late = t >= t[-1] - 10.0
    return dict(
        rope_taut_time=rope_taut_time(history),
        lift_off_time=lift,
        peak_eta=peak_eta,
        peak_eta_time=t_peak_eta,
        peak_abs_az=peak_az,
        peak_abs_az_time=t_peak_az,
        peak_luff_rope_force=float(np.max(history["luff_rope_force"])),
        max_pedestal_top_tilt=float(np.max(np.abs(history["pedestal_top_tilt"]))),
        hook_speed=hook_speed(history, lift + HOOK_SPEED_DELAY) if math.isfinite(lift) else math.nan,
        late_eta_mean=float(np.mean(eta[late])),
        late_eta_min=float(np.min(eta[late])),
        late_eta_max=float(np.max(eta[late])),
        final_load_z=float(history["load_z"][-1]),
    )


def section4_metrics(history: History) -> dict[str, float]:
    """The section-4 run's figures: range of the load height and of the hoist rope force,
    largest pedestal top tilt."""
    z = np.asarray(history["load_z"])
    force = np.asarray(history["hoist_rope_force"])
    return dict(
        load_z_min=float(z.min()),
        load_z_max=float(z.max()),
        hoist_rope_force_min=float(force.min()),
        hoist_rope_force_max=float(force.max()),
        max_pedestal_top_tilt=float(np.max(np.abs(history["pedestal_top_tilt"]))),
    )
