"""Hoist and luffing ropes, the load and the deck against hand-derived results (the checks of
`crane-sim verify`: crane_model/apps/verification/ropes.py; these tests assert their verdicts and numbers)."""

import numpy as np
import pytest

import crane_model as cm
from crane_model.apps.verification import result
from crane_model.apps.verification.ropes import (  # noqa: F401  (the helpers, for rope tests of other parts)
    _hanging,
    _modes,
    _two_dof_lower_frequency,
    _vertical_frequency,
)

G = 9.81


def test_vertical_frequency_with_a_very_stiff_luffing_rope():
    check = result("hoist_spring_mass")
    assert check.passed, check.failure()
    v = check.values
    assert abs(v["linearised"] / v["expected"] - 1) <= 0.02
    # and in the time domain: released from a 1 cm stretch, zero crossings of z - z_eq
    assert abs(v["free_vibration"] / v["expected"] - 1) <= 0.02


def test_vertical_frequency_with_the_reference_luffing_rope_matches_two_dof_model():
    check = result("hoist_two_dof")
    assert check.passed, check.failure()
    v = check.values
    assert abs(v["measured"] / v["expected"] - 1) <= 0.03
    # the coupling matters: the stiff-luff formula alone would be off by more than the tolerance
    assert abs(v["spring_mass"] / v["expected"] - 1) > 0.03


def test_small_swing_pendulum_period():
    check = result("pendulum_period")
    assert check.passed, check.failure()
    assert abs(check.values["period"] / check.values["expected"] - 1) <= 0.02


def test_slack_rope_carries_exactly_zero_force():
    check = result("slack_rope")
    assert check.passed, check.failure()
    v = check.values
    # the drum takes in the 0.75 m of slack (the unstretched length falls) before any force appears
    assert v["taut_from"] > 0 and v["zero_before"] == 1.0
    assert abs(v["taken_in"] - 0.75) <= 0.02
    assert v["on_deck"] == 1.0


def test_load_stays_on_deck_until_the_hook_force_exceeds_its_weight():
    """A slow kinematic pull: the deck carries the load until the rope takes its whole weight."""
    check = result("lift_off_at_weight")
    assert check.passed, check.failure()
    v = check.values
    assert v["once"] == 1.0
    rise = v["at"] - v["before"]  # the force's rise over one 2 ms row, some 27 N
    assert 0 < rise < 1e-3 * 1e4 * G and v["before"] - rise < 1e4 * G <= v["at"] + rise


def _luffing_statics(overrides, name="K0W0J0"):
    spec = cm.load_spec(overrides=overrides)
    model = cm.compile_model(spec, name)
    sim = cm.Simulator(model, load_start="deck", base_motion="none", hoist_drive="kinematic")
    sim.outputs()
    return spec, model, sim, sim.data


def _unit(a, b):
    return (b - a) / np.linalg.norm(b - a)


@pytest.mark.parametrize("falls", [1, 2, 3])
def test_luffing_rope_tension_balances_the_boom_about_its_heel(falls):
    """Load on the deck (hoist rope slack): the boom's weight about the heel pin is carried by `falls` parts
    of the luffing rope pulling the head toward the apex, T = M_weight / (falls (head - heel) x u_span)_y."""
    from crane_model.kernels.layout import Point, Scal

    spec, model, sim, d = _luffing_statics({"luffing_rope": {"falls": falls}})
    heel = d.pos[next(b for b, body in enumerate(model.bodies) if body.name == "rfe(4,0)")]
    weight = 0.0
    for b, body in enumerate(model.bodies):
        if body.name.startswith("rfe(4,"):
            r = d.pos[b] + d.R[b] @ d.com[b] - heel
            weight += r[0] * d.mass[b] * G  # (r x (-m g e_z))_y
    head = d.pt_pos[Point.HEAD] - heel
    span = _unit(d.pt_pos[Point.APEX], d.pt_pos[Point.HEAD])
    arm = head[2] * span[0] - head[0] * span[2]  # ((head - heel) x u_span)_y: the pull -T u_span per part
    assert d.scal[Scal.HOIST_TENSION] == 0.0
    # Newton's residual tolerance (1e-6 in the accelerations) leaves ~1e-9 of the tension
    assert d.scal[Scal.LUFF_TENSION] == pytest.approx(weight / (falls * arm), rel=1e-7)


def test_the_frame_apex_carries_both_legs_of_the_luffing_rope():
    """K0W1J0 (one frame sde): the sde's spring moment balances the upper frame element's weight and the
    ropes' pull on its apex sheave, the luffing rope's lead (-T u_lead) plus its span (T u_span)."""
    from crane_model.kernels.layout import Point, Scal

    spec, model, sim, d = _luffing_statics({}, "K0W1J0")
    b = next(i for i, body in enumerate(model.bodies) if body.name == "rfe(3,1)")
    c = model.coordinate_names.index("frame_1_y")
    tension = d.scal[Scal.LUFF_TENSION]
    pull = tension * (_unit(d.pt_pos[Point.APEX], d.pt_pos[Point.HEAD])
                      - _unit(d.pt_pos[Point.LUFF_DRUM], d.pt_pos[Point.APEX]))
    origin = d.pos[b]
    centre = origin + d.R[b] @ d.com[b]
    moment = np.cross(d.pt_pos[Point.APEX] - origin, pull) + np.cross(centre - origin, [0, 0, -d.mass[b] * G])
    spring = sim.joint_efforts()[c]  # -c q: balances the moment about the sde's axis
    assert spring == pytest.approx(-moment @ d.Jw[b, :, c], rel=1e-6)
    # the lead matters: the span's pull alone would put the moment 10 % off
    span_only = np.cross(d.pt_pos[Point.APEX] - origin, tension * _unit(d.pt_pos[Point.APEX], d.pt_pos[Point.HEAD]))
    assert abs((span_only @ d.Jw[b, :, c]) / (moment @ d.Jw[b, :, c]) - 1) > 0.1


def test_elastic_luffing_rope_law():
    """stiffness_law = "elastic": c = E F / L of the unstretched rope (like eq. 27); the static tension is
    the constant law's (the balance does not depend on the stiffness), the stretch E F / c's."""
    from crane_model.kernels.layout import Scal, Sim

    _, _, _, d0 = _luffing_statics({})
    spec, model, sim, d = _luffing_statics({"luffing_rope": {"stiffness_law": "elastic"}})
    rope = spec.luffing_rope
    unstretched = d.sim[Sim.LUFF_L0] - sim.y[model.i_luff]
    assert d.scal[Scal.LUFF_STIFFNESS] == pytest.approx(rope.youngs_modulus * rope.area / unstretched, rel=1e-12)
    assert d.scal[Scal.LUFF_TENSION] == pytest.approx(d0.scal[Scal.LUFF_TENSION], rel=1e-7)
    assert d.scal[Scal.LUFF_ELONGATION] == pytest.approx(d.scal[Scal.LUFF_TENSION] / d.scal[Scal.LUFF_STIFFNESS],
                                                         rel=1e-9)


def test_luffing_rope_keys_are_checked():
    with pytest.raises(cm.SpecError, match=r"`luffing_rope.stiffness_law`: unknown stiffness law, got 'linear'"):
        cm.load_spec(overrides={"luffing_rope": {"stiffness_law": "linear"}})
    with pytest.raises(cm.SpecError, match=r"`luffing_rope.falls`: out of range, got 0; expected an integer in 1..12"):
        cm.load_spec(overrides={"luffing_rope": {"falls": 0}})
    with pytest.raises(cm.SpecError, match=r"`deck.friction_coefficient`: out of range, got -0.1"):
        cm.load_spec(overrides={"deck": {"friction_coefficient": -0.1}})



def test_drive_loads_of_a_hanging_load_are_the_rope_forces():
    """Simulator.drive_loads at rest: the drum holds one fall's tension on its radius (m g / reeving x r,
    statics of the hanging load) and the luffing winch the luffing rope's tension (the luff_rope_force output)."""
    spec = cm.load_spec()
    sim = cm.Simulator(cm.compile_model(spec, "K1W1J1"), load_start="hanging", base_motion="none",
                       hoist_drive="kinematic", load_mass=12000.0)
    loads = sim.drive_loads()
    expected = 12000.0 * G / spec.hoist_rope.reeving * spec.hoist.drum_radius
    assert loads["hoist_drum"] == pytest.approx(expected, rel=1e-9)  # the statics' residual is ~1e-12
    assert loads["luffing_winch"] == pytest.approx(sim.outputs()["luff_rope_force"], rel=1e-12)
