"""Hoist and luffing ropes, the load and the deck against hand-derived results (the checks of
`crane-sim verify`: crane_model/verification/ropes.py; these tests assert their verdicts and numbers)."""

from crane_model.verification import result
from crane_model.verification.ropes import (  # noqa: F401  (the helpers, for rope tests of other parts)
    _hanging,
    _modes,
    _two_dof_lower_frequency,
    _vertical_frequency,
)

G = 9.81


def test_vertical_frequency_with_a_very_stiff_luffing_rope():
    check = result("hoist_spring_mass")
    assert check.passed, check.failure()
    v = check.values
    assert abs(v["linearised"] / v["expected"] - 1) <= 0.02
    # and in the time domain: released from a 1 cm stretch, zero crossings of z - z_eq
    assert abs(v["free_vibration"] / v["expected"] - 1) <= 0.02


def test_vertical_frequency_with_the_reference_luffing_rope_matches_two_dof_model():
    check = result("hoist_two_dof")
    assert check.passed, check.failure()
    v = check.values
    assert abs(v["measured"] / v["expected"] - 1) <= 0.03
    # the coupling matters: the stiff-luff formula alone would be off by more than the tolerance
    assert abs(v["spring_mass"] / v["expected"] - 1) > 0.03


def test_small_swing_pendulum_period():
    check = result("pendulum_period")
    assert check.passed, check.failure()
    assert abs(check.values["period"] / check.values["expected"] - 1) <= 0.02


def test_slack_rope_carries_exactly_zero_force():
    check = result("slack_rope")
    assert check.passed, check.failure()
    v = check.values
    # the drum takes in the 0.75 m of slack (the unstretched length falls) before any force appears
    assert v["taut_from"] > 0 and v["zero_before"] == 1.0
    assert abs(v["taken_in"] - 0.75) <= 0.02
    assert v["on_deck"] == 1.0


def test_load_stays_on_deck_until_the_hook_force_exceeds_its_weight():
    """A slow kinematic pull: the deck carries the load until the rope takes its whole weight."""
    check = result("lift_off_at_weight")
    assert check.passed, check.failure()
    v = check.values
    assert v["once"] == 1.0
    assert v["before"] < 1e4 * G <= v["at"] * (1 + 1e-3)
