"""Energy balance: conserved without damping, never increasing with it (the checks of `crane-sim
verify`: crane_model/apps/verification/energy.py; these tests assert their verdicts and numbers)."""


from crane_model.apps.verification import result
from crane_model.apps.verification.energy import UNDAMPED, _disturbed  # noqa: F401  (for energy tests of other parts)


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



def test_equivalent_pedestal_energy_is_conserved_like_rk4():
    """Issue 14: the equivalent pedestal is a Lagrangian system (V = integral of M dphi, l(1,0)(phi) in
    the kinematics, mass and inertia following l(1,0)): without damping its energy drifts only by RK4's
    error, which falls like h^4 (halving the step: 16; > 10 leaves room for the higher-order terms at
    these steps, while a modelling inconsistency would not fall at all and a C2-only law falls like h^3,
    ratio 8; measured 30) and is below 1e-6 of the disturbance at the default step (measured 6e-9 of
    12 kJ).  Below Table 1's first row the law is much stiffer and more curved (it must reach row 1's
    secant 7.48e9 from EI/H): a swing through there needs a smaller step for the same accuracy."""
    check = result("equivalent_pedestal_energy")
    assert check.passed, check.failure()
    v = check.values
    assert v["same_disturbance"] == v["disturbance"] and v["disturbance"] > 1e4  # J
    assert v["knots"] >= 4  # the swing passes knots
    assert v["coarse"] / v["fine"] > 10.0
    assert v["fine"] < 1e-6 * v["disturbance"]
