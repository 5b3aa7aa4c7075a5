"""The hoist drum, its brake and the deck's Coulomb friction against hand-derived results: the brake
holds below its torque and slips at it, the deck holds a load below the friction angle and lets it
slide at mu N beyond it, and a spun-up drum pushes the base with its motor's torque."""

from __future__ import annotations

import math

import numpy as np

from ...api.compile import compile_model
from ...api.simulate import Simulator
from ...api.spec import load_spec
from ...kernels.layout import Par, Scal
from ...signals import BY_NAME
from .core import CheckResult, rel, table

LOAD_MASS = BY_NAME["load_mass"].default  # kg: the runs checked use the default load
SLIP_RATIO = 0.5  # brake_torque_ratio: 0.5 M_n = 16.2 kN m against the hanging load's 29.4 kN m on the drum
HOLD_RATIO = 2.5  # the default: 80.9 kN m
STICK_ROLL = 0.2  # rad: tan 0.2 = 0.203 below mu = 0.3
SLIDE_ROLL = 0.4  # rad: tan 0.4 = 0.423 above it


def _brake_run(ratio: float, drive: str, t_end: float = 0.3):
    spec = load_spec(overrides={"hoist": {"brake_torque_ratio": ratio}})
    model = compile_model(spec, "K0W0J0")
    sim = Simulator(model, load_start="hanging", base_motion="none", hoist_drive=drive, hanging_rope_length=20.0,
                    internal_step=0.001)
    return spec, model, sim.run(t_end, output_step=0.001)


def brake_stick_and_slip() -> CheckResult:
    """The holding brake holds the drum to the bit below its torque and slips at exactly that torque above it."""
    rows, held, slip_errors, slips = [], True, [], []
    for drive in ("kinematic", "torque"):
        _, _, hist = _brake_run(HOLD_RATIO, drive)
        still = bool(np.all(hist["hoist_drum_speed"] == 0.0)
                     and np.all(hist["hoist_drum_angle"] == hist["hoist_drum_angle"][0]))
        held &= still
        spec, model, hist = _brake_run(SLIP_RATIO, drive)
        w = hist["hoist_drum_speed"]
        par = model.kernel.par
        # the drum's balance J w' = -T r_6 + T_brake, w' by central differences of the 1 ms outputs: the
        # drum's speed is smooth while slipping (its third derivative below 1e3 rad/s^4), so the difference
        # quotient errs by under (1e-3 s)^2 / 6 * 1e3 * J = 1 N m, 6e-5 of T_b; the tension is the output's
        accel = (w[2:] - w[:-2]) / (2 * 0.001)
        tension = hist["hoist_rope_force"][1:-1] / spec.hoist_rope.reeving
        brake = (par[Par.DRUM_INERTIA] * accel + tension * spec.hoist.drum_radius)[5:-1]
        tb = par[Par.BRAKE_TORQUE]
        broke_away = bool(w[0] == 0.0 and w[-1] < -1.0)
        slips.append(broke_away)
        slip_errors.append(float(np.abs(brake / tb - 1.0).max()) if broke_away else math.inf)
        rows.append((drive, "held to the bit" if still else "moved", f"{np.mean(brake):.2f}", f"{tb:.2f}",
                     f"{slip_errors[-1]:.1e}"))
    worst = max(slip_errors)
    return CheckResult(
        title="Hoist brake: stick below its torque, slip at it",
        checked=f"K0W0J0, 10 t hanging on 20 m, zero hoist demand, both hoist drives: with the brake at "
                f"{HOLD_RATIO} M_n (above the rope's torque m g r_6 / 2 = 29.4 kN m) the drum's angle and speed over "
                f"0.3 s; at {SLIP_RATIO} M_n the torque that brakes the slipping drum, J w' + T r_6 from the outputs",
        reference="Coulomb's law of a friction brake: a drum whose load torque stays below T_b does not move; a "
                  "slipping one is braked by exactly T_b",
        tolerance="held: angle and speed unchanged to the bit; slipping: J w' + T r_6 within 1e-3 of T_b (the 1 ms "
                  "difference quotient errs by about 6e-5 of T_b)",
        measured=f"held to the bit: {'yes' if held else 'no'}; slip torque within {worst:.1e} of T_b",
        passed=bool(held and all(slips) and worst < 1e-3),
        values={"held": float(held), "slip_error": worst, "slip_torque": float(rows[-1][2]),
                "brake_torque": float(rows[-1][3])},
        details=table(("drive", f"at {HOLD_RATIO} M_n", "mean slip torque (N m)", "T_b (N m)",
                       "largest deviation"), rows),
    )


def _deck_run(roll: float, t_end: float):
    spec = load_spec(overrides={"deck_motion": {"harmonics": [
        {"dof": "roll", "amplitude": roll, "omega": 0.0, "phase": math.pi / 2}]}})
    model = compile_model(spec, "K0W0J0")
    sim = Simulator(model, load_start="deck", base_motion="none", hoist_drive="kinematic", rope_slack=3.0,
                    internal_step=0.001)
    return spec, sim, sim.run(t_end, output_step=0.001)


def _stick_force(sim: Simulator) -> tuple[float, float]:
    """|the Coulomb law's tangential force| and the contact's normal force at the simulator's state."""
    sim.outputs()
    sc = sim.data.scal
    return float(math.hypot(sc[Scal.DECK_STICK_X], sc[Scal.DECK_STICK_Y], sc[Scal.DECK_STICK_Z])), \
        float(sc[Scal.DECK_FORCE])


def deck_coulomb_friction() -> CheckResult:
    """A load on a tilted deck sticks below the friction angle and slides at mu N beyond it."""
    g = load_spec().environment.gravity
    spec, sim, hist = _deck_run(STICK_ROLL, 3.0)
    mu = spec.deck.friction_coefficient
    y = hist["load_y"] - hist["load_y"][0]  # the deck rolls about x: the slope runs along y
    creep = float(np.ptp(y[hist["time"] > 2.0]))  # after the start's spring-out (~0.2 s)
    stick, normal = _stick_force(sim)
    downhill = LOAD_MASS * g * math.sin(STICK_ROLL)
    stick_error = abs(rel(stick, downhill))
    stuck = creep < 1e-6 and stick_error < 1e-6 and stick < mu * normal
    spec, sim, hist = _deck_run(SLIDE_ROLL, 1.0)
    c = spec.deck.friction
    v_slope = -(hist["load_vy"] * math.cos(SLIDE_ROLL) + hist["load_vz"] * math.sin(SLIDE_ROLL))
    v_inf = LOAD_MASS * g * (math.sin(SLIDE_ROLL) - mu * math.cos(SLIDE_ROLL)) / c
    speed_error = float(np.abs(v_slope[hist["time"] > 0.5] / v_inf - 1.0).max())
    slide, normal = _stick_force(sim)
    cap_error = abs(rel(slide, mu * normal))
    sliding = speed_error < 5e-3 and cap_error < 1e-9
    return CheckResult(
        title="Deck friction: Coulomb stick and slip",
        checked=f"K0W0J0, a 10 t load on a deck tilted by a fixed roll, the rope slack: at {STICK_ROLL} rad (below "
                f"the friction angle atan mu, mu = {mu}) its creep over 2-3 s and the friction force; at {SLIDE_ROLL} "
                "rad its sliding speed after 0.5 s and the friction force",
        reference="Coulomb: below the friction angle the friction force carries the downhill weight m g sin a (< mu "
                  "N) and nothing moves; beyond it the force is mu N and, with the viscous sliding damping c, "
                  "m v' = m g (sin a - mu cos a) - c v tends to v_inf = m g (sin a - mu cos a) / c within "
                  "m / c = 0.1 s",
        tolerance="stuck: creep below 1e-6 m (a viscous law would creep 19 mm/s) and the force m g sin a to 1e-6; "
                  "sliding: speed within 5e-3 of v_inf (exp(-5) of the start left after 0.5 s), the force mu N to "
                  "round-off",
        measured=f"creep {creep:.1e} m, force {stick:.1f} N against m g sin a = {downhill:.1f} N; sliding speed within "
                 f"{speed_error:.1e} of {v_inf:.4f} m/s, force within {cap_error:.1e} of mu N",
        passed=bool(stuck and sliding),
        values={"creep": creep, "stick_error": stick_error, "speed_error": speed_error, "cap_error": cap_error,
                "v_inf": v_inf},
    )


def drum_motor_reaction() -> CheckResult:
    """A drum spun up by its motor pushes a rigid crane's base with the motor's torque about the drum axis."""
    model = compile_model(load_spec(), "K0W0J0")
    rows, worst, moved = [], 0.0, 0.0
    for slew in (0.0, math.pi / 2):
        sim = Simulator(model, load_start="deck", base_motion="none", hoist_drive="torque", initial_slew_angle=slew)
        held = sim.outputs()
        sim.set_inputs(hoist_speed_cmd=0.7)
        driven = sim.outputs()
        torque = float(sim.data.scal[Scal.MOTOR_TORQUE])
        slack = sim.data.scal[Scal.HOIST_TENSION] == 0.0
        # the axis e = -y of the king frame: slewed by s it is (sin s, -cos s, 0) in {0}; the base gets -M e
        expected = (-torque * math.sin(slew), torque * math.cos(slew), 0.0)
        change = [driven[f"base_torque_{a}"] - held[f"base_torque_{a}"] for a in "xyz"]
        moved = max(moved, max(abs(driven[f"base_force_{a}"] - held[f"base_force_{a}"]) for a in "xyz"))
        error = max(abs(c - e) for c, e in zip(change, expected, strict=True)) / torque
        worst = max(worst, error if slack else math.inf)
        rows.append((f"{math.degrees(slew):g}", f"{torque:.1f}", *(f"{c:.2f}" for c in change)))
    return CheckResult(
        title="Hoist drum: the motor's reaction on the base",
        checked="K0W0J0 (no coordinate moves the king frame), load on the deck with the rope slack, torque drive: "
                "the base wrench just before and just after a hoist demand of 0.7 m/s switches the motor on, slewed "
                "by 0 and 90 deg",
        reference="the motor's torque M spins up the drum alone (J theta'' = M); the stator's reaction -M e on the "
                  "king frame is all that changes, e = -y of the king frame (hauling in turns the drum's top "
                  "backwards): +M about y of {0} slewed by 0, -M about x slewed by 90 deg, no force",
        tolerance="the torque change within 1e-9 of M, the forces unchanged to 1e-6 N (round-off)",
        measured=f"torque change within {worst:.1e} of M, forces changed by at most {moved:.1e} N",
        passed=bool(worst < 1e-9 and moved < 1e-6),
        values={"error": worst, "force_change": moved, "motor_torque": float(rows[0][1])},
        details=table(("slew (deg)", "motor torque M (N m)", "change of base_torque_x", "_y", "_z"), rows),
    )
