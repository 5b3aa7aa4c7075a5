"""A pedestal-only cantilever against Euler-Bernoulli beam theory (the checks of `crane-sim verify`:
crane_model/verification/beam.py; these tests assert their verdicts and numbers)."""

import crane_model as cm
from crane_model.verification import result
from crane_model.verification.beam import _cantilever as _cantilever_of
from crane_model.verification.beam import _first_bending_frequency  # noqa: F401  (for beam tests of other parts)

# gravity nearly off: beam theory has no self-weight (P-delta) term
SPEC = cm.load_spec(overrides={"environment": {"gravity": 1e-9}})


def _cantilever(n):
    return _cantilever_of(SPEC, n)


def test_first_bending_frequency_converges_to_euler_bernoulli():
    check = result("pedestal_bending_frequency")
    assert check.passed, check.failure()
    errors = {n: check.values[f"error_{n}"] for n in (2, 5, 10)}
    assert abs(errors[10]) < 0.01
    assert abs(errors[10]) < abs(errors[5]) < abs(errors[2])  # converges


def test_tip_rotation_under_an_end_moment():
    """Static tip rotation under an end moment M about x: M L / (E I)."""
    check = result("pedestal_tip_rotation")
    assert check.passed, check.failure()
    assert abs(check.values["tilt"] / check.values["exact"] - 1) <= 1e-4
