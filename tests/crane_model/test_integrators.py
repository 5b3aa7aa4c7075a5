"""RK4: order of convergence (the check of `crane-sim verify`, crane_model/apps/verification/energy.py),
stability limit, and the step check."""

import math

import numpy as np
import pytest

import crane_model as cm
from crane_model.api.integrators import RK4, rk_step
from crane_model.apps.verification import result
from crane_model.kernels.init_kernels import rk4_stability_limit as kernel_limit


def rk4_stability_limit(eigenvalues):
    eigenvalues = np.asarray(eigenvalues, dtype=complex)
    return kernel_limit(eigenvalues.real.copy(), eigenvalues.imag.copy(), 1e-6)


def test_rk4_error_falls_sixteen_fold_when_the_step_is_halved():
    check = result("rk4_order")
    assert check.passed, check.failure()
    e1, e2 = check.values["error_0.002"], check.values["error_0.001"]
    assert 12.0 < e1 / e2 < 20.0


def test_stability_limit_of_a_known_eigenvalue():
    # real axis: |1 - z + z^2/2 - z^3/6 + z^4/24| = 1 at z = -2.7853
    assert rk4_stability_limit(np.array([-1.0])) == pytest.approx(2.7853, rel=1e-4)
    # imaginary axis: the limit is 2 sqrt(2)
    assert rk4_stability_limit(np.array([10j, -10j])) == pytest.approx(2 * math.sqrt(2) / 10, rel=1e-6)
    assert rk4_stability_limit(np.array([0.0, 1e-9])) == math.inf


def test_generic_rk_step_matches_the_exponential():
    y = rk_step(lambda t, y: -y, 0.0, np.array([1.0]), 0.1, RK4)
    assert y[0] == pytest.approx(1 - 0.1 + 0.01 / 2 - 0.001 / 6 + 0.0001 / 24, rel=1e-15)


def test_reference_estimate_of_the_stable_step():
    """reference-crane.md estimates RK4 stable up to about 2.4 ms at K3W3J3."""
    model = cm.compile_model(cm.load_spec(), "K3W3J3")
    sim = cm.Simulator(model, load_start="deck", internal_step=0.0)
    assert sim.stable_step == pytest.approx(2.4e-3, rel=0.1)
    assert sim.internal_step == pytest.approx(0.8 * sim.stable_step)


def test_too_large_a_step_is_refused_naming_the_largest_stable_step():
    model = cm.compile_model(cm.load_spec(), "K5W5J5")
    with pytest.raises(cm.InputError) as err:
        cm.Simulator(model, internal_step=0.005)
    msg = str(err.value)
    assert "`internal_step`" in msg and "got 0.005" in msg and "expected at most 0.000" in msg
