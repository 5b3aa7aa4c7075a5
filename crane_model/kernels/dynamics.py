"""Equations of motion ``A q'' = F`` (paper eq. 32): the fast, compiled form.

The Lagrange equations (1) of a chain of rigid elements reduce, element by
element, to the projected Newton-Euler form: with the element's angular and
centre-of-mass velocity Jacobians J_w, J_c (columns = structure coordinates)

    A = sum J_c^T m J_c + J_w^T I J_w                       (= sum tr(T_k H T_j^T), eq. 9)
    e = sum J_c^T m a_c + J_w^T (I alpha + w x I w)          (velocity and base terms of eq. 9)
    G = -sum J_c^T m g                                       (eq. 11)

where a_c and alpha are the element's accelerations at q'' = 0: they carry
the quadratic velocity terms and the base motion 0T(t) (eq. 9's last term)
and the prescribed slew.  The Jacobians and accelerations are built in one
recursive pass down the chain.  ``dynamics_reference`` evaluates the paper's
trace formulas literally; the two agree to round-off (tests).

The equivalent pedestal (section 4) as a Lagrangian system.  rfe(1,0) (fixed to the base) has the
length l = l(1,0)(phi), phi = |(q_0, q_1)| the bending angle of the sde, whose joint sits at height l
on its axis; rfe(1,1), of length H_k - l, is framed at the pedestal top (H_k - l along the joint's
axis) and reaches down to the joint, so its material stays fixed in its frame as l moves (material
leaves or joins an element only at the joint, at rest relative to both); the king frame sits on it.
(Framed at the joint instead, the upper tube would slide along its axis with l' = dl/dphi phi', up
to 2e4 m/rad times the bending rate: a fictitious inertia.)  The
law l(phi), M(phi) (``equivalent_pedestal.EquivalentPedestalLaw``, C4) is taken at every evaluation.
With T = sum 1/2 tr(T' H T'^T) (eq. 9's kinetic energy), where the two tube segments' pseudo-inertia
matrices H(q) follow their lengths (mass, centre and inertia from the tube's linear density), and
V = sum g theta_3 T H e_4 + V_sde(phi), V_sde = integral of M dphi (the spring's potential), Lagrange's
equations d/dt dT/dq'_k - dT/dq_k + dV/dq_k = Q_k give, besides the terms above,

    + sum tr(T_k H' T'^T) - 1/2 tr(T' H_k T'^T) + g theta_3 T H_k e_4      (H' = sum_j H_j q'_j)

(``equivalent_pedestal_forces``: l' P_k - l_k T'_l + g (m' p_z + h'_z) l_k per segment, with the
l-derivatives m', h', J' of its mass, first moment and inertia and P_k, T'_l the bilinear and
quadratic forms of its motion with them), while l(q) in the offsets enters T_k and T'' through
dl/dq_k and d2l/dq_j dq_k: the joint slides by R_0 e_z dl, the top by -R_1 e_z dl relative to it
(``chain_kinematics``: Jacobian columns and the q''=0 accelerations 2 w x d l' + d l''; in
``assemble_inertia`` a second motion piece (0, t_k) of the top's subtree).  dV_sde/dq_k =
M(phi) q_k / phi: the sde's moment with the secant stiffness M/phi of this very state.

Everything is allocation-free: the caller owns a :class:`SimData`, the kernels take
``(model, data, ...)`` (the model's arrays ``KernelData``, one simulation's ``SimData``).

Compilation (measured, see BENCHMARKS.md): the kernels are compiled with
numba's reference counting off (``_nrt=False``).  Every array they touch is
owned by the caller and outlives the call, and the counting of each
named-tuple field read cost more than the arithmetic (4 us of a 5 us
evaluation at K0W0J0).  Such a kernel must never allocate.  The parts of one
evaluation are inlined into ``evaluate`` (``inline="always"``) because a
call that passes the model and workspace tuples costs about 0.3 us; the
evaluation itself stays a call (inlining it into the RK4 loop quadruples the
compile time for another 25% of speed).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from ..signals import INPUT_NAMES
from .data import KernelData
from .forces import contact_force, hoist_rope_stiffness, motor_torque, norm3, rope_tension
from .jit import KERNEL
from .kinematics import BASE_IN_SIZE, axis_rotation, euler_frame, harmonic_motion, harmonic_rows, input_motion
from .layout import N_DRIVE, N_POINTS, N_SCAL, N_SIM, N_TAIL, BaseMotion, Coord, Drive, Par, Point, Scal, Sim
from .pedestal import law_at


class SimData(NamedTuple):
    """Everything one simulation changes (never shared between simulators or threads): its
    scalars (``sim``: load, rope rest lengths from the statics, deck position, modes, the limit
    switch, the time; indices ``layout.Sim``), its state ``y = [q, q']`` and inputs, the drive values of the
    current step and the scratch of the evaluation.  The model (``KernelData``) holds the constants.
    """

    sim: np.ndarray  # (N_SIM,): layout.Sim
    y: np.ndarray  # (2 nq,): the state [q, q'] the stepping advances
    inputs: np.ndarray  # (len(INPUTS),): the held inputs, in the signal table's order (commands first)
    base_in: np.ndarray  # (19,): the base inputs as input_motion reads them: t_ref, positions, rates, accelerations
    drv: np.ndarray  # (N_DRIVE,): layout.Drive, held over one step
    stage: np.ndarray  # (3, 2 nq): RK4 scratch (stage derivative, stage state, new state)
    # working copies of the model's parts the equivalent pedestal changes
    offset: np.ndarray
    mass: np.ndarray
    com: np.ndarray
    inertia: np.ndarray
    stiffness: np.ndarray
    damping: np.ndarray
    point_local: np.ndarray
    # scratch of an evaluation
    R: np.ndarray  # (nb, 3, 3) element orientation in {0}
    pos: np.ndarray  # (nb, 3) element frame origin
    w: np.ndarray  # (nb, 3) angular velocity
    v: np.ndarray  # (nb, 3) origin velocity
    al: np.ndarray  # (nb, 3) angular acceleration at q'' = 0
    acc: np.ndarray  # (nb, 3) origin acceleration at q'' = 0
    Jw: np.ndarray  # (nb, 3, ns)
    Jo: np.ndarray  # (nb, 3, ns)
    frames: np.ndarray  # (2, 6, 3): base and deck frames: p, v, w, alpha, a, spare
    frame_R: np.ndarray  # (2, 3, 3)
    eta: np.ndarray  # (3, 6)
    sea_eta: np.ndarray  # (2, 3, 6): the sea's part of the base's and the deck's motion
    sea_sincos: np.ndarray  # (2, N): sine and cosine of each wave component's phase now
    sea_rotation: np.ndarray  # (2, N): cosine and sine of each component's phase advance over half a step
    A: np.ndarray  # (ns, ns) mass matrix
    L: np.ndarray  # (ns, ns) Cholesky factor
    F: np.ndarray  # (nq,) right-hand side
    qdd: np.ndarray  # (nq,)
    comp: np.ndarray  # (nb, 10) composite inertia of each subtree: m, h, J
    wrench: np.ndarray  # (nb, 6) subtree inertial + gravity wrench
    motion: np.ndarray  # (ns, 6) spatial motion of each structure coordinate
    pt_pos: np.ndarray  # (N_POINTS, 3)
    pt_vel: np.ndarray
    pt_J: np.ndarray  # (N_POINTS, 3, ns)
    row: np.ndarray  # (ns,) rope elongation Jacobian
    Rrot: np.ndarray  # (3, 3)
    scal: np.ndarray  # (N_SCAL,): layout.Scal


def make_data(kernel: KernelData) -> SimData:
    """A fresh data object for one simulation of the model with arrays ``kernel``: rope rest
    lengths slack (1e9 m) until the statics set them, no limit switch tripped, inputs 0."""
    nb = kernel.body_parent.shape[0]
    ns = kernel.sde_stiffness.shape[0]
    nq = ns + N_TAIL
    nsa = max(ns, 1)
    sim = np.zeros(N_SIM)
    sim[Sim.HOIST_L0] = sim[Sim.LUFF_L0] = 1e9
    sim[Sim.HOOK_CLEARANCE] = math.inf
    sim[Sim.SEA_TIME] = sim[Sim.SEA_HALF_STEP] = sim[Sim.SEA_ROTATED_BY] = math.nan
    return SimData(
        sim=sim,
        y=np.zeros(2 * nq),
        inputs=np.zeros(len(INPUT_NAMES)),
        base_in=np.zeros(BASE_IN_SIZE),
        drv=np.zeros(N_DRIVE),
        stage=np.zeros((3, 2 * nq)),
        offset=kernel.body_offset.copy(),
        mass=kernel.body_mass.copy(),
        com=kernel.body_com.copy(),
        inertia=kernel.body_inertia.copy(),
        stiffness=kernel.sde_stiffness.copy(),
        damping=kernel.sde_damping.copy(),
        point_local=kernel.point_local.copy(),
        R=np.zeros((nb, 3, 3)),
        pos=np.zeros((nb, 3)),
        w=np.zeros((nb, 3)),
        v=np.zeros((nb, 3)),
        al=np.zeros((nb, 3)),
        acc=np.zeros((nb, 3)),
        Jw=np.zeros((nb, 3, nsa)),
        Jo=np.zeros((nb, 3, nsa)),
        frames=np.zeros((2, 6, 3)),
        frame_R=np.zeros((2, 3, 3)),
        eta=np.zeros((3, 6)),
        sea_eta=np.zeros((2, 3, 6)),
        sea_sincos=np.zeros((2, kernel.sea_omega.shape[0])),
        sea_rotation=np.zeros((2, kernel.sea_omega.shape[0])),
        A=np.zeros((nsa, nsa)),
        L=np.zeros((nsa, nsa)),
        F=np.zeros(nq),
        qdd=np.zeros(nq),
        comp=np.zeros((nb, 10)),
        wrench=np.zeros((nb, 6)),
        motion=np.zeros((nsa, 6)),
        pt_pos=np.zeros((N_POINTS, 3)),
        pt_vel=np.zeros((N_POINTS, 3)),
        pt_J=np.zeros((N_POINTS, 3, nsa)),
        row=np.zeros(nsa),
        Rrot=np.zeros((3, 3)),
        scal=np.zeros(N_SCAL),
    )


SEA_RESYNC = 64  # phase advances by rotation (32 RK4 steps) before an exact sine and cosine again


@njit(**KERNEL, inline="always")
def sea_motion(model, data, t):
    """The sea's part of the base's and the deck's motion at time t into ``data.sea_eta`` (frame,
    value/rate/acceleration, dof): one sine and cosine per wave component serve both frames."""
    last = data.sim[Sim.SEA_TIME]
    if last == t:
        return  # computed for this time already (RK4's second midpoint stage, the next step's first)
    data.sim[Sim.SEA_TIME] = t
    n = model.sea_omega.shape[0]
    sc = data.sea_sincos
    half = data.sim[Sim.SEA_HALF_STEP]
    if half > 0.0 and abs(t - last - half) <= 1e-12 * (1.0 + abs(t)) and data.sim[Sim.SEA_ROTATIONS] < SEA_RESYNC:
        # an RK4 stage half a step on: the phases turn by omega h / 2, a rotation of (sin, cos) by the
        # precomputed cos and sin of omega h / 2 (four products instead of a sine and a cosine)
        rot = data.sea_rotation
        if data.sim[Sim.SEA_ROTATED_BY] != half:
            for i in range(n):
                rot[0, i] = math.cos(model.sea_omega[i] * half)
                rot[1, i] = math.sin(model.sea_omega[i] * half)
            data.sim[Sim.SEA_ROTATED_BY] = half
        for i in range(n):
            s_i = sc[0, i]
            c_i = sc[1, i]
            sc[0, i] = s_i * rot[0, i] + c_i * rot[1, i]
            sc[1, i] = c_i * rot[0, i] - s_i * rot[1, i]
        data.sim[Sim.SEA_ROTATIONS] += 1.0
    else:
        for i in range(n):  # one sine and one cosine per component, for every dof of both frames
            arg = model.sea_omega[i] * t + model.sea_phase[i]
            sc[0, i] = math.sin(arg)
            sc[1, i] = math.cos(arg)
        data.sim[Sim.SEA_ROTATIONS] = 0.0
    response = model.sea_response
    omega = model.sea_omega
    se = data.sea_eta
    for f in range(2):
        for d in range(6):
            p = 0.0
            v = 0.0
            a = 0.0
            for i in range(n):  # three independent sums held in registers, contiguous loads
                s_i = sc[0, i]
                c_i = sc[1, i]
                w = omega[i]
                ra = response[f, d, 0, i]
                rb = response[f, d, 1, i]
                x = ra * s_i + rb * c_i
                p += x
                v += w * (ra * c_i - rb * s_i)
                a -= w * w * x
            se[f, 0, d] = p
            se[f, 1, d] = v
            se[f, 2, d] = a


@njit(**KERNEL, inline="always")
def _add_sea(data, f):
    for k in range(3):
        for d in range(6):
            data.eta[k, d] += data.sea_eta[f, k, d]


@njit(**KERNEL, inline="always")
def moving_frames(model, data, t):
    """Crane base {A} (frame 0) and supply-vessel deck (frame 1) at time t: the base motion of the
    simulation's mode and the deck's harmonics, each plus its part of the sea's waves (if any)."""
    eta = data.eta
    sea = model.sea_omega.shape[0] > 0
    if sea:
        sea_motion(model, data, t)
    mode = int(data.sim[Sim.BASE_MODE])
    if mode == BaseMotion.INPUT:
        input_motion(data.base_in, t, eta)
    else:  # a prescribed motion (none: no rows, at rest)
        start = model.base_harmonic_start
        harmonic_rows(model.base_harmonics, start[mode], start[mode + 1], t, eta)
    if sea:
        _add_sea(data, 0)
    euler_frame(eta, 0.0, 0.0, 0.0, data.frame_R, data.frames, 0)
    harmonic_motion(model.deck_harmonics, t, eta)
    if sea:
        _add_sea(data, 1)
    euler_frame(eta, data.sim[Sim.DECK_X], data.sim[Sim.DECK_Y], model.par[Par.DECK_HEIGHT], data.frame_R,
                data.frames, 1)


@njit(**KERNEL, inline="always")
def chain_kinematics(model, data, y, nq, ns):
    """Positions, velocities, Jacobians and q''=0 accelerations of every element.

    Written with scalar locals and direct indexing: array views cost reference
    counting in the innermost loop of the simulator.
    """
    nb = model.body_parent.shape[0]
    f = data.frames
    Rg = data.R
    FR = data.frame_R
    Jw = data.Jw
    Jo = data.Jo
    Rr = data.Rrot
    # the equivalent pedestal (section 4): the sde's joint slides along rfe(1,0)'s axis to l(1,0), the
    # pedestal top (rfe(1,1)'s frame) along the joint's axis to H - l(1,0); both move with the bending
    eq_body = int(model.par[Par.EQ_BODY]) if model.par[Par.EQUIVALENT] > 0.0 else -2
    eq_top = int(model.par[Par.EQ_TOP]) if model.par[Par.EQUIVALENT] > 0.0 else -2
    for b in range(nb):
        p = model.body_parent[b]
        ox, oy, oz = data.offset[b, 0], data.offset[b, 1], data.offset[b, 2]
        if p < 0:
            r00, r01, r02 = FR[0, 0, 0], FR[0, 0, 1], FR[0, 0, 2]
            r10, r11, r12 = FR[0, 1, 0], FR[0, 1, 1], FR[0, 1, 2]
            r20, r21, r22 = FR[0, 2, 0], FR[0, 2, 1], FR[0, 2, 2]
            ppx, ppy, ppz = f[0, 0, 0], f[0, 0, 1], f[0, 0, 2]
            vpx, vpy, vpz = f[0, 1, 0], f[0, 1, 1], f[0, 1, 2]
            wx, wy, wz = f[0, 2, 0], f[0, 2, 1], f[0, 2, 2]
            ax_, ay_, az_ = f[0, 3, 0], f[0, 3, 1], f[0, 3, 2]
            apx, apy, apz = f[0, 4, 0], f[0, 4, 1], f[0, 4, 2]
        else:
            r00, r01, r02 = Rg[p, 0, 0], Rg[p, 0, 1], Rg[p, 0, 2]
            r10, r11, r12 = Rg[p, 1, 0], Rg[p, 1, 1], Rg[p, 1, 2]
            r20, r21, r22 = Rg[p, 2, 0], Rg[p, 2, 1], Rg[p, 2, 2]
            ppx, ppy, ppz = data.pos[p, 0], data.pos[p, 1], data.pos[p, 2]
            vpx, vpy, vpz = data.v[p, 0], data.v[p, 1], data.v[p, 2]
            wx, wy, wz = data.w[p, 0], data.w[p, 1], data.w[p, 2]
            ax_, ay_, az_ = data.al[p, 0], data.al[p, 1], data.al[p, 2]
            apx, apy, apz = data.acc[p, 0], data.acc[p, 1], data.acc[p, 2]
        rx = r00 * ox + r01 * oy + r02 * oz
        ry = r10 * ox + r11 * oy + r12 * oz
        rz = r20 * ox + r21 * oy + r22 * oz
        data.pos[b, 0] = ppx + rx
        data.pos[b, 1] = ppy + ry
        data.pos[b, 2] = ppz + rz
        data.v[b, 0] = vpx + wy * rz - wz * ry
        data.v[b, 1] = vpy + wz * rx - wx * rz
        data.v[b, 2] = vpz + wx * ry - wy * rx
        # a = a_p + alpha_p x r + w_p x (w_p x r)
        cx = wy * rz - wz * ry
        cy = wz * rx - wx * rz
        cz = wx * ry - wy * rx
        data.acc[b, 0] = apx + ay_ * rz - az_ * ry + wy * cz - wz * cy
        data.acc[b, 1] = apy + az_ * rx - ax_ * rz + wz * cx - wx * cz
        data.acc[b, 2] = apz + ax_ * ry - ay_ * rx + wx * cy - wy * cx
        slide = 1.0 if b == eq_body else (-1.0 if b == eq_top else 0.0)
        dx = dy = dz = 0.0
        if slide != 0.0:
            # offset d l along the parent's z axis: v += d l', a += 2 w_p x d l' + d l''(q''=0)
            dx, dy, dz = slide * r02, slide * r12, slide * r22
            ld = data.scal[Scal.EQ_LDOT]
            ldd = data.scal[Scal.EQ_LDD]
            data.v[b, 0] += dx * ld
            data.v[b, 1] += dy * ld
            data.v[b, 2] += dz * ld
            data.acc[b, 0] += 2.0 * (wy * dz - wz * dy) * ld + dx * ldd
            data.acc[b, 1] += 2.0 * (wz * dx - wx * dz) * ld + dy * ldd
            data.acc[b, 2] += 2.0 * (wx * dy - wy * dx) * ld + dz * ldd
        # Jacobians inherited from the parent: Jo = Jo_p + Jw_p x r
        if p >= 0:
            for k in range(model.body_nchain[p]):
                c = model.body_chain[p, k]
                jx, jy, jz = Jw[p, 0, c], Jw[p, 1, c], Jw[p, 2, c]
                Jw[b, 0, c] = jx
                Jw[b, 1, c] = jy
                Jw[b, 2, c] = jz
                Jo[b, 0, c] = Jo[p, 0, c] + jy * rz - jz * ry
                Jo[b, 1, c] = Jo[p, 1, c] + jz * rx - jx * rz
                Jo[b, 2, c] = Jo[p, 2, c] + jx * ry - jy * rx
        for k in range(model.body_nrot[b]):
            a0, a1, a2 = model.body_axes[b, k, 0], model.body_axes[b, k, 1], model.body_axes[b, k, 2]
            c = model.body_coord[b, k]
            ux = r00 * a0 + r01 * a1 + r02 * a2
            uy = r10 * a0 + r11 * a1 + r12 * a2
            uz = r20 * a0 + r21 * a1 + r22 * a2
            rate = y[nq + c]
            # alpha += w x u rate (+ u q'' for a prescribed coordinate)
            ax_ += (wy * uz - wz * uy) * rate
            ay_ += (wz * ux - wx * uz) * rate
            az_ += (wx * uy - wy * ux) * rate
            wx += ux * rate
            wy += uy * rate
            wz += uz * rate
            if c < ns:
                Jw[b, 0, c] = ux
                Jw[b, 1, c] = uy
                Jw[b, 2, c] = uz
                Jo[b, 0, c] = 0.0
                Jo[b, 1, c] = 0.0
                Jo[b, 2, c] = 0.0
            else:  # the slew drive (eq. 31)
                acc = data.drv[Drive.ACC_SLEW]
                ax_ += ux * acc
                ay_ += uy * acc
                az_ += uz * acc
            axis_rotation(a0, a1, a2, y[c], Rr)
            # R = R @ Rrot
            n00 = r00 * Rr[0, 0] + r01 * Rr[1, 0] + r02 * Rr[2, 0]
            n01 = r00 * Rr[0, 1] + r01 * Rr[1, 1] + r02 * Rr[2, 1]
            n02 = r00 * Rr[0, 2] + r01 * Rr[1, 2] + r02 * Rr[2, 2]
            n10 = r10 * Rr[0, 0] + r11 * Rr[1, 0] + r12 * Rr[2, 0]
            n11 = r10 * Rr[0, 1] + r11 * Rr[1, 1] + r12 * Rr[2, 1]
            n12 = r10 * Rr[0, 2] + r11 * Rr[1, 2] + r12 * Rr[2, 2]
            n20 = r20 * Rr[0, 0] + r21 * Rr[1, 0] + r22 * Rr[2, 0]
            n21 = r20 * Rr[0, 1] + r21 * Rr[1, 1] + r22 * Rr[2, 1]
            n22 = r20 * Rr[0, 2] + r21 * Rr[1, 2] + r22 * Rr[2, 2]
            r00, r01, r02, r10, r11, r12, r20, r21, r22 = n00, n01, n02, n10, n11, n12, n20, n21, n22
        if slide != 0.0:  # the slide's Jacobian columns: d l / d q_k along the parent's axis
            for k in range(2):
                lk = data.scal[Scal.EQ_LX + k]
                Jo[b, 0, k] += dx * lk
                Jo[b, 1, k] += dy * lk
                Jo[b, 2, k] += dz * lk
        Rg[b, 0, 0], Rg[b, 0, 1], Rg[b, 0, 2] = r00, r01, r02
        Rg[b, 1, 0], Rg[b, 1, 1], Rg[b, 1, 2] = r10, r11, r12
        Rg[b, 2, 0], Rg[b, 2, 1], Rg[b, 2, 2] = r20, r21, r22
        data.w[b, 0] = wx
        data.w[b, 1] = wy
        data.w[b, 2] = wz
        data.al[b, 0] = ax_
        data.al[b, 1] = ay_
        data.al[b, 2] = az_


@njit(**KERNEL, inline="always")
def body_mass_geometry(data, b):
    """Centre-of-mass offset in {0} (from the element origin) and the world
    central inertia R I R^T (six entries, symmetric) of element b."""
    R = data.R
    Ib = data.inertia
    l0, l1, l2 = data.com[b, 0], data.com[b, 1], data.com[b, 2]
    cx = R[b, 0, 0] * l0 + R[b, 0, 1] * l1 + R[b, 0, 2] * l2
    cy = R[b, 1, 0] * l0 + R[b, 1, 1] * l1 + R[b, 1, 2] * l2
    cz = R[b, 2, 0] * l0 + R[b, 2, 1] * l1 + R[b, 2, 2] * l2
    Iw00 = Iw01 = Iw02 = Iw11 = Iw12 = Iw22 = 0.0
    for i in range(3):
        for j in range(3):
            ib = Ib[b, i, j]
            if ib == 0.0:
                continue
            t0 = R[b, 0, i] * ib
            t1 = R[b, 1, i] * ib
            t2 = R[b, 2, i] * ib
            Iw00 += t0 * R[b, 0, j]
            Iw01 += t0 * R[b, 1, j]
            Iw02 += t0 * R[b, 2, j]
            Iw11 += t1 * R[b, 1, j]
            Iw12 += t1 * R[b, 2, j]
            Iw22 += t2 * R[b, 2, j]
    return cx, cy, cz, Iw00, Iw01, Iw02, Iw11, Iw12, Iw22


@njit(**KERNEL, inline="always")
def com_motion(data, b, cx, cy, cz):
    """w x c and the centre-of-mass acceleration at q'' = 0, a + alpha x c + w x (w x c),
    of element b with centre-of-mass offset c (in {0})."""
    w0, w1, w2 = data.w[b, 0], data.w[b, 1], data.w[b, 2]
    al0, al1, al2 = data.al[b, 0], data.al[b, 1], data.al[b, 2]
    ux = w1 * cz - w2 * cy
    uy = w2 * cx - w0 * cz
    uz = w0 * cy - w1 * cx
    acx = data.acc[b, 0] + al1 * cz - al2 * cy + w1 * uz - w2 * uy
    acy = data.acc[b, 1] + al2 * cx - al0 * cz + w2 * ux - w0 * uz
    acz = data.acc[b, 2] + al0 * cy - al1 * cx + w0 * uy - w1 * ux
    return ux, uy, uz, acx, acy, acz


@njit(**KERNEL, inline="always")
def assemble_inertia(model, data, g, ns):
    """Mass matrix A and the inertial + gravity part of F (eqs. 9 and 11), structure rows.

    Composite-rigid-body form: every structure coordinate c is a rotation of
    the subtree below its joint about a world axis u through the joint point
    p, i.e. the spatial motion s_c = (u, p x u) about a reference point.  With
    each subtree's mass m, first moment h and rotational inertia J about that
    point (summed from the leaves up),
        A[i, j] = s_j . (Ic s_i)   for j moving the body of i (eq. 9),
        F[c]   = s_c . (subtree wrench of m (g - a_c), -(I alpha + w x I w)),
    which equals the element sums of the module docstring at O(n x depth)
    cost instead of O(sum of chain lengths squared).
    """
    A = data.A
    F = data.F
    cm = data.comp  # (nb, 10): m, h (3), J (00, 01, 02, 11, 12, 22)
    wr = data.wrench  # (nb, 6): moment about the reference point, force
    Sc = data.motion  # (ns, 6): u, p x u
    for i in range(ns):
        for j in range(ns):
            A[i, j] = 0.0
    fr = data.frames
    # reference point: the base origin keeps the lever arms short (round-off)
    ox, oy, oz = fr[0, 0, 0], fr[0, 0, 1], fr[0, 0, 2]
    nb = model.body_parent.shape[0]
    for b in range(nb):
        if model.body_nchain[b] == 0:
            continue  # moved by no structure coordinate (nor are its ancestors): no part in A or F
        m = data.mass[b]
        cx, cy, cz, Iw00, Iw01, Iw02, Iw11, Iw12, Iw22 = body_mass_geometry(data, b)
        w0, w1, w2 = data.w[b, 0], data.w[b, 1], data.w[b, 2]
        al0, al1, al2 = data.al[b, 0], data.al[b, 1], data.al[b, 2]
        _, _, _, acx, acy, acz = com_motion(data, b, cx, cy, cz)
        # linear force: m (g - a_c); moment: -(I alpha + w x I w)
        fx = -m * acx
        fy = -m * acy
        fz = m * (-g - acz)
        Iwx = Iw00 * w0 + Iw01 * w1 + Iw02 * w2
        Iwy = Iw01 * w0 + Iw11 * w1 + Iw12 * w2
        Iwz = Iw02 * w0 + Iw12 * w1 + Iw22 * w2
        tx = -(Iw00 * al0 + Iw01 * al1 + Iw02 * al2 + w1 * Iwz - w2 * Iwy)
        ty = -(Iw01 * al0 + Iw11 * al1 + Iw12 * al2 + w2 * Iwx - w0 * Iwz)
        tz = -(Iw02 * al0 + Iw12 * al1 + Iw22 * al2 + w0 * Iwy - w1 * Iwx)
        # centre of mass relative to the reference point
        px = data.pos[b, 0] + cx - ox
        py = data.pos[b, 1] + cy - oy
        pz = data.pos[b, 2] + cz - oz
        wr[b, 0] = tx + py * fz - pz * fy
        wr[b, 1] = ty + pz * fx - px * fz
        wr[b, 2] = tz + px * fy - py * fx
        wr[b, 3] = fx
        wr[b, 4] = fy
        wr[b, 5] = fz
        cm[b, 0] = m
        cm[b, 1] = m * px
        cm[b, 2] = m * py
        cm[b, 3] = m * pz
        cm[b, 4] = Iw00 + m * (py * py + pz * pz)
        cm[b, 5] = Iw01 - m * px * py
        cm[b, 6] = Iw02 - m * px * pz
        cm[b, 7] = Iw11 + m * (px * px + pz * pz)
        cm[b, 8] = Iw12 - m * py * pz
        cm[b, 9] = Iw22 + m * (px * px + py * py)
    for b in range(nb - 1, -1, -1):  # subtree sums, leaves first (bodies are in topological order)
        p = model.body_parent[b]
        if p >= 0 and model.body_nchain[p] > 0:
            for i in range(10):
                cm[p, i] += cm[b, i]
            for i in range(6):
                wr[p, i] += wr[b, i]
    # motion of each structure coordinate; its subtree's generalized force
    for b in range(nb):
        qx = data.pos[b, 0] - ox
        qy = data.pos[b, 1] - oy
        qz = data.pos[b, 2] - oz
        for k in range(model.body_nrot[b]):
            c = model.body_coord[b, k]
            if c >= ns:
                continue
            ux, uy, uz = data.Jw[b, 0, c], data.Jw[b, 1, c], data.Jw[b, 2, c]
            # velocity of the reference point moved with the subtree: q x u, plus the joint's own
            # translation (the equivalent pedestal's slide; zero for a pure rotation)
            vx = qy * uz - qz * uy + data.Jo[b, 0, c]
            vy = qz * ux - qx * uz + data.Jo[b, 1, c]
            vz = qx * uy - qy * ux + data.Jo[b, 2, c]
            Sc[c, 0], Sc[c, 1], Sc[c, 2] = ux, uy, uz
            Sc[c, 3], Sc[c, 4], Sc[c, 5] = vx, vy, vz
            F[c] = ux * wr[b, 0] + uy * wr[b, 1] + uz * wr[b, 2] + vx * wr[b, 3] + vy * wr[b, 4] + vz * wr[b, 5]
    # the equivalent pedestal: bending coordinate k also translates the subtree K of the pedestal top
    # (rfe(1,1) and all above) by t_k = -R_1 e_z dl/dq_k relative to the joint frame (the top at H - l
    # on its axis): a second motion piece (0, t_k)
    eq_king = int(model.par[Par.EQ_TOP]) if model.par[Par.EQUIVALENT] > 0.0 else -1
    tx0 = ty0 = tz0 = tx1 = ty1 = tz1 = 0.0
    if eq_king >= 0:
        e1 = int(model.par[Par.EQ_BODY])
        lx, ly = data.scal[Scal.EQ_LX], data.scal[Scal.EQ_LY]
        ex, ey, ez = -data.R[e1, 0, 2], -data.R[e1, 1, 2], -data.R[e1, 2, 2]
        tx0, ty0, tz0 = ex * lx, ey * lx, ez * lx
        tx1, ty1, tz1 = ex * ly, ey * ly, ez * ly
        F[0] += tx0 * wr[eq_king, 3] + ty0 * wr[eq_king, 4] + tz0 * wr[eq_king, 5]
        F[1] += tx1 * wr[eq_king, 3] + ty1 * wr[eq_king, 4] + tz1 * wr[eq_king, 5]
    for b in range(nb):
        m = cm[b, 0]
        hx, hy, hz = cm[b, 1], cm[b, 2], cm[b, 3]
        J00, J01, J02, J11, J12, J22 = cm[b, 4], cm[b, 5], cm[b, 6], cm[b, 7], cm[b, 8], cm[b, 9]
        for k in range(model.body_nrot[b]):
            ci = model.body_coord[b, k]
            if ci >= ns:
                continue
            wx, wy, wz = Sc[ci, 0], Sc[ci, 1], Sc[ci, 2]
            vx, vy, vz = Sc[ci, 3], Sc[ci, 4], Sc[ci, 5]
            # Ic s_i = (J w + h x v, m v + w x h)
            nx = J00 * wx + J01 * wy + J02 * wz + hy * vz - hz * vy
            ny = J01 * wx + J11 * wy + J12 * wz + hz * vx - hx * vz
            nz = J02 * wx + J12 * wy + J22 * wz + hx * vy - hy * vx
            gx = m * vx + wy * hz - wz * hy
            gy = m * vy + wz * hx - wx * hz
            gz = m * vz + wx * hy - wy * hx
            in_king = eq_king >= 0 and b >= eq_king  # (compile: every element after the top is above it)
            for j in range(model.body_nchain[b]):
                cj = model.body_chain[b, j]
                a = (Sc[cj, 0] * nx + Sc[cj, 1] * ny + Sc[cj, 2] * nz
                     + Sc[cj, 3] * gx + Sc[cj, 4] * gy + Sc[cj, 5] * gz)
                if in_king and cj < 2:  # coordinate cj moves this subtree by t_cj as well
                    a += (tx0 * gx + ty0 * gy + tz0 * gz) if cj == 0 else (tx1 * gx + ty1 * gy + tz1 * gz)
                A[ci, cj] = a
                A[cj, ci] = a
    if eq_king >= 0:
        # the bending/torsion block of rfe(1,1): + t_j . Ic_K s_i + t_i . Ic_K s_j + m_K t_i . t_j
        m = cm[eq_king, 0]
        hx, hy, hz = cm[eq_king, 1], cm[eq_king, 2], cm[eq_king, 3]
        for i in range(3):
            wx, wy, wz = Sc[i, 0], Sc[i, 1], Sc[i, 2]
            gxi = m * Sc[i, 3] + wy * hz - wz * hy
            gyi = m * Sc[i, 4] + wz * hx - wx * hz
            gzi = m * Sc[i, 5] + wx * hy - wy * hx
            for j in range(2):
                txj, tyj, tzj = (tx0, ty0, tz0) if j == 0 else (tx1, ty1, tz1)
                extra = txj * gxi + tyj * gyi + tzj * gzi
                A[i, j] += extra
                A[j, i] += extra
        # (the double count of i = j < 2 above is the two cross terms; the t . t term once)
        A[0, 0] += m * (tx0 * tx0 + ty0 * ty0 + tz0 * tz0)
        A[1, 1] += m * (tx1 * tx1 + ty1 * ty1 + tz1 * tz1)
        t01 = m * (tx0 * tx1 + ty0 * ty1 + tz0 * tz1)
        A[0, 1] += t01
        A[1, 0] += t01


@njit(**KERNEL, inline="always")
def attachment_points(model, data, ns):
    """Position, velocity and Jacobian of the rope attachment points."""
    for k in range(N_POINTS):
        b = model.point_body[k]
        R = data.R
        l0, l1, l2 = data.point_local[k, 0], data.point_local[k, 1], data.point_local[k, 2]
        rx = R[b, 0, 0] * l0 + R[b, 0, 1] * l1 + R[b, 0, 2] * l2
        ry = R[b, 1, 0] * l0 + R[b, 1, 1] * l1 + R[b, 1, 2] * l2
        rz = R[b, 2, 0] * l0 + R[b, 2, 1] * l1 + R[b, 2, 2] * l2
        w0, w1, w2 = data.w[b, 0], data.w[b, 1], data.w[b, 2]
        data.pt_pos[k, 0] = data.pos[b, 0] + rx
        data.pt_pos[k, 1] = data.pos[b, 1] + ry
        data.pt_pos[k, 2] = data.pos[b, 2] + rz
        data.pt_vel[k, 0] = data.v[b, 0] + w1 * rz - w2 * ry
        data.pt_vel[k, 1] = data.v[b, 1] + w2 * rx - w0 * rz
        data.pt_vel[k, 2] = data.v[b, 2] + w0 * ry - w1 * rx
        for j in range(model.body_nchain[b]):
            c = model.body_chain[b, j]
            jx, jy, jz = data.Jw[b, 0, c], data.Jw[b, 1, c], data.Jw[b, 2, c]
            data.pt_J[k, 0, c] = data.Jo[b, 0, c] + jy * rz - jz * ry
            data.pt_J[k, 1, c] = data.Jo[b, 1, c] + jz * rx - jx * rz
            data.pt_J[k, 2, c] = data.Jo[b, 2, c] + jx * ry - jy * rx


@njit(**KERNEL, inline="always")
def _segment(data, a, b):
    """Unit vector, length and length rate of the segment from point a to point b."""
    dx = data.pt_pos[b, 0] - data.pt_pos[a, 0]
    dy = data.pt_pos[b, 1] - data.pt_pos[a, 1]
    dz = data.pt_pos[b, 2] - data.pt_pos[a, 2]
    length = norm3(dx, dy, dz)
    ux, uy, uz = dx / length, dy / length, dz / length
    rate = (
        ux * (data.pt_vel[b, 0] - data.pt_vel[a, 0])
        + uy * (data.pt_vel[b, 1] - data.pt_vel[a, 1])
        + uz * (data.pt_vel[b, 2] - data.pt_vel[a, 2])
    )
    return ux, uy, uz, length, rate


@njit(**KERNEL, inline="always")
def _add_segment_row(data, a, b, ux, uy, uz, factor, ns):
    for c in range(ns):
        data.row[c] += factor * (
            ux * (data.pt_J[b, 0, c] - data.pt_J[a, 0, c])
            + uy * (data.pt_J[b, 1, c] - data.pt_J[a, 1, c])
            + uz * (data.pt_J[b, 2, c] - data.pt_J[a, 2, c])
        )


@njit(**KERNEL, inline="always")
def luff_rope_stiffness(par, unstretched_length):
    """The luffing rope's stiffness: the paper's constant one, or E F / L of the unstretched rope
    (both legs) as eq. (27) has it for the hoist rope."""
    if par[Par.LUFF_ELASTIC] > 0.0:
        return hoist_rope_stiffness(par[Par.LUFF_EF], unstretched_length)  # like eq. (27)
    return par[Par.LUFF_STIFFNESS]


@njit(**KERNEL, inline="always")
def deck_contact(model, data, hook_x, hook_y, hook_z, hv_x, hv_y, hv_z):
    """The load against the deck plane (frames of the last ``moving_frames``): penetration, the deck's
    normal, the load's velocity relative to the deck point beneath it, its normal part and the
    unilateral normal force (0 off the deck)."""
    fr = data.frames
    ex, ey, ez = hook_x - fr[1, 0, 0], hook_y - fr[1, 0, 1], hook_z - fr[1, 0, 2]
    nx, ny, nz = data.frame_R[1, 0, 2], data.frame_R[1, 1, 2], data.frame_R[1, 2, 2]
    pen = -(nx * ex + ny * ey + nz * ez)
    rvx = hv_x - (fr[1, 1, 0] + fr[1, 2, 1] * ez - fr[1, 2, 2] * ey)
    rvy = hv_y - (fr[1, 1, 1] + fr[1, 2, 2] * ex - fr[1, 2, 0] * ez)
    rvz = hv_z - (fr[1, 1, 2] + fr[1, 2, 0] * ey - fr[1, 2, 1] * ex)
    vn = nx * rvx + ny * rvy + nz * rvz
    fn = 0.0
    if pen > 0.0:
        fn = contact_force(pen, -vn, model.par[Par.DECK_STIFFNESS], model.par[Par.DECK_DAMPING])
    return pen, nx, ny, nz, rvx, rvy, rvz, vn, fn


@njit(**KERNEL, inline="always")
def deck_stick_offset(data, hook_x, hook_y, hook_z, nx, ny, nz):
    """The load's tangential offset from the stick spring's anchor (``Sim.DECK_ANCHOR_*``, fixed in the
    deck's frame), in {0}."""
    sim = data.sim
    R = data.frame_R
    f = data.frames
    a0, a1, a2 = sim[Sim.DECK_ANCHOR_X], sim[Sim.DECK_ANCHOR_Y], sim[Sim.DECK_ANCHOR_Z]
    sx = hook_x - (f[1, 0, 0] + R[1, 0, 0] * a0 + R[1, 0, 1] * a1 + R[1, 0, 2] * a2)
    sy = hook_y - (f[1, 0, 1] + R[1, 1, 0] * a0 + R[1, 1, 1] * a1 + R[1, 1, 2] * a2)
    sz = hook_z - (f[1, 0, 2] + R[1, 2, 0] * a0 + R[1, 2, 1] * a1 + R[1, 2, 2] * a2)
    sn = nx * sx + ny * sy + nz * sz
    return sx - sn * nx, sy - sn * ny, sz - sn * nz


@njit(**KERNEL, inline="always")
def deck_stick_force(model, data, hook_x, hook_y, hook_z, nx, ny, nz, fn):
    """Coulomb friction, regularised: a stiff tangential spring from the anchor below the load
    (``deck.friction_stiffness``), its force capped at mu N.  Sticking, the load stays within
    mu N / k of the anchor; beyond, the force is mu N against the offset and, between steps, the
    anchor slides along (``stepping.deck_anchor_update``).  0 off the deck or before the anchor is set."""
    if fn <= 0.0 or data.sim[Sim.DECK_STUCK] <= 0.0:
        return 0.0, 0.0, 0.0
    sx, sy, sz = deck_stick_offset(data, hook_x, hook_y, hook_z, nx, ny, nz)
    k = model.par[Par.DECK_STICK_STIFFNESS]
    spring = k * norm3(sx, sy, sz)
    limit = model.par[Par.DECK_MU] * fn
    scale = k if spring <= limit else limit / norm3(sx, sy, sz)
    return -scale * sx, -scale * sy, -scale * sz


@njit(**KERNEL, inline="always")
def rope_and_contact_forces(model, data, y, nq, ns):
    """Hoist and luffing ropes (eqs. 25-27), the load's weight and deck contact (normal spring-damper,
    Coulomb friction with a stick spring, viscous damping), and the hoist drum torque, added to F."""
    par = model.par
    F = data.F
    g = par[Par.GRAVITY]
    i_load = ns + Coord.LOAD_X
    i_drum = ns + Coord.DRUM
    i_luff = ns + Coord.LUFF
    mL = data.sim[Sim.LOAD_MASS]
    n = par[Par.REEVING]
    r6 = par[Par.DRUM_RADIUS]
    hook_x, hook_y, hook_z = y[i_load], y[i_load + 1], y[i_load + 2]
    hv_x, hv_y, hv_z = y[nq + i_load], y[nq + i_load + 1], y[nq + i_load + 2]

    # hoist rope: drum -> frame apex -> boom head -> n falls -> hook (reference-crane.md)
    u1x, u1y, u1z, l1, r1 = _segment(data, Point.DRUM, Point.APEX)
    u2x, u2y, u2z, l2, r2 = _segment(data, Point.APEX, Point.HEAD)
    H = Point.HEAD
    hx0, hx1, hx2 = data.pt_pos[H, 0], data.pt_pos[H, 1], data.pt_pos[H, 2]
    hv0, hv1, hv2 = data.pt_vel[H, 0], data.pt_vel[H, 1], data.pt_vel[H, 2]
    dx, dy, dz = hook_x - hx0, hook_y - hx1, hook_z - hx2
    l3 = norm3(dx, dy, dz)
    u3x, u3y, u3z = dx / l3, dy / l3, dz / l3
    r3 = u3x * (hv_x - hv0) + u3y * (hv_y - hv1) + u3z * (hv_z - hv2)
    unstretched = data.sim[Sim.HOIST_L0] - y[i_drum] * r6
    c6 = hoist_rope_stiffness(par[Par.HOIST_EF], unstretched)  # eq. (27)
    elong = l1 + l2 + n * l3 - unstretched
    elong_rate = r1 + r2 + n * r3 + y[nq + i_drum] * r6
    tension = rope_tension(elong, elong_rate, c6, par[Par.HOIST_DAMPING_TIME] * c6)
    data.scal[Scal.HOIST_TENSION] = tension
    data.scal[Scal.HOIST_ELONGATION] = elong
    data.scal[Scal.HOIST_STIFFNESS] = c6
    data.scal[Scal.FALL_UX] = u3x
    data.scal[Scal.FALL_UY] = u3y
    data.scal[Scal.FALL_UZ] = u3z
    if tension > 0.0:
        for c in range(ns):
            data.row[c] = 0.0
        _add_segment_row(data, Point.DRUM, Point.APEX, u1x, u1y, u1z, 1.0, ns)
        _add_segment_row(data, Point.APEX, Point.HEAD, u2x, u2y, u2z, 1.0, ns)
        for c in range(ns):
            data.row[c] -= n * (u3x * data.pt_J[Point.HEAD, 0, c] + u3y * data.pt_J[Point.HEAD, 1, c]
                             + u3z * data.pt_J[Point.HEAD, 2, c])
            F[c] -= tension * data.row[c]
    F[i_load] = -tension * n * u3x
    F[i_load + 1] = -tension * n * u3y
    F[i_load + 2] = -tension * n * u3z - mL * g  # eq. (30)
    F[i_drum] = -tension * r6
    data.scal[Scal.ROPE_TORQUE] = -tension * r6

    # luffing rope (reference-crane.md): luffing drum on the king frame -> frame apex sheave -> `falls`
    # parts between apex and boom head (the span u2, l2, r2 of the hoist rope's); the winch's haul-in
    # lambda shortens the whole unstretched rope, so the apex feels both legs' pull
    u4x, u4y, u4z, l4, r4 = _segment(data, Point.LUFF_DRUM, Point.APEX)
    nl = par[Par.LUFF_FALLS]
    luff_len = data.sim[Sim.LUFF_L0] - y[i_luff]
    kl = luff_rope_stiffness(par, luff_len)
    luff_elong = l4 + nl * l2 - luff_len
    luff_tension = rope_tension(luff_elong, r4 + nl * r2 + y[nq + i_luff], kl, par[Par.LUFF_DAMPING_TIME] * kl)
    data.scal[Scal.LUFF_TENSION] = luff_tension
    data.scal[Scal.LUFF_ELONGATION] = luff_elong
    data.scal[Scal.LUFF_STIFFNESS] = kl
    if luff_tension > 0.0:
        for c in range(ns):
            data.row[c] = 0.0
        _add_segment_row(data, Point.LUFF_DRUM, Point.APEX, u4x, u4y, u4z, 1.0, ns)
        _add_segment_row(data, Point.APEX, Point.HEAD, u2x, u2y, u2z, nl, ns)
        for c in range(ns):
            F[c] -= luff_tension * data.row[c]

    # deck contact: the load's depth below the deck plane, in the deck's frame
    pen, nx, ny, nz, rvx, rvy, rvz, vn, fn = deck_contact(model, data, hook_x, hook_y, hook_z, hv_x, hv_y, hv_z)
    data.scal[Scal.PENETRATION] = pen
    data.scal[Scal.DECK_FORCE] = fn
    sfx, sfy, sfz = deck_stick_force(model, data, hook_x, hook_y, hook_z, nx, ny, nz, fn)
    data.scal[Scal.DECK_STICK_X] = sfx
    data.scal[Scal.DECK_STICK_Y] = sfy
    data.scal[Scal.DECK_STICK_Z] = sfz
    if pen > 0.0:
        # Coulomb friction (the stick spring, capped at mu N) plus the viscous damping of the sliding
        cv = par[Par.DECK_FRICTION]
        F[i_load] += fn * nx + sfx - cv * (rvx - vn * nx)
        F[i_load + 1] += fn * ny + sfy - cv * (rvy - vn * ny)
        F[i_load + 2] += fn * nz + sfz - cv * (rvz - vn * nz)

    # hoist drum torque: motor characteristic (Fig. 5) or the slipping brake's (stepping.drive_step)
    torque = 0.0
    drv = data.drv
    if drv[Drive.MOTOR_ON] > 0.0:
        torque = motor_torque(y[nq + i_drum], drv[Drive.MOTOR_W0], drv[Drive.MOTOR_SLOPE], drv[Drive.MOTOR_LO],
                              drv[Drive.MOTOR_HI])
    else:
        torque = drv[Drive.BRAKE_TORQUE]
    data.scal[Scal.MOTOR_TORQUE] = torque
    F[i_drum] += torque


@njit(**KERNEL, inline="always")
def drum_axis(model, data):
    """The body b carrying the hoist drum and the drum's axis e in {0}, positive in the hauling-in sense of
    its angle: the rope leaves over the drum's top toward the frame apex (reference-crane.md), so hauling in
    turns the top backwards, about -y of the king frame {2}."""
    b = model.point_body[Point.DRUM]
    return b, -data.R[b, 0, 1], -data.R[b, 1, 1], -data.R[b, 2, 1]


@njit(**KERNEL, inline="always")
def drum_spin(model, data, y, nq, ns):
    """The hoist drum's spin in the Lagrange equations.  Its kinetic energy is 1/2 J s^2 with the absolute
    spin s = theta' + w_b . e (w_b the angular velocity of the king frame b that carries it, e its axis),
    not the relative 1/2 J theta'^2: the drum row and the structure rows couple through d_c = Jw_c . e,

        drum:      J (theta'' + sum d_c q''_c) = Q_d - J (alpha_b . e)                 (alpha_b at q'' = 0)
        structure: A q'' + J d_c (theta'' + sum d_k q''_k) = F_c - J d_c (alpha_b . e) - J s Jw_c . (w_b x e)

    (the projection Jw_c . dH/dt of the drum's angular momentum H = J s e; e turns with b).  F[drum]
    becomes the drum row's right-hand side Q_d - J alpha_b . e.  A kinematic drum (theta'' prescribed: the
    hoist held, or driven at its demand) takes the theta'' terms to the right and adds J d d^T to A; a
    dynamic one (motor or slipping brake) is eliminated: A keeps the structure's inertia and F_c loses
    d_c Q_d (``evaluate`` then finds theta'' = F[drum] / J - d . q'').  So the drum's reaction on the king
    frame, and through the structure on the base, is its inertia torque -dH/dt."""
    par = model.par
    J = par[Par.DRUM_INERTIA]
    i_drum = ns + Coord.DRUM
    b, ex, ey, ez = drum_axis(model, data)
    w0, w1, w2 = data.w[b, 0], data.w[b, 1], data.w[b, 2]
    spin = y[nq + i_drum] + w0 * ex + w1 * ey + w2 * ez
    alpha_e = data.al[b, 0] * ex + data.al[b, 1] * ey + data.al[b, 2] * ez
    gx, gy, gz = w1 * ez - w2 * ey, w2 * ex - w0 * ez, w0 * ey - w1 * ex  # w_b x e
    F = data.F
    A = data.A
    drive = data.F[i_drum]  # Q_d: the rope's and the motor's (or brake's) torque
    F[i_drum] = drive - J * alpha_e
    dynamic = data.drv[Drive.DRUM_DYNAMIC] > 0.0
    theta_dd = data.drv[Drive.ACC_DRUM]
    n = model.body_nchain[b]
    for i in range(n):
        ci = model.body_chain[b, i]
        di = data.Jw[b, 0, ci] * ex + data.Jw[b, 1, ci] * ey + data.Jw[b, 2, ci] * ez
        gyro = J * spin * (data.Jw[b, 0, ci] * gx + data.Jw[b, 1, ci] * gy + data.Jw[b, 2, ci] * gz)
        if dynamic:
            F[ci] -= di * drive + gyro
        else:
            F[ci] -= J * di * (theta_dd + alpha_e) + gyro
            for j in range(n):
                cj = model.body_chain[b, j]
                A[ci, cj] += J * di * (data.Jw[b, 0, cj] * ex + data.Jw[b, 1, cj] * ey + data.Jw[b, 2, cj] * ez)


@njit(**KERNEL, inline="always")
def drum_relative_acceleration(model, data, qdd, ns):
    """theta'' of a dynamic drum from the structure's q'': F[drum] / J - sum d_c q''_c (``drum_spin``)."""
    b, ex, ey, ez = drum_axis(model, data)
    acc = data.F[ns + Coord.DRUM] / model.par[Par.DRUM_INERTIA]
    for i in range(model.body_nchain[b]):
        c = model.body_chain[b, i]
        acc -= (data.Jw[b, 0, c] * ex + data.Jw[b, 1, c] * ey + data.Jw[b, 2, c] * ez) * qdd[c]
    return acc




@njit(**KERNEL, inline="always")
def cholesky_solve(A, L, b, n):
    """Solve A x = b in place (b becomes x) for the symmetric positive-definite A."""
    for j in range(n):
        s = A[j, j]
        for k in range(j):
            s -= L[j, k] * L[j, k]
        if s <= 0.0:
            return False
        d = math.sqrt(s)
        L[j, j] = d
        for i in range(j + 1, n):
            s = A[i, j]
            for k in range(j):
                s -= L[i, k] * L[j, k]
            L[i, j] = s / d
    for i in range(n):
        s = b[i]
        for k in range(i):
            s -= L[i, k] * b[k]
        b[i] = s / L[i, i]
    for i in range(n - 1, -1, -1):
        s = b[i]
        for k in range(i + 1, n):
            s -= L[k, i] * b[k]
        b[i] = s / L[i, i]
    return True


@njit(**KERNEL, inline="always")
def mass_and_rhs(model, data, t, y):
    """Evaluate A (data.A, structure block) and F (data.F, all coordinates) of eq. (32)."""
    ns = model.sde_stiffness.shape[0]
    nq = ns + N_TAIL
    g = model.par[Par.GRAVITY]
    moving_frames(model, data, t)
    update_equivalent_pedestal(model, data, y)  # section 4: the law at this very state (every stage)
    chain_kinematics(model, data, y, nq, ns)
    assemble_inertia(model, data, g, ns)
    equivalent_pedestal_forces(model, data, g, ns)
    for c in range(ns):  # sde springs and dampers, eqs. (14) and (17)
        data.F[c] -= data.stiffness[c] * y[c] + data.damping[c] * y[nq + c]
    for c in range(ns, nq):
        data.F[c] = 0.0
    if model.par[Par.HAS_CRANE] > 0.0:
        attachment_points(model, data, ns)
        rope_and_contact_forces(model, data, y, nq, ns)
        drum_spin(model, data, y, nq, ns)


@njit(**KERNEL)
def evaluate(model, data, t, y, ydot):
    """State derivative ``ydot = [q', q'']`` at (t, y) with the drive values ``data.drv``; False if
    the mass matrix is not positive definite."""
    ns = model.sde_stiffness.shape[0]
    nq = ns + N_TAIL
    mass_and_rhs(model, data, t, y)
    qdd = data.qdd
    drv = data.drv
    for c in range(nq):
        qdd[c] = data.F[c]
    ok = cholesky_solve(data.A, data.L, qdd, ns)
    i_load = ns + Coord.LOAD_X
    if model.par[Par.HAS_CRANE] > 0.0:
        mL = data.sim[Sim.LOAD_MASS]
        for k in range(3):
            qdd[i_load + k] = data.F[i_load + k] / mL
    else:
        for k in range(3):
            qdd[i_load + k] = 0.0
    if drv[Drive.DRUM_DYNAMIC] > 0.0 and model.par[Par.HAS_CRANE] > 0.0:
        qdd[ns + Coord.DRUM] = drum_relative_acceleration(model, data, qdd, ns)
    elif drv[Drive.DRUM_DYNAMIC] > 0.0:
        qdd[ns + Coord.DRUM] = data.F[ns + Coord.DRUM] / model.par[Par.DRUM_INERTIA]
    else:
        qdd[ns + Coord.DRUM] = drv[Drive.ACC_DRUM]
    qdd[ns + Coord.SLEW] = drv[Drive.ACC_SLEW]
    qdd[ns + Coord.LUFF] = drv[Drive.ACC_LUFF]
    for c in range(nq):
        ydot[c] = y[nq + c]
        ydot[nq + c] = qdd[c]
    return ok


@njit(**KERNEL, inline="always")
def update_equivalent_pedestal(model, data, y):
    """Section 4 at the state ``y`` (every evaluation, i.e. every RK4 stage): l(1,0), its derivatives
    and the sde's secant stiffness M(phi)/phi from the law of ``equivalent_pedestal.law_at``, with
    phi = |(q_0, q_1)|; the lengths, masses, centres and inertias of rfe(1,0) and rfe(1,1) follow l(1,0)
    (the tube's linear density).  Into ``data.scal``: l, dl/dq_0, dl/dq_1, dl/dt, the q''=0 part of
    d2l/dt2 and the potential V(phi)."""
    if model.par[Par.EQUIVALENT] <= 0.0:
        return
    par = model.par
    ns = model.sde_stiffness.shape[0]
    nq = ns + N_TAIL
    x0, x1 = y[0], y[1]
    r0, r1 = y[nq], y[nq + 1]
    phi = math.sqrt(x0 * x0 + x1 * x1)
    height = par[Par.PEDESTAL_HEIGHT]
    _, _, stiff, l10, g, h, potential = law_at(model.eq_knots, phi)
    # l depends on (q_0, q_1) through phi: dl/dq_k = g q_k, d2l/dq_j dq_k = g delta_jk + h q_j q_k
    s = x0 * r0 + x1 * r1
    sc = data.scal
    sc[Scal.EQ_L] = l10
    sc[Scal.EQ_LX] = g * x0
    sc[Scal.EQ_LY] = g * x1
    sc[Scal.EQ_LDOT] = g * s
    sc[Scal.EQ_LDD] = g * (r0 * r0 + r1 * r1) + h * s * s
    sc[Scal.EQ_POTENTIAL] = potential
    upper = height - l10
    mu = par[Par.PEDESTAL_LINEAR_DENSITY]
    rot = par[Par.PEDESTAL_ROTARY]
    data.offset[int(par[Par.EQ_BODY]), 2] = l10  # the joint on rfe(1,0)'s axis
    m = mu * l10  # rfe(1,0): from the foot up to the joint
    data.mass[0] = m
    data.com[0, 2] = 0.5 * l10
    transverse = rot * l10 + m * l10 * l10 / 12.0
    data.inertia[0, 0, 0] = transverse
    data.inertia[0, 1, 1] = transverse
    data.inertia[0, 2, 2] = par[Par.PEDESTAL_POLAR] * l10
    b = int(par[Par.EQ_TOP])  # rfe(1,1): from the top (its frame) down to the joint
    data.offset[b, 2] = upper
    m = mu * upper
    data.mass[b] = m
    data.com[b, 2] = -0.5 * upper
    transverse = rot * upper + m * upper * upper / 12.0
    data.inertia[b, 0, 0] = transverse
    data.inertia[b, 1, 1] = transverse
    data.inertia[b, 2, 2] = par[Par.PEDESTAL_POLAR] * upper
    dt = par[Par.SDE_DAMPING_TIME]
    data.stiffness[0] = stiff  # the moment M(phi) q_k / phi = dV/dq_k, eq. (14) with the secant stiffness
    data.stiffness[1] = stiff
    data.stiffness[2] = par[Par.EQ_TORSION]
    data.damping[0] = dt * stiff
    data.damping[1] = dt * stiff
    data.damping[2] = dt * par[Par.EQ_TORSION]


@njit(**KERNEL, inline="always")
def _varying_mass_terms(data, b, sigma, direction, length, mu, rot, polar, g, ns):
    """Lagrange terms of element b whose length ``length`` = L(l(1,0)) (dL/dl = ``sigma``), reaching
    from its origin along ``direction`` e_z, carries its mass, centre and inertia: subtracts from
    F[0..2] (rfe(1,1)'s coordinates) the part of d/dt dT/dq' - dT/dq + dV/dq that the
    configuration-dependent pseudo-inertia H(q) adds (module docstring):
    l' P_k - l_k T' + g (m' p_z + h'_z) l_k."""
    sc = data.scal
    R = data.R
    # derivatives with respect to l of the mass, first moment (world) and inertia about the origin
    dm = sigma * mu
    ez0, ez1, ez2 = R[b, 0, 2], R[b, 1, 2], R[b, 2, 2]
    hl = direction * sigma * mu * length  # h = m c = direction mu L^2 / 2 e_z
    h0, h1, h2 = hl * ez0, hl * ez1, hl * ez2
    it = sigma * (rot + mu * length * length)  # transverse, about the element's origin
    ip = sigma * polar
    w0, w1, w2 = data.w[b, 0], data.w[b, 1], data.w[b, 2]
    v0, v1, v2 = data.v[b, 0], data.v[b, 1], data.v[b, 2]
    # J' w = R diag(it, it, ip) R^T w = it w + (ip - it) (ez . w) ez
    ew = ez0 * w0 + ez1 * w1 + ez2 * w2
    jw0 = it * w0 + (ip - it) * ew * ez0
    jw1 = it * w1 + (ip - it) * ew * ez1
    jw2 = it * w2 + (ip - it) * ew * ez2
    # w x h'
    c0 = w1 * h2 - w2 * h1
    c1 = w2 * h0 - w0 * h2
    c2 = w0 * h1 - w1 * h0
    tprime = (0.5 * dm * (v0 * v0 + v1 * v1 + v2 * v2) + v0 * c0 + v1 * c1 + v2 * c2
              + 0.5 * (w0 * jw0 + w1 * jw1 + w2 * jw2))
    ldot = sc[Scal.EQ_LDOT]
    grav = g * (dm * data.pos[b, 2] + h2)
    for k in range(3):  # the bending coordinates and the torsion (which moves rfe(1,1) too; dl/dq_2 = 0)
        lk = sc[Scal.EQ_LX + k] if k < 2 else 0.0
        pk = 0.0
        if k < ns:
            a0, a1, a2 = data.Jw[b, 0, k], data.Jw[b, 1, k], data.Jw[b, 2, k]
            o0, o1, o2 = data.Jo[b, 0, k], data.Jo[b, 1, k], data.Jo[b, 2, k]
            # m' Jo.v + Jo.(w x h') + v.(Jw x h') + Jw.J'w
            pk = (dm * (o0 * v0 + o1 * v1 + o2 * v2) + o0 * c0 + o1 * c1 + o2 * c2
                  + v0 * (a1 * h2 - a2 * h1) + v1 * (a2 * h0 - a0 * h2) + v2 * (a0 * h1 - a1 * h0)
                  + a0 * jw0 + a1 * jw1 + a2 * jw2)
        data.F[k] -= ldot * pk - lk * tprime + grav * lk


@njit(**KERNEL, inline="always")
def equivalent_pedestal_forces(model, data, g, ns):
    """The varying-mass Lagrange terms of rfe(1,0) (fixed to the base, length l) and rfe(1,1)
    (length H - l) added to F[0..2]."""
    if model.par[Par.EQUIVALENT] <= 0.0:
        return
    par = model.par
    mu = par[Par.PEDESTAL_LINEAR_DENSITY]
    rot = par[Par.PEDESTAL_ROTARY]
    polar = par[Par.PEDESTAL_POLAR]
    l10 = data.scal[Scal.EQ_L]
    b = int(par[Par.EQ_TOP])
    # rfe(1,0) has no coordinate: its Jacobian columns are zero (P_k = 0), only T' and gravity act
    for k in range(3):
        for i in range(3):
            data.Jw[0, i, k] = 0.0
            data.Jo[0, i, k] = 0.0
    _varying_mass_terms(data, 0, 1.0, 1.0, l10, mu, rot, polar, g, ns)
    _varying_mass_terms(data, b, -1.0, -1.0, par[Par.PEDESTAL_HEIGHT] - l10, mu, rot, polar, g, ns)

