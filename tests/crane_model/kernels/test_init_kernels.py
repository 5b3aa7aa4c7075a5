"""The compiled set-up (crane_model/kernels/init_kernels.py: the Simulator's and the native FMU's, the only
one) against independent routines: scipy's root finder (MINPACK's hybrid method) on the same static
balance, numpy's eigenvalues (LAPACK's dgeev) of the same linearisation, and the message table."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import optimize

import crane_model as cm
from crane_model.api.build import model_for
from crane_model.api.setup_messages import CONTEXT_FIELDS, SETUP_MESSAGES, fields, shortest
from crane_model.kernels import init_kernels as IK
from crane_model.kernels.layout import Coord, Sim
from crane_model.signals import PARAMETER_NAMES

CASES = [
    ("K1W1J1", "rfem", {}),
    ("K3W3J3", "rfem", {"load_start": "hanging", "hanging_rope_length": 25.0}),
    ("K1W1J1", "equivalent", {"internal_step": 0.0, "initial_slew_angle": 0.7}),
    ("K0W0J0", "rfem", {"base_motion": "none", "hoist_drive": "kinematic", "load_mass": 30000.0}),
]


def balance(model, sim, start_time):
    """The static balance's residual as a function of its unknowns x (structure, load, rope rest
    lengths), the kernel's own residual on a copy of the simulator's data, and the solution found."""
    data = sim.make_data()
    ns, nq = model.n_struct, model.nq
    il = ns + Coord.LOAD_X
    p = sim.params
    hanging = p["load_start"] == "hanging"
    y = sim.data.y.copy()
    ydot = np.zeros(2 * nq)
    small = np.zeros(9)

    def residual(x):
        r = np.zeros(ns + 5)
        IK.static_residual(model.kernel, data, start_time, np.ascontiguousarray(x), r, y, ydot, small, hanging,
                           p["initial_boom_angle"], p["rope_slack"], p["hanging_rope_length"])
        return r

    solution = np.concatenate([sim.data.y[:ns], sim.data.y[il : il + 3],
                               [sim.data.sim[Sim.HOIST_L0], sim.data.sim[Sim.LUFF_L0]]])
    return residual, solution


@pytest.mark.parametrize(("disc", "pedestal", "params"), CASES)
def test_the_static_state_is_the_root_scipy_finds(disc, pedestal, params):
    model = model_for(cm.load_spec(), disc, pedestal)
    sim = cm.Simulator(model, start_time=1.5, **params)
    residual, solution = balance(model, sim, 1.5)
    assert np.max(np.abs(residual(solution))) < IK.RESIDUAL_TOLERANCE
    # MINPACK's hybrid method from a start 1e-6 off (relative) finds the same root: the state agrees to
    # 1e-9 of its scale (measured 1e-16 to 2e-11).  Further off the deck starts leave its trust region:
    # the deck's stiff contact spring and the slack rope make the balance non-smooth (1e-4 failed them)
    start = solution * (1 + 1e-6) + 1e-6
    found = optimize.root(residual, start, method="hybr", options={"xtol": 1e-13, "factor": 0.1})
    assert found.success, found.message
    scale = np.maximum(1.0, np.abs(solution))
    assert np.max(np.abs(found.x - solution) / scale) < 1e-9
    assert 1 <= sim.statics.iterations <= IK.MAX_ITERATIONS


def test_the_qr_eigenvalues_are_numpys():
    model = model_for(cm.load_spec(), "K3W3J3")
    sim = cm.Simulator(model)
    jac = sim.linearize()
    reference = np.linalg.eigvals(jac)
    a = jac.copy()
    scale, wr, wi = np.zeros(len(a)), np.zeros(len(a)), np.zeros(len(a))
    IK.balance(a, scale)
    IK.hessenberg(a)
    assert IK.hessenberg_eigenvalues(a, wr, wi)
    ours = wr + 1j * wi
    # every eigenvalue matched to 1e-7 of the spectral radius (the conditioning of the rigid-body
    # drift modes near 0 bounds the absolute accuracy, not the relative one)
    radius = np.max(np.abs(reference))
    for lam in reference:
        assert np.min(np.abs(ours - lam)) < 1e-7 * radius
    # the simulator's stable step is RK4's limit over numpy's eigenvalues to 1e-8
    limit = IK.rk4_stability_limit(reference.real.copy(), reference.imag.copy(), 1e-6)
    assert sim.stable_step == pytest.approx(limit, rel=1e-8)


@pytest.mark.parametrize(("params", "status", "words"), [
    ({"initial_boom_angle": 1.44}, IK.InitStatus.BOOM_ANGLE,
     "`initial_boom_angle`: beyond the luffing end stops, got 1.44; expected from "),
    ({"load_start": "hanging", "hanging_rope_length": 199.0}, IK.InitStatus.HOOK_IN_DECK,
     "`hanging_rope_length`: the hook would hang in the supply-vessel deck, got 199; expected less than "),
    ({"internal_step": 0.05}, IK.InitStatus.STEP_TOO_LARGE,
     "`internal_step`: too large for RK4 stability of K1W1J1, got 0.05; expected at most "),
    ({"internal_step": 1e-9}, IK.InitStatus.STEP_TOO_SMALL, "`internal_step`: too small, got 1e-09; expected 0"),
])
def test_a_refused_set_up_says_its_status_in_the_tables_words(params, status, words):
    model = model_for(cm.load_spec(), "K1W1J1")
    error = SETUP_MESSAGES[status].error
    with pytest.raises(error) as refused:
        cm.Simulator(model, **params)
    assert str(refused.value).startswith(words)
    assert "{" not in str(refused.value)


def test_every_status_but_ok_has_words_the_c_layer_can_fill():
    assert set(SETUP_MESSAGES) == set(IK.InitStatus) - {IK.InitStatus.OK}
    known = {*IK.Info.__members__, *PARAMETER_NAMES, *CONTEXT_FIELDS}
    for status, message in SETUP_MESSAGES.items():
        for name, form in fields(message.template):
            assert name in known, (status, name)
            assert form in ("", "g", ".3g", ".4g"), (status, form)
            assert form or name not in IK.Info.__members__, (status, name)  # a figure always has its format


@pytest.mark.parametrize(("value", "text"), [
    (10000.0, "10000"), (1e-9, "1e-09"), (0.5236, "0.5236"), (0.1 + 0.2, "0.30000000000000004"), (25.0, "25"),
    (-2.5e-300, "-2.5e-300"),
])
def test_a_value_given_is_said_as_its_shortest_text(value, text):
    assert shortest(value) == text
    assert float(shortest(value)) == value
