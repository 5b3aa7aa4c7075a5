"""Energy balance: conserved without damping, never increasing with it (the checks of `crane-sim
verify`: crane_model/verification/energy.py; these tests assert their verdicts and numbers)."""

from crane_model.verification import result
from crane_model.verification.energy import UNDAMPED, _disturbed  # noqa: F401  (for energy tests of other parts)


def test_energy_conserved_without_damping():
    check = result("energy_conserved_without_damping")
    assert check.passed, check.failure()
    v = check.values
    assert v["drift"] < 1e-6 * abs(v["total"])
    # stricter: against the energy of the disturbance itself
    assert v["disturbance"] > 1e3
    assert v["drift"] < 1e-3 * v["disturbance"]


def test_energy_never_increases_with_damping():
    check = result("energy_never_increases_with_damping")
    assert check.passed, check.failure()
    v = check.values
    assert v["rise"] <= 1e-9 * abs(v["total"])
    assert v["lost"] > 0
