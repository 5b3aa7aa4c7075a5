"""Reference equations of motion: the paper's trace formulas, literally.

For every rigid element with transformation T = 0T(t) * T-bar(q) (eq. 9) and
pseudo-inertia matrix H:

    a_kj = tr(T_k H T_j^T)                                          (eq. 9)
    e_k  = tr(T_k H [0T (sum_jl T-bar_jl z'_j z'_l + T-bar_s s'')
                     + 2 0T' T-bar' + 0T'' T-bar]^T)                 (eq. 9, base terms)
    g_k  = m g theta_3 T_k r_C                                      (eq. 11)

with the prescribed slew angle s among the coordinates z of the chain, plus
the sde terms (eqs. 14, 17), the ropes (eqs. 25-27) through the points'
derivatives T_k r, and the load (eqs. 28-30).  Slow (pure numpy, 4x4
products) and written for readability: it checks the compiled form.
"""

from __future__ import annotations

import math

import numpy as np

from ..kernels import dynamics as D
from ..kernels.forces import contact_force, motor_torque, rope_tension
from ..kernels.kinematics import harmonic_motion, input_motion
from ..kernels.layout import BaseMotion, Drive, Par, Point, Sim
from .compile import pedestal_section
from .equivalent_pedestal import equivalent_law, equivalent_pedestal
from .model import CraneModel

THETA3 = np.array([0.0, 0.0, 1.0, 0.0])


def skew4(axis) -> np.ndarray:
    """Omega matrix: d Rot(a, q)/dq = Rot(a, q) Omega (4x4 homogeneous)."""
    x, y, z = axis
    out = np.zeros((4, 4))
    out[:3, :3] = [[0, -z, y], [z, 0, -x], [-y, x, 0]]
    return out


def rot4(axis, angle) -> np.ndarray:
    a = np.asarray(axis, dtype=float)
    k = skew4(a)[:3, :3]
    out = np.eye(4)
    out[:3, :3] = np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * (k @ k)
    return out


def trans4(offset) -> np.ndarray:
    out = np.eye(4)
    out[:3, 3] = offset
    return out


def pseudo_inertia(mass: float, com, central) -> np.ndarray:
    """H = integral of r r^T dm over the element, in its own frame (4x4)."""
    c = np.asarray(com, dtype=float)
    inertia_origin = np.reshape(central, (3, 3)) + mass * (c @ c * np.eye(3) - np.outer(c, c))
    H = np.zeros((4, 4))
    H[:3, :3] = 0.5 * np.trace(inertia_origin) * np.eye(3) - inertia_origin
    H[:3, 3] = H[3, :3] = mass * c
    H[3, 3] = mass
    return H


def euler_transform(eta, eta_d, eta_dd):
    """0T, its first and second time derivatives for R = Rz(yaw) Ry(pitch) Rx(roll)."""
    axes = ((1.0, 0, 0), (0, 1.0, 0), (0, 0, 1.0))
    # factors in application order: Rz(yaw), Ry(pitch), Rx(roll)
    order = (5, 4, 3)
    factors = [rot4(axes[i - 3], eta[i]) for i in order]

    def product(d1=None, d2=None):
        out = np.eye(4)
        for k, f in enumerate(factors):
            m = f
            if k == d1:
                m = m @ skew4(axes[order[k] - 3])
            if k == d2:
                m = m @ skew4(axes[order[k] - 3])
            out = out @ m
        return out

    T = product()
    T[:3, 3] = eta[:3]
    Td = np.zeros((4, 4))
    Tdd = np.zeros((4, 4))
    for a in range(3):
        Td += product(a) * eta_d[order[a]]
        Tdd += product(a) * eta_dd[order[a]]
        for b in range(3):
            Tdd += product(a, b) * eta_d[order[a]] * eta_d[order[b]]
    Td[:3, 3] = eta_d[:3]
    Tdd[:3, 3] = eta_dd[:3]
    Td[3, :] = Tdd[3, :] = 0.0
    return T, Td, Tdd


class _Element:
    """An element's T-bar(q) = product of its chain's factors, with the first and second derivatives
    T-bar_j, T-bar_jl by the product rule.  A factor is a rotation Rot(axis, q_c), or a translation
    whose offset may follow l(1,0)(q) (the equivalent pedestal: ``slide`` = d offset_z / d l)."""

    def __init__(self, model: CraneModel, index: int, q: np.ndarray, offsets, eq=None):
        chain = []
        b = index
        while b >= 0:
            chain.append(b)
            b = model.bodies[b].parent
        # each factor: (matrix, {c: d matrix / d q_c}, {(c, d): d2 matrix / d q_c d q_d})
        self.factors: list[tuple[np.ndarray, dict, dict]] = []
        for b in reversed(chain):
            body = model.bodies[b]
            slide = eq.slide.get(b, 0.0) if eq is not None else 0.0
            if slide:
                e = np.zeros((4, 4))
                e[2, 3] = slide
                first = {c: e * eq.dl[c] for c in eq.dl}
                second = {(c, d): e * eq.ddl[c, d] for c in eq.dl for d in eq.dl}
                self.factors.append((trans4(offsets[b]), first, second))
            else:
                self.factors.append((trans4(offsets[b]), {}, {}))
            for axis, c in body.rotations:
                m = rot4(axis, q[c])
                om = skew4(axis)
                self.factors.append((m, {c: m @ om}, {(c, c): m @ om @ om}))
        coords = sorted({c for _, first, _ in self.factors for c in first})
        self.coords = coords
        value = np.eye(4)
        d1 = {c: np.zeros((4, 4)) for c in coords}
        d2 = {(c, d): np.zeros((4, 4)) for c in coords for d in coords}
        for m, first, second in self.factors:  # (P F)_jl = P_jl F + P_j F_l + P_l F_j + P F_jl
            z = np.zeros((4, 4))
            d2 = {(c, d): d2[c, d] @ m + d1[c] @ first.get(d, z) + d1[d] @ first.get(c, z)
                  + value @ second.get((c, d), z) for c, d in d2}
            d1 = {c: d1[c] @ m + value @ first.get(c, z) for c in coords}
            value = value @ m
        self.value, self.d1, self.d2 = value, d1, d2


class _EquivalentPedestal:
    """l(1,0)(q) and its derivatives by the chain rule of phi = |(q_0, q_1)|, from the law of the spec
    (``EquivalentPedestalLaw``), and the pseudo-inertia of a tube segment of length L."""

    def __init__(self, model: CraneModel, q: np.ndarray):
        spec = model.spec
        ped = spec.pedestal
        _, second_moment, _ = pedestal_section(spec)
        self.law = equivalent_law(equivalent_pedestal(spec.equivalent_pedestal.fem_table, ped.height,
                                                      ped.flange_radius),
                                  ped.height, ped.youngs_modulus * second_moment / ped.height)
        x = q[:2]
        phi = float(np.hypot(*x))
        self.phi = phi
        self.l = self.law.l10(phi)
        d1, d2 = self.law.dl10(phi), self.law.d2l10(phi)
        self.dl = {c: d1 * x[c] / phi if phi > 0 else 0.0 for c in range(2)}
        self.ddl = {(c, d): (d2 * x[c] * x[d] / phi**2 + d1 * ((c == d) / phi - x[c] * x[d] / phi**3))
                    if phi > 0 else 0.0 for c in range(2) for d in range(2)}
        k = model.kernel
        self.slide = {int(k.par[Par.EQ_BODY]): 1.0, int(k.par[Par.EQ_TOP]): -1.0}
        self.height = ped.height
        self.mu = k.par[Par.PEDESTAL_LINEAR_DENSITY]
        self.polar = k.par[Par.PEDESTAL_POLAR]

    def tube(self, length: float, direction: float) -> tuple[np.ndarray, np.ndarray]:
        """H = integral of r r^T dm of a tube segment on the z axis from 0 to ``direction`` L, and dH/dL."""
        mu, half = self.mu, 0.5 * self.polar  # integral of x^2 dm per length = rho J / 2 = rho I
        H = np.diag([half * length, half * length, mu * length**3 / 3.0, mu * length])
        H[2, 3] = H[3, 2] = direction * mu * length**2 / 2.0
        dH = np.diag([half, half, mu * length**2, mu])
        dH[2, 3] = dH[3, 2] = direction * mu * length
        return H, dH


def reference_mass_and_rhs(model: CraneModel, data: D.SimData, t: float,
                           y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A (structure block) and F (all coordinates) of eq. (32) from the trace formulas, with the
    drive values ``data.drv``.

    ``data`` supplies the lengths, masses and stiffnesses of the classical division (the model's).
    The equivalent pedestal (section 4) takes its own from the spec's law at ``y``: l(1,0)(q) in the
    offsets (the factors' derivatives carry dl/dq and d2l/dq2), the tube segments' pseudo-inertia
    H(q) of lengths l and H_k - l, and the Lagrange terms such an H(q) adds,
    tr(T_k H' T'^T) - 1/2 tr(T' H_k T'^T) + g theta_3 T H_k e_4 (module docstring of ``dynamics``).
    """
    k = model.kernel
    ns, nq = model.n_struct, model.nq
    q, qd = y[:nq], y[nq:]
    drv = data.drv
    qdd_prescribed = np.zeros(nq)
    qdd_prescribed[model.i_slew] = drv[Drive.ACC_SLEW]
    offsets = data.offset
    masses = data.mass
    coms = data.com
    inertias = data.inertia
    stiffness = data.stiffness
    damping = data.damping
    points_local = data.point_local
    g = k.par[Par.GRAVITY]

    eta = np.zeros((3, 6))
    mode = int(data.sim[Sim.BASE_MODE])
    if mode == BaseMotion.INPUT:
        input_motion(data.base_in, t, eta)
    else:
        start = k.base_harmonic_start
        harmonic_motion(k.base_harmonics[start[mode] : start[mode + 1]], t, eta)
    T0, T0d, T0dd = euler_transform(*eta)

    eq = _EquivalentPedestal(model, q) if k.par[Par.EQUIVALENT] > 0 else None
    if eq is not None:  # the lengths, masses and potential follow l(1,0)(q) (section 4)
        offsets = np.array(offsets, dtype=float)
        offsets[int(k.par[Par.EQ_BODY]), 2] = eq.l  # the joint
        eq_top = int(k.par[Par.EQ_TOP])  # rfe(1,1), framed at the top, reaching down to the joint
        offsets[eq_top, 2] = eq.height - eq.l
    A = np.zeros((ns, ns))
    F = np.zeros(nq)
    elements = [_Element(model, b, q, offsets, eq) for b in range(len(model.bodies))]
    for b, el in enumerate(elements):
        varying = eq is not None and b in (0, eq_top)
        if not any(c < ns for c in el.coords) and not varying:
            continue  # rfe (1,0) and elements fixed to the base: no coordinates (section 2.1)
        H = pseudo_inertia(masses[b], coms[b], inertias[b])
        dH = {}
        if varying:  # H(q) of a tube segment of length l or H - l: dH/dq_c = dH/dL dL/dl dl/dq_c
            sign = 1.0 if b == 0 else -1.0
            H, dH_dL = eq.tube(eq.l, 1.0) if b == 0 else eq.tube(eq.height - eq.l, -1.0)
            dH = {c: sign * dH_dL * eq.dl[c] for c in range(2)}
        Tbar = el.value
        Tbar_j = el.d1
        Tbar_dot = sum((Tbar_j[c] * qd[c] for c in el.coords), np.zeros((4, 4)))
        T_k = {c: T0 @ Tbar_j[c] for c in el.coords if c < ns}
        inner = sum((el.d2[j, l] * qd[j] * qd[l] for j in el.coords for l in el.coords), np.zeros((4, 4)))
        inner = inner + sum((Tbar_j[c] * qdd_prescribed[c] for c in el.coords if c >= ns), np.zeros((4, 4)))
        rest = T0 @ inner + 2.0 * T0d @ Tbar_dot + T0dd @ Tbar
        T_dot = T0d @ Tbar + T0 @ Tbar_dot
        H_dot = sum((dH[c] * qd[c] for c in dH), np.zeros((4, 4)))
        e4 = np.array([0.0, 0.0, 0.0, 1.0])
        for kk, Tk in T_k.items():
            F[kk] -= np.trace(Tk @ H @ rest.T)  # e_k
            F[kk] -= g * THETA3 @ Tk @ H @ e4  # g_k, eq. (11): m g theta_3 T_k r_C
            F[kk] -= np.trace(Tk @ H_dot @ T_dot.T)  # d/dt dT/dq' with H(q): tr(T_k H' T'^T)
            for jj, Tj in T_k.items():
                A[kk, jj] += np.trace(Tk @ H @ Tj.T)
        for c, Hc in dH.items():  # - dT/dq_c and dV/dq_c through H(q): T = 1/2 tr(T' H T'^T), V = g theta_3 T H e4
            F[c] += 0.5 * np.trace(T_dot @ Hc @ T_dot.T)
            F[c] -= g * THETA3 @ T0 @ Tbar @ Hc @ e4
    if eq is not None:  # the bending sde: dV/dq_c = M(phi) q_c / phi, V = integral of M dphi; torsion linear
        secant = eq.law.stiffness(eq.phi)
        stiffness = np.array(stiffness, dtype=float)
        stiffness[:2] = secant
        damping = np.array(damping, dtype=float)
        damping[:2] = k.par[Par.SDE_DAMPING_TIME] * secant
    for c in range(ns):
        F[c] -= stiffness[c] * q[c] + damping[c] * qd[c]  # eqs. (14), (17)
    if model.structure != "crane":
        return A, F

    # --- attachment points: p = T r, dp/dq_k = T_k r, p' = T' r
    def point(index):
        el = elements[k.point_body[index]]
        r = np.append(points_local[index], 1.0)
        Tbar = el.value
        Tbar_j = el.d1
        T_dot = T0d @ Tbar + T0 @ sum((Tbar_j[c] * qd[c] for c in el.coords), np.zeros((4, 4)))
        jac = np.zeros((3, ns))
        for c, Tb in Tbar_j.items():
            if c < ns:
                jac[:, c] = (T0 @ Tb @ r)[:3]
        return (T0 @ Tbar @ r)[:3], (T_dot @ r)[:3], jac

    drum, apex, head = (point(i) for i in (Point.DRUM, Point.APEX, Point.HEAD))
    il = model.i_load
    hook, hook_v = q[il : il + 3], qd[il : il + 3]
    n = k.par[Par.REEVING]
    r6 = k.par[Par.DRUM_RADIUS]

    def segment(a, b):
        d = b[0] - a[0]
        length = np.linalg.norm(d)
        u = d / length
        return length, u @ (b[1] - a[1]), u @ (b[2] - a[2])

    hook_point = (hook, hook_v, np.zeros((3, ns)))
    l1, r1, j1 = segment(drum, apex)
    l2, r2, j2 = segment(apex, head)
    l3, r3, j3 = segment(head, hook_point)
    u3 = (hook - head[0]) / l3
    unstretched = data.sim[Sim.HOIST_L0] - q[model.i_drum] * r6
    c6 = k.par[Par.HOIST_EF] / unstretched  # eq. (27)
    elong = l1 + l2 + n * l3 - unstretched
    tension = rope_tension(elong, r1 + r2 + n * r3 + qd[model.i_drum] * r6, c6, k.par[Par.HOIST_DAMPING_TIME] * c6)
    F[:ns] -= tension * (j1 + j2 + n * j3)
    F[il : il + 3] -= tension * n * u3
    F[il + 2] -= data.sim[Sim.LOAD_MASS] * g  # eq. (30)
    F[model.i_drum] -= tension * r6

    # luffing rope: luffing drum -> apex sheave -> `falls` parts to the boom head, one unstretched
    # length for both legs (the winch's haul-in shortens it)
    luff_drum = point(Point.LUFF_DRUM)
    nl = k.par[Par.LUFF_FALLS]
    luff_len = data.sim[Sim.LUFF_L0] - q[model.i_luff]
    kl = k.par[Par.LUFF_EF] / luff_len if k.par[Par.LUFF_ELASTIC] > 0 else k.par[Par.LUFF_STIFFNESS]  # cf. eq. (27)
    l4, r4, j4 = segment(luff_drum, apex)
    luff_tension = rope_tension(l4 + nl * l2 - luff_len, r4 + nl * r2 + qd[model.i_luff], kl,
                                k.par[Par.LUFF_DAMPING_TIME] * kl)
    F[:ns] -= luff_tension * (j4 + nl * j2)

    # deck contact: depth of the load below the deck plane
    deck_eta = np.zeros((3, 6))
    harmonic_motion(k.deck_harmonics, t, deck_eta)
    TD, TDd, _ = euler_transform(*deck_eta)
    origin = np.array([data.sim[Sim.DECK_X], data.sim[Sim.DECK_Y], k.par[Par.DECK_HEIGHT]])
    TD[:3, 3] += origin
    normal = TD[:3, 2]
    pen = -normal @ (hook - TD[:3, 3])
    if pen > 0:
        # deck point velocity: TD' TD^-1 applied to the load's position
        deck_point_v = (TDd @ np.linalg.inv(TD) @ np.append(hook, 1.0))[:3]
        rel = hook_v - deck_point_v
        vn = normal @ rel
        fn = contact_force(pen, -vn, k.par[Par.DECK_STIFFNESS], k.par[Par.DECK_DAMPING])
        F[il : il + 3] += fn * normal - k.par[Par.DECK_FRICTION] * (rel - vn * normal)
        if fn > 0 and data.sim[Sim.DECK_STUCK] > 0:
            # Coulomb friction: the stick spring from the anchor (fixed in the deck), capped at mu N
            anchor = (TD @ np.append(data.sim[Sim.DECK_ANCHOR_X : Sim.DECK_ANCHOR_Z + 1], 1.0))[:3]
            offset = hook - anchor
            offset -= (normal @ offset) * normal
            spring = k.par[Par.DECK_STICK_STIFFNESS] * offset
            cap = k.par[Par.DECK_MU] * fn
            size = np.linalg.norm(spring)
            F[il : il + 3] -= spring if size <= cap else spring * (cap / size)

    if drv[Drive.MOTOR_ON] > 0:
        F[model.i_drum] += motor_torque(qd[model.i_drum], drv[Drive.MOTOR_W0], drv[Drive.MOTOR_SLOPE],
                                        drv[Drive.MOTOR_LO], drv[Drive.MOTOR_HI])
    else:
        F[model.i_drum] += drv[Drive.BRAKE_TORQUE]
    _drum_spin(model, data, elements[k.point_body[Point.DRUM]], T0, T0d, T0dd, q, qd, qdd_prescribed, A, F)
    return A, F


DRUM_AXIS = (0.0, -1.0, 0.0)  # in the king frame {2}: hauling in turns the drum's top backwards


def _drum_spin(model: CraneModel, data: D.SimData, king: _Element, T0, T0d, T0dd, q, qd, qdd_prescribed,
               A: np.ndarray, F: np.ndarray) -> None:
    """The hoist drum as one more element of eq. (9): T = 0T T-bar_king Trans(drum) Rot(e, theta), its
    pseudo-inertia that of the polar moment J about e alone (mass and transverse inertia are the king
    frame's), over the king frame's coordinates and theta.  Its trace terms give the full rows of the
    coordinates (structure and drum); the kinematic drum's prescribed theta'' then goes to the right-hand
    side, and a dynamic drum is eliminated from the structure rows (Schur complement), which is the form
    the fast kernels assemble (``dynamics.drum_spin``)."""
    k = model.kernel
    ns, i_drum = model.n_struct, model.i_drum
    axis = np.array(DRUM_AXIS)
    factor = trans4(data.point_local[Point.DRUM]) @ rot4(axis, q[i_drum])
    om = skew4(axis)
    coords = [*king.coords, i_drum]
    d1 = {c: king.d1[c] @ factor for c in king.coords}
    d1[i_drum] = king.value @ factor @ om
    d2 = {(a, b): king.d2[a, b] @ factor for a in king.coords for b in king.coords}
    for c in king.coords:
        d2[c, i_drum] = d2[i_drum, c] = king.d1[c] @ factor @ om
    d2[i_drum, i_drum] = king.value @ factor @ om @ om
    H = pseudo_inertia(0.0, np.zeros(3), k.par[Par.DRUM_INERTIA] * np.outer(axis, axis))
    value = king.value @ factor
    Tbar_dot = sum((d1[c] * qd[c] for c in coords), np.zeros((4, 4)))
    inner = sum((d2[a, b] * qd[a] * qd[b] for a in coords for b in coords), np.zeros((4, 4)))
    inner = inner + sum((d1[c] * qdd_prescribed[c] for c in king.coords if c >= ns), np.zeros((4, 4)))
    rest = T0 @ inner + 2.0 * T0d @ Tbar_dot + T0dd @ value
    rows = [c for c in coords if c < ns or c == i_drum]
    T_r = {r: T0 @ d1[r] for r in rows}
    M = {(a, b): np.trace(T_r[a] @ H @ T_r[b].T) for a in rows for b in rows}
    for r in rows:
        F[r] -= np.trace(T_r[r] @ H @ rest.T)  # e_k of eq. (9); no mass, no weight
    structure = [r for r in rows if r != i_drum]
    for a in structure:
        for b in structure:
            A[a, b] += M[a, b]
    if data.drv[Drive.DRUM_DYNAMIC] > 0:  # eliminated: theta'' = (F_drum - sum M_drum,c q''_c) / M_drum,drum
        for a in structure:
            for b in structure:
                A[a, b] -= M[a, i_drum] * M[i_drum, b] / M[i_drum, i_drum]
            F[a] -= M[a, i_drum] * F[i_drum] / M[i_drum, i_drum]
    else:  # prescribed theta''
        for a in structure:
            F[a] -= M[a, i_drum] * data.drv[Drive.ACC_DRUM]
