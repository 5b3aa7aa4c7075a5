"""The figures of merit, on histories whose answers are known by construction."""

from __future__ import annotations

import math

import numpy as np
import pytest

from crane_model.apps.paper.metrics import (
    hook_speed,
    lift_off_time,
    rope_taut_time,
    section3_metrics,
    section4_metrics,
)
from crane_model.signals import OUTPUT_NAMES


def history(n: int = 401, t_end: float = 4.0) -> dict[str, np.ndarray]:
    t = np.linspace(0.0, t_end, n)
    hist = {"time": t, **{name: np.zeros(n) for name in OUTPUT_NAMES}}
    return hist


def test_lift_off_and_rope_taut():
    h = history()
    t = h["time"]
    h["load_on_deck"] = (t < 1.5).astype(float)
    h["hoist_rope_force"] = np.where(t >= 1.0, 1e3, 0.0)
    assert lift_off_time(h) == pytest.approx(1.5)
    assert rope_taut_time(h) == pytest.approx(1.0)
    h["load_on_deck"][:] = 1.0
    h["hoist_rope_force"][:] = 0.0
    assert math.isnan(lift_off_time(h))
    assert math.isnan(rope_taut_time(h))


def test_hook_speed_ignores_the_base_heave():
    h = history(4001, 40.0)
    t = h["time"]
    heave = 1.2 * np.sin(0.52 * t + 1.57)
    h["boom_head_z"] = 64.0 + heave
    h["load_z"] = -25.0 + heave + np.where(t > 3.0, 0.7 * (t - 3.0), 0.0)
    assert hook_speed(h, 5.0) == pytest.approx(0.7, rel=1e-9)
    assert math.isnan(hook_speed(h, 41.0))


def test_section3_metrics():
    h = history(4001, 40.0)
    t = h["time"]
    h["load_on_deck"] = (t < 3.0).astype(float)
    h["hoist_rope_force"] = np.where(t >= 2.5, 1e5, 0.0)
    h["dynamic_coefficient"] = np.where(t >= 2.5, 1.0 + 0.3 * np.exp(-(t - 3.2) ** 2 * 20), 0.0)
    h["load_az"] = -np.sin(t)
    h["luff_rope_force"] = 6e5 + t
    h["pedestal_top_tilt"] = -1e-3 * t / 40
    h["boom_head_z"] = np.full_like(t, 64.0)
    h["load_z"] = -25.0 + np.where(t > 3.0, 0.71 * (t - 3.0), 0.0)
    m = section3_metrics(h)
    assert m["lift_off_time"] == pytest.approx(3.0)
    assert m["rope_taut_time"] == pytest.approx(2.5)
    assert m["peak_eta"] == pytest.approx(1.3, abs=1e-6)
    assert m["peak_eta_time"] == pytest.approx(3.2)
    assert m["peak_abs_az"] == pytest.approx(1.0, abs=1e-4)
    assert m["peak_luff_rope_force"] == pytest.approx(6e5 + 40.0)
    assert m["max_pedestal_top_tilt"] == pytest.approx(1e-3)
    assert m["hook_speed"] == pytest.approx(0.71)
    assert m["late_eta_mean"] == pytest.approx(1.0)
    assert m["final_load_z"] == pytest.approx(-25.0 + 0.71 * 37.0)


def test_section4_metrics():
    h = history()
    h["load_z"] = 15.0 + np.sin(h["time"])
    h["hoist_rope_force"] = 1e5 + 1e4 * np.cos(h["time"])
    m = section4_metrics(h)
    assert m["load_z_max"] == pytest.approx(16.0, abs=1e-4)
    assert m["hoist_rope_force_max"] == pytest.approx(1.1e5)
    assert m["max_pedestal_top_tilt"] == 0.0
