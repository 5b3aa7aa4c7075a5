"""The fast equations of motion against the paper's trace formulas (second formulation), and the base
wrench against the weights and the momentum balance: the checks of `crane-sim verify`
(crane_model/apps/verification/formulations.py), whose verdicts and numbers these tests assert."""

from dataclasses import replace

import numpy as np
import pytest

import crane_model as cm
from crane_model.api.dynamics_reference import euler_transform, reference_mass_and_rhs
from crane_model.apps.verification import result
from crane_model.apps.verification.formulations import (  # noqa: F401  (the helpers, for tests of other parts)
    FORMULATION_CASES,
    _random_case,
    _read_only,
    _with_base_harmonics,
)
from crane_model.kernels import dynamics as D
from crane_model.kernels import stepping as S
from crane_model.kernels.kinematics import harmonic_motion
from crane_model.kernels.layout import BaseMotion, Drive, Par, Scal, Sim


def test_fast_equals_reference_on_random_states():
    """K0W0J0, K1W1J1, K2W3J2, K3W3J3 (3 random states each, the hoist motor on and off) and the
    equivalent pedestal K0W1J1: A and F agree to 1e-9 relative, and 1e-9 of the largest entry."""
    assert FORMULATION_CASES == ("K0W0J0", "K1W1J1", "K2W3J2", "K3W3J3")
    check = result("fast_equals_reference")
    assert check.passed, check.failure()
    assert check.values["worst"] <= 1.0  # the worst |fast - ref| / (1e-9 |ref| + 1e-9 max|ref|)


def _agree(case, data, t, y):
    """The fast A and F against the trace formulas' at (t, y) with the drive values ``data.drv``;
    both in eq. (32)'s units, so 1e-9 of the largest entry is round-off of sums of that size."""
    ns = case.n_struct
    D.mass_and_rhs(case.kernel, data, t, y)
    A_ref, F_ref = reference_mass_and_rhs(case, data, t, y)
    np.testing.assert_allclose(data.A[:ns, :ns], A_ref, rtol=1e-9, atol=1e-9 * np.abs(A_ref).max())
    np.testing.assert_allclose(data.F, F_ref, rtol=1e-9, atol=1e-9 * np.abs(F_ref).max())
    return data.F.copy()


def _contact_case(model, rng, base_input):
    """A load pressed into a moving deck (both frames turning in all six dofs), with its drum braking
    (torque drive, no demand, the drum still turning) and the base either given from outside
    (base_motion = input: positions, rates and accelerations held from a reference time) or moving
    harmonically."""
    deck = np.array([[i, 0.3 if i < 3 else 0.03, 0.5 + 0.2 * i, 0.3 * i] for i in range(6)])
    case = _with_base_harmonics(model, np.array([[i, 0.3 if i < 3 else 0.03, 0.3 + 0.25 * i, 0.1 * i]
                                                 for i in range(6)]))
    case = replace(case, kernel=case.kernel._replace(deck_harmonics=_read_only(deck)))
    sim = cm.Simulator(case, load_start="deck", base_motion="none", hoist_drive="torque", internal_step=0.0)
    data = sim.data
    t = rng.uniform(0, 40)
    if base_input:
        data.sim[Sim.BASE_MODE] = BaseMotion.INPUT
        data.base_in[0] = t - rng.uniform(0.0, 0.01)  # the inputs' reference time: a step ago at most
        data.base_in[1:] = rng.uniform(-1, 1, 18) * np.repeat([[0.3] * 3 + [0.03] * 3], 3, axis=0).ravel()
    else:
        data.sim[Sim.BASE_MODE] = BaseMotion.HARMONIC
    y = sim.y
    ns, nq = case.n_struct, case.nq
    y[:ns] += 5e-3 * rng.standard_normal(ns)
    y[nq:] += 0.2 * rng.standard_normal(nq)
    y[case.i_slew] = rng.uniform(-3, 3)
    y[nq + case.i_drum] = rng.choice([-1.0, 1.0]) * rng.uniform(1.0, 3.0)  # turning: the brake slows it
    # the load 5 cm into the deck where the deck is at t, sliding over it
    eta = np.zeros((3, 6))
    harmonic_motion(deck, t, eta)
    T_deck = euler_transform(*eta)[0]
    origin = T_deck[:3, 3] + [data.sim[Sim.DECK_X], data.sim[Sim.DECK_Y], case.kernel.par[Par.DECK_HEIGHT]]
    y[case.i_load : case.i_load + 3] = origin + T_deck[:3, :3] @ np.array([*rng.uniform(-1, 1, 2), -0.05])
    # no demands: the hoist's holding brake is applied; the drive logic sets the drive values (as the
    # outputs do, for a step as long as the last one)
    data.inputs[:] = 0.0
    data.y[:] = y
    S.outputs(case.kernel, data, t, np.zeros(len(cm.OUTPUTS)))
    return case, data, y, t


@pytest.mark.parametrize("name", ["K1W1J1", "K2W3J2"])
@pytest.mark.parametrize("base_input", [True, False])
def test_fast_equals_reference_with_deck_contact_brake_and_base_input(name, base_input):
    """What the random states above do not reach: deck contact on a moving deck, the hoist brake and
    base_motion = input."""
    model = cm.compile_model(cm.load_spec(), name)
    rng = np.random.default_rng(abs(hash((name, base_input))) % 2**32)
    case, data, y, t = _contact_case(model, rng, base_input)
    F = _agree(case, data, t, y)
    assert data.scal[Scal.PENETRATION] > 0.0 and data.scal[Scal.DECK_FORCE] > 0.0  # in contact
    assert data.drv[Drive.DRUM_DYNAMIC] > 0.0  # the brake drives the drum, not a prescribed motion
    braked = data.drv.copy()
    data.drv[:] = 0.0
    D.mass_and_rhs(case.kernel, data, t, y)
    assert F[case.i_drum] != data.F[case.i_drum]  # the brake's torque is in F
    data.drv[:] = braked
    # the deck's and the base's motion are in F: the same state on still frames gives another F
    still = replace(case, kernel=case.kernel._replace(deck_harmonics=_read_only(np.zeros((0, 4)))))
    data.sim[Sim.BASE_MODE] = BaseMotion.NONE
    D.mass_and_rhs(still.kernel, data, t, y)
    assert np.abs(data.F[: case.n_struct] - F[: case.n_struct]).max() > 1e-6 * np.abs(F).max()
    assert np.abs(data.F[case.i_load : case.i_load + 3] - F[case.i_load : case.i_load + 3]).max() > 1.0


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
    check = result("static_base_wrench")
    assert check.passed, check.failure()
    v = check.values
    assert abs(v["error"]) <= 1e-9
    assert v["horizontal"] < 1e-6
    # the overturning moment about y equals the weights' moments about the foot
    assert v["torque_y"] > 0.0
    assert abs(v["eta"] - 1.0) <= 1e-9


def test_base_wrench_closes_the_momentum_balance_like_h_squared():
    """Free motion of K1W1J1: the base wrench against weights - d/dt(momentum of elements and load), the
    momenta from positions and orientations by central differences; the residual falls like h^2."""
    check = result("momentum_balance")
    assert check.passed, check.failure()
    v = check.values
    assert 3.0 < v["ratio_force"] and 3.0 < v["ratio_torque"]
    assert v["force"] < 1e-3 * v["dynamic_force"] and v["torque"] < 1e-3 * v["dynamic_torque"]
