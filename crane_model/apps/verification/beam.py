"""The structure's division against beam theory: each component alone (pedestal K, frame W, boom J) as
a cantilever against Euler-Bernoulli bending and St Venant torsion: the first frequencies converging
as the number of sdes grows, the tip deflection under a tip force, the tip rotation under an end
moment."""

from __future__ import annotations

import functools
import itertools
import math
from typing import NamedTuple

import numpy as np

from ...api.compile import compile_model, pedestal_section
from ...api.discretization import divide_beam
from ...api.simulate import Simulator
from ...api.spec import CraneSpec, load_spec
from ...kernels import dynamics as D
from .core import CheckResult, Figure, Series, table

FIRST_ROOT = 1.8751  # beta_1 L of a clamped-free beam: cos(bL) cosh(bL) = -1
DIVISIONS = (2, 5, 10)
STRUCTURES = ("pedestal", "frame", "boom")
ROTATION_DIVISION = 5  # the tip rotation is exact for any n
UNIT = {a: np.eye(3)[i] for i, a in enumerate("xyz")}
NO_LOAD = np.zeros(3)
NO_LOAD.setflags(write=False)


class Beam(NamedTuple):
    """A component as a beam: its length, mass per length, the bending stiffness about each axis it
    bends about, its own axis, and (when it twists) the axis, GJ and rho I_p of its torsion."""

    length: float
    mass_per_length: float
    bending: dict[str, float]
    axis: str
    twist: str | None = None
    torsion: float | None = None
    polar_inertia: float | None = None  # rho I_p per length

    def rigidities(self) -> dict[str, float]:
        """EI about each bending axis and GJ about the twist axis."""
        out = dict(self.bending)
        if self.twist is not None:
            out[self.twist] = self.torsion
        return out


@functools.cache
def _spec() -> CraneSpec:
    # gravity nearly off: beam theory has no self-weight (P-delta) term
    return load_spec(overrides={"environment": {"gravity": 1e-9}})


@functools.cache
def beams() -> dict[str, Beam]:
    """The three components of the default crane as beams."""
    spec = _spec()
    area, second_moment, polar = pedestal_section(spec)
    p, f, b = spec.pedestal, spec.frame, spec.boom
    ei = p.youngs_modulus * second_moment
    return {
        # vertical (z), bends about x and y (the same tube), twists about z
        "pedestal": Beam(p.height, p.density * area, {"x": ei, "y": ei}, "z", "z", p.shear_modulus * polar,
                         p.density * polar),
        "frame": Beam(f.height, f.mass_per_length, {"y": f.bending_stiffness}, "z"),  # the boom plane only (eq. 21)
        # horizontal (x), twists about x
        "boom": Beam(b.length, b.mass_per_length, {"y": b.bending_stiffness_luffing, "z": b.bending_stiffness_slewing},
                     "x", "x", b.torsional_stiffness, b.mass_per_length * b.radius_of_gyration_polar**2),
    }


@functools.cache
def _model(structure: str, n: int):
    name = {"pedestal": f"K{n}W0J0", "frame": f"K0W{n}J0", "boom": f"K0W0J{n}"}[structure]
    return compile_model(_spec(), name, structure=structure)


def _cantilever(structure: str, n: int):
    """The component alone with n sdes, clamped at its foot (the model compiled once, a fresh simulator)."""
    model = _model(structure, n)
    return model, Simulator(model, base_motion="none", internal_step=0.0)


def _tip(model, data) -> tuple[int, np.ndarray]:
    """The tip element and the tip point in {0} (the far end of the last element)."""
    b = len(model.bodies) - 1
    beam = beams()[model.structure]
    local = np.zeros(3)
    n = getattr(model.discretization, model.structure)
    local["xyz".index(beam.axis)] = divide_beam(beam.length, n)[0][-1].length
    return b, data.pos[b] + data.R[b] @ local


def _static_tip(model, sim, force=NO_LOAD, moment=NO_LOAD):
    """The static state under a tip force and an end moment (fixed in {0}): Newton on F(q) + J^T w = 0
    with a finite-difference stiffness; returns the tip element's rotation matrix and the tip point."""
    data = sim.data
    y = sim.y
    data.drv[:] = 0.0
    ns = model.n_struct

    def generalized_force(q):
        y[:ns] = q
        D.mass_and_rhs(model.kernel, data, 0.0, y)
        b, tip = _tip(model, data)
        r = tip - data.pos[b]
        jw = data.Jw[b, :, :ns]
        jp = data.Jo[b, :, :ns] + np.cross(jw.T, r).T  # the tip point's velocity Jacobian, Jo + Jw x r
        return data.F[:ns].copy() + jp.T @ force + jw.T @ moment  # the loads' virtual work

    q = np.zeros(ns)
    for _ in range(6):
        r = generalized_force(q)
        K = np.column_stack([(generalized_force(q + 1e-7 * e) - r) / 1e-7 for e in np.eye(ns)])
        q -= np.linalg.solve(K, r)
    generalized_force(q)
    b, tip = _tip(model, data)
    return data.R[b].copy(), tip


def _first_frequencies(model, sim) -> tuple[dict[str, float], float]:
    """The lowest undamped frequency (rad/s) of each family of modes, named by the sde axis (x, y, z)
    of its coordinates: eq. (32) linearised at the straight rest state, A q'' + C q = 0 (gravity
    off), over each family's coordinates. The families decouple there (a straight beam's bending
    planes and its torsion do not share kinetic energy); also returns the largest coupling entry of
    the mass matrix relative to its largest entry, which must be below 1e-12."""
    ns = model.n_struct
    A = sim.mass_matrix()
    C = np.diag(sim.data.stiffness[:ns])
    names = model.coordinate_names[:ns]
    lowest: dict[str, float] = {}
    coupling = 0.0
    for family in "xyz":
        idx = [i for i, n in enumerate(names) if n.endswith("_" + family)]
        if not idx:
            continue
        rest = [i for i in range(ns) if i not in idx]
        coupling = max(coupling, np.abs(A[np.ix_(idx, rest)]).max(initial=0.0) / np.abs(A).max())
        w2 = np.linalg.eigvals(np.linalg.solve(A[np.ix_(idx, idx)], C[np.ix_(idx, idx)]))
        lowest[family] = math.sqrt(w2.real.min())
    return lowest, float(coupling)


def exact_frequencies(structure: str) -> dict[str, float]:
    """Euler-Bernoulli bending in each plane, beta_1^2 sqrt(EI / (mu L^4)), and the St Venant shaft's
    first torsion mode, pi / 2 sqrt(GJ / (rho I_p L^2)), by the axis of their rotations."""
    beam = beams()[structure]
    out = {a: FIRST_ROOT**2 * math.sqrt(ei / (beam.mass_per_length * beam.length**4)) for a, ei in beam.bending.items()}
    if beam.twist is not None:
        out[beam.twist] = math.pi / 2 * math.sqrt(beam.torsion / (beam.polar_inertia * beam.length**2))
    return out


def _twist(structure: str) -> str | None:
    return beams()[structure].twist


def _family(structure: str, axis: str) -> str:
    return "torsion" if axis == _twist(structure) else f"bending {axis}"


def beam_frequencies() -> CheckResult:
    """First frequency of every mode family (bending in each plane, torsion) of each component alone
    as its division is refined (n = 2, 5, 10)."""
    values: dict[str, float] = {}
    rows, series = [], []
    passed = True
    worst = (0.0, "")
    coupling = 0.0
    for structure in STRUCTURES:
        exact = exact_frequencies(structure)
        omega = {}
        for n in DIVISIONS:
            omega[n], c = _first_frequencies(*_cantilever(structure, n))
            coupling = max(coupling, c)
        for axis, ref in exact.items():
            key = f"{structure}_{axis}"
            errors = {n: omega[n][axis] / ref - 1 for n in DIVISIONS}
            e = [abs(errors[n]) for n in DIVISIONS]
            converges = all(a > b for a, b in itertools.pairwise(e))
            ok = e[-1] < 0.01 and converges
            passed &= ok
            if e[-1] >= abs(worst[0]):
                worst = (errors[DIVISIONS[-1]], f"{structure} {_family(structure, axis)}")
            values[f"{key}_exact"] = ref
            values.update({f"{key}_error_{n}": errors[n] for n in DIVISIONS})
            values[f"{key}_converges"] = float(converges)
            rows.append((structure, _family(structure, axis), f"{ref:.4f}",
                         *(f"{omega[n][axis]:.4f} ({errors[n]:+.3%})" for n in DIVISIONS),
                         "yes" if converges else "NO"))
            # bending x, bending y and torsion marked apart: some families share their errors exactly
            style = {"x": "o-", "y": "s--", "z": "^:"}[axis] if axis != _twist(structure) else "d-."
            series.append(Series(f"{structure} {_family(structure, axis)}", np.array(DIVISIONS, float), np.array(e),
                                 style))
    values["coupling"] = coupling
    passed &= coupling < 1e-12
    finest = DIVISIONS[-1]
    return CheckResult(
        title="Cantilever first frequencies (Euler-Bernoulli, St Venant)",
        checked="lowest undamped frequency of each mode family (bending in every plane the component bends in, "
                "torsion) of the pedestal, frame and boom alone, linearised at rest (gravity off), n = "
                + ", ".join(map(str, DIVISIONS)) + " sdes",
        reference="Euler-Bernoulli cantilever, omega_1 = 1.8751^2 sqrt(EI / (mu L^4)); St Venant shaft, "
                  "omega_1 = pi / 2 sqrt(GJ / (rho I_p L^2))",
        tolerance=f"|error| < 1 % at n = {finest} and |error| falling as n grows, every family (the division's "
                  "error plus the elements' rotary inertia m r_g^2, which beam theory leaves out: about "
                  "(beta_1 r_g / L)^2 / 2, 0.26 % for the frame); families decoupled in the mass matrix (< 1e-12)",
        measured=f"worst error at n = {finest} {worst[0]:+.3%} ({worst[1]}); all converge: "
                 f"{'yes' if all(values[k] for k in values if k.endswith('_converges')) else 'no'}; "
                 f"coupling {coupling:.1e}",
        passed=bool(passed),
        values=values,
        details=table(("component", "family", "exact (rad/s)", *(f"n = {n} (rad/s, error)" for n in DIVISIONS),
                       "converges"), rows),
        figures=(Figure("convergence", "Cantilevers: first frequencies against beam theory", "sdes in the component n",
                        "|omega_1 / omega_beam - 1|", tuple(series), logx=True, logy=True),),
    )


def beam_tip_deflection() -> CheckResult:
    """Static tip deflection of each component alone under a tip force, in each bending plane, n = 2, 5, 10."""
    values: dict[str, float] = {}
    rows = []
    passed = True
    worst = 0.0
    for structure in STRUCTURES:
        beam = beams()[structure]
        for axis, ei in beam.bending.items():
            # a bending rotation about `axis` moves the tip along axis x beam axis
            direction = np.cross(UNIT[axis], UNIT[beam.axis])
            load = 1e-4 * 2.0 * ei / beam.length**2  # tip rotation P L^2 / (2 E I) = 1e-4 rad
            exact = load * beam.length**3 / (3.0 * ei)
            key = f"{structure}_{axis}"
            errors = []
            for n in DIVISIONS:
                model, sim = _cantilever(structure, n)
                _, before = _tip(model, sim.data)
                _, tip = _static_tip(model, sim, force=load * direction)
                ratio = (tip - before) @ direction / exact
                division = 1 - 1 / (4 * n * n)
                deviation = ratio - division
                worst = max(worst, abs(deviation))
                errors.append(ratio - 1)
                passed &= abs(deviation) <= 1e-6
                values[f"{key}_ratio_{n}"] = ratio
                rows.append((structure, f"about {axis}", n, f"{exact:.4e}", f"{ratio - 1:+.4%}", f"{division - 1:+.4%}",
                             f"{deviation:+.1e}"))
            converges = all(abs(a) > abs(b) for a, b in itertools.pairwise(errors))
            passed &= converges
            values[f"{key}_exact"] = exact
            values[f"{key}_converges"] = float(converges)
    values["worst_deviation"] = worst
    return CheckResult(
        title="Cantilever tip deflection under a tip force (Euler-Bernoulli)",
        checked="static tip deflection of the pedestal, frame and boom alone under a tip force in each bending plane "
                "(the load turning the tip by 1e-4 rad), n = " + ", ".join(map(str, DIVISIONS)) + " sdes",
        reference="Euler-Bernoulli, delta = P L^3 / (3 E I); the classical division's springs (EI n / L at the middle "
                  "of each of n segments) give exactly P L^3 / (3 E I) (1 - 1 / (4 n^2)) in the linear limit "
                  "(the sum of (k + 1/2)^2 over k < n is n^3 / 3 - n / 12): -6.25 %, -1 %, -0.25 % for n = 2, 5, 10",
        tolerance="delta / delta_EB within 1e-6 of 1 - 1 / (4 n^2) (at 1e-4 rad the geometric nonlinearity "
                  "stays below 1e-7 relative; the Newton solve's finite-difference stiffness), and |error| "
                  "against P L^3 / (3 E I) falling as n grows",
        measured=f"largest deviation from the division's factor {worst:.1e}",
        passed=bool(passed),
        values=values,
        details=table(("component", "bending", "n", "P L^3 / (3 E I) (m)", "error vs EB", "1 - 1/(4 n^2) - 1",
                       "deviation"), rows),
    )


def beam_tip_rotation() -> CheckResult:
    """Static tip rotation of each component alone under an end moment about each axis it bends or
    twists about (n = 5)."""
    values: dict[str, float] = {}
    rows = []
    passed = True
    worst = worst_coupling = 0.0
    n = ROTATION_DIVISION
    for structure in STRUCTURES:
        beam = beams()[structure]
        model, sim = _cantilever(structure, n)
        for axis, rigidity in beam.rigidities().items():
            moment = 1e-4 * rigidity / beam.length
            R, _ = _static_tip(model, sim, moment=moment * UNIT[axis])
            rotation = 0.5 * np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])  # small angles
            exact = moment * beam.length / rigidity
            error = rotation @ UNIT[axis] / exact - 1
            coupling = max(abs(rotation @ UNIT[a]) for a in "xyz" if a != axis)
            passed &= abs(error) <= 1e-6 and coupling < 1e-9
            worst, worst_coupling = max(worst, abs(error)), max(worst_coupling, coupling)
            key = f"{structure}_{axis}"
            values.update({f"{key}_rotation": float(rotation @ UNIT[axis]), f"{key}_exact": exact,
                           f"{key}_error": error, f"{key}_coupling": coupling})
            formula = "T L / (G J)" if axis == beam.twist else "M L / (E I)"
            rows.append((structure, f"{_family(structure, axis)} (about {axis})", formula, f"{exact:.6e}",
                         f"{error:+.1e}", f"{coupling:.1e}"))
    values["worst_error"], values["worst_coupling"] = worst, worst_coupling
    return CheckResult(
        title="Cantilever tip rotation under an end moment (Euler-Bernoulli, St Venant)",
        checked=f"static rotation of the tip of the pedestal, frame and boom alone (n = {n}) under an end moment about "
                "each axis it bends or twists about (the moment turning the tip by 1e-4 rad)",
        reference="Euler-Bernoulli bending, theta = M L / (E I); St Venant torsion, theta = T L / (G J); exact for "
                  "any division (the moment is uniform and the sdes' springs are in series)",
        tolerance="1e-6 relative (at 1e-4 rad the rotations' non-commutativity, ~1e-8, stays out; the Newton "
                  "solve's finite-difference stiffness); the rotation about the other axes < 1e-9 rad (no coupling)",
        measured=f"largest error {worst:.1e}, largest rotation about another axis {worst_coupling:.1e} rad",
        passed=bool(passed),
        values=values,
        details=table(("component", "load", "reference", "exact (rad)", "error", "other axes (rad)"), rows),
    )
