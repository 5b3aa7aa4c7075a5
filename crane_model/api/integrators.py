"""Integrators over any ``f(t, y)``: RK4's Butcher tableau as data and a generic
explicit Runge-Kutta step (RK4's stability limit is the set-up kernel's,
``kernels.init_kernels.rk4_stability_limit``).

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
