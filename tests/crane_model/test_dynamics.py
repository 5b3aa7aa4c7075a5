"""The fast equations of motion against the paper's trace formulas (second formulation)."""

from dataclasses import replace

import numpy as np
import pytest

import crane_model as cm
from crane_model import dynamics as D
from crane_model.dynamics_reference import reference_mass_and_rhs
from crane_model.layout import BaseMotion, Drive, Sim


def _with_base_harmonics(model, harmonics):
    """The model with ``harmonics`` as its base_motion = harmonic table (the spec's, replaced)."""
    k = model.kernel
    start = k.base_harmonic_start
    first, last = start[BaseMotion.HARMONIC], start[BaseMotion.HARMONIC + 1]
    table = np.concatenate([k.base_harmonics[:first], harmonics, k.base_harmonics[last:]])
    bounds = start.copy()
    bounds[BaseMotion.HARMONIC + 1 :] += len(harmonics) - (last - first)
    return replace(model, kernel=k._replace(base_harmonics=table, base_harmonic_start=bounds))


def _random_case(model, rng, motor_on):
    # a general 6-DOF base motion and a slewing king frame exercise every term of eq. (9)
    harmonics = np.array([[i, 0.4 if i < 3 else 0.04, 0.4 + 0.3 * i, 0.2 * i] for i in range(6)])
    model = _with_base_harmonics(model, harmonics)
    sim = cm.Simulator(model, load_start="hanging", base_motion="none", hoist_drive="torque", internal_step=0.0)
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


@pytest.mark.parametrize("name", ["K0W0J0", "K1W1J1", "K2W3J2", "K3W3J3"])
def test_fast_equals_reference_on_random_states(name):
    spec = cm.load_spec()
    model = cm.compile_model(spec, name)
    rng = np.random.default_rng(abs(hash(name)) % 2**32)
    ns = model.n_struct
    for trial in range(3):
        case, sim, y, t = _random_case(model, rng, motor_on=trial % 2 == 0)
        data = sim.data
        D.mass_and_rhs(case.kernel, data, t, y)
        A_ref, F_ref = reference_mass_and_rhs(case, data, t, y)
        np.testing.assert_allclose(data.A[:ns, :ns], A_ref, rtol=1e-9, atol=1e-9 * np.abs(A_ref).max())
        np.testing.assert_allclose(data.F, F_ref, rtol=1e-9, atol=1e-9 * np.abs(F_ref).max())


@pytest.mark.parametrize("trial", range(3))
def test_equivalent_pedestal_fast_equals_reference(trial):
    """Section 4 with l(1,0)(phi): random bending angles across the law's range (below row 1, between
    rows, beyond the last), random rates, base motion and slew, so the slide of the joint, the king
    frame's seat, the varying masses and their velocity terms all act."""
    model = cm.compile_model(cm.load_spec(), "K0W1J1", pedestal_model="equivalent")
    rng = np.random.default_rng(7 + trial)
    case, sim, y, t = _random_case(model, rng, motor_on=trial == 1)
    phi = (1.5e-4, 2.0e-3, 1.2e-2)[trial]  # rad: below row 1, inside Table 1, beyond its last row
    direction = rng.uniform(0, 2 * np.pi)
    y[0], y[1] = phi * np.cos(direction), phi * np.sin(direction)
    y[model.nq : model.nq + 2] = 0.05 * rng.standard_normal(2)  # bending rates: l(1,0) moving
    data = sim.data
    D.mass_and_rhs(case.kernel, data, t, y)
    A_ref, F_ref = reference_mass_and_rhs(case, data, t, y)
    ns = model.n_struct
    # the same equations by two formulations: round-off, 1e-9 as for the classical division; below
    # row 1 l(1,0) is a degree-9 polynomial whose terms nearly cancel (it dips from 21.3 m to 15 m and
    # back within 0.27 mrad), so the law inlined into the kernel and the law called from Python (the
    # same function, rounded differently under fastmath) differ by ~3e-9 in dl/dphi: 1e-8 there
    tol = 1e-8 if trial == 0 else 1e-9
    np.testing.assert_allclose(data.A[:ns, :ns], A_ref, rtol=tol, atol=tol * np.abs(A_ref).max())
    np.testing.assert_allclose(data.F, F_ref, rtol=tol, atol=tol * np.abs(F_ref).max())


def test_static_base_wrench_is_the_total_weight():
    """Hanging load at rest: the crane presses on its base with its whole weight plus the load's."""
    spec = cm.load_spec()
    model = cm.compile_model(spec, "K2W2J2")
    sim = cm.Simulator(model, load_start="hanging", base_motion="none", hoist_drive="kinematic")
    out = sim.outputs()
    total = sum(b.mass for b in model.bodies) + sim.params["load_mass"]
    assert out["base_force_z"] == pytest.approx(-total * spec.environment.gravity, rel=1e-9)
    assert abs(out["base_force_x"]) < 1e-6 * total and abs(out["base_force_y"]) < 1e-6 * total
    # the overturning moment about y equals the weights' moments about the foot
    assert out["base_torque_y"] > 0.0
    assert out["dynamic_coefficient"] == pytest.approx(1.0, abs=1e-9)
