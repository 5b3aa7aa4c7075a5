"""The hoist's holding brake (stick and slip) and the deck's Coulomb friction against hand-derived results."""

import math

import numpy as np
import pytest

import crane_model as cm
from crane_model import dynamics as D
from crane_model.dynamics_reference import reference_mass_and_rhs
from crane_model.layout import Drive, Par, Scal, Sim

G = 9.81
MASS = 1.0e4


def _brake_run(ratio, drive, t_end=0.3):
    spec = cm.load_spec(overrides={"hoist": {"brake_torque_ratio": ratio}})
    model = cm.compile_model(spec, "K0W0J0")
    sim = cm.Simulator(model, load_start="hanging", base_motion="none", hoist_drive=drive, hanging_rope_length=20.0,
                       internal_step=0.001)
    return spec, model, sim, sim.run(t_end, output_step=0.001)


@pytest.mark.parametrize("drive", ["kinematic", "torque"])
def test_brake_holds_the_drum_to_the_bit_below_its_torque(drive):
    # rope torque m g / 2 r_6 = 29.4 kN m against 2.5 M_n = 80.9 kN m
    _, _, _, hist = _brake_run(2.5, drive)
    assert np.all(hist["hoist_drum_speed"] == 0.0) and np.all(hist["hoist_drum_angle"] == hist["hoist_drum_angle"][0])


@pytest.mark.parametrize("drive", ["kinematic", "torque"])
def test_brake_slips_at_its_torque_above_it(drive):
    """0.5 M_n = 16.2 kN m holds less than the rope's 29.4 kN m: the drum pays out, braked by exactly T_b."""
    spec, model, sim, hist = _brake_run(0.5, drive)
    w = hist["hoist_drum_speed"]
    assert w[0] == 0.0 and w[-1] < -1.0  # it broke away and pays out
    par = model.kernel.par
    # the drum's balance J w' = -T r_6 + T_brake, w' by central differences of the 1 ms outputs: the
    # drum's speed is smooth while slipping (its third derivative below 1e3 rad/s^4), so the difference
    # quotient errs by under (1e-3 s)^2 / 6 * 1e3 * J = 1 N m, 6e-5 of T_b; the tension is the output's
    slipping = slice(5, len(w) - 1)
    accel = (w[2:] - w[:-2]) / (2 * 0.001)
    tension = hist["hoist_rope_force"][1:-1] / spec.hoist_rope.reeving
    brake = par[Par.DRUM_INERTIA] * accel + tension * spec.hoist.drum_radius
    tb = par[Par.BRAKE_TORQUE]
    print(f"measured slip torque {np.mean(brake[slipping]):.6g} N m against T_b = {tb:.6g} N m")
    np.testing.assert_allclose(brake[slipping], tb, rtol=1e-3)


def test_brake_sticks_again_when_the_drum_stops():
    """Lowering at speed on the torque drive, then zero demand: the brake (2.5 M_n, above the rope's torque)
    stops the drum, which then stays stuck (w exactly 0), and the load hangs still."""
    spec = cm.load_spec()
    model = cm.compile_model(spec, "K0W0J0")
    sim = cm.Simulator(model, load_start="hanging", base_motion="none", hoist_drive="torque", hanging_rope_length=20.0,
                       internal_step=0.001)
    hist = sim.run(4.0, output_step=0.01, schedule=[(0.0, {"hoist_speed_cmd": -0.5}), (2.0, {"hoist_speed_cmd": 0.0})])
    w = hist["hoist_drum_speed"]
    lowering = hist["time"] < 2.0
    assert w[lowering][-1] < -1.0
    # stopping at about (T_b + T r_6) / J: within 0.1 s, then stuck to the bit
    stuck = hist["time"] > 2.2
    assert np.all(w[stuck] == 0.0) and np.ptp(hist["hoist_drum_angle"][stuck]) == 0.0


def _deck_run(roll, t_end, friction=None):
    overrides = {"deck_motion": {"harmonics": [{"dof": "roll", "amplitude": roll, "omega": 0.0,
                                                "phase": math.pi / 2}]}}
    if friction is not None:
        overrides["deck"] = {"friction": friction}
    spec = cm.load_spec(overrides=overrides)
    model = cm.compile_model(spec, "K0W0J0")
    sim = cm.Simulator(model, load_start="deck", base_motion="none", hoist_drive="kinematic", rope_slack=3.0,
                       internal_step=0.001)
    return spec, sim, sim.run(t_end, output_step=0.001)


def test_load_sticks_on_a_deck_tilted_below_the_friction_angle():
    roll = 0.2  # tan 0.2 = 0.203 < mu = 0.3
    spec, sim, hist = _deck_run(roll, 3.0)
    y = hist["load_y"] - hist["load_y"][0]  # the deck rolls about x: the slope runs along y
    # the start presses the load in by m g / cos(roll) (the statics balance it vertically, not along the
    # normal): it springs out over ~0.2 s, slipping a little, then sticks: no creep over the last second
    # beyond 1e-6 m (the stick spring holds it; a viscous law would creep at m g sin(roll) / c = 19 mm/s)
    last = hist["time"] > 2.0
    assert np.ptp(y[last]) < 1e-6
    assert np.max(np.abs(y)) < 0.01
    assert np.all(hist["load_on_deck"] > 0.5)
    # the stick spring then carries the downhill weight m g sin(roll), below mu N = mu m g cos(roll)
    d = sim.data
    sim.outputs()
    stick = np.array([d.scal[Scal.DECK_STICK_X], d.scal[Scal.DECK_STICK_Y], d.scal[Scal.DECK_STICK_Z]])
    assert np.linalg.norm(stick) == pytest.approx(MASS * G * math.sin(roll), rel=1e-6)
    assert np.linalg.norm(stick) < spec.deck.friction_coefficient * d.scal[Scal.DECK_FORCE]


def test_load_slides_at_mu_n_on_a_deck_tilted_beyond_it():
    """m v' = m g (sin a - mu cos a) - c v: v -> v_inf = m g (sin a - mu cos a) / c within m / c = 0.1 s."""
    roll = 0.4  # tan 0.4 = 0.423 > 0.3
    spec, sim, hist = _deck_run(roll, 1.0)
    c = spec.deck.friction
    mu = spec.deck.friction_coefficient
    v_slope = -(hist["load_vy"] * math.cos(roll) + hist["load_vz"] * math.sin(roll))  # downhill along the deck
    v_inf = MASS * G * (math.sin(roll) - mu * math.cos(roll)) / c
    # after the start's transient (the load pressed in by m g / cos(roll) springs out, ~0.2 s) the
    # sliding speed is v_inf within the exp(-c t / m) = exp(-5) left of any start after 0.5 s
    late = hist["time"] > 0.5
    np.testing.assert_allclose(v_slope[late], v_inf, rtol=5e-3)
    # and the Coulomb force is mu N while sliding (N the contact force, to round-off)
    d = sim.data
    sim.outputs()
    stick = np.array([d.scal[Scal.DECK_STICK_X], d.scal[Scal.DECK_STICK_Y], d.scal[Scal.DECK_STICK_Z]])
    assert np.linalg.norm(stick) == pytest.approx(mu * d.scal[Scal.DECK_FORCE], rel=1e-9)


def test_fast_equals_reference_with_deck_contact_friction_and_a_slipping_brake():
    spec = cm.load_spec(overrides={"deck_motion": {"harmonics": [
        {"dof": "roll", "amplitude": 0.05, "omega": 0.6, "phase": 0.3},
        {"dof": "z", "amplitude": 1.0, "omega": 0.8, "phase": 1.0}]}})
    model = cm.compile_model(spec, "K1W1J1")
    sim = cm.Simulator(model, load_start="deck", base_motion="none", hoist_drive="torque", rope_slack=0.3)
    rng = np.random.default_rng(3)
    ns = model.n_struct
    for anchor_offset in (1e-3, 0.2):  # sticking (spring) and sliding (capped at mu N)
        data = sim.data
        y = sim.y
        y[:ns] += 1e-3 * rng.standard_normal(ns)
        y[model.nq:] += 0.1 * rng.standard_normal(model.nq)
        data.sim[Sim.DECK_STUCK] = 1.0
        data.sim[Sim.DECK_ANCHOR_X] += anchor_offset
        data.sim[Sim.DECK_ANCHOR_Y] -= anchor_offset
        data.drv[:] = 0.0
        data.drv[Drive.DRUM_DYNAMIC] = 1.0
        data.drv[Drive.BRAKE_TORQUE] = model.kernel.par[Par.BRAKE_TORQUE]
        t = 1.3
        D.mass_and_rhs(model.kernel, data, t, y)
        assert data.scal[Scal.PENETRATION] > 0.0 and data.scal[Scal.DECK_FORCE] > 0.0
        A_ref, F_ref = reference_mass_and_rhs(model, data, t, y)
        np.testing.assert_allclose(data.A[:ns, :ns], A_ref, rtol=1e-9, atol=1e-9 * np.abs(A_ref).max())
        np.testing.assert_allclose(data.F, F_ref, rtol=1e-9, atol=1e-9 * np.abs(F_ref).max())


@pytest.mark.parametrize("slew", [0.0, math.pi / 2])
def test_the_drum_motor_pushes_the_base_with_its_torque_about_the_drum_axis(slew):
    """Rigid crane (K0W0J0: no coordinate moves the king frame), load on the deck with the rope slack: the
    motor's torque M spins up the drum alone (J theta'' = M), so the drum's inertia torque -J theta'' e on
    the king frame, i.e. the stator's reaction -M e, is all that changes in the base wrench when the hoist
    demand switches the motor on.  The drum axis e is -y of the king frame (hauling in turns the drum's top
    backwards), so slewed by 0 the base gets +M about y, slewed by 90 deg -M about x."""
    model = cm.compile_model(cm.load_spec(), "K0W0J0")
    sim = cm.Simulator(model, load_start="deck", base_motion="none", hoist_drive="torque",
                       initial_slew_angle=slew)
    held = sim.outputs()
    assert held["hoist_drum_speed"] == 0.0
    sim.set_inputs(hoist_speed_cmd=0.7)
    driven = sim.outputs()
    torque = sim.data.scal[Scal.MOTOR_TORQUE]
    assert sim.data.scal[Scal.HOIST_TENSION] == 0.0 and torque > 1e4  # slack rope; the motor at full torque
    expected = {"x": -torque * math.sin(slew), "y": torque * math.cos(slew), "z": 0.0}
    for axis in "xyz":
        assert driven[f"base_force_{axis}"] == pytest.approx(held[f"base_force_{axis}"], abs=1e-6)
        # round-off of moments of ~1e7 N m: 1e-9 of them
        change = driven[f"base_torque_{axis}"] - held[f"base_torque_{axis}"]
        assert change == pytest.approx(expected[axis], abs=1e-9 * abs(held["base_torque_y"]) + 1e-9 * torque)
