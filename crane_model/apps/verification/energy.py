"""Energy balance: conserved without damping, never increasing with it; and the RK4 order."""

from __future__ import annotations

import numpy as np

from ...api.compile import compile_model
from ...api.equivalent_pedestal import equivalent_pedestal
from ...api.simulate import SimState, Simulator
from ...api.spec import CraneSpec, load_spec
from .core import CheckResult, Figure, Series, table

UNDAMPED = {
    # the disturbance snaps the hoist rope taut at up to 105 kN m on the drum, beyond the 2.5 M_n = 81 kN m
    # brake, which would slip and dissipate (as it should); here the drum is to be held
    "hoist": {"brake_torque_ratio": 100.0},
    "sde": {"damping_time": 0.0},
    "hoist_rope": {"damping_time": 0.0},
    "luffing_rope": {"damping_time": 0.0},
}


def _disturbed(spec: CraneSpec, name: str, step: float):
    model = compile_model(spec, name)
    sim = Simulator(model, load_start="hanging", base_motion="none", hoist_drive="kinematic", internal_step=step)
    state = sim.get_state()
    y = state.y.copy()
    rng = np.random.default_rng(3)
    y[model.i_load] += 0.3  # displaced load (swing)
    y[model.i_load + 2] -= 0.02  # and stretched rope
    y[model.nq : model.nq + model.n_struct] += 0.01 * rng.standard_normal(model.n_struct)
    sim.set_state(SimState(state.t, y, state.inputs, state.base_in))
    return model, sim


def energy_conserved_without_damping() -> CheckResult:
    """Total energy of a disturbed crane (K2W2J2, every damping off, drives held) over 20 s."""
    model, sim = _disturbed(load_spec(overrides=UNDAMPED), "K2W2J2", 2.5e-4)
    hist = sim.run(20.0, output_step=0.05)
    energy = hist["energy_total"]
    drift = float(np.abs(energy - energy[0]).max())
    rest = Simulator(model, load_start="hanging", base_motion="none", hoist_drive="kinematic")
    disturbance = float(energy[0] - rest.outputs()["energy_total"])
    ok = drift < 1e-6 * abs(energy[0]) and disturbance > 1e3 and drift < 1e-3 * disturbance
    return CheckResult(
        title="Energy conserved without damping",
        checked="total energy (kinetic + gravity + sde springs + ropes, eqs. 10-13, 25, 29-30) of K2W2J2 "
                "released from a swing, a stretched rope and random sde rates; every damping off; RK4 at 0.25 ms, 20 s",
        reference="energy balance: with no damping and the drives held nothing does work, the energy stays "
                  "at its initial value",
        tolerance="drift < 1e-3 of the disturbance energy (and < 1e-6 of the total): a missing or wrong term of "
                  "the energy or of the equations shows at the size of the disturbance, RK4's error at this step "
                  "stays far below it",
        measured=f"max drift {drift:.3e} J = {drift / disturbance:.2e} of the disturbance ({disturbance:.4g} J)",
        passed=bool(ok),
        values={"drift": drift, "disturbance": disturbance, "total": float(energy[0])},
        figures=(Figure("drift", "Energy drift without damping (K2W2J2, RK4 at 0.25 ms)", "t (s)",
                        "(E - E(0)) / disturbance energy",
                        (Series("energy_total", hist["time"], (energy - energy[0]) / disturbance, style="-"),)),),
    )


def energy_never_increases_with_damping() -> CheckResult:
    """Total energy of the same disturbed crane with the reference damping, 10 s."""
    _, sim = _disturbed(load_spec(), "K2W2J2", 5e-4)
    hist = sim.run(10.0, output_step=0.01)
    energy = hist["energy_total"]
    rise = float(np.diff(energy).max())
    lost = float(energy[0] - energy[-1])
    ok = rise <= 1e-9 * abs(energy[0]) and energy[-1] < energy[0]
    return CheckResult(
        title="Energy never increases with damping",
        checked="total energy of the disturbed K2W2J2 with the reference damping (sdes and ropes), RK4 at 0.5 ms, "
                "10 s, read every 10 ms",
        reference="energy balance: damping only dissipates, dE/dt <= 0",
        tolerance="no rise between rows above 1e-9 of the total energy (round-off of a sum of ~1e7 J terms), "
                  "and less energy at the end",
        measured=f"largest change between rows {rise:+.3e} J ({rise / abs(energy[0]):+.1e} of the total), "
                 f"{lost:.4g} J dissipated",
        passed=bool(ok),
        values={"rise": rise, "lost": lost, "total": float(energy[0])},
    )


RK4_STEPS = (2e-3, 1e-3, 5e-4)  # s; the order is judged on the first two, the third shows the trend
RK4_REFERENCE_STEP = 1e-3 / 16


EQUIVALENT_STEPS = (2e-3, 1e-3)  # s: the second is the signal table's default internal_step


def _equivalent_swing(step: float) -> tuple[float, float, np.ndarray, np.ndarray, int]:
    """The section-4 equivalent pedestal (K0W1J1) swinging undamped after a kick of the pedestal top's
    bending rates, drives held, 4 s: (largest |E - E(0)|, disturbance energy E(0) - E(rest), time, E - E(0),
    Table 1 knots the swing passes)."""

    model = compile_model(load_spec(overrides=UNDAMPED), "K0W1J1", pedestal_model="equivalent")
    sim = Simulator(model, load_start="hanging", base_motion="none", hoist_drive="kinematic", internal_step=step)
    rest = sim.outputs()["energy_total"]
    state = sim.get_state()
    y = state.y.copy()
    # 20 mrad/s on the bending rates: the top's tilt swings over 0.9-2.9 mrad, across rows 3-7 of Table 1
    # (the law's knots), so the check sees the law between and at its knots
    y[model.nq] += 2e-2
    y[model.nq + 1] += 1e-2
    sim.set_state(SimState(state.t, y, state.inputs, state.base_in))
    hist = sim.run(4.0, output_step=0.01)
    energy = hist["energy_total"]
    tilt = hist["pedestal_top_tilt"]
    knots = sum(tilt.min() < r.phi < tilt.max() for r in equivalent_pedestal())
    return float(np.abs(energy - energy[0]).max()), float(energy[0] - rest), hist["time"], energy - energy[0], knots


def equivalent_pedestal_energy() -> CheckResult:
    """Issue 14: the equivalent pedestal as a Lagrangian system conserves energy to RK4's error."""
    runs = {h: _equivalent_swing(h) for h in EQUIVALENT_STEPS}
    (coarse, disturbance, _, _, knots), (fine, same, t, drift, _) = runs[EQUIVALENT_STEPS[0]], runs[EQUIVALENT_STEPS[1]]
    ratio = coarse / fine
    ok = same == disturbance and disturbance > 1e4 and knots >= 4 and ratio > 10.0 and fine < 1e-6 * disturbance
    return CheckResult(
        title="Equivalent pedestal: energy conserved like RK4 (section 4)",
        checked="total energy (with the sde's potential, the integral of M dphi) of the equivalent pedestal K0W1J1 "
                "swinging undamped across Table 1's rows 3-7 after a kick of the top's bending rates, drives held, "
                f"4 s, RK4 at {EQUIVALENT_STEPS[0] * 1e3:g} and {EQUIVALENT_STEPS[1] * 1e3:g} ms",
        reference="energy balance of a Lagrangian system (l(1,0)(phi) in the kinematics, masses following "
                  "l(1,0), V = integral of M dphi): without damping only the integrator's error remains, "
                  "falling like h^4",
        tolerance="halving the step cuts the drift > 10-fold (RK4: 16; a modelling inconsistency would not fall "
                  "at all, a law smooth to C2 only falls like h^3, 8), and the drift at the default step is "
                  "< 1e-6 of the disturbance energy",
        measured=f"drift {coarse / disturbance:.2e} -> {fine / disturbance:.2e} of the disturbance "
                 f"({disturbance:.4g} J), ratio {ratio:.1f}; {knots} knots crossed",
        passed=bool(ok),
        values={"coarse": coarse, "fine": fine, "disturbance": disturbance, "same_disturbance": float(same),
                "ratio": ratio, "knots": float(knots)},
        figures=(Figure("drift", "Equivalent pedestal: energy drift without damping (K0W1J1, RK4 at 1 ms)",
                        "t (s)", "(E - E(0)) / disturbance energy",
                        (Series("energy_total", t, drift / disturbance, style="-"),)),),
    )


def _final_state(step: float, t_end: float = 1.0) -> np.ndarray:
    model = compile_model(load_spec(), "K1W1J1")
    sim = Simulator(model, load_start="hanging", base_motion="paper_eq33", hoist_drive="kinematic",
                    internal_step=step)
    state = sim.get_state()
    y = state.y.copy()
    y[model.i_load] += 0.2  # a smooth free response: rope stays taut, no events
    y[model.nq : model.nq + model.n_struct] += 1e-3
    sim.set_state(SimState(0.0, y, state.inputs, state.base_in))
    sim.advance(t_end)
    return sim.y.copy()


def rk4_order() -> CheckResult:
    """Error of the state after 1 s against a 16-times finer step, as the RK4 step is halved (K1W1J1)."""
    reference = _final_state(RK4_REFERENCE_STEP)
    errors = [float(np.abs(_final_state(h) - reference).max()) for h in RK4_STEPS]
    ratio = errors[0] / errors[1]
    order = float(np.log2(ratio))
    rows = [(f"{h * 1e3:g}", f"{e:.3e}", f"{errors[i - 1] / e:.2f}" if i else "-") for i, (h, e)
            in enumerate(zip(RK4_STEPS, errors, strict=True))]
    return CheckResult(
        title="RK4 order of convergence",
        checked="largest state error after 1 s of a free response (K1W1J1, the paper's base motion eq. 33) "
                "at steps 2, 1 and 0.5 ms against a run at 1/16 ms",
        reference="RK4 is a fourth-order method: halving the step divides the error by 2^4 = 16",
        tolerance="error ratio 2 ms / 1 ms between 12 and 20 (order 3.6 to 4.3: the reference's own error and "
                  "higher-order terms)",
        measured=f"ratio {ratio:.2f} (order {order:.2f})",
        passed=12.0 < ratio < 20.0,
        values={"ratio": ratio, "order": order, **{f"error_{h:g}": e for h, e in zip(RK4_STEPS, errors, strict=True)}},
        details=table(("step (ms)", "max state error", "ratio to the previous"), rows),
        figures=(Figure("order", "RK4: state error after 1 s against the step", "step (s)", "max |y - y_ref|",
                        (Series("K1W1J1", np.array(RK4_STEPS), np.array(errors)),
                         Series("slope 4", np.array(RK4_STEPS), errors[1] * (np.array(RK4_STEPS) / RK4_STEPS[1]) ** 4,
                                style="--")), logx=True, logy=True),),
    )
