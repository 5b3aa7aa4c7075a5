"""Hoist and luffing ropes, the load and the deck against hand-derived results."""

import math

import numpy as np
import pytest

import crane_model as cm

G = 9.81


def _hanging(spec, name="K0W0J0", **params):
    model = cm.compile_model(spec, name)
    kw = dict(load_start="hanging", base_motion="none", hoist_drive="kinematic", hanging_rope_length=30.0)
    kw.update(params)
    return model, cm.Simulator(model, **kw)


def _modes(sim, model):
    """Natural frequencies (rad/s) and the load's vertical share of each mode."""
    ev, vec = np.linalg.eig(sim.linearize())
    keep = ev.imag > 1e-6
    ev, vec = ev[keep], vec[:, keep]
    pos = np.abs(vec[: model.nq])
    boom = 59.0 * pos[model.i_psi] if model.structure == "crane" else 0
    share = pos[model.i_load + 2] / (pos[model.i_load : model.i_load + 3].sum(axis=0) + boom)
    return np.abs(ev), share


def _vertical_frequency(sim, model):
    freq, share = _modes(sim, model)
    return freq[np.argmax(share)]


def test_vertical_frequency_with_a_very_stiff_luffing_rope():
    spec = cm.load_spec(overrides={"luffing_rope": {"stiffness": 1e11, "damping_time": 0.0}})
    model, sim = _hanging(spec)
    n = spec.hoist_rope.reeving
    length = sim.outputs()["hoist_rope_length"]
    expected = math.sqrt(n**2 * spec.hoist_rope.youngs_modulus * spec.hoist_rope.area / (length * 1e4))
    assert _vertical_frequency(sim, model) == pytest.approx(expected, rel=0.02)
    # and in the time domain: released from a 1 cm stretch, zero crossings of z - z_eq
    zeq = sim.outputs()["load_z"]
    state = sim.get_state()
    y = state.y.copy()
    y[model.i_load + 2] -= 0.01
    spec0 = cm.load_spec(overrides={"luffing_rope": {"stiffness": 1e11, "damping_time": 0.0},
                                    "hoist_rope": {"damping_time": 0.0}})
    model0, sim0 = _hanging(spec0)
    sim0.set_state(cm.SimState(0.0, y, state.inputs, state.base_in))
    hist = sim0.run(3.0, output_step=0.001)
    dz = hist["load_z"] - zeq
    crossings = hist["time"][1:][np.diff(np.sign(dz)) != 0]
    period = 2 * np.mean(np.diff(crossings))
    assert 2 * math.pi / period == pytest.approx(expected, rel=0.02)


def _two_dof_lower_frequency(spec, psi, hanging):
    """Boom rotation on the luffing rope and the load on the hoist rope, linearised by hand."""
    kf, bm, ped = spec.king_frame, spec.boom, spec.pedestal
    lift = np.array([0.0, 0.0, ped.height])
    heel = lift + np.array(kf.boom_heel)
    apex = lift + np.array(kf.frame_foot) + np.array([0.0, 0.0, spec.frame.height])
    drum = lift + np.array(kf.hoist_drum)
    head = heel + bm.length * np.array([math.cos(psi), 0.0, math.sin(psi)])
    dhead = bm.length * np.array([-math.sin(psi), 0.0, math.cos(psi)])  # d head / d psi
    u_luff = (head - apex) / np.linalg.norm(head - apex)
    n = spec.hoist_rope.reeving
    rope_length = np.linalg.norm(apex - drum) + np.linalg.norm(head - apex) + n * hanging
    a_luff = np.array([u_luff @ dhead, 0.0])
    a_hoist = np.array([u_luff @ dhead + n * dhead[2], -n])  # falls shorten as the head rises
    c_hoist = spec.hoist_rope.youngs_modulus * spec.hoist_rope.area / rope_length
    K = spec.luffing_rope.stiffness * np.outer(a_luff, a_luff) + c_hoist * np.outer(a_hoist, a_hoist)
    m_boom = bm.mass_per_length * bm.length
    j_heel = m_boom * (bm.radius_of_gyration_transverse**2 + bm.length**2 / 12) + m_boom * (bm.length / 2) ** 2
    Mm = np.diag([j_heel, 1e4])
    return math.sqrt(min(np.linalg.eigvals(np.linalg.solve(Mm, K)).real))


def test_vertical_frequency_with_the_reference_luffing_rope_matches_two_dof_model():
    spec = cm.load_spec()
    model, sim = _hanging(spec)
    expected = _two_dof_lower_frequency(spec, 0.5236, 30.0)
    assert _vertical_frequency(sim, model) == pytest.approx(expected, rel=0.03)
    # the coupling matters: the stiff-luff formula alone would be off by more than the tolerance
    n = spec.hoist_rope.reeving
    rope = sim.outputs()["hoist_rope_length"]
    stiff = math.sqrt(n**2 * spec.hoist_rope.youngs_modulus * spec.hoist_rope.area / (rope * 1e4))
    assert abs(stiff / expected - 1) > 0.03


def test_small_swing_pendulum_period():
    spec = cm.load_spec()
    model, sim = _hanging(spec, internal_step=0.01)
    out = sim.outputs()
    length = out["boom_head_z"] - out["load_z"]
    state = sim.get_state()
    y = state.y.copy()
    y[model.i_load + 1] += 0.05  # swing out of the boom plane
    sim.set_state(cm.SimState(0.0, y, state.inputs, state.base_in))
    hist = sim.run(40.0, output_step=0.01)
    dy = hist["load_y"] - out["load_y"]
    crossings = hist["time"][1:][np.diff(np.sign(dy)) != 0]
    period = 2 * np.mean(np.diff(crossings))
    assert period == pytest.approx(2 * math.pi * math.sqrt(length / G), rel=0.02)


def test_slack_rope_carries_exactly_zero_force():
    model = cm.compile_model(cm.load_spec(), "K1W1J1")
    hist = cm.run_scenario(model, "paper_section3", t_end=3.0, output_step=0.002, base_motion="none")
    force = hist["hoist_rope_force"]
    taut_from = int(np.argmax(force > 0))
    # the drum takes in the 0.75 m of slack (the unstretched length falls) before any force appears
    assert taut_from > 0 and np.all(force[:taut_from] == 0.0)
    taken_in = hist["hoist_rope_length"][0] - hist["hoist_rope_length"][taut_from]
    assert taken_in == pytest.approx(0.75, abs=0.02)
    assert np.all(hist["load_on_deck"][:taut_from] > 0.5)


def test_load_stays_on_deck_until_the_hook_force_exceeds_its_weight():
    """A slow kinematic pull: the deck carries the load until the rope takes its whole weight."""
    model = cm.compile_model(cm.load_spec(), "K1W1J1")
    sim = cm.Simulator(model, load_start="deck", base_motion="none", hoist_drive="kinematic", rope_slack=0.1)
    hist = sim.run(8.0, output_step=0.002, schedule=[(0.0, {"hoist_speed_cmd": 0.05})])
    force = hist["hoist_rope_force"]
    on_deck = hist["load_on_deck"] > 0.5
    lift = int(np.argmax(~on_deck))
    weight = 1e4 * G
    assert lift > 0 and np.all(on_deck[:lift]) and not on_deck[lift:].any()
    assert force[lift - 1] < weight <= force[lift] * (1 + 1e-3)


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
    from crane_model.layout import Point, Scal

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
    from crane_model.layout import Point, Scal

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
    from crane_model.layout import Scal, Sim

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
