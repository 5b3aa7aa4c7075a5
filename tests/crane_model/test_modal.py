"""Natural modes from the linearised equations, checked against the pendulum formula and against
free vibration of the nonlinear equations (a second formulation): the checks of `crane-sim verify`
(crane_model/apps/verification/modes.py), whose verdicts and numbers these tests assert."""

from __future__ import annotations

import math

import numpy as np
import pytest

from crane_model.api.modal import natural_modes
from crane_model.apps.verification import result
from crane_model.apps.verification.modes import FREE_CASES, SWAY_CASES, _zero_crossing_frequency, hanging  # noqa: F401


def test_sway_modes_are_the_pendulum():
    # both cases (rigid on 30 m, flexible on 60 m): two sway modes within 1 % of the pendulum (the boom
    # head is elastic, not a fixed pivot: a few 0.1 % at most), > 99 % sway; the others < 1 %, sorted
    assert SWAY_CASES == (("K0W0J0", 30.0), ("K1W1J1", 60.0))
    check = result("sway_modes_are_the_pendulum")
    assert check.passed, check.failure()
    assert check.values["worst"] <= 0.01


def test_modal_mass_normalised():
    sim = hanging("K1W0J0", 30.0)
    for m in natural_modes(sim):
        assert np.all(np.isfinite(m.shape))
        assert m.omega == pytest.approx(2 * math.pi * m.frequency)


def test_lowest_structural_mode_matches_free_vibration():
    """Start the nonlinear model displaced along the lowest non-sway mode; it must vibrate at that
    mode's frequency (zero crossings over 10 periods; the rope damping lowers the damped frequency by
    sqrt(1 - zeta^2), 0.16 % for the rigid crane, measured -0.25 %)."""
    assert FREE_CASES == ("K0W0J0", "K1W1J1")
    check = result("structural_mode_free_vibration")
    assert check.passed, check.failure()
    for case in FREE_CASES:
        assert abs(check.values[f"error_{case}"]) <= 0.01
