"""The hoist's holding brake (stick and slip) and the deck's Coulomb friction against hand-derived results."""


import numpy as np

import crane_model as cm
from crane_model.api.dynamics_reference import reference_mass_and_rhs
from crane_model.apps.verification import result
from crane_model.kernels import dynamics as D
from crane_model.kernels.layout import Drive, Par, Scal, Sim

G = 9.81
MASS = 1.0e4


def test_brake_holds_below_its_torque_and_slips_at_it():
    """Both hoist drives: 2.5 M_n holds the drum to the bit against the rope's 29.4 kN m; 0.5 M_n = 16.2 kN m
    lets it pay out, braked by exactly T_b (J w' + T r_6 from the outputs)."""
    check = result("brake_stick_and_slip")
    assert check.passed, check.failure()
    v = check.values
    assert v["held"] == 1.0 and v["slip_error"] < 1e-3
    print(f"measured slip torque {v['slip_torque']:.6g} N m against T_b = {v['brake_torque']:.6g} N m")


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


def test_load_sticks_below_the_friction_angle_and_slides_at_mu_n_beyond_it():
    check = result("deck_coulomb_friction")
    assert check.passed, check.failure()
    v = check.values
    # a viscous law would creep at m g sin(roll) / c = 19 mm/s; the stick spring holds it to 1e-6 m
    assert v["creep"] < 1e-6 and v["stick_error"] < 1e-6
    assert v["speed_error"] < 5e-3 and v["cap_error"] < 1e-9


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


def test_the_drum_motor_pushes_the_base_with_its_torque_about_the_drum_axis():
    """Rigid crane, slack rope: switching the motor on changes the base torque by -M e (e = -y of the king
    frame) and no force, slewed by 0 and 90 deg."""
    check = result("drum_motor_reaction")
    assert check.passed, check.failure()
    assert check.values["error"] < 1e-9 and check.values["motor_torque"] > 1e4
