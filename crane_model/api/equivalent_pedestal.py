"""Equivalent parameters of a pedestal modelled by two rigid elements (paper section 4).

The pedestal of length ``H_k`` is replaced by two rigid elements joined by one
spring-damping element (sde). The length ``l(1,0)`` of the lower element and the
bending stiffness ``c`` of the sde both vary with the bending angle ``phi_k``;
they are derived from a static FEM analysis of the pedestal under a top moment
``M_k`` giving the horizontal displacement ``dU_y`` of the centre of the upper
flange and the vertical displacement ``dU_z`` of the flange edge:

    phi_k   = asin(dU_z / r)                  (35)
    l(1,0)  = H_k - dU_y / tan(phi_k)         (36)
    c       = M_k / phi_k                     (37)

with ``r`` the external radius of the upper flange. ``equivalent_pedestal``
evaluates (35)-(37) row by row; ``equivalent_law`` turns the rows into the
run-time law ``EquivalentPedestalLaw`` (moment, secant stiffness and ``l(1,0)``
as functions of the current bending angle) used by the dynamics.

Reproduction of the paper's Table 1 (``PAPER_TABLE1``, ``H_k`` = 31.9 m,
``r`` = 1.945 m):

* ``phi_k`` rounded to 0.01 deg equals the printed column in every row.
* The printed stiffness column is in kN m/rad (printed as "N/m") and was computed
  from ``phi_k`` *rounded to 0.01 deg*; ``EquivalentRow.stiffness_as_printed``
  reproduces it to its 3 printed significant figures in every row. That rounding
  is a relative error of up to 0.005 deg / phi_k, so the printed column zig-zags
  (e.g. 5.21, 5.29, 5.01 e6 in rows 5-7) while the exact ``M_k / phi_k`` falls
  smoothly from 7.48e9 N m/rad (row 1) to 4.94e9 N m/rad (row 20, within 0.5 % of
  EI/H_k = 4.97e9 N m/rad of the reference tube). In rows 1-4, where phi_k is
  smallest, the exact stiffness differs from the printed one most:
  +31 %, +2.9 %, -4.4 %, +4.3 % (the rounded angles 0.02, 0.04, 0.06 deg of rows
  1-3 are exactly proportional to M_k, hence the three equal printed 5.73e6);
  in rows 5-20 by at most 2.6 % (row 6). The run-time law uses the exact values.
* ``l(1,0)`` from the exact phi_k agrees with the printed column within 0.04 %
  in rows 5-20 (largest deviation: row 5, +0.04 %). Rows 1-4 differ by -0.75 %,
  -0.23 %, +0.13 %, +0.07 %. Why: (36) amplifies a relative error e in phi_k to
  an error of about (H_k - l(1,0)) e in l(1,0), and at small angles the relative
  error is large. The paper evidently computed l(1,0) from the unrounded FEM
  displacements, but we only have ``dU_z`` as printed, to 0.01 mm: in row 1
  (0.52 mm) that is up to 1 % in phi_k, i.e. up to 0.15 m in l(1,0). Each printed
  l(1,0) of rows 1-4 is met exactly by a ``dU_z`` inside its rounding interval
  (0.524, 1.325, 2.125, 2.926 mm). Computing l(1,0) from phi_k rounded to
  0.01 deg, as the paper did for ``c``, would be far worse (row 1: 19.72 m
  instead of the printed 16.124 m), so ``l10`` and ``stiffness`` use the exact
  angle and only ``stiffness_as_printed`` uses the rounded one.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from numbers import Real
from typing import Any

import numpy as np

from ..errors import InputError, problem
from ..kernels.pedestal import DEGREE, N_TABLE_ROWS, T_HEIGHT, T_L, T_MOMENT, T_P, T_PHI, T_Q, T_Y, law_at
from .spec import check_fem_flange, check_fem_table

__all__ = [
    "PAPER_TABLE1",
    "PAPER_TABLE1_PRINTED",
    "EquivalentPedestalLaw",
    "EquivalentRow",
    "equivalent_law",
    "equivalent_pedestal",
]

PAPER_TABLE1: tuple[tuple[float, float, float], ...] = (
    # (M_k [N m], dU_y [m], dU_z [m]): the FEM columns of Table 1, in SI.
    (2.0e6, 4.25e-3, 0.52e-3),
    (4.0e6, 8.50e-3, 1.32e-3),
    (6.0e6, 12.75e-3, 2.13e-3),
    (8.0e6, 17.00e-3, 2.93e-3),
    (10.0e6, 21.25e-3, 3.73e-3),
    (12.0e6, 25.50e-3, 4.53e-3),
    (14.0e6, 29.74e-3, 5.33e-3),
    (16.0e6, 33.99e-3, 6.13e-3),
    (18.0e6, 38.24e-3, 6.93e-3),
    (20.0e6, 42.49e-3, 7.73e-3),
    (22.0e6, 46.74e-3, 8.53e-3),
    (24.0e6, 50.99e-3, 9.33e-3),
    (26.0e6, 55.24e-3, 10.13e-3),
    (28.0e6, 59.49e-3, 10.93e-3),
    (30.0e6, 63.74e-3, 11.73e-3),
    (32.0e6, 67.99e-3, 12.53e-3),
    (34.0e6, 72.24e-3, 13.33e-3),
    (36.0e6, 76.49e-3, 14.13e-3),
    (38.0e6, 80.73e-3, 14.94e-3),
    (40.0e6, 84.98e-3, 15.74e-3),
)
"""Table 1 FEM results: one row ``(M_k [N m], dU_y [m], dU_z [m])`` per substep."""

PAPER_TABLE1_PRINTED: tuple[tuple[float, float, float], ...] = (
    # (phi_k [deg], l(1,0) [mm], c [kN m/rad, printed as "N/m"]), exactly as printed.
    (0.02, 16124.0, 5.73e6),
    (0.04, 19420.0, 5.73e6),
    (0.06, 20232.0, 5.73e6),
    (0.09, 20600.0, 5.09e6),
    (0.11, 20811.0, 5.21e6),
    (0.13, 20946.0, 5.29e6),
    (0.16, 21041.0, 5.01e6),
    (0.18, 21111.0, 5.09e6),
    (0.20, 21165.0, 5.16e6),
    (0.23, 21208.0, 4.98e6),
    (0.25, 21242.0, 5.04e6),
    (0.27, 21271.0, 5.09e6),
    (0.30, 21295.0, 4.97e6),
    (0.32, 21316.0, 5.01e6),
    (0.35, 21333.0, 4.91e6),
    (0.37, 21349.0, 4.96e6),
    (0.39, 21363.0, 5.00e6),
    (0.42, 21375.0, 4.91e6),
    (0.44, 21386.0, 4.95e6),
    (0.46, 21396.0, 4.98e6),
)
"""Table 1 printed results per row: ``(phi_k [deg], l(1,0) [mm], c [kN m/rad])``."""

@dataclass(frozen=True)
class EquivalentRow:
    """Equivalent parameters of one FEM row (eqs. 35-37), SI units.

    ``moment`` M_k [N m], ``du_y`` and ``du_z`` [m] are the FEM inputs; ``phi``
    [rad] is eq. (35) exactly and ``phi_deg_rounded`` [deg] the same angle rounded
    to 0.01 deg as the paper printed it; ``l10`` [m] is eq. (36) and ``stiffness``
    [N m/rad] eq. (37), both with the exact angle; ``stiffness_as_printed``
    [N m/rad] is eq. (37) with the rounded angle, as the paper computed its
    stiffness column (``math.inf`` if the angle rounds to 0).
    """

    moment: float
    du_y: float
    du_z: float
    phi: float
    phi_deg_rounded: float
    l10: float
    stiffness: float
    stiffness_as_printed: float


def _is_number(value: Any) -> bool:
    return isinstance(value, Real) and not isinstance(value, (bool, np.bool_))


def _shown(value: Any) -> Any:
    """A value as shown in a message: plain floats instead of numpy scalars."""
    return float(value) if _is_number(value) else value


def _check_length(name: str, value: Any, problems: list[str]) -> float | None:
    if _is_number(value) and math.isfinite(value) and value > 0:
        return float(value)
    problems.append(problem(name, "not a positive finite length in m", _shown(value), f"0 < {name} < inf"))
    return None


def _raise(problems: list[str]) -> None:
    if len(problems) == 1:
        raise InputError(problems[0])
    raise InputError("\n  ".join([f"{len(problems)} problems in the input:", *problems]))


def equivalent_pedestal(
    table: Sequence[Sequence[float]] | np.ndarray = PAPER_TABLE1,
    height: float = 31.9,
    flange_radius: float = 1.945,
) -> list[EquivalentRow]:
    """Equivalent parameters (eqs. 35-37) of every FEM row of ``table``.

    ``table`` holds rows ``(M_k [N m], dU_y [m], dU_z [m])`` with M_k strictly
    increasing (a sequence or an (n, 3) array) and dU_z below ``flange_radius``;
    ``height`` is the pedestal height H_k [m] and ``flange_radius`` the external
    radius r [m] of the upper flange. The table is checked as a spec's
    ``equivalent_pedestal.fem_table`` is (:func:`crane_model.api.spec.check_fem_table`,
    same ranges and messages, here named ``table[i]``) except that one row is
    enough. Every problem found is reported in one ``InputError`` naming the row,
    the value and the allowed range. A row whose l(1,0) would not be positive is
    rejected too.
    """
    problems: list[str] = []
    h = _check_length("height", height, problems)
    r = _check_length("flange_radius", flange_radius, problems)
    rows = check_fem_table("table", table, problems, min_rows=1)
    if rows is not None and r is not None:
        check_fem_flange("table", rows, r, "flange_radius", problems)
    if problems:
        _raise(problems)
    assert h is not None and r is not None and rows is not None
    result: list[EquivalentRow] = []
    for i, (moment, du_y, du_z) in enumerate(rows):
        phi = math.asin(du_z / r)  # (35)
        l10 = h - du_y / math.tan(phi)  # (36)
        if not l10 > 0:
            problems.append(
                problem(
                    f"table[{i}]",
                    f"l(1,0) [m] = height - dU_y / tan(phi_k) of row {i + 1} not positive (dU_y too large for dU_z)",
                    l10,
                    f"0 < l(1,0) < {h!r}",
                )
            )
            continue
        phi_deg_rounded = round(math.degrees(phi), 2)
        phi_rounded = math.radians(phi_deg_rounded)
        result.append(
            EquivalentRow(
                moment=moment,
                du_y=du_y,
                du_z=du_z,
                phi=phi,
                phi_deg_rounded=phi_deg_rounded,
                l10=l10,
                stiffness=moment / phi,  # (37)
                stiffness_as_printed=moment / phi_rounded if phi_rounded > 0 else math.inf,
            )
        )
    if problems:
        _raise(problems)
    return result


# the run-time law (the table's layout and law_at): crane_model/kernels/pedestal.py


def _hermite(delta: float, left: np.ndarray, right: np.ndarray) -> np.ndarray:
    """Coefficients c_0..c_9 in t of the degree-9 polynomial on [0, delta] with the value and the
    derivatives 1-4 ``left`` at 0 and ``right`` at delta."""
    fact = np.array([math.factorial(k) for k in range(DEGREE + 1)], dtype=float)
    c = np.zeros(DEGREE + 1)
    c[:5] = left / fact[:5]
    # unknowns d_k = c_k delta^k, k = 5..9: sum_k d_k k!/(k-j)! = delta^j f^(j)(delta) - known part
    matrix = np.array([[fact[k] / fact[k - j] for k in range(5, 10)] for j in range(5)])
    rhs = np.array([delta**j * right[j] - sum(c[k] * fact[k] / fact[k - j] * delta**k for k in range(j, 5))
                    for j in range(5)])
    d = np.linalg.solve(matrix, rhs)
    c[5:] = d / delta ** np.arange(5, 10)
    return c


def _local_derivatives(x: np.ndarray, f: np.ndarray, i: int) -> tuple[float, float]:
    """First and second derivative at x_i of the parabola through the three knots around i."""
    a = min(max(i - 1, 0), len(x) - 3)
    xs, fs = x[a : a + 3], f[a : a + 3]
    # Newton's divided differences of the parabola through (xs, fs)
    d1 = (fs[1] - fs[0]) / (xs[1] - xs[0])
    d2 = (fs[2] - fs[1]) / (xs[2] - xs[1])
    dd = (d2 - d1) / (xs[2] - xs[0])
    return d1 + dd * (2.0 * x[i] - xs[0] - xs[1]), 2.0 * dd


def _hermite_table(x: np.ndarray, f: np.ndarray, first: np.ndarray, last: np.ndarray) -> np.ndarray:
    """(10, n) coefficients through (x_j, f_j): derivatives 1-4 ``first`` at x_0 and ``last`` at
    x_{n-1} (where the last column continues as that polynomial of degree 1), between them the
    parabola's f' and f'' at each knot and f''' = f'''' = 0 (the knots' derivatives are shared by both
    neighbours: C4)."""
    n = len(x)
    ders = np.zeros((n, 5))
    ders[:, 0] = f
    ders[0, 1:] = first
    ders[-1, 1:] = last
    for i in range(1, n - 1):
        ders[i, 1:3] = _local_derivatives(x, f, i)
    coef = np.zeros((DEGREE + 1, n))
    for j in range(n - 1):
        coef[:, j] = _hermite(x[j + 1] - x[j], ders[j], ders[j + 1])
    coef[0, -1], coef[1, -1] = f[-1], last[0]
    return coef


def _eq36_jet(height: float, p: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Value and derivatives 1-4 in M of l = H - dU_y(M) / tan(phi(M)) at a knot, from the Taylor
    coefficients ``p``, ``y`` (t^0..t^4) of phi(M) and dU_y(M) there (truncated power series)."""
    def mul(a, b):
        return np.convolve(a, b)[:5]

    def inv(a):  # 1 / a for a[0] != 0
        out = np.zeros(5)
        out[0] = 1.0 / a[0]
        for k in range(1, 5):
            out[k] = -sum(a[i] * out[k - i] for i in range(1, k + 1)) / a[0]
        return out

    d = np.array(p, dtype=float)
    d[0] = 0.0  # phi = p0 + d, d = O(t)
    d2 = mul(d, d)
    d3 = mul(d2, d)
    d4 = mul(d3, d)
    cos_d = np.array([1.0, 0, 0, 0, 0]) - d2 / 2 + d4 / 24
    sin_d = d - d3 / 6
    sin_p = math.sin(p[0]) * cos_d + math.cos(p[0]) * sin_d
    cos_p = math.cos(p[0]) * cos_d - math.sin(p[0]) * sin_d
    series = -mul(mul(np.asarray(y, dtype=float), cos_p), inv(sin_p))
    series[0] += height
    return series * np.array([math.factorial(k) for k in range(5)])


@dataclass(frozen=True)
class EquivalentPedestalLaw:
    """Run-time law of the equivalent pedestal's bending sde: M(phi) and l(1,0)(phi), smooth (C4).

    Knots (one per FEM row): ``phi_knots`` phi_k [rad] (eq. 35) and ``moment_knots`` M_k [N m], both
    positive and strictly increasing, ``l10_knots`` l(1,0) [m] (eq. 36) and ``du_y_knots`` dU_y [m];
    ``height`` H_k [m] and ``zero_stiffness`` k_0 [N m/rad], the stiffness at phi -> 0 (EI/H_k of the
    tube: :func:`equivalent_law` takes it from the spec).

    **Interpolation.** The FEM columns are smooth, nearly linear functions of the moment (dU_y is
    proportional to M_k, dU_z affine in it), while l(1,0) and the secant stiffness are not functions one
    can spline in phi without overshoot (l(1,0) rises 16.0 -> 19.4 -> 20.3 m over rows 1-3, then by
    0.1 % a row; a C2 cubic spline of it in phi swings below 15 m and makes dM/dphi negative).  So the
    moment is the parameter: phi(M) and dU_y(M) are piecewise polynomials of degree 9 through the
    knots (the origin and every row, exactly), each piece fixed by the value and the derivatives 1-4 at
    its two knots; at a row the first two derivatives are those of the parabola through it and its two
    neighbours, the third and fourth are zero; local (no ringing) and C4.  The moment law M(phi) is the
    inverse of phi(M) (Newton, to round-off), increasing (checked: ``InputError`` otherwise), and from
    row 1 on l(1,0)(phi) = H_k - dU_y(M(phi)) / tan(phi), eq. (36) applied to the interpolated FEM
    columns: through every row's l(1,0) exactly, and the top's lever arm d(dU_y)/dphi stays near the
    FEM's 10.3 m (interpolating l(1,0) itself instead makes it swing between 7 and 11 m over rows 1-5).
    Why C4: the equations of motion contain d2 l/dphi2 (in the velocity terms) and M; RK4 keeps its
    order 4 across a knot only if they are C2 there (with a C2 law the energy error jumps at every knot
    the pedestal top passes, by O(h^3)).

    **Below row 1** (the interval from the origin): phi(0) = 0 with dphi/dM = 1/k_0, k_0 = EI/H_k, and
    zero second to fourth derivatives (odd to fourth order: the moment vector M (phi_x, phi_y) / phi is
    a C4 function of the angle vector at 0); l(1,0)(0) = c0 = H_k - k_0 dU_y,1 / M_1, eq. (36)'s limit
    phi -> 0 for dU_y proportional to M (as the FEM's is) and the stiffness EI/H_k; here l(1,0)(M) is
    the degree-9 piece from c0 with zero derivatives 1-4 (l(1,0) flat at 0, so its gradient vanishes
    there) to eq. (36)'s value and derivatives 1-4 at row 1 (C4).  Why not the row-1 secant
    stiffness down to 0: it is 7.48e9 N m/rad, 50 % above EI/H_k = 4.97e9 of the reference tube, an
    artefact of dU_z = 0.52 mm printed to two figures (the FEM's tangent dM/dphi between rows is
    4.8-4.9e9, within 3.5 % of EI/H_k).  Passing through row 1 with the tangent k_0 at 0, the law is
    stiffer in between (dM/dphi up to 1.6e10; that is what row 1 says), and a swing down there needs
    a smaller step for the same accuracy; l(1,0) goes from c0 = 21.3 m to row 1's 16.0 m.

    **Beyond the last row** phi(M) and dU_y(M) continue along their tangents (the second to fourth
    derivatives are zero at the last knot: a constant tangent stiffness, C4), l(1,0) by eq. (36).

    The potential ``potential(phi)`` is the integral of M dphi, exact for the interpolant:
    ``M phi - integral of phi(M) dM``, the latter of polynomials.  The methods take Python or numpy
    scalars and return floats; a NaN angle gives NaN, a negative angle raises ``InputError``.  The
    fields are tuples, so the law is hashable; ``table`` is the array the kernels read (``law_at``).
    """

    phi_knots: tuple[float, ...]
    moment_knots: tuple[float, ...]
    l10_knots: tuple[float, ...]
    du_y_knots: tuple[float, ...]
    height: float
    zero_stiffness: float
    table: np.ndarray = field(init=False, repr=False, compare=False, hash=False)

    def __post_init__(self) -> None:
        problems: list[str] = []
        n = len(self.phi_knots)
        if n == 0:
            problems.append(problem("phi_knots", "no knots", self.phi_knots, "at least one knot"))
        if len(self.moment_knots) != n or len(self.l10_knots) != n or len(self.du_y_knots) != n:
            problems.append(
                problem(
                    "moment_knots, l10_knots, du_y_knots",
                    "lengths differ from that of phi_knots",
                    (len(self.moment_knots), len(self.l10_knots), len(self.du_y_knots)),
                    f"{n} knots each",
                )
            )
        for name, knots in (("phi_knots", self.phi_knots), ("moment_knots", self.moment_knots)):
            for i, value in enumerate(knots):
                if not (_is_number(value) and math.isfinite(value) and value > 0):
                    problems.append(problem(f"{name}[{i}]", "not a positive finite number", _shown(value), "> 0"))
                elif i > 0 and _is_number(knots[i - 1]) and not value > knots[i - 1]:
                    problems.append(
                        problem(
                            f"{name}[{i}]",
                            f"not greater than {name}[{i - 1}] (row {i + 1} against row {i})",
                            float(value),
                            f"> {float(knots[i - 1])!r} (strictly increasing)",
                        )
                    )
        for name, knots in (("l10_knots", self.l10_knots), ("du_y_knots", self.du_y_knots)):
            for i, value in enumerate(knots):
                if not (_is_number(value) and math.isfinite(value)):
                    problems.append(problem(f"{name}[{i}]", "not a finite number", _shown(value), "a finite length"))
        for name in ("height", "zero_stiffness"):
            value = getattr(self, name)
            if not (_is_number(value) and math.isfinite(value) and value > 0):
                problems.append(problem(name, "not a positive finite number", _shown(value), "> 0"))
        if problems:
            _raise(problems)
        object.__setattr__(self, "table", self._make_table())
        self._check_shape()

    def _make_table(self) -> np.ndarray:
        n = len(self.phi_knots)
        moment = np.array((0.0, *self.moment_knots), dtype=np.float64)
        phi = np.array((0.0, *self.phi_knots), dtype=np.float64)
        k0 = float(self.zero_stiffness)
        c0 = float(self.height) - k0 * self.du_y_knots[0] / self.moment_knots[0]  # eq. (36) at phi -> 0
        length = np.array((c0, *self.l10_knots), dtype=np.float64)
        if n >= 2:
            end_slope = _local_derivatives(moment, phi, n)[0]
        else:
            end_slope = (phi[1] - phi[0]) / (moment[1] - moment[0])
        table = np.zeros((N_TABLE_ROWS, n + 1))
        table[T_MOMENT] = moment
        table[T_PHI] = phi
        if n == 1:  # no neighbours for the parabola: the single row's own two-point law
            p = np.zeros((DEGREE + 1, 2))
            p[:, 0] = _hermite(moment[1], np.array([0.0, 1.0 / k0, 0.0, 0.0, 0.0]),
                               np.array([phi[1], end_slope, 0.0, 0.0, 0.0]))
            p[:2, 1] = phi[1], end_slope
            lc = np.zeros((DEGREE + 1, 2))
            lc[:, 0] = _hermite(moment[1], np.array([c0, 0.0, 0.0, 0.0, 0.0]),
                                np.array([length[1], 0.0, 0.0, 0.0, 0.0]))
            lc[0, 1] = length[1]
            yc = np.zeros((DEGREE + 1, 2))
            yc[:2, 1] = self.du_y_knots[0], self.du_y_knots[0] / moment[1]
            table[T_Y : T_Y + DEGREE + 1] = yc
            lc[:, 0] = _hermite(moment[1], np.array([c0, 0.0, 0.0, 0.0, 0.0]),
                                _eq36_jet(float(self.height), p[:5, 1], yc[:5, 1]))
        else:
            p = _hermite_table(moment, phi, np.array([1.0 / k0, 0.0, 0.0, 0.0]), np.array([end_slope, 0.0, 0.0, 0.0]))
            du_y = np.array((0.0, *self.du_y_knots), dtype=np.float64)
            y_end = _local_derivatives(moment, du_y, n)[0]
            # dU_y from row 1 on (the origin only lends its parabola to row 1's derivatives)
            yc = _hermite_table(moment, du_y, np.array([du_y[1] / moment[1], 0.0, 0.0, 0.0]),
                                np.array([y_end, 0.0, 0.0, 0.0]))
            yc[:, 0] = 0.0
            table[T_Y : T_Y + DEGREE + 1] = yc
            # below row 1, l(1,0)(M) meets l = H - dU_y / tan(phi) at M_1 in value and derivatives 1-4
            lc = np.zeros((DEGREE + 1, n + 1))
            lc[:, 0] = _hermite(moment[1], np.array([c0, 0.0, 0.0, 0.0, 0.0]),
                                _eq36_jet(float(self.height), p[:5, 1], yc[:5, 1]))
        table[T_P : T_P + DEGREE + 1] = p
        table[T_L : T_L + DEGREE + 1] = lc
        table[T_HEIGHT, 0] = float(self.height)
        dx = np.diff(moment)
        q = sum(p[k, :-1] * dx ** (k + 1) / (k + 1) for k in range(DEGREE + 1))
        table[T_Q, 1:] = np.cumsum(q)
        return table

    def _check_shape(self) -> None:
        """The law must be usable: dM/dphi > 0 (a stable spring) and 0 < l(1,0) < H_k everywhere."""
        phi = np.array(self.phi_knots)
        grid = np.unique(np.concatenate([np.linspace(0.0, phi[0], 513)]
                                        + [np.linspace(a, b, 65) for a, b in zip(phi[:-1], phi[1:], strict=True)]
                                        + [np.linspace(phi[-1], 3.0 * phi[-1], 33)]))
        for x in grid:
            _, tangent, _, length, _, _, _ = law_at(self.table, float(x))
            if not tangent > 0.0:
                _raise([problem("fem_table", "the interpolated moment law M(phi) is not increasing "
                                f"(dM/dphi [N m/rad] at phi = {x!r} rad)", float(tangent), "> 0")])
            if not 0.0 < length < self.height:
                _raise([problem("fem_table", f"the interpolated l(1,0) [m] at phi = {x!r} rad is outside "
                                "the pedestal", float(length), f"0 < l(1,0) < {float(self.height)!r}")])

    def _at(self, phi: float) -> tuple[float, ...]:
        x = _angle(phi)
        if math.isnan(x):
            return (math.nan,) * 7
        return law_at(self.table, x)

    def moment(self, phi: float) -> float:
        """Bending moment M [N m] of the sde at the angle magnitude ``phi`` [rad]."""
        return float(self._at(phi)[0])

    def tangent_stiffness(self, phi: float) -> float:
        """dM/dphi [N m/rad]; ``zero_stiffness`` at phi = 0."""
        return float(self._at(phi)[1])

    def stiffness(self, phi: float) -> float:
        """Secant stiffness M(phi) / phi [N m/rad]; ``zero_stiffness`` at phi = 0."""
        return float(self._at(phi)[2])

    def l10(self, phi: float) -> float:
        """Length l(1,0) [m] of the lower rigid element at the angle magnitude ``phi`` [rad]."""
        return float(self._at(phi)[3])

    def dl10(self, phi: float) -> float:
        """d l(1,0) / d phi [m/rad]."""
        _, _, _, _, g, _, _ = self._at(phi)
        return float(g * _angle(phi))

    def d2l10(self, phi: float) -> float:
        """d2 l(1,0) / d phi2 [m/rad^2]."""
        _, _, _, _, g, h, _ = self._at(phi)
        return float(g + h * _angle(phi) ** 2)

    def potential(self, phi: float) -> float:
        """Potential energy V(phi) [J] of the bending sde: the integral of M dphi from 0."""
        return float(self._at(phi)[6])

    def knots(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The knots as new float64 arrays ``(phi [rad], M [N m], l10 [m])``, each of shape (n,)."""
        return (
            np.array(self.phi_knots, dtype=np.float64),
            np.array(self.moment_knots, dtype=np.float64),
            np.array(self.l10_knots, dtype=np.float64),
        )


def _angle(phi: Any) -> float:
    """``phi`` as a float; NaN passes, a negative or non-scalar angle raises."""
    if type(phi) is not float:
        value = phi[()] if isinstance(phi, np.ndarray) and phi.ndim == 0 else phi
        if not _is_number(value):
            raise InputError(problem("phi", "not a real scalar angle", phi, "a number >= 0 (rad)"))
        phi = float(value)
    if phi < 0:
        raise InputError(problem("phi", "negative bending angle magnitude", phi, "phi >= 0 (rad)"))
    return phi


def equivalent_law(rows: Sequence[EquivalentRow], height: float, zero_stiffness: float) -> EquivalentPedestalLaw:
    """The run-time law (moment, l(1,0) and their derivatives against phi) through ``rows``.

    ``rows`` come from ``equivalent_pedestal``; their angles must be strictly increasing
    (``InputError`` otherwise, naming the row).  ``height`` is H_k [m] and ``zero_stiffness`` the
    bending stiffness at phi -> 0 [N m/rad], EI/H_k of the pedestal tube (see
    :class:`EquivalentPedestalLaw`).
    """
    if isinstance(rows, (str, bytes)) or not isinstance(rows, Sequence) or len(rows) == 0:
        raise InputError(problem("rows", "no equivalent rows", rows, "at least one EquivalentRow"))
    for i, row in enumerate(rows):
        if not isinstance(row, EquivalentRow):
            raise InputError(problem(f"rows[{i}]", "not an EquivalentRow", row, "rows from equivalent_pedestal()"))
    for i in range(1, len(rows)):
        if not rows[i].phi > rows[i - 1].phi:
            raise InputError(
                problem(
                    f"rows[{i}].phi",
                    f"angle of row {i + 1} not greater than that of row {i} (dU_z not increasing)",
                    rows[i].phi,
                    f"> {rows[i - 1].phi!r} (strictly increasing)",
                )
            )
    return EquivalentPedestalLaw(
        phi_knots=tuple(float(r.phi) for r in rows),
        moment_knots=tuple(float(r.moment) for r in rows),
        l10_knots=tuple(float(r.l10) for r in rows),
        du_y_knots=tuple(float(r.du_y) for r in rows),
        height=float(height),
        zero_stiffness=float(zero_stiffness),
    )
