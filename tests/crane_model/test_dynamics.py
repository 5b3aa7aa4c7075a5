"""The fast equations of motion against the paper's trace formulas (second formulation), and the base
wrench against the weights and the momentum balance: the checks of `crane-sim verify`
(crane_model/verification/formulations.py), whose verdicts and numbers these tests assert."""

from crane_model.verification import result
from crane_model.verification.formulations import (  # noqa: F401  (the helpers, for tests of other parts)
    FORMULATION_CASES,
    _random_case,
    _with_base_harmonics,
)


def test_fast_equals_reference_on_random_states():
    """K0W0J0, K1W1J1, K2W3J2, K3W3J3 (3 random states each, the hoist motor on and off) and the
    equivalent pedestal K0W1J1: A and F agree to 1e-9 relative, and 1e-9 of the largest entry."""
    assert FORMULATION_CASES == ("K0W0J0", "K1W1J1", "K2W3J2", "K3W3J3")
    check = result("fast_equals_reference")
    assert check.passed, check.failure()
    assert check.values["worst"] <= 1.0  # the worst |fast - ref| / (1e-9 |ref| + 1e-9 max|ref|)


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
