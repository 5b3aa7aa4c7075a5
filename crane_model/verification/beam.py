"""The structure's division against beam theory: a pedestal-only cantilever against Euler-Bernoulli."""

from __future__ import annotations

import itertools
import math

import numpy as np

from .. import dynamics as D
from ..compile import compile_model, pedestal_section
from ..layout import Par
from ..simulate import Simulator
from ..spec import CraneSpec, load_spec
from .core import CheckResult, Figure, Series, table

FIRST_ROOT = 1.8751  # beta_1 L of a clamped-free beam: cos(bL) cosh(bL) = -1
PEDESTAL_DIVISIONS = (2, 5, 10)


def _weightless() -> CraneSpec:
    # gravity nearly off: beam theory has no self-weight (P-delta) term
    return load_spec(overrides={"environment": {"gravity": 1e-9}})


def _cantilever(spec: CraneSpec, n: int):
    model = compile_model(spec, f"K{n}W0J0", structure="pedestal")
    return model, Simulator(model, base_motion="none", internal_step=0.0)


def _first_bending_frequency(sim: Simulator) -> float:
    ev = np.linalg.eigvals(sim.linearize())
    return float(np.min(np.abs(ev.imag[ev.imag > 1e-6])))


def pedestal_bending_frequency() -> CheckResult:
    """First bending frequency of the pedestal alone (a clamped tube) as its division is refined."""
    spec = _weightless()
    area, second_moment, _ = pedestal_section(spec)
    p = spec.pedestal
    exact = FIRST_ROOT**2 * math.sqrt(p.youngs_modulus * second_moment / (p.density * area * p.height**4))
    omega = {n: _first_bending_frequency(_cantilever(spec, n)[1]) for n in PEDESTAL_DIVISIONS}
    errors = {n: omega[n] / exact - 1 for n in PEDESTAL_DIVISIONS}
    finest = PEDESTAL_DIVISIONS[-1]
    converges = all(abs(errors[a]) > abs(errors[b]) for a, b in itertools.pairwise(PEDESTAL_DIVISIONS))
    rows = [(f"K{n}", f"{omega[n]:.4f}", f"{errors[n]:+.3%}") for n in PEDESTAL_DIVISIONS]
    return CheckResult(
        title="Pedestal bending frequency (Euler-Bernoulli)",
        checked="lowest bending frequency of the linearised pedestal-only model (gravity off), K2, K5, K10",
        reference=f"Euler-Bernoulli cantilever, omega_1 = 1.8751^2 sqrt(EI/(rho A L^4)) = {exact:.4f} rad/s",
        tolerance="|error| < 1 % at K10 (the lumped division's error at ten sdes), and |error| falling as n grows",
        measured=f"error {errors[finest]:+.3%} at K{finest} ({', '.join(f'K{n} {errors[n]:+.2%}' for n in omega)})",
        passed=abs(errors[finest]) < 0.01 and converges,
        values={"exact": exact, **{f"error_{n}": errors[n] for n in PEDESTAL_DIVISIONS}, "converges": float(converges)},
        details=table(("division", "omega_1 (rad/s)", "error"), rows),
        figures=(Figure("convergence", "Pedestal: first bending frequency against Euler-Bernoulli",
                        "sdes in the pedestal n", "|omega_1 / omega_EB - 1|",
                        (Series("RFEM division", np.array(PEDESTAL_DIVISIONS, float),
                                np.abs([errors[n] for n in PEDESTAL_DIVISIONS])),), logx=True, logy=True),),
    )


def pedestal_tip_rotation() -> CheckResult:
    """Static rotation of the pedestal's top under an end moment about x, K10."""
    spec = _weightless()
    model, sim = _cantilever(spec, 10)
    area, second_moment, _ = pedestal_section(spec)
    p = spec.pedestal
    moment = 4.0e7  # N m: a tilt of ~0.5 mrad, well inside the linear range
    data = sim.data
    y = sim.y
    data.drv[:] = 0.0
    ns = model.n_struct
    top = int(model.kernel.par[Par.TOP_BODY])

    def generalized_force(q):
        y[:ns] = q
        D.mass_and_rhs(model.kernel, data, 0.0, y)
        return data.F[:ns].copy() + data.Jw[top, 0, :ns] * moment  # the moment's virtual work: J_w^T M

    q = np.zeros(ns)
    for _ in range(8):  # Newton on F(q) = 0 with a finite-difference stiffness
        r = generalized_force(q)
        K = np.column_stack([(generalized_force(q + 1e-7 * e) - r) / 1e-7 for e in np.eye(ns)])
        q -= np.linalg.solve(K, r)
    generalized_force(q)
    tilt = math.asin(-data.R[top][1, 2])  # rotation of the top plane about x
    exact = moment * p.height / (p.youngs_modulus * second_moment)
    error = tilt / exact - 1
    return CheckResult(
        title="Pedestal tip rotation (Euler-Bernoulli)",
        checked=f"static rotation of the pedestal top under an end moment M = {moment:.3g} N m about x (K10)",
        reference=f"Euler-Bernoulli, theta = M L / (E I) = {exact:.6e} rad (exact for any division: the moment is "
                  "uniform, each sde carries it)",
        tolerance="1e-4 relative (the Newton solve's finite-difference stiffness and the small-angle asin)",
        measured=f"theta = {tilt:.6e} rad, error {error:+.2e}",
        passed=abs(error) <= 1e-4,
        values={"tilt": tilt, "exact": exact, "error": error},
    )
