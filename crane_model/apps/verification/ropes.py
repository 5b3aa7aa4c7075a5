"""Hoist and luffing ropes, the load and the deck against hand-derived results: spring-mass,
a two-DOF boom-and-load model, the pendulum, the slack rope and the lift-off."""

from __future__ import annotations

import math

import numpy as np

from ...api.compile import compile_model
from ...api.scenarios import run_scenario
from ...api.simulate import SimState, Simulator
from ...api.spec import CraneSpec, load_spec
from ...signals import BY_NAME
from .core import CheckResult, rel

LOAD_MASS = BY_NAME["load_mass"].default  # kg: the runs checked use the default load
HANGING = 30.0  # m of hanging rope in the rope checks
STIFF_LUFF = {"luffing_rope": {"stiffness": 1e11, "damping_time": 0.0}}


def _hanging(spec: CraneSpec, name: str = "K0W0J0", **params):
    model = compile_model(spec, name)
    kw = dict(load_start="hanging", base_motion="none", hoist_drive="kinematic", hanging_rope_length=HANGING)
    kw.update(params)
    return model, Simulator(model, **kw)


def _modes(sim: Simulator, model):
    """Natural frequencies (rad/s) and the load's vertical share of each mode."""
    ev, vec = np.linalg.eig(sim.linearize())
    keep = ev.imag > 1e-6
    ev, vec = ev[keep], vec[:, keep]
    pos = np.abs(vec[: model.nq])
    boom = 59.0 * pos[model.i_psi] if model.structure == "crane" else 0
    share = pos[model.i_load + 2] / (pos[model.i_load : model.i_load + 3].sum(axis=0) + boom)
    return np.abs(ev), share


def _vertical_frequency(sim: Simulator, model) -> float:
    freq, share = _modes(sim, model)
    return float(freq[np.argmax(share)])


def _spring_mass(spec: CraneSpec, rope_length: float) -> float:
    """omega of the load on n falls of a rope of EA over its whole length: sqrt(n^2 EA / (L m))."""
    n = spec.hoist_rope.reeving
    return math.sqrt(n**2 * spec.hoist_rope.youngs_modulus * spec.hoist_rope.area / (rope_length * LOAD_MASS))


def hoist_spring_mass() -> CheckResult:
    """Vertical frequency of the hanging load with a very stiff luffing rope (K0W0J0)."""
    spec = load_spec(overrides=STIFF_LUFF)
    model, sim = _hanging(spec)
    expected = _spring_mass(spec, sim.outputs()["hoist_rope_length"])
    linear = _vertical_frequency(sim, model)
    # and in the time domain: released from a 1 cm stretch, zero crossings of z - z_eq (rope damping off)
    zeq = sim.outputs()["load_z"]
    state = sim.get_state()
    y = state.y.copy()
    y[model.i_load + 2] -= 0.01
    spec0 = load_spec(overrides={**STIFF_LUFF, "hoist_rope": {"damping_time": 0.0}})
    _, sim0 = _hanging(spec0)
    sim0.set_state(SimState(0.0, y, state.inputs, state.base_in))
    hist = sim0.run(3.0, output_step=0.001)
    dz = hist["load_z"] - zeq
    crossings = hist["time"][1:][np.diff(np.sign(dz)) != 0]
    timed = 2 * math.pi / (2 * np.mean(np.diff(crossings)))
    e_lin, e_time = rel(linear, expected), rel(timed, expected)
    return CheckResult(
        title="Hoist rope as a spring-mass system",
        checked="vertical frequency of a 10 t load on 30 m of hanging rope, luffing rope 1e11 N/m: the "
                "linearised model's mode and the nonlinear model's free vibration (zero crossings over 3 s)",
        reference=f"spring-mass, omega = sqrt(n^2 EA / (L m)) over the whole rope length L = {expected:.4f} rad/s",
        tolerance="2 % (the boom's rotation on the stiff luffing rope, left out of the formula)",
        measured=f"linearised {linear:.4f} rad/s ({e_lin:+.2%}), free vibration {timed:.4f} rad/s ({e_time:+.2%})",
        passed=abs(e_lin) <= 0.02 and abs(e_time) <= 0.02,
        values={"expected": expected, "linearised": linear, "free_vibration": timed},
    )


def _two_dof_lower_frequency(spec: CraneSpec, psi: float, hanging: float) -> float:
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
    Mm = np.diag([j_heel, LOAD_MASS])
    return math.sqrt(min(np.linalg.eigvals(np.linalg.solve(Mm, K)).real))


def hoist_two_dof() -> CheckResult:
    """Vertical frequency of the hanging load with the reference luffing rope (K0W0J0)."""
    spec = load_spec()
    model, sim = _hanging(spec)
    expected = _two_dof_lower_frequency(spec, 0.5236, HANGING)
    measured = _vertical_frequency(sim, model)
    # the coupling matters: the stiff-luff formula alone would be off by more than the tolerance
    stiff = _spring_mass(spec, sim.outputs()["hoist_rope_length"])
    error, coupling = rel(measured, expected), rel(stiff, expected)
    return CheckResult(
        title="Load on the hoist rope and boom on the luffing rope (two-DOF model)",
        checked="vertical frequency of a 10 t load on 30 m of hanging rope with the reference luffing rope, "
                "rigid crane at psi = 30 deg",
        reference=f"a two-DOF model linearised by hand (boom rotation about the heel on the luffing rope, the load "
                  f"on the hoist rope): lower frequency {expected:.4f} rad/s",
        tolerance="3 % (the hand model's lumped boom inertia); and the coupling must matter: the spring-mass "
                  "formula alone is off by more than 3 %",
        measured=f"{measured:.4f} rad/s ({error:+.2%}); the spring-mass formula {stiff:.4f} rad/s ({coupling:+.2%})",
        passed=abs(error) <= 0.03 and abs(coupling) > 0.03,
        values={"expected": expected, "measured": measured, "spring_mass": stiff},
    )


def pendulum_period() -> CheckResult:
    """Period of a small swing of the hanging load out of the boom plane (K0W0J0, 40 s)."""
    spec = load_spec()
    model, sim = _hanging(spec, internal_step=0.01)
    out = sim.outputs()
    length = out["boom_head_z"] - out["load_z"]
    state = sim.get_state()
    y = state.y.copy()
    y[model.i_load + 1] += 0.05  # swing out of the boom plane
    sim.set_state(SimState(0.0, y, state.inputs, state.base_in))
    hist = sim.run(40.0, output_step=0.01)
    dy = hist["load_y"] - out["load_y"]
    crossings = hist["time"][1:][np.diff(np.sign(dy)) != 0]
    period = float(2 * np.mean(np.diff(crossings)))
    expected = 2 * math.pi * math.sqrt(length / spec.environment.gravity)
    error = rel(period, expected)
    return CheckResult(
        title="Pendulum period of the hanging load",
        checked=f"period of a 5 cm swing of the load out of the boom plane, {length:.2f} m below the boom head "
                "(zero crossings over 40 s)",
        reference=f"small-swing pendulum, T = 2 pi sqrt(L / g) = {expected:.4f} s",
        tolerance="2 % (the zero crossings are read at the 0.01 s output step; the boom head moves a little on "
                  "the luffing rope)",
        measured=f"T = {period:.4f} s ({error:+.3%})",
        passed=abs(error) <= 0.02,
        values={"period": period, "expected": expected},
    )


def slack_rope() -> CheckResult:
    """The slack hoist rope of the paper's section-3 lift carries exactly zero force until taut (K1W1J1)."""
    model = compile_model(load_spec(), "K1W1J1")
    hist = run_scenario(model, "paper_section3", t_end=3.0, output_step=0.002, base_motion="none")
    force = hist["hoist_rope_force"]
    taut_from = int(np.argmax(force > 0))
    # the drum takes in the 0.75 m of slack (the unstretched length falls) before any force appears
    taken_in = float(hist["hoist_rope_length"][0] - hist["hoist_rope_length"][taut_from])
    zero_before = bool(taut_from > 0 and np.all(force[:taut_from] == 0.0))
    on_deck = bool(np.all(hist["load_on_deck"][:taut_from] > 0.5))
    return CheckResult(
        title="Slack hoist rope",
        checked="hoist rope force and the rope taken in before it tightens in the paper's section-3 lift",
        reference="a rope carries no compression: zero force while slack; the scenario's slack is 0.75 m",
        tolerance="force exactly 0 while slack; slack taken in 0.75 m +- 0.02 m (the drum's start-up ramp, "
                  "read at 2 ms rows); the load on the deck throughout",
        measured=f"taut after {hist['time'][taut_from]:.3f} s, {taken_in:.4f} m taken in, force before "
                 f"{'exactly 0' if zero_before else 'NOT 0'}",
        passed=zero_before and abs(taken_in - 0.75) <= 0.02 and on_deck,
        values={"taken_in": taken_in, "taut_from": float(taut_from), "zero_before": float(zero_before),
                "on_deck": float(on_deck)},
    )


def lift_off_at_weight() -> CheckResult:
    """A slow kinematic pull: the deck carries the load until the rope takes its whole weight (K1W1J1)."""
    spec = load_spec()
    model = compile_model(spec, "K1W1J1")
    sim = Simulator(model, load_start="deck", base_motion="none", hoist_drive="kinematic", rope_slack=0.1)
    hist = sim.run(8.0, output_step=0.002, schedule=[(0.0, {"hoist_speed_cmd": 0.05})])
    force = hist["hoist_rope_force"]
    on_deck = hist["load_on_deck"] > 0.5
    lift = int(np.argmax(~on_deck))
    weight = LOAD_MASS * spec.environment.gravity
    once = bool(lift > 0 and np.all(on_deck[:lift]) and not on_deck[lift:].any())
    before, at = float(force[lift - 1]), float(force[lift])
    return CheckResult(
        title="Lift-off at the load's weight",
        checked="the hook force at which a 10 t load leaves the deck under a slow pull (0.05 m/s)",
        reference=f"statics: the deck lets go when the rope carries the weight m g = {weight:.1f} N",
        tolerance="m g between the hook forces of the last row on the deck and the first one off, widened by one "
                  "row's rise of the force (2 ms) on either side: the deck lets go when its spring-damper force "
                  "reaches zero, with the load accelerating upward a little above m g (by m a_z); the load leaves "
                  "once and stays off",
        measured=f"hook force {before:.1f} N on the deck, {at:.1f} N at lift-off (t = {hist['time'][lift]:.3f} s)",
        passed=once and before < at and before - (at - before) < weight <= at + (at - before),
        values={"before": before, "at": at, "weight": weight, "once": float(once)},
    )
