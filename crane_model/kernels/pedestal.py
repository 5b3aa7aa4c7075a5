"""The equivalent pedestal's law at run time (section 4): the kernels read the law's table
(``EquivalentPedestalLaw.table``, made by crane_model.api.equivalent_pedestal) with :func:`law_at`."""

from __future__ import annotations

import math

from numba import njit

from .jit import KERNEL

# --- the run-time law -----------------------------------------------------------------------------
# Layout of the law's table (``EquivalentPedestalLaw.table``): column 0 is the origin (M = 0), column
# i = 1..n the FEM row i; column j holds the interval [M_j, M_j+1] (the last one: the continuation
# beyond the last row).  The kernels read it (``law_at``).
T_MOMENT = 0  # M_j [N m]
T_PHI = 1  # phi_j [rad] (eq. 35)
DEGREE = 9  # Hermite segments of degree 9: value and derivatives 1-4 at both ends (C4)
T_P = 2  # rows 2..11: phi(M) on interval j as sum c_k t^k, t = M - M_j
T_L = T_P + DEGREE + 1  # rows 12..21: l(1,0)(M) below row 1 (interval 0 only), same form
T_Y = T_L + DEGREE + 1  # rows 22..31: dU_y(M) from row 1 on (intervals 1..n), same form
T_Q = T_Y + DEGREE + 1  # integral of phi(M) dM from 0 to M_j
T_HEIGHT = T_Q + 1  # H_k in column 0
N_TABLE_ROWS = T_HEIGHT + 1


@njit(**KERNEL, inline="always")
def _poly(table, row, j, t):
    """Value and first two derivatives at t of the degree-9 polynomial in rows row.. of column j."""
    p = 0.0
    dp = 0.0
    ddp = 0.0
    for k in range(DEGREE, -1, -1):
        ddp = ddp * t + 2.0 * dp
        dp = dp * t + p
        p = p * t + table[row + k, j]
    return p, dp, ddp


@njit(**KERNEL, inline="always")  # inlined into the evaluation: 9.1 -> 8.0 us at K1W0J0
def law_at(table, phi):
    """The law at the bending angle magnitude ``phi >= 0`` [rad]: ``(M, dM/dphi, M/phi, l10, g, h, V)``.

    ``g = l10'(phi) / phi`` and ``h = (l10''(phi) - g) / phi^2`` are the even functions of phi that the
    Jacobian and the velocity terms of the bending coordinates need (``d l10 / d phi_k = g phi_k``,
    ``d2 l10 / d phi_j d phi_k = g delta_jk + h phi_j phi_k``; both 0 at phi = 0); ``V`` is the
    potential, the integral of M dphi from 0.  See :class:`EquivalentPedestalLaw`."""
    n = table.shape[1]  # intervals: the origin's, one per row after it, the continuation
    j = 0
    while j < n - 1 and table[T_PHI, j + 1] <= phi:
        j += 1
    if j < n - 1:
        t = (phi - table[T_PHI, j]) / (table[T_PHI, j + 1] - table[T_PHI, j]) * (
            table[T_MOMENT, j + 1] - table[T_MOMENT, j])
    else:
        t = (phi - table[T_PHI, j]) / table[T_P + 1, j]
    scale = table[T_MOMENT, j] + abs(t) + 1e-300
    for _ in range(60):  # Newton on phi(M) = phi: phi(M) is increasing (checked when the law is made)
        p = 0.0
        dp = 0.0
        for k in range(DEGREE, -1, -1):
            dp = dp * t + p
            p = p * t + table[T_P + k, j]
        step = (p - phi) / dp
        t -= step
        if abs(step) <= 2e-16 * scale:
            break
    _, dp, ddp = _poly(table, T_P, j, t)
    moment = table[T_MOMENT, j] + t
    dm = 1.0 / dp  # dM/dphi of the inverse function
    ddm = -ddp * dm * dm * dm
    if j == 0:  # below row 1: l(1,0)(M) directly
        length, dl_m, ddl_m = _poly(table, T_L, j, t)
        dl = dl_m * dm
        ddl = ddl_m * dm * dm + dl_m * ddm
    else:  # from row 1 on: eq. (36) with the interpolated dU_y, l = H - dU_y(M(phi)) / tan(phi)
        yv, dy, ddy = _poly(table, T_Y, j, t)
        yp = dy * dm  # d dU_y / d phi
        ypp = ddy * dm * dm + dy * ddm
        sn = math.sin(phi)
        cs = math.cos(phi)
        length = table[T_HEIGHT, 0] - yv * cs / sn
        dl = -yp * cs / sn + yv / (sn * sn)
        ddl = -ypp * cs / sn + 2.0 * yp / (sn * sn) - 2.0 * yv * cs / (sn * sn * sn)
    q = table[T_Q, j]
    tk = t
    for k in range(DEGREE + 1):  # integral of phi(M) dM over [M_j, M], exact for the polynomial
        q += table[T_P + k, j] * tk / (k + 1)
        tk *= t
    potential = moment * phi - q  # V = integral of M dphi = M phi - integral of phi dM
    if phi > 0.0:
        g = dl / phi
        h = (ddl - g) / (phi * phi)
        secant = moment / phi
    else:  # the limits: l(1,0) is flat to fourth order at 0 (see the class), M ~ phi / phi'(0)
        g = 0.0
        h = 0.0
        secant = dm
    return moment, dm, secant, length, g, h, potential
