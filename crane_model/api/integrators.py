"""Integrators over any ``f(t, y)``: RK4's Butcher tableau as data, a generic
explicit Runge-Kutta step and RK4's stability limit.

The compiled crane loop (``stepping.rk4_step``) is the fused form of
``rk_step`` with ``RK4``; ``tests`` check the two agree.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import numpy as np


class ButcherTableau(NamedTuple):
    a: np.ndarray
    b: np.ndarray
    c: np.ndarray


RK4 = ButcherTableau(
    a=np.array([[0, 0, 0, 0], [0.5, 0, 0, 0], [0, 0.5, 0, 0], [0, 0, 1.0, 0]], dtype=float),
    b=np.array([1 / 6, 1 / 3, 1 / 3, 1 / 6]),
    c=np.array([0.0, 0.5, 0.5, 1.0]),
)


def rk_step(f: Callable[[float, np.ndarray], np.ndarray], t: float, y: np.ndarray, h: float,
            tableau: ButcherTableau = RK4) -> np.ndarray:
    """One explicit Runge-Kutta step; returns the new state (y is not touched)."""
    stages = []
    for i in range(len(tableau.b)):
        yi = y + h * sum(tableau.a[i, j] * stages[j] for j in range(i)) if i else y
        stages.append(np.asarray(f(t + tableau.c[i] * h, yi), dtype=float))
    return y + h * sum(bi * k for bi, k in zip(tableau.b, stages, strict=True))


def rk4_amplification(z: np.ndarray) -> np.ndarray:
    """|R(z)| of classical RK4, R(z) = 1 + z + z^2/2 + z^3/6 + z^4/24."""
    return np.abs(1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24)


def rk4_stability_limit(eigenvalues: np.ndarray, *, ignore_below: float = 1e-6) -> float:
    """Largest step h for which every eigenvalue's hλ lies in RK4's stability region.

    Eigenvalues with |λ| below ``ignore_below`` (rigid-body drift) or with a
    positive real part (a physical instability no step size cures) are skipped.
    Returns ``inf`` when nothing limits the step.
    """
    limit = np.inf
    for lam in np.asarray(eigenvalues, dtype=complex):
        size = abs(lam)
        if size < ignore_below or lam.real > 1e-9 * size:
            continue
        lo, hi = 0.0, 3.0 / size  # RK4's region lies within |z| < 2.8
        if rk4_amplification(np.array(hi * lam)) <= 1.0:
            limit = min(limit, hi)
            continue
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            if rk4_amplification(np.array(mid * lam)) <= 1.0:
                lo = mid
            else:
                hi = mid
        limit = min(limit, lo)
    return float(limit)
