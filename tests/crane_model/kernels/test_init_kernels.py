"""The compiled set-up (crane_model/kernels/init_kernels.py, what the native FMU runs) against the Python one."""

from __future__ import annotations

import numpy as np
import pytest

import crane_model as cm
from crane_model.api.build import model_for
from crane_model.api.integrators import rk4_stability_limit
from crane_model.api.simulate import check_parameters, linearization
from crane_model.kernels import dynamics as D
from crane_model.kernels import init_kernels as IK

CASES = [
    ("K1W1J1", "rfem", {}),
    ("K3W3J3", "rfem", {"load_start": "hanging", "hanging_rope_length": 25.0}),
    ("K1W1J1", "equivalent", {"internal_step": 0.0, "initial_slew_angle": 0.7}),
    ("K0W0J0", "rfem", {"base_motion": "none", "hoist_drive": "kinematic", "load_mass": 30000.0}),
]


def compiled_setup(model, params, start_time=0.0):
    data = D.make_data(model.kernel)
    n = 2 * model.nq
    info = np.zeros(IK.N_INFO)
    status = IK.setup_simulation(model.kernel, data, IK.setup_vector(check_parameters(params, model), start_time),
                                 np.zeros((n, n)), np.zeros(IK.work_size(model.nq, model.n_struct)), info)
    return status, data, info


@pytest.mark.parametrize(("disc", "pedestal", "params"), CASES)
def test_the_compiled_setup_gives_the_simulators_state(disc, pedestal, params):
    model = model_for(cm.load_spec(), disc, pedestal)
    sim = cm.Simulator(model, start_time=1.5, **params)
    status, data, info = compiled_setup(model, params, 1.5)
    assert status == IK.InitStatus.OK
    # the same Newton iterations from the same start; the linear solves round differently (Gaussian
    # elimination against LAPACK's blocked LU): the state agrees to 1e-9 of its scale (measured 1e-14)
    assert np.allclose(data.y, sim.data.y, rtol=0, atol=1e-9 * max(1.0, np.max(np.abs(sim.data.y))))
    finite = np.isfinite(sim.data.sim)
    assert np.allclose(data.sim[finite], sim.data.sim[finite], rtol=1e-12, atol=1e-12)
    assert info[IK.Info.ITERATIONS] == sim.statics.iterations
    # the stability limit from the QR eigenvalues against numpy's (LAPACK dgeev), to 1e-8 relative:
    # the eigenvalues of the balanced matrix agree to rounding of its norm
    assert info[IK.Info.STABLE_STEP] == pytest.approx(sim.stable_step, rel=1e-8)
    assert info[IK.Info.INTERNAL_STEP] == pytest.approx(sim.internal_step, rel=1e-8)


def test_the_qr_eigenvalues_are_numpys():
    model = model_for(cm.load_spec(), "K3W3J3")
    sim = cm.Simulator(model)
    jac = linearization(model, sim.data, sim.t, sim.data.y.copy())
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
    assert IK.rk4_stability_limit(wr, wi, 1e-6) == pytest.approx(rk4_stability_limit(reference), rel=1e-8)


@pytest.mark.parametrize(("params", "status"), [
    ({"initial_boom_angle": 1.44}, IK.InitStatus.BOOM_ANGLE),
    ({"load_mass": 20000.0}, None),
    ({"load_start": "hanging", "hanging_rope_length": 199.0}, IK.InitStatus.HOOK_IN_DECK),
    ({"internal_step": 0.05}, IK.InitStatus.STEP_TOO_LARGE),
])
def test_the_compiled_setup_refuses_what_the_simulator_refuses(params, status):
    model = model_for(cm.load_spec(), "K1W1J1")
    got, _, _ = compiled_setup(model, params)
    try:
        cm.Simulator(model, **params)
    except cm.CraneError:
        assert got == status and got != IK.InitStatus.OK
    else:
        assert got == IK.InitStatus.OK and status is None
