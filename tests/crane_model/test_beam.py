"""Each component alone as a cantilever (pedestal K, frame W, boom J) against Euler-Bernoulli
bending and St Venant torsion: tip deflection under a tip force, tip rotation under an end moment,
first frequencies, the division converging as the number of sdes grows.

The computations are `crane-sim verify`'s checks (crane_model/apps/verification/beam.py: beam_frequencies,
beam_tip_deflection, beam_tip_rotation); these tests assert their verdicts and, number by number,
the same thresholds (``result(name)`` runs each check once per process)."""

import pytest

import crane_model as cm
from crane_model.apps.verification import result
from crane_model.apps.verification.beam import DIVISIONS, ROTATION_DIVISION, beams, exact_frequencies

SPEC = cm.load_spec(overrides={"environment": {"gravity": 1e-9}})
STRUCTURES = ["pedestal", "frame", "boom"]


def _check(name):
    check = result(name)
    assert check.passed, check.failure()
    return check


def test_the_beams_are_the_components_families():
    """Bending in every plane the component bends in (the frame: the boom plane only, eq. 21) and
    torsion (the pedestal about z, the boom about x; the frame's is not modelled)."""
    assert {s: sorted(exact_frequencies(s)) for s in STRUCTURES} == {
        "pedestal": ["x", "y", "z"], "frame": ["y"], "boom": ["x", "y", "z"]}


@pytest.mark.parametrize("structure", STRUCTURES)
def test_first_frequencies_converge_to_beam_theory(structure):
    """Bending in every plane the component bends in and torsion. The elements carry their rotary
    inertia m r_g^2, which beam theory leaves out: it lowers f1 by about (beta_1 r_g / L)^2 / 2 ...
    0.26 % for the frame (r_g / L = 1/30), less for the others, so 1 % at n = 10 is the division's
    error plus that. The families decouple in the mass matrix at the straight rest state."""
    check = _check("beam_frequencies")
    assert check.values["coupling"] < 1e-12  # decoupled
    assert DIVISIONS == (2, 5, 10)
    for family in exact_frequencies(structure):
        e = [abs(check.values[f"{structure}_{family}_error_{n}"]) for n in DIVISIONS]
        assert e[2] < 0.01, (family, e)
        assert e[2] < e[1] < e[0], (family, e)  # converges


@pytest.mark.parametrize("structure", STRUCTURES)
def test_tip_deflection_under_a_tip_force(structure):
    """Euler-Bernoulli: P L^3 / (3 E I). The classical division's springs (EI n / L at the middle of
    each of n segments) give P L^3 / (3 E I) (1 - 1 / (4 n^2)) exactly in the linear limit (the
    sum of (k + 1/2)^2 over k < n is n^3 / 3 - n / 12): -6.25 %, -1 %, -0.25 % for n = 2, 5, 10.
    The load turns the tip by 1e-4 rad, so geometric nonlinearity stays below 1e-7 relative."""
    check = _check("beam_tip_deflection")
    for axis in beams()[structure].bending:
        ratios = [check.values[f"{structure}_{axis}_ratio_{n}"] for n in DIVISIONS]
        for n, ratio in zip(DIVISIONS, ratios, strict=True):
            assert ratio == pytest.approx(1 - 1 / (4 * n * n), abs=1e-6), (axis, n)
        errors = [ratio - 1 for ratio in ratios]
        assert abs(errors[2]) < abs(errors[1]) < abs(errors[0])  # converges to beam theory


@pytest.mark.parametrize("structure", STRUCTURES)
def test_tip_rotation_under_an_end_moment(structure):
    """Bending M L / (E I) and St Venant torsion T L / (G J): the division's springs are in series, so
    the rotation is exact for every n; 1e-4 rad keeps the rotations' non-commutativity (~1e-8) out."""
    check = _check("beam_tip_rotation")
    assert ROTATION_DIVISION == 5
    beam = beams()[structure]
    for axis, rigidity in beam.rigidities().items():
        exact = 1e-4 * rigidity / beam.length * beam.length / rigidity
        assert check.values[f"{structure}_{axis}_exact"] == pytest.approx(exact, rel=1e-12)
        assert check.values[f"{structure}_{axis}_rotation"] == pytest.approx(exact, rel=1e-6), axis
        assert check.values[f"{structure}_{axis}_coupling"] < 1e-9  # no coupling into the other axes


def test_a_component_alone_is_checked_when_compiled():
    with pytest.raises(cm.InputError, match=r"^`structure`: unknown structure, got 'mast'; expected one of: crane, "
                                            r"pedestal, frame, boom$"):
        cm.compile_model(SPEC, "K0W2J0", structure="mast")
    with pytest.raises(cm.InputError, match=r"^`pedestal_model`: the frame alone stands on a rigid pedestal"):
        cm.compile_model(SPEC, "K0W2J0", "equivalent", structure="frame")
    boom = cm.compile_model(SPEC, "K3W2J4", structure="boom")  # the other counts do not apply
    assert boom.name == "K0W0J4" and boom.n_struct == 12 and "psi" not in boom.coordinate_names


