"""Tests of the equivalent pedestal (paper section 4, eqs. 35-37, Table 1)."""

from __future__ import annotations

import dataclasses
import itertools
import math
import tomllib
from pathlib import Path

import numpy as np
import pytest

from crane_model.api.equivalent_pedestal import (
    PAPER_TABLE1,
    PAPER_TABLE1_PRINTED,
    EquivalentPedestalLaw,
    EquivalentRow,
    equivalent_law,
    equivalent_pedestal,
)
from crane_model.api.spec import FEM_ROW_EXPECTED, MAX_ROWS, fem_table_expected, spec_from_dict
from crane_model.errors import InputError, SpecError

H_K = 31.9  # m, pedestal height (reference crane)
R_FLANGE = 1.945  # m, external radius of the upper flange
ROWS = range(1, 21)  # the paper's row numbers ("No.")
TABLE_EXPECTED = fem_table_expected(1)  # the spec's words for a FEM table; one row is enough here
ROW_EXPECTED = FEM_ROW_EXPECTED
EI_OVER_H = 210e9 * math.pi / 64 * (3.54**4 - (3.54 - 2 * 0.045) ** 4) / H_K  # the reference tube's EI/H_k


def sig3(x: float) -> float:
    """``x`` rounded to 3 significant figures."""
    return float(f"{x:.3g}")


@pytest.fixture(scope="module")
def rows() -> list[EquivalentRow]:
    return equivalent_pedestal(PAPER_TABLE1, height=H_K, flange_radius=R_FLANGE)


@pytest.fixture(scope="module")
def law(rows: list[EquivalentRow]) -> EquivalentPedestalLaw:
    return equivalent_law(rows, H_K, EI_OVER_H)


# --- the data ----------------------------------------------------------------------


def test_paper_table1_as_printed() -> None:
    assert len(PAPER_TABLE1) == 20
    assert len(PAPER_TABLE1_PRINTED) == 20
    # M_k printed as 2 000 ... 40 000 kNm in steps of 5 % of the maximum
    assert [m for m, _, _ in PAPER_TABLE1] == [2.0e6 * n for n in ROWS]
    assert PAPER_TABLE1[0] == (2.0e6, 4.25e-3, 0.52e-3)
    assert PAPER_TABLE1[18] == (38.0e6, 80.73e-3, 14.94e-3)
    assert PAPER_TABLE1[19] == (40.0e6, 84.98e-3, 15.74e-3)
    assert PAPER_TABLE1_PRINTED[0] == (0.02, 16124.0, 5.73e6)
    assert PAPER_TABLE1_PRINTED[19] == (0.46, 21396.0, 4.98e6)
    for row in (*PAPER_TABLE1, *PAPER_TABLE1_PRINTED):
        assert len(row) == 3
        assert all(type(v) is float for v in row)


def test_reference_crane_file_holds_the_same_table() -> None:
    """The default spec's FEM table (crane_model/data) is Table 1 too."""
    path = Path(__file__).resolve().parents[2] / "crane_model" / "data" / "reference_crane.toml"
    spec = tomllib.loads(path.read_text(encoding="utf-8"))
    table = spec["equivalent_pedestal"]["fem_table"]
    assert [tuple(row) for row in table] == list(PAPER_TABLE1)
    assert spec["pedestal"]["height"] == H_K
    assert spec["pedestal"]["flange_radius"] == R_FLANGE


# --- reproduction of Table 1 ----------------------------------------------------------


def test_defaults_are_the_paper_case(rows: list[EquivalentRow]) -> None:
    assert equivalent_pedestal() == rows
    assert len(rows) == 20
    assert all(isinstance(r, EquivalentRow) for r in rows)


def test_row_is_frozen(rows: list[EquivalentRow]) -> None:
    with pytest.raises(dataclasses.FrozenInstanceError):
        rows[0].phi = 0.0  # type: ignore[misc]


def test_equations_35_to_37(rows: list[EquivalentRow]) -> None:
    for no, row, (m, du_y, du_z) in zip(ROWS, rows, PAPER_TABLE1, strict=True):
        assert (row.moment, row.du_y, row.du_z) == (m, du_y, du_z), f"row {no}"
        assert math.sin(row.phi) == pytest.approx(du_z / R_FLANGE, rel=1e-14), f"row {no}"
        assert row.l10 == pytest.approx(H_K - du_y / math.tan(row.phi), rel=1e-14), f"row {no}"
        assert row.stiffness * row.phi == pytest.approx(m, rel=1e-14), f"row {no}"
        assert row.stiffness_as_printed * math.radians(row.phi_deg_rounded) == pytest.approx(m, rel=1e-14)


@pytest.mark.parametrize("no", ROWS, ids=lambda n: f"row{n}")
def test_phi_as_printed(rows: list[EquivalentRow], no: int) -> None:
    printed = PAPER_TABLE1_PRINTED[no - 1][0]
    assert rows[no - 1].phi_deg_rounded == printed, (
        f"row {no}: phi_k rounded to 0.01 deg = {rows[no - 1].phi_deg_rounded}, printed {printed}"
    )
    assert abs(math.degrees(rows[no - 1].phi) - printed) <= 0.005 + 1e-12, f"row {no}"


@pytest.mark.parametrize("no", range(5, 21), ids=lambda n: f"row{n}")
def test_l10_as_printed_rows_5_to_20(rows: list[EquivalentRow], no: int) -> None:
    printed_m = PAPER_TABLE1_PRINTED[no - 1][1] / 1e3
    got = rows[no - 1].l10
    deviation = (got - printed_m) / printed_m
    assert abs(deviation) <= 0.5e-2, (
        f"row {no}: l(1,0) = {got * 1e3:.1f} mm, printed {printed_m * 1e3:.0f} mm, deviation {deviation:+.3%}"
    )


def test_l10_rows_1_to_4_deviations_as_documented(rows: list[EquivalentRow]) -> None:
    """Rows 1-4 differ (row 1 by more than 0.5 %), as the module docstring says."""
    documented = {1: -0.75e-2, 2: -0.23e-2, 3: +0.13e-2, 4: +0.07e-2}
    for no, expected in documented.items():
        printed_m = PAPER_TABLE1_PRINTED[no - 1][1] / 1e3
        deviation = (rows[no - 1].l10 - printed_m) / printed_m
        assert deviation == pytest.approx(expected, abs=0.005e-2), f"row {no}: deviation {deviation:+.3%}"


@pytest.mark.parametrize("no", range(1, 5), ids=lambda n: f"row{n}")
def test_l10_rows_1_to_4_explained_by_the_rounding_of_du_z(no: int) -> None:
    """Each printed l(1,0) of rows 1-4 is met by a dU_z inside its printed rounding interval.

    dU_z is printed to 0.01 mm; l(1,0) is monotone increasing in dU_z, so the printed
    l(1,0) must lie between the values at the two ends of the interval.
    """
    m, du_y, du_z = PAPER_TABLE1[no - 1]
    printed_m = PAPER_TABLE1_PRINTED[no - 1][1] / 1e3
    half_unit = 0.005e-3
    low, high = (
        equivalent_pedestal([(m, du_y, z)], height=H_K, flange_radius=R_FLANGE)[0].l10
        for z in (du_z - half_unit, du_z + half_unit)
    )
    assert low < printed_m < high, f"row {no}: printed {printed_m} m outside [{low}, {high}] m"


@pytest.mark.parametrize("no", ROWS, ids=lambda n: f"row{n}")
def test_stiffness_as_printed(rows: list[EquivalentRow], no: int) -> None:
    printed = PAPER_TABLE1_PRINTED[no - 1][2] * 1e3  # kN m/rad -> N m/rad
    got = rows[no - 1].stiffness_as_printed
    assert sig3(got) == pytest.approx(printed, rel=1e-12), (
        f"row {no}: c from rounded phi_k = {got:.4e} N m/rad, printed {printed:.2e} N m/rad"
    )


def test_exact_stiffness_of_last_row_agrees_with_beam_theory(rows: list[EquivalentRow]) -> None:
    e_modulus, outer, wall = 210e9, 3.54, 0.045
    inner = outer - 2 * wall
    second_moment = math.pi / 64 * (outer**4 - inner**4)
    beam = e_modulus * second_moment / H_K
    assert beam == pytest.approx(4.97e9, rel=1e-3)  # reference-crane.md
    assert rows[-1].stiffness == pytest.approx(beam, rel=1.5e-2)


def test_exact_stiffness_falls_smoothly(rows: list[EquivalentRow]) -> None:
    """Unlike the printed (rounded) column, M_k / phi_k decreases monotonically."""
    stiffness = [r.stiffness for r in rows]
    assert all(b < a for a, b in itertools.pairwise(stiffness))
    assert stiffness[0] == pytest.approx(7.48e9, rel=1e-3)
    assert stiffness[-1] == pytest.approx(4.94e9, rel=1e-3)


def test_numpy_table_gives_the_same_rows(rows: list[EquivalentRow]) -> None:
    assert equivalent_pedestal(np.array(PAPER_TABLE1), np.float64(H_K), np.float64(R_FLANGE)) == rows
    assert all(type(r.phi) is float and type(r.moment) is float for r in equivalent_pedestal(np.array(PAPER_TABLE1)))


def test_tiny_angle_rounds_to_zero_printed_stiffness_infinite() -> None:
    (row,) = equivalent_pedestal([(1.0e3, 1.0e-9, 1.0e-5)])
    assert row.phi_deg_rounded == 0.0
    assert row.stiffness_as_printed == math.inf
    assert math.isfinite(row.stiffness)


# --- the run-time law ---------------------------------------------------------------
# Independent references: the rows of eqs. (35)-(37) (the law must pass through them), central finite
# differences of the law's own functions (its analytic derivatives), the trapezoidal integral of M
# (its exact potential), beam theory EI/H_k (its small-angle stiffness).


def _grid(law: EquivalentPedestalLaw, per: int = 40) -> np.ndarray:
    """Angles inside every interval (the origin's, each row's, beyond the last), off the knots."""
    phi = np.array((0.0, *law.phi_knots, 2.0 * law.phi_knots[-1]))
    return np.concatenate([a + (b - a) * (np.arange(per) + 0.5) / per for a, b in itertools.pairwise(phi)])


def test_law_passes_through_every_row(law: EquivalentPedestalLaw, rows: list[EquivalentRow]) -> None:
    assert law.moment(0.0) == 0.0
    for no, row in zip(ROWS, rows, strict=True):
        # Newton's inversion of phi(M) to round-off: 1e-13
        assert law.moment(row.phi) == pytest.approx(row.moment, rel=1e-13), f"row {no}"
        assert law.l10(row.phi) == pytest.approx(row.l10, rel=1e-13), f"row {no}"
        assert law.stiffness(row.phi) == pytest.approx(row.stiffness, rel=1e-13), f"row {no}"


def test_law_small_angle_stiffness_is_ei_over_h(law: EquivalentPedestalLaw) -> None:
    """Below row 1 the law tends to beam theory's EI/H_k (not row 1's secant 7.48e9, 50 % more)."""
    d_out, wall, young = 3.54, 0.045, 210e9  # the reference tube (reference-crane.toml)
    ei_over_h = young * math.pi / 64 * (d_out**4 - (d_out - 2 * wall) ** 4) / H_K
    assert ei_over_h == pytest.approx(4.97e9, rel=1e-3)
    assert law.zero_stiffness == pytest.approx(ei_over_h, rel=1e-12)
    assert law.stiffness(0.0) == pytest.approx(ei_over_h, rel=1e-12)
    assert law.tangent_stiffness(0.0) == pytest.approx(ei_over_h, rel=1e-12)
    # the derivatives 2-4 of phi(M) vanish at 0: the secant stiffness departs from EI/H like phi^4
    assert law.stiffness(1e-3 * law.phi_knots[0]) == pytest.approx(ei_over_h, rel=1e-9)
    # the FEM's own tangent stiffness between rows lies within 3.5 % of EI/H_k (the "trend")
    tangents = np.diff(law.moment_knots) / np.diff(law.phi_knots)
    assert np.all(np.abs(tangents / ei_over_h - 1) < 0.035)
    # l(1,0) at 0: eq. (36) with dU_y proportional to M (dU_y,1 / M_1) and the stiffness EI/H_k
    c0 = H_K - ei_over_h * PAPER_TABLE1[0][1] / PAPER_TABLE1[0][0]
    assert law.l10(0.0) == pytest.approx(c0, rel=1e-12)
    assert law.dl10(0.0) == 0.0


def test_law_is_c4_at_the_knots(law: EquivalentPedestalLaw) -> None:
    """Both sides of every knot (row 1 included: the law below it meets the spline law there) agree in
    M, dM/dphi, l(1,0), dl/dphi, d2l/dphi2; the third and fourth derivatives by finite differences."""
    for no, phi in zip(ROWS, law.phi_knots, strict=True):
        eps = 1e-9 * phi
        for f in (law.moment, law.tangent_stiffness, law.l10, law.dl10, law.d2l10, law.potential):
            left, right = f(phi - eps), f(phi + eps)
            scale = max(abs(f(phi)), abs(f(phi * 1.1)), 1.0)
            assert right == pytest.approx(left, abs=1e-6 * scale), f"row {no}, {f.__name__}"


def test_law_derivatives_against_finite_differences(law: EquivalentPedestalLaw) -> None:
    for x in _grid(law, 7):
        d = 1e-5 * x  # central differences: truncation ~d^2 f''', round-off ~eps f / d; 1e-6 of the scale
        dm = (law.moment(x + d) - law.moment(x - d)) / (2 * d)
        assert dm == pytest.approx(law.tangent_stiffness(x), rel=1e-6), x
        dl = (law.l10(x + d) - law.l10(x - d)) / (2 * d)
        assert dl == pytest.approx(law.dl10(x), rel=1e-5, abs=1e-6 * abs(law.d2l10(x)) * x + 1e-3), x
        ddl = (law.dl10(x + d) - law.dl10(x - d)) / (2 * d)
        assert ddl == pytest.approx(law.d2l10(x), rel=1e-5, abs=1e-4 * abs(law.dl10(x)) / x + 1.0), x


def test_law_potential_is_the_integral_of_the_moment(law: EquivalentPedestalLaw) -> None:
    """V' = M (finite differences) and V = integral of M dphi (Simpson on a fine grid)."""
    for x in _grid(law, 5):
        d = 1e-5 * x
        dv = (law.potential(x + d) - law.potential(x - d)) / (2 * d)
        assert dv == pytest.approx(law.moment(x), rel=1e-7), x
    end = 1.5 * law.phi_knots[-1]
    grid = np.unique(np.concatenate([np.linspace(0.0, end, 20001), law.phi_knots]))
    m = np.array([law.moment(x) for x in grid])
    integral = np.concatenate([[0.0], np.cumsum(np.diff(grid) * (m[1:] + m[:-1]) / 2)])
    # trapezoids: error h^2/12 max|M''| per length; 1e-5 of V here
    v = np.array([law.potential(x) for x in grid])
    np.testing.assert_allclose(v[1:], integral[1:], rtol=1e-5)


def test_law_is_monotone_and_l10_inside_the_pedestal(law: EquivalentPedestalLaw) -> None:
    grid = _grid(law)
    assert all(law.tangent_stiffness(x) > 0 for x in grid)
    m = np.array([law.moment(x) for x in grid])
    assert np.all(np.diff(m) > 0)
    length = np.array([law.l10(x) for x in grid])
    assert np.all((0.45 * H_K < length) & (length < 0.7 * H_K))
    # beyond the last row: the tangent stiffness constant, l(1,0) by eq. (36) of the extended columns
    last = law.phi_knots[-1]
    assert law.tangent_stiffness(3 * last) == pytest.approx(law.tangent_stiffness(1.5 * last), rel=1e-12)
    assert law.l10(3 * last) == pytest.approx(law.l10_knots[-1], rel=5e-3)  # 21.46 m against 21.40 m


def test_law_lever_arm_is_the_fem_tangent(law: EquivalentPedestalLaw, rows: list[EquivalentRow]) -> None:
    """The top's horizontal displacement dU_y = (H - l) sin(phi) per phi: between rows 5 and 20 it is
    the FEM columns' own d(dU_y)/dphi (the difference quotient of adjacent rows, 10.3 m), within 1 %
    (the rounding of dU_z to 0.01 mm moves a row's quotient by up to 1.2 %)."""
    for a, b in itertools.pairwise(rows[4:]):
        quotient = (b.du_y - a.du_y) / (b.phi - a.phi)
        mid = 0.5 * (a.phi + b.phi)
        arm = (H_K - law.l10(mid)) * math.cos(mid) - law.dl10(mid) * math.sin(mid)
        assert arm == pytest.approx(quotient, rel=0.013)
        assert 10.0 < arm < 10.7


def test_law_rejects_a_table_whose_moment_would_not_increase() -> None:
    # a row far stiffer than EI/H below it: dM/dphi must turn negative to pass through it from EI/H
    rows = equivalent_pedestal([(2.0e6, 0.425e-3, 0.052e-3), (4.0e6, 8.5e-3, 1.32e-3), (6.0e6, 12.75e-3, 2.13e-3)])
    with pytest.raises(InputError, match=r"^`fem_table`: the interpolated moment law M\(phi\) is not increasing"):
        equivalent_law(rows, H_K, 4.97e9)


def test_law_accepts_numpy_scalars(law: EquivalentPedestalLaw, rows: list[EquivalentRow]) -> None:
    phi = rows[7].phi
    for value in (np.float64(phi), np.float32(phi), np.array(phi)):
        for f in (law.moment, law.l10, law.stiffness, law.potential, law.dl10):
            got = f(value)
            assert type(got) is float
            assert got == pytest.approx(f(float(np.float64(value))), rel=1e-12)
    assert law.moment(np.int64(0)) == 0.0


def test_law_nan_propagates(law: EquivalentPedestalLaw) -> None:
    for f in (law.moment, law.l10, law.stiffness, law.potential):
        assert math.isnan(f(math.nan))
        assert math.isnan(f(np.float64("nan")))


def test_law_is_hashable_and_frozen(law: EquivalentPedestalLaw, rows: list[EquivalentRow]) -> None:
    assert hash(law) == hash(equivalent_law(list(rows), H_K, law.zero_stiffness))
    assert law == equivalent_law(tuple(rows), H_K, law.zero_stiffness)
    assert {law: 1}[equivalent_law(rows, H_K, law.zero_stiffness)] == 1
    assert all(isinstance(t, tuple) for t in (law.phi_knots, law.moment_knots, law.l10_knots))
    with pytest.raises(dataclasses.FrozenInstanceError):
        law.phi_knots = ()  # type: ignore[misc]


def test_law_knots(law: EquivalentPedestalLaw, rows: list[EquivalentRow]) -> None:
    phi, m, length = law.knots()
    for array in (phi, m, length):
        assert isinstance(array, np.ndarray)
        assert array.dtype == np.float64
        assert array.shape == (20,)
    np.testing.assert_array_equal(phi, [r.phi for r in rows])
    np.testing.assert_array_equal(m, [r.moment for r in rows])
    np.testing.assert_array_equal(length, [r.l10 for r in rows])
    phi[0] = 99.0  # a copy: the law is unchanged
    assert law.phi_knots[0] == rows[0].phi


def test_law_of_a_single_row() -> None:
    (last,) = equivalent_pedestal([PAPER_TABLE1[-1]])
    law = equivalent_law([last], H_K, 4.97e9)
    assert law.moment(last.phi) == pytest.approx(last.moment, rel=1e-13)
    assert law.l10(last.phi) == pytest.approx(last.l10, rel=1e-13)
    assert law.stiffness(0.0) == pytest.approx(4.97e9, rel=1e-12)
    assert law.moment(2 * last.phi) > law.moment(last.phi)


# --- bad inputs ---------------------------------------------------------------------


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        (
            {"height": 0.0},
            "`height`: not a positive finite length in m, got 0.0; expected 0 < height < inf",
        ),
        (
            {"height": -31.9},
            "`height`: not a positive finite length in m, got -31.9; expected 0 < height < inf",
        ),
        (
            {"height": math.inf},
            "`height`: not a positive finite length in m, got inf; expected 0 < height < inf",
        ),
        (
            {"height": "31.9"},
            "`height`: not a positive finite length in m, got '31.9'; expected 0 < height < inf",
        ),
        (
            {"flange_radius": math.nan},
            "`flange_radius`: not a positive finite length in m, got nan; expected 0 < flange_radius < inf",
        ),
        (
            {"flange_radius": True},
            "`flange_radius`: not a positive finite length in m, got True; expected 0 < flange_radius < inf",
        ),
        (
            {"table": []},
            f"`table`: too few rows (0), got []; expected {TABLE_EXPECTED}",
        ),
        (
            {"table": 5.0},
            f"`table`: wrong type, float is not a list, got 5.0; expected {TABLE_EXPECTED}",
        ),
        (
            {"table": [(2.0e6, 4.25e-3, 0.52e-3), (4.0e6, 8.5e-3)]},
            f"`table[1]`: wrong length, 2 numbers instead of 3, got [4000000.0, 0.0085]; expected {ROW_EXPECTED}",
        ),
        (
            {"table": [(2.0e6, 4.25e-3, 0.52e-3), "abc"]},
            f"`table[1]`: wrong type, str is not a list, got 'abc'; expected {ROW_EXPECTED}",
        ),
        (
            {"table": [(2.0e6, 4.25e-3, 0.52e-3), (4.0e6, -8.5e-3, 1.32e-3)]},
            f"`table[1]`: out of range, got [4000000.0, -0.0085, 0.00132]; expected {ROW_EXPECTED}",
        ),
        (
            {"table": [(2.0e6, 4.25e-3, math.nan)]},
            f"`table[0]`: not finite, got [2000000.0, 0.00425, nan]; expected {ROW_EXPECTED}",
        ),
        (
            {"table": [(2.0e6, 4.25e-3, 0.0)]},
            f"`table[0]`: out of range, got [2000000.0, 0.00425, 0.0]; expected {ROW_EXPECTED}",
        ),
        (
            {"table": [(2.0e6, 4.25e-3, 0.52e-3), (None, 8.5e-3, 1.32e-3)]},
            f"`table[1]`: wrong type, NoneType is not a number, got [None, 0.0085, 0.00132]; expected {ROW_EXPECTED}",
        ),
        (
            {"table": [(2.0e6, 4.25e-3, 0.52e-3), (4.0e6, 8.5e-3, 1.945)]},
            (
                "`table[1]`: dU_z not below the flange radius, got [4000000.0, 0.0085, 1.945]; "
                "expected dU_z < flange_radius = 1.945"
            ),
        ),
        (
            {"table": [(2.0e6, 4.25e-3, 0.52e-3), (2.0e6, 8.5e-3, 1.32e-3)]},
            (
                "`table[1]`: M_k not strictly increasing, got [2000000.0, 0.0085, 0.00132]; "
                "expected M_k > 2000000.0 (the M_k of row 0)"
            ),
        ),
        (
            {"table": [(2.0e6, 4.25e-3, 0.52e-3), (4.0e6, 8.5e-3, 1.32e-3), (np.float64(3.0e6), 9e-3, 2e-3)]},
            (
                "`table[2]`: M_k not strictly increasing, got [3000000.0, 0.009, 0.002]; "
                "expected M_k > 4000000.0 (the M_k of row 1)"
            ),
        ),
    ],
)
def test_bad_input_message(kwargs: dict, message: str) -> None:
    with pytest.raises(InputError) as info:
        equivalent_pedestal(**kwargs)
    assert str(info.value) == message


def test_bad_l10_is_rejected() -> None:
    with pytest.raises(InputError, match=r"^`table\[0\]`: l\(1,0\) \[m\] = height - dU_y / tan\(phi_k\) of row 1 "):
        equivalent_pedestal([(2.0e6, 1.0, 0.52e-3)])


def test_every_problem_is_reported() -> None:
    table = [(2.0e6, 4.25e-3, 0.52e-3), (1.0e6, -1.0, 0.52e-3), (1.5e6, 8.5e-3, 5.0)]
    with pytest.raises(InputError) as info:
        equivalent_pedestal(table, height=-1.0)
    assert str(info.value).splitlines() == [
        "3 problems in the input:",
        "  `height`: not a positive finite length in m, got -1.0; expected 0 < height < inf",
        f"  `table[1]`: out of range, got [1000000.0, -1.0, 0.00052]; expected {ROW_EXPECTED}",
        (
            "  `table[2]`: M_k not strictly increasing, got [1500000.0, 0.0085, 5.0]; "
            "expected M_k > 2000000.0 (the M_k of row 0)"
        ),
    ]
    # the flange radius is checked on a table that is good otherwise, as in a spec
    with pytest.raises(InputError) as info:
        equivalent_pedestal([(2.0e6, 4.25e-3, 0.52e-3), (3.0e6, 8.5e-3, 5.0)], height=-1.0)
    assert str(info.value).splitlines()[2] == (
        "  `table[1]`: dU_z not below the flange radius, got [3000000.0, 0.0085, 5.0]; "
        "expected dU_z < flange_radius = 1.945"
    )


BAD_TABLES = {
    "not a list": 5.0,
    "a string": "abc",
    "too many rows": [(2.0e6 + i, 4.25e-3, 0.52e-3) for i in range(MAX_ROWS + 1)],
    "short row": [(2.0e6, 4.25e-3, 0.52e-3), (4.0e6, 8.5e-3)],
    "row not a list": [(2.0e6, 4.25e-3, 0.52e-3), "abc"],
    "not a number": [(2.0e6, 4.25e-3, 0.52e-3), (4.0e6, None, 1.32e-3)],
    "a bool": [(True, 4.25e-3, 0.52e-3), (4.0e6, 8.5e-3, 1.32e-3)],
    "not finite": [(2.0e6, 4.25e-3, math.inf), (4.0e6, 8.5e-3, 1.32e-3)],
    "negative": [(2.0e6, 4.25e-3, 0.52e-3), (4.0e6, -8.5e-3, 1.32e-3)],
    "M_k too large": [(2.0e6, 4.25e-3, 0.52e-3), (2.0e12, 8.5e-3, 1.32e-3)],
    "M_k not increasing": [(2.0e6, 4.25e-3, 0.52e-3), (4.0e6, 8.5e-3, 1.32e-3), (3.0e6, 9e-3, 2e-3)],
    "dU_z at the flange": [(2.0e6, 4.25e-3, 0.52e-3), (4.0e6, 8.5e-3, R_FLANGE)],
    "numpy, several faults": np.array([(2.0e6, 4.25e-3, 0.52e-3), (1.0e6, 8.5e-3, 0.0), (0.5e6, 1e-3, 1e-3)]),
}


@pytest.mark.parametrize("table", BAD_TABLES.values(), ids=BAD_TABLES.keys())
def test_bad_table_refused_with_the_spec_message(table: object) -> None:
    """equivalent_pedestal() checks its table with the spec's own check: the same problems, in the
    same words, as a spec whose equivalent_pedestal.fem_table is that table (the key named ``table``,
    the radius ``flange_radius``; at least one row instead of two)."""
    with pytest.raises(SpecError) as spec_info:
        spec_from_dict({"equivalent_pedestal": {"fem_table": table}})
    assert spec_from_dict({}).pedestal.flange_radius == R_FLANGE
    expected = [
        p.replace("`equivalent_pedestal.fem_table", "`table")
        .replace("pedestal.flange_radius", "flange_radius")
        .replace(fem_table_expected(2), TABLE_EXPECTED)
        for p in spec_info.value.problems
    ]
    with pytest.raises(InputError) as info:
        equivalent_pedestal(table, height=H_K, flange_radius=R_FLANGE)  # type: ignore[arg-type]
    lines = str(info.value).splitlines()
    got = lines if len(lines) == 1 else [line.removeprefix("  ") for line in lines[1:]]
    assert got == expected


def test_one_row_is_enough_for_equivalent_pedestal_not_for_a_spec() -> None:
    """The only difference from a spec's fem_table: equivalent_pedestal() evaluates a single row."""
    assert len(equivalent_pedestal([PAPER_TABLE1[0]])) == 1
    with pytest.raises(SpecError, match=r"`equivalent_pedestal.fem_table`: too few rows \(1\)"):
        spec_from_dict({"equivalent_pedestal": {"fem_table": [PAPER_TABLE1[0]]}})


def test_input_error_is_a_value_error() -> None:
    with pytest.raises(ValueError):
        equivalent_pedestal(height=0.0)


def test_law_rejects_negative_and_non_scalar_angles(law: EquivalentPedestalLaw) -> None:
    for f in (law.moment, law.l10, law.stiffness):
        with pytest.raises(InputError) as info:
            f(-0.001)
        assert str(info.value) == "`phi`: negative bending angle magnitude, got -0.001; expected phi >= 0 (rad)"
        with pytest.raises(InputError, match=r"^`phi`: not a real scalar angle, got "):
            f(np.array([0.001, 0.002]))
        with pytest.raises(InputError, match=r"^`phi`: not a real scalar angle, got '0.1'"):
            f("0.1")


def test_law_rejects_bad_rows(rows: list[EquivalentRow]) -> None:
    with pytest.raises(InputError) as info:
        equivalent_law([], H_K, EI_OVER_H)
    assert str(info.value) == "`rows`: no equivalent rows, got []; expected at least one EquivalentRow"
    with pytest.raises(InputError, match=r"^`rows\[1\]`: not an EquivalentRow, got \(1, 2, 3\)"):
        equivalent_law([rows[0], (1, 2, 3)], H_K, EI_OVER_H)  # type: ignore[list-item]
    # dU_z not increasing although M_k is: the angles are not increasing
    swapped = equivalent_pedestal([(2.0e6, 4.25e-3, 1.32e-3), (4.0e6, 8.5e-3, 0.52e-3)])
    with pytest.raises(InputError) as info:
        equivalent_law(swapped, H_K, EI_OVER_H)
    assert str(info.value) == (
        f"`rows[1].phi`: angle of row 2 not greater than that of row 1 (dU_z not increasing), "
        f"got {swapped[1].phi!r}; expected > {swapped[0].phi!r} (strictly increasing)"
    )


def test_law_validates_itself() -> None:
    def law(phi, moment, l10, du_y=None, height=H_K, k0=EI_OVER_H):
        return EquivalentPedestalLaw(phi_knots=phi, moment_knots=moment, l10_knots=l10,
                                     du_y_knots=du_y if du_y is not None else l10, height=height, zero_stiffness=k0)

    with pytest.raises(InputError, match=r"^`phi_knots\[1\]`: not greater than phi_knots\[0\]"):
        law((0.002, 0.001), (1.0, 2.0), (20.0, 21.0))
    with pytest.raises(InputError, match=r"`moment_knots\[0\]`: not a positive finite number, got -1.0"):
        law((0.001,), (-1.0,), (20.0,))
    with pytest.raises(InputError, match=r"^`moment_knots, l10_knots, du_y_knots`: lengths differ"):
        law((0.001, 0.002), (1.0,), (20.0, 21.0))
    with pytest.raises(InputError, match=r"^`phi_knots`: no knots"):
        law((), (), ())
    with pytest.raises(InputError, match=r"^`zero_stiffness`: not a positive finite number, got 0.0"):
        law((0.001,), (1.0,), (20.0,), k0=0.0)


def test_table1_check_of_crane_sim_verify() -> None:
    """The report's Table 1 check (crane_model/apps/verification/table1.py) passes every row the tests above
    check one by one."""
    from crane_model.apps.verification import result

    check = result("table1_reproduced")
    assert check.passed, check.failure()
    v = check.values
    assert (v["phi_rows"], v["c_rows"], v["l10_rows"], v["rounding_rows"]) == (20, 20, 16, 4)
    assert v["worst_l10"] <= 0.5e-2 and abs(v["beam_error"]) <= 1.5e-2
