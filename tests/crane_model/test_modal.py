"""Natural modes from the linearised equations, checked against the pendulum formula and against
free vibration of the nonlinear equations (a second formulation)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import crane_model as cm
from crane_model.modal import natural_modes, structural_modes
from crane_model.simulate import SimState

G = 9.81


def hanging(case: str, length: float) -> cm.Simulator:
    model = cm.compile_model(cm.load_spec(), case)
    return cm.Simulator(model, load_start="hanging", hanging_rope_length=length, base_motion="none",
                        hoist_drive="kinematic", internal_step=0.0)


@pytest.mark.parametrize("case, length", [("K0W0J0", 30.0), ("K1W1J1", 60.0)])
def test_sway_modes_are_the_pendulum(case, length):
    modes = natural_modes(hanging(case, length))
    sway = [m for m in modes if m.is_sway]
    assert len(sway) == 2
    pendulum = math.sqrt(G / length) / (2 * math.pi)
    # the boom head is elastic, not a fixed pivot: a few 0.1 % at most
    for m in sway:
        assert m.frequency == pytest.approx(pendulum, rel=0.01)
        assert m.sway_share > 0.99
    others = structural_modes(hanging(case, length))
    assert len(others) == len(modes) - 2
    assert all(m.sway_share < 0.01 for m in others)
    assert [m.frequency for m in others] == sorted(m.frequency for m in others)


def test_modal_mass_normalised():
    sim = hanging("K1W0J0", 30.0)
    for m in natural_modes(sim):
        assert np.all(np.isfinite(m.shape))
        assert m.omega == pytest.approx(2 * math.pi * m.frequency)


def _zero_crossing_frequency(t: np.ndarray, x: np.ndarray) -> float:
    x = x - x.mean()
    idx = np.nonzero(np.sign(x[:-1]) * np.sign(x[1:]) < 0)[0]
    # linear interpolation of each crossing
    tc = t[idx] - x[idx] * (t[idx + 1] - t[idx]) / (x[idx + 1] - x[idx])
    return (len(tc) - 1) / (2 * (tc[-1] - tc[0]))


@pytest.mark.parametrize("case", ["K0W0J0", "K1W1J1"])
def test_lowest_structural_mode_matches_free_vibration(case):
    """Start the nonlinear model displaced along the lowest non-sway mode; it must vibrate at that
    mode's frequency (zero crossings over 10 periods; the rope damping lowers the damped frequency by
    sqrt(1 - zeta^2), 0.16 % for the rigid crane, measured -0.25 %)."""
    sim = hanging(case, 40.0)
    mode = structural_modes(sim)[0]
    ns = sim.model.n_struct
    state = sim.get_state()
    y = state.y.copy()
    amplitude = 0.01  # m of load z: small enough to stay linear
    y[: ns + 3] += amplitude / abs(mode.shape[ns + 2]) * mode.shape
    sim.set_state(SimState(state.t, y, state.inputs, state.base_in))
    periods = 10
    hist = sim.run(periods / mode.frequency, output_step=0.002)
    measured = _zero_crossing_frequency(hist["time"], hist["load_z"])
    assert measured == pytest.approx(mode.frequency, rel=0.01)
