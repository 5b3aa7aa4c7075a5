"""The equations of motion against a second formulation (the paper's trace formulas), and the base
wrench against the weights and the momentum balance of the whole crane."""

from __future__ import annotations

import itertools
import zlib
from dataclasses import replace

import numpy as np

from ...api.compile import compile_model
from ...api.dynamics_reference import DRUM_AXIS, reference_mass_and_rhs, rot4
from ...api.simulate import SimState, Simulator
from ...api.spec import load_spec
from ...kernels import dynamics as D
from ...kernels.layout import BaseMotion, Drive, Par, Point, Sim
from .core import CheckResult, Figure, Series, table

FORMULATION_CASES = ("K0W0J0", "K1W1J1", "K2W3J2", "K3W3J3")
RTOL = 1e-9  # relative, and absolute against the largest entry: round-off of sums of ~1e2 products


def _with_base_harmonics(model, harmonics):
    """The model with ``harmonics`` as its base_motion = harmonic table (the spec's, replaced)."""
    k = model.kernel
    start = k.base_harmonic_start
    first, last = start[BaseMotion.HARMONIC], start[BaseMotion.HARMONIC + 1]
    table_ = np.concatenate([k.base_harmonics[:first], harmonics, k.base_harmonics[last:]])
    bounds = start.copy()
    bounds[BaseMotion.HARMONIC + 1 :] += len(harmonics) - (last - first)
    return replace(model, kernel=k._replace(base_harmonics=_read_only(table_), base_harmonic_start=_read_only(bounds)))


def _read_only(array):
    """As compile_model leaves a model's arrays: the kernels are compiled for read-only arrays, and a
    writable one would compile them all once more for that type (half a minute and more)."""
    array = np.ascontiguousarray(array)
    array.setflags(write=False)
    return array


def _random_case(model, rng, motor_on):
    # a general 6-DOF base motion and a slewing king frame exercise every term of eq. (9)
    harmonics = np.array([[i, 0.4 if i < 3 else 0.04, 0.4 + 0.3 * i, 0.2 * i] for i in range(6)])
    model = _with_base_harmonics(model, harmonics)
    sim = Simulator(model, load_start="hanging", base_motion="none", hoist_drive="torque", internal_step=0.0)
    sim.data.sim[Sim.BASE_MODE] = BaseMotion.HARMONIC  # after the statics, which this motion would defeat
    y = sim.y
    y[: model.n_struct] += 5e-3 * rng.standard_normal(model.n_struct)
    y[model.nq :] += 0.2 * rng.standard_normal(model.nq)
    y[model.i_slew] = rng.uniform(-3, 3)
    drv = sim.data.drv
    drv[:] = 0.0
    drv[Drive.ACC_SLEW] = rng.uniform(-0.05, 0.05)
    if motor_on:
        drv[Drive.MOTOR_ON] = 1.0
        drv[Drive.MOTOR_W0] = 2.7
        drv[Drive.MOTOR_SLOPE] = 9.0e4
        drv[Drive.MOTOR_HI] = 6.5e4
    return model, sim, y, rng.uniform(0, 40)


def _deviation(fast: np.ndarray, ref: np.ndarray) -> float:
    """The largest |fast - ref| / (RTOL |ref| + RTOL max|ref|): at most 1 passes (numpy's assert_allclose)."""
    return float(np.max(np.abs(fast - ref) / (RTOL * np.abs(ref) + RTOL * np.abs(ref).max())))


def _compare(case, sim, y, t) -> tuple[float, float]:
    data = sim.data
    ns = case.n_struct
    if case.pedestal_model == "equivalent":  # the length and stiffness of Table 1 at this state first
        D.update_equivalent_pedestal(case.kernel, data, y)
    D.mass_and_rhs(case.kernel, data, t, y)
    A_ref, F_ref = reference_mass_and_rhs(case, data, t, y)
    return _deviation(data.A[:ns, :ns], A_ref), _deviation(data.F, F_ref)


def fast_equals_reference() -> CheckResult:
    """The fast kernels' mass matrix and right-hand side against the paper's trace formulas, random states."""
    spec = load_spec()
    rows, worst = [], 0.0
    for name in FORMULATION_CASES:
        model = compile_model(spec, name)
        rng = np.random.default_rng(zlib.crc32(name.encode()))  # the same states in every process
        dev_a = dev_f = 0.0
        for trial in range(3):
            a, f = _compare(*_random_case(model, rng, motor_on=trial % 2 == 0))
            dev_a, dev_f = max(dev_a, a), max(dev_f, f)
        rows.append((name, f"{dev_a:.2e}", f"{dev_f:.2e}"))
        worst = max(worst, dev_a, dev_f)
    eq = compile_model(spec, "K0W1J1", pedestal_model="equivalent")
    dev_a, dev_f = _compare(*_random_case(eq, np.random.default_rng(7), motor_on=False))
    rows.append(("K0W1J1 equivalent pedestal", f"{dev_a:.2e}", f"{dev_f:.2e}"))
    worst = max(worst, dev_a, dev_f)
    return CheckResult(
        title="Fast kernels = the paper's trace formulas",
        checked="mass matrix A and right-hand side F of eq. (32) from the fast kernels (recursive Newton-Euler "
                "style) against the reference formulation (homogeneous transforms and the trace formulas of "
                "eqs. 9-14), 3 random states each of K0W0J0, K1W1J1, K2W3J2, K3W3J3 (6-DOF harmonic base motion, "
                "slewing, the hoist motor on and off) and 1 of the equivalent pedestal K0W1J1",
        reference="a second formulation of the same equations (crane_model/api/dynamics_reference.py)",
        tolerance="|fast - ref| <= 1e-9 |ref| + 1e-9 max|ref| per entry (round-off); shown as the worst "
                  "ratio of the difference to that bound (<= 1 passes)",
        measured=f"worst ratio {worst:.2e}",
        passed=worst <= 1.0,
        values={"worst": worst},
        details=table(("case", "A: worst ratio", "F: worst ratio"), rows),
    )


def static_base_wrench() -> CheckResult:
    """Hanging load at rest (K2W2J2): the crane presses on its base with its whole weight plus the load's."""
    spec = load_spec()
    model = compile_model(spec, "K2W2J2")
    sim = Simulator(model, load_start="hanging", base_motion="none", hoist_drive="kinematic")
    out = sim.outputs()
    total = sum(b.mass for b in model.bodies) + sim.params["load_mass"]
    weight = -total * spec.environment.gravity
    error = out["base_force_z"] / weight - 1
    horizontal = max(abs(out["base_force_x"]), abs(out["base_force_y"])) / total
    ok = (abs(error) <= 1e-9 and horizontal < 1e-6 and out["base_torque_y"] > 0.0
          and abs(out["dynamic_coefficient"] - 1.0) <= 1e-9)
    return CheckResult(
        title="Static base wrench = total weight",
        checked="base force of K2W2J2 with the 10 t load hanging at rest",
        reference=f"statics: the weight of every element plus the load, {weight:.6e} N down; no horizontal force; "
                  "a positive overturning moment about y (boom along +x); eta = 1",
        tolerance="1e-9 relative (round-off of the Newton solve); horizontal < 1e-6 N per kg",
        measured=f"base_force_z {out['base_force_z']:.6e} N ({error:+.1e}), horizontal {horizontal:.1e} N/kg, "
                 f"eta {out['dynamic_coefficient']:.12f}",
        passed=bool(ok),
        values={"error": error, "horizontal": horizontal, "torque_y": out["base_torque_y"],
                "eta": out["dynamic_coefficient"]},
    )


# --- momentum balance


def _momenta(sim: Simulator, states: list[tuple[float, np.ndarray]], h: float, foot: np.ndarray):
    """Linear and angular momentum (about the fixed foot) of the elements and the load at the inner
    states, from positions and orientations only: velocities and angular velocities by central
    differences (O(h^2)), never the model's own velocities or accelerations."""
    model = sim.model
    il = model.i_load
    cs, Rs, Is, loads = [], [], [], []
    for t, y in states:
        sim.geometry(y, t)  # evaluates the kinematics at (t, y) into the scratch read below
        data = sim.data
        R = data.R.copy()
        cs.append(data.pos + np.einsum("bij,bj->bi", R, data.com))  # centres of mass in {0}
        Rs.append(R)
        Is.append(np.einsum("bij,bjk,blk->bil", R, data.inertia, R))  # R I R^T
        loads.append(y[il : il + 3].copy())
    mass = sim.data.mass.copy()
    m_load = sim.params["load_mass"]
    spins = _drum_spin_momenta(sim, states, h)
    P, H = [], []
    for k in range(1, len(states) - 1):
        v = (cs[k + 1] - cs[k - 1]) / (2 * h)
        v_load = (loads[k + 1] - loads[k - 1]) / (2 * h)
        Rdot = (Rs[k + 1] - Rs[k - 1]) / (2 * h)
        W = np.einsum("bij,bkj->bik", Rdot, Rs[k])  # Rdot R^T = [w]x
        w = np.stack([W[:, 2, 1] - W[:, 1, 2], W[:, 0, 2] - W[:, 2, 0], W[:, 1, 0] - W[:, 0, 1]], axis=1) / 2
        r = cs[k] - foot
        P.append((mass[:, None] * v).sum(axis=0) + m_load * v_load)
        H.append((np.cross(r, mass[:, None] * v) + np.einsum("bij,bj->bi", Is[k], w)).sum(axis=0)
                 + np.cross(loads[k] - foot, m_load * v_load) + spins[k - 1])
    gravity_moment = [np.cross(c - foot, mass[:, None] * np.array([0.0, 0.0, -1.0])).sum(axis=0)
                      + np.cross(ld - foot, [0.0, 0.0, -m_load]) for c, ld in zip(cs, loads, strict=True)]
    return np.array(P), np.array(H), np.array(gravity_moment), float(mass.sum() + m_load)


def _drum_spin_momenta(sim: Simulator, states: list[tuple[float, np.ndarray]], h: float) -> list[np.ndarray]:
    """The hoist drum's angular momentum J (Omega . e) e at the inner states (its polar inertia J about its
    axis e; its mass is the king frame's), Omega from the drum's orientation R_king Rot(e, theta) by central
    differences like the elements' (the axis as in the trace formulas, ``dynamics_reference.DRUM_AXIS``)."""
    model = sim.model
    king = int(model.kernel.point_body[Point.DRUM])
    axis = np.array(DRUM_AXIS)
    orientations = []
    for t, y in states:
        sim.geometry(y, t)
        orientations.append(sim.data.R[king] @ rot4(axis, y[model.i_drum])[:3, :3])
    J = model.kernel.par[Par.DRUM_INERTIA]
    spins = []
    for k in range(1, len(states) - 1):
        W = (orientations[k + 1] - orientations[k - 1]) @ orientations[k].T / (2 * h)  # [Omega]x
        omega = np.array([W[2, 1] - W[1, 2], W[0, 2] - W[2, 0], W[1, 0] - W[0, 1]]) / 2
        e = orientations[k] @ axis  # the axis turns with the king frame only
        spins.append(J * (omega @ e) * e)
    return spins


MOMENTUM_STEPS = (4e-3, 2e-3, 1e-3)  # s between the sampled states; RK4 itself at 0.1 ms
MOMENTUM_SPAN = 2.0  # s of motion
# s compared from: the start's transient (the random sde rates ring the stiffest structural modes, which the
# luffing rope's lead stiffened; it dies out within ~50 ms) is followed by the 1-4 ms differences only to
# first order: residual 38 N at t = 0 falling to 2 N by 50 ms at h = 1 ms
MOMENTUM_SETTLE = 0.1
SLEW_SPEED = 0.05  # rad/s: centripetal and Coriolis terms in every element's momentum
HOOK_SPEED = 0.3  # m/s hoisting demand: the drum turns at 1 rad/s and accelerates


def _momentum_residual(h: float) -> tuple[float, float, float, float, np.ndarray, np.ndarray]:
    # hoisting on the torque drive from the nominal drum speed: the motor's characteristic is smooth there
    # (between its clips), the drum accelerates under motor and rope, and its spin (the slewing king frame
    # turns its axis) is part of the momentum
    spec = load_spec()
    model = compile_model(spec, "K1W1J1")
    sim = Simulator(model, load_start="hanging", base_motion="none", hoist_drive="torque", internal_step=1e-4)
    state = sim.get_state()
    y = state.y.copy()
    rng = np.random.default_rng(5)
    # a swing in both directions and random sde rates: every element accelerates; the rope stays taut
    # (a rope going slack is a kink in the wrench that no difference quotient follows)
    y[model.i_load] += 0.3
    y[model.i_load + 1] += 0.2
    y[model.nq : model.nq + model.n_struct] += 2e-3 * rng.standard_normal(model.n_struct)
    y[model.nq + model.i_slew] = SLEW_SPEED  # slewing at the demanded speed: the drive holds it, no ramp
    y[model.nq + model.i_drum] = spec.hoist_rope.reeving * HOOK_SPEED / spec.hoist.drum_radius  # nominal: motor at M_n
    sim.set_state(SimState(0.0, y, state.inputs, state.base_in))
    sim.set_inputs(slew_speed_cmd=SLEW_SPEED, hoist_speed_cmd=HOOK_SPEED)
    g = spec.environment.gravity
    n = int(round(MOMENTUM_SPAN / h))
    states, wrench = [(0.0, sim.y.copy())], []
    out = sim.outputs()
    wrench.append([out[f"base_{kind}_{axis}"] for kind in ("force", "torque") for axis in "xyz"])
    for i in range(1, n + 1):
        out = sim.advance(i * h)
        states.append((i * h, sim.y.copy()))
        wrench.append([out[f"base_{kind}_{axis}"] for kind in ("force", "torque") for axis in "xyz"])
    foot = sim.data.frames[0, 0, :3].copy()  # the pedestal foot: the base is still (base_motion none)
    P, H, gm, total = _momenta(sim, states, h, foot)
    # crane on base = weights - rate of momentum (the base is the only other body pushing on crane + load)
    force = total * np.array([0.0, 0.0, -g]) - (P[2:] - P[:-2]) / (2 * h)
    torque = g * gm[2:-2] - (H[2:] - H[:-2]) / (2 * h)
    t = np.array([s[0] for s in states])[2:-2]
    settled = t >= MOMENTUM_SETTLE
    model_w, force, torque, t = np.array(wrench)[2:-2][settled], force[settled], torque[settled], t[settled]
    dyn_f = np.abs(model_w[:, :3] - total * np.array([0.0, 0.0, -g])).max()  # the weight is static
    dyn_t = np.abs(model_w[:, 3:] - model_w[:, 3:].mean(axis=0)).max()
    res_f = float(np.abs(model_w[:, :3] - force).max())
    res_t = float(np.abs(model_w[:, 3:] - torque).max())
    return res_f, res_t, float(dyn_f), float(dyn_t), t, np.linalg.norm(model_w[:, :3] - force, axis=1)


def momentum_balance() -> CheckResult:
    """The base wrench against the rate of the whole crane's momentum (K1W1J1 in motion, slewing, 2 s)."""
    runs = {h: _momentum_residual(h) for h in MOMENTUM_STEPS}
    finest = MOMENTUM_STEPS[-1]
    res_f, res_t, dyn_f, dyn_t, _, _ = runs[finest]
    ratios_f = [runs[a][0] / runs[b][0] for a, b in itertools.pairwise(MOMENTUM_STEPS)]
    ratios_t = [runs[a][1] / runs[b][1] for a, b in itertools.pairwise(MOMENTUM_STEPS)]
    second_order = all(3.0 < r < 5.0 for r in ratios_f + ratios_t)
    ok = second_order and res_f < 1e-3 * dyn_f and res_t < 1e-3 * dyn_t
    rows = [(f"{h * 1e3:g}", f"{runs[h][0]:.3e}", f"{runs[h][0] / runs[h][2]:.2e}", f"{runs[h][1]:.3e}",
             f"{runs[h][1] / runs[h][3]:.2e}") for h in MOMENTUM_STEPS]
    return CheckResult(
        title="Momentum balance of the base wrench",
        checked="base force and moment about the pedestal foot (outputs base_force_*, base_torque_*) of K1W1J1 in "
                "motion (the load swinging in both directions, random sde rates, slewing at 0.05 rad/s, hoisting at "
                "0.3 m/s on the torque drive so the drum accelerates under motor and rope; fixed base; "
                "2 s, RK4 at 0.1 ms; compared from 0.1 s on, after the stiff frame mode the start rings has died out)",
        reference="Newton-Euler for crane + load as one system: wrench on the base = weights - d/dt(momentum), the "
                  "momenta from the elements' positions and orientations alone, differentiated by central "
                  "differences over h = 4, 2, 1 ms; the drum's spin J (Omega . e) e from its orientation "
                  "likewise (without it the moment residual stalls at 2.3e3 N m)",
        tolerance="the residual falls like h^2 (ratio 3 to 5 per halving: the central differences' order) and "
                  "is below 1e-3 of the wrench's dynamic part at h = 1 ms",
        measured=f"residual at 1 ms: force {res_f:.2e} N ({res_f / dyn_f:.1e} of the dynamic part), moment "
                 f"{res_t:.2e} N m ({res_t / dyn_t:.1e}); ratios per halving force "
                 f"{', '.join(f'{r:.2f}' for r in ratios_f)}, moment {', '.join(f'{r:.2f}' for r in ratios_t)}",
        passed=bool(ok),
        values={"force": res_f, "torque": res_t, "dynamic_force": dyn_f, "dynamic_torque": dyn_t,
                "ratio_force": min(ratios_f), "ratio_torque": min(ratios_t), "second_order": float(second_order)},
        details=table(("h (ms)", "force residual (N)", "of the dynamic part", "moment residual (N m)",
                       "of the dynamic part"), rows),
        figures=(Figure("convergence", "Base wrench against the momentum rate", "difference step h (s)",
                        "largest residual",
                        (Series("force (N)", np.array(MOMENTUM_STEPS), np.array([runs[h][0] for h in MOMENTUM_STEPS])),
                         Series("moment (N m)", np.array(MOMENTUM_STEPS),
                                np.array([runs[h][1] for h in MOMENTUM_STEPS])),
                         Series("slope 2", np.array(MOMENTUM_STEPS),
                                res_f * (np.array(MOMENTUM_STEPS) / finest) ** 2, style="--")),
                        logx=True, logy=True),),
    )
