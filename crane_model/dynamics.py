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

Everything is allocation-free: the caller owns a :class:`Workspace`.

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

from . import model as M
from .forces import contact_force, hoist_rope_stiffness, motor_torque, norm3, rope_tension
from .kinematics import axis_rotation, euler_frame, harmonic_motion, input_motion

# --- per-run scalars (RunData.sim)
# S_HOOK_CLEARANCE: the hook's distance below the boom-head sheave as the upper hoist limit switch last saw it
S_LOAD_MASS, S_HOIST_L0, S_LUFF_L0, S_DECK_X, S_DECK_Y, S_DECK_Z, S_BASE_MODE, S_HOOK_CLEARANCE, N_SIM = range(9)
BASE_NONE, BASE_HARMONIC, BASE_INPUT = 0, 1, 2

# --- per-step drive values (drv), set by the drive logic at each step's start
(
    D_ACC_DRUM,  # prescribed drum acceleration (when the drum is not dynamic)
    D_ACC_SLEW,
    D_ACC_LUFF,
    D_DRUM_DYNAMIC,  # 1: drum driven by the motor or braking torque, 0: prescribed
    D_MOTOR_ON,
    D_MOTOR_W0,  # signed speed of zero motor torque
    D_MOTOR_SLOPE,
    D_MOTOR_LO,
    D_MOTOR_HI,
    D_BRAKE_TORQUE,  # constant braking torque while a released drum is being stopped
    N_DRV,
) = range(11)

# --- scalars the last evaluation leaves behind (Workspace.scal)
(
    C_HOIST_TENSION,
    C_HOIST_ELONGATION,
    C_HOIST_STIFFNESS,
    C_LUFF_TENSION,
    C_LUFF_ELONGATION,
    C_DECK_FORCE,
    C_PENETRATION,
    C_MOTOR_TORQUE,
    C_FALL_UX,
    C_FALL_UY,
    C_FALL_UZ,
    N_SCAL,
) = range(12)


class RunData(NamedTuple):
    """What a simulation adds to the model: load, rope lengths, motions."""

    sim: np.ndarray  # (N_SIM,)
    base_harmonics: np.ndarray  # (k, 4)
    deck_harmonics: np.ndarray  # (k, 4)
    base_in: np.ndarray  # (19,) base motion given from outside


class Workspace(NamedTuple):
    """Scratch arrays of one simulation (never shared between threads)."""

    offset: np.ndarray  # working copies of the parts the equivalent pedestal changes
    mass: np.ndarray
    com: np.ndarray
    inertia: np.ndarray
    stiffness: np.ndarray
    damping: np.ndarray
    point_local: np.ndarray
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
    scal: np.ndarray  # (N_SCAL,)


def make_workspace(kernel: M.KernelData) -> Workspace:
    nb = kernel.body_parent.shape[0]
    ns = kernel.sde_stiffness.shape[0]
    nq = ns + 6
    nsa = max(ns, 1)
    return Workspace(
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
        A=np.zeros((nsa, nsa)),
        L=np.zeros((nsa, nsa)),
        F=np.zeros(nq),
        qdd=np.zeros(nq),
        comp=np.zeros((nb, 10)),
        wrench=np.zeros((nb, 6)),
        motion=np.zeros((nsa, 6)),
        pt_pos=np.zeros((M.N_POINTS, 3)),
        pt_vel=np.zeros((M.N_POINTS, 3)),
        pt_J=np.zeros((M.N_POINTS, 3, nsa)),
        row=np.zeros(nsa),
        Rrot=np.zeros((3, 3)),
        scal=np.zeros(N_SCAL),
    )


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def moving_frames(K, W, run, t):
    """Crane base {A} (frame 0) and supply-vessel deck (frame 1) at time t."""
    eta = W.eta
    mode = int(run.sim[S_BASE_MODE])
    if mode == BASE_INPUT:
        input_motion(run.base_in, t, eta)
    elif mode == BASE_HARMONIC:
        harmonic_motion(run.base_harmonics, t, eta)
    else:
        for i in range(6):
            eta[0, i] = 0.0
            eta[1, i] = 0.0
            eta[2, i] = 0.0
    euler_frame(eta, 0.0, 0.0, 0.0, W.frame_R, W.frames, 0)
    harmonic_motion(run.deck_harmonics, t, eta)
    euler_frame(eta, run.sim[S_DECK_X], run.sim[S_DECK_Y], run.sim[S_DECK_Z], W.frame_R, W.frames, 1)


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def chain_kinematics(K, W, y, nq, drv, ns):
    """Positions, velocities, Jacobians and q''=0 accelerations of every element.

    Written with scalar locals and direct indexing: array views cost reference
    counting in the innermost loop of the simulator.
    """
    nb = K.body_parent.shape[0]
    f = W.frames
    Rg = W.R
    FR = W.frame_R
    Jw = W.Jw
    Jo = W.Jo
    Rr = W.Rrot
    for b in range(nb):
        p = K.body_parent[b]
        ox, oy, oz = W.offset[b, 0], W.offset[b, 1], W.offset[b, 2]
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
            ppx, ppy, ppz = W.pos[p, 0], W.pos[p, 1], W.pos[p, 2]
            vpx, vpy, vpz = W.v[p, 0], W.v[p, 1], W.v[p, 2]
            wx, wy, wz = W.w[p, 0], W.w[p, 1], W.w[p, 2]
            ax_, ay_, az_ = W.al[p, 0], W.al[p, 1], W.al[p, 2]
            apx, apy, apz = W.acc[p, 0], W.acc[p, 1], W.acc[p, 2]
        rx = r00 * ox + r01 * oy + r02 * oz
        ry = r10 * ox + r11 * oy + r12 * oz
        rz = r20 * ox + r21 * oy + r22 * oz
        W.pos[b, 0] = ppx + rx
        W.pos[b, 1] = ppy + ry
        W.pos[b, 2] = ppz + rz
        W.v[b, 0] = vpx + wy * rz - wz * ry
        W.v[b, 1] = vpy + wz * rx - wx * rz
        W.v[b, 2] = vpz + wx * ry - wy * rx
        # a = a_p + alpha_p x r + w_p x (w_p x r)
        cx = wy * rz - wz * ry
        cy = wz * rx - wx * rz
        cz = wx * ry - wy * rx
        W.acc[b, 0] = apx + ay_ * rz - az_ * ry + wy * cz - wz * cy
        W.acc[b, 1] = apy + az_ * rx - ax_ * rz + wz * cx - wx * cz
        W.acc[b, 2] = apz + ax_ * ry - ay_ * rx + wx * cy - wy * cx
        # Jacobians inherited from the parent: Jo = Jo_p + Jw_p x r
        if p >= 0:
            for k in range(K.body_nchain[p]):
                c = K.body_chain[p, k]
                jx, jy, jz = Jw[p, 0, c], Jw[p, 1, c], Jw[p, 2, c]
                Jw[b, 0, c] = jx
                Jw[b, 1, c] = jy
                Jw[b, 2, c] = jz
                Jo[b, 0, c] = Jo[p, 0, c] + jy * rz - jz * ry
                Jo[b, 1, c] = Jo[p, 1, c] + jz * rx - jx * rz
                Jo[b, 2, c] = Jo[p, 2, c] + jx * ry - jy * rx
        for k in range(K.body_nrot[b]):
            a0, a1, a2 = K.body_axes[b, k, 0], K.body_axes[b, k, 1], K.body_axes[b, k, 2]
            c = K.body_coord[b, k]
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
                acc = drv[D_ACC_SLEW]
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
        Rg[b, 0, 0], Rg[b, 0, 1], Rg[b, 0, 2] = r00, r01, r02
        Rg[b, 1, 0], Rg[b, 1, 1], Rg[b, 1, 2] = r10, r11, r12
        Rg[b, 2, 0], Rg[b, 2, 1], Rg[b, 2, 2] = r20, r21, r22
        W.w[b, 0] = wx
        W.w[b, 1] = wy
        W.w[b, 2] = wz
        W.al[b, 0] = ax_
        W.al[b, 1] = ay_
        W.al[b, 2] = az_


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def body_mass_geometry(W, b):
    """Centre-of-mass offset in {0} (from the element origin) and the world
    central inertia R I R^T (six entries, symmetric) of element b."""
    R = W.R
    Ib = W.inertia
    l0, l1, l2 = W.com[b, 0], W.com[b, 1], W.com[b, 2]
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


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def com_motion(W, b, cx, cy, cz):
    """w x c and the centre-of-mass acceleration at q'' = 0, a + alpha x c + w x (w x c),
    of element b with centre-of-mass offset c (in {0})."""
    w0, w1, w2 = W.w[b, 0], W.w[b, 1], W.w[b, 2]
    al0, al1, al2 = W.al[b, 0], W.al[b, 1], W.al[b, 2]
    ux = w1 * cz - w2 * cy
    uy = w2 * cx - w0 * cz
    uz = w0 * cy - w1 * cx
    acx = W.acc[b, 0] + al1 * cz - al2 * cy + w1 * uz - w2 * uy
    acy = W.acc[b, 1] + al2 * cx - al0 * cz + w2 * ux - w0 * uz
    acz = W.acc[b, 2] + al0 * cy - al1 * cx + w0 * uy - w1 * ux
    return ux, uy, uz, acx, acy, acz


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def assemble_inertia(K, W, g, ns):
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
    A = W.A
    F = W.F
    cm = W.comp  # (nb, 10): m, h (3), J (00, 01, 02, 11, 12, 22)
    wr = W.wrench  # (nb, 6): moment about the reference point, force
    Sc = W.motion  # (ns, 6): u, p x u
    for i in range(ns):
        for j in range(ns):
            A[i, j] = 0.0
    fr = W.frames
    # reference point: the base origin keeps the lever arms short (round-off)
    ox, oy, oz = fr[0, 0, 0], fr[0, 0, 1], fr[0, 0, 2]
    nb = K.body_parent.shape[0]
    for b in range(nb):
        if K.body_nchain[b] == 0:
            continue  # moved by no structure coordinate (nor are its ancestors): no part in A or F
        m = W.mass[b]
        cx, cy, cz, Iw00, Iw01, Iw02, Iw11, Iw12, Iw22 = body_mass_geometry(W, b)
        w0, w1, w2 = W.w[b, 0], W.w[b, 1], W.w[b, 2]
        al0, al1, al2 = W.al[b, 0], W.al[b, 1], W.al[b, 2]
        _, _, _, acx, acy, acz = com_motion(W, b, cx, cy, cz)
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
        px = W.pos[b, 0] + cx - ox
        py = W.pos[b, 1] + cy - oy
        pz = W.pos[b, 2] + cz - oz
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
        p = K.body_parent[b]
        if p >= 0 and K.body_nchain[p] > 0:
            for i in range(10):
                cm[p, i] += cm[b, i]
            for i in range(6):
                wr[p, i] += wr[b, i]
    # motion of each structure coordinate; its subtree's generalized force
    for b in range(nb):
        qx = W.pos[b, 0] - ox
        qy = W.pos[b, 1] - oy
        qz = W.pos[b, 2] - oz
        for k in range(K.body_nrot[b]):
            c = K.body_coord[b, k]
            if c >= ns:
                continue
            ux, uy, uz = W.Jw[b, 0, c], W.Jw[b, 1, c], W.Jw[b, 2, c]
            vx = qy * uz - qz * uy
            vy = qz * ux - qx * uz
            vz = qx * uy - qy * ux
            Sc[c, 0], Sc[c, 1], Sc[c, 2] = ux, uy, uz
            Sc[c, 3], Sc[c, 4], Sc[c, 5] = vx, vy, vz
            F[c] = ux * wr[b, 0] + uy * wr[b, 1] + uz * wr[b, 2] + vx * wr[b, 3] + vy * wr[b, 4] + vz * wr[b, 5]
    for b in range(nb):
        m = cm[b, 0]
        hx, hy, hz = cm[b, 1], cm[b, 2], cm[b, 3]
        J00, J01, J02, J11, J12, J22 = cm[b, 4], cm[b, 5], cm[b, 6], cm[b, 7], cm[b, 8], cm[b, 9]
        for k in range(K.body_nrot[b]):
            ci = K.body_coord[b, k]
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
            for j in range(K.body_nchain[b]):
                cj = K.body_chain[b, j]
                a = (Sc[cj, 0] * nx + Sc[cj, 1] * ny + Sc[cj, 2] * nz
                     + Sc[cj, 3] * gx + Sc[cj, 4] * gy + Sc[cj, 5] * gz)
                A[ci, cj] = a
                A[cj, ci] = a


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def attachment_points(K, W, ns):
    """Position, velocity and Jacobian of the rope attachment points."""
    for k in range(M.N_POINTS):
        b = K.point_body[k]
        R = W.R
        l0, l1, l2 = W.point_local[k, 0], W.point_local[k, 1], W.point_local[k, 2]
        rx = R[b, 0, 0] * l0 + R[b, 0, 1] * l1 + R[b, 0, 2] * l2
        ry = R[b, 1, 0] * l0 + R[b, 1, 1] * l1 + R[b, 1, 2] * l2
        rz = R[b, 2, 0] * l0 + R[b, 2, 1] * l1 + R[b, 2, 2] * l2
        w0, w1, w2 = W.w[b, 0], W.w[b, 1], W.w[b, 2]
        W.pt_pos[k, 0] = W.pos[b, 0] + rx
        W.pt_pos[k, 1] = W.pos[b, 1] + ry
        W.pt_pos[k, 2] = W.pos[b, 2] + rz
        W.pt_vel[k, 0] = W.v[b, 0] + w1 * rz - w2 * ry
        W.pt_vel[k, 1] = W.v[b, 1] + w2 * rx - w0 * rz
        W.pt_vel[k, 2] = W.v[b, 2] + w0 * ry - w1 * rx
        for j in range(K.body_nchain[b]):
            c = K.body_chain[b, j]
            jx, jy, jz = W.Jw[b, 0, c], W.Jw[b, 1, c], W.Jw[b, 2, c]
            W.pt_J[k, 0, c] = W.Jo[b, 0, c] + jy * rz - jz * ry
            W.pt_J[k, 1, c] = W.Jo[b, 1, c] + jz * rx - jx * rz
            W.pt_J[k, 2, c] = W.Jo[b, 2, c] + jx * ry - jy * rx


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _segment(W, a, b):
    """Unit vector, length and length rate of the segment from point a to point b."""
    dx = W.pt_pos[b, 0] - W.pt_pos[a, 0]
    dy = W.pt_pos[b, 1] - W.pt_pos[a, 1]
    dz = W.pt_pos[b, 2] - W.pt_pos[a, 2]
    length = norm3(dx, dy, dz)
    ux, uy, uz = dx / length, dy / length, dz / length
    rate = (
        ux * (W.pt_vel[b, 0] - W.pt_vel[a, 0])
        + uy * (W.pt_vel[b, 1] - W.pt_vel[a, 1])
        + uz * (W.pt_vel[b, 2] - W.pt_vel[a, 2])
    )
    return ux, uy, uz, length, rate


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _add_segment_row(W, a, b, ux, uy, uz, factor, ns):
    for c in range(ns):
        W.row[c] += factor * (
            ux * (W.pt_J[b, 0, c] - W.pt_J[a, 0, c])
            + uy * (W.pt_J[b, 1, c] - W.pt_J[a, 1, c])
            + uz * (W.pt_J[b, 2, c] - W.pt_J[a, 2, c])
        )


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def rope_and_contact_forces(K, W, run, y, nq, drv, ns):
    """Hoist and luffing ropes (eqs. 25-27), the load's weight and deck contact,
    and the hoist drum torque, added to F."""
    par = K.par
    F = W.F
    g = par[P_G]
    i_load = ns
    i_drum = ns + 3
    i_luff = ns + 5
    mL = run.sim[S_LOAD_MASS]
    n = par[M.P_REEVING]
    r6 = par[M.P_DRUM_RADIUS]
    hook_x, hook_y, hook_z = y[i_load], y[i_load + 1], y[i_load + 2]
    hv_x, hv_y, hv_z = y[nq + i_load], y[nq + i_load + 1], y[nq + i_load + 2]

    # hoist rope: drum -> frame apex -> boom head -> n falls -> hook (reference-crane.md)
    u1x, u1y, u1z, l1, r1 = _segment(W, M.POINT_DRUM, M.POINT_APEX)
    u2x, u2y, u2z, l2, r2 = _segment(W, M.POINT_APEX, M.POINT_HEAD)
    H = M.POINT_HEAD
    hx0, hx1, hx2 = W.pt_pos[H, 0], W.pt_pos[H, 1], W.pt_pos[H, 2]
    hv0, hv1, hv2 = W.pt_vel[H, 0], W.pt_vel[H, 1], W.pt_vel[H, 2]
    dx, dy, dz = hook_x - hx0, hook_y - hx1, hook_z - hx2
    l3 = norm3(dx, dy, dz)
    u3x, u3y, u3z = dx / l3, dy / l3, dz / l3
    r3 = u3x * (hv_x - hv0) + u3y * (hv_y - hv1) + u3z * (hv_z - hv2)
    unstretched = run.sim[S_HOIST_L0] - y[i_drum] * r6
    c6 = hoist_rope_stiffness(par[M.P_HOIST_EF], unstretched)  # eq. (27)
    elong = l1 + l2 + n * l3 - unstretched
    elong_rate = r1 + r2 + n * r3 + y[nq + i_drum] * r6
    tension = rope_tension(elong, elong_rate, c6, par[M.P_HOIST_DAMPING_TIME] * c6)
    W.scal[C_HOIST_TENSION] = tension
    W.scal[C_HOIST_ELONGATION] = elong
    W.scal[C_HOIST_STIFFNESS] = c6
    W.scal[C_FALL_UX] = u3x
    W.scal[C_FALL_UY] = u3y
    W.scal[C_FALL_UZ] = u3z
    if tension > 0.0:
        for c in range(ns):
            W.row[c] = 0.0
        _add_segment_row(W, M.POINT_DRUM, M.POINT_APEX, u1x, u1y, u1z, 1.0, ns)
        _add_segment_row(W, M.POINT_APEX, M.POINT_HEAD, u2x, u2y, u2z, 1.0, ns)
        for c in range(ns):
            W.row[c] -= n * (u3x * W.pt_J[M.POINT_HEAD, 0, c] + u3y * W.pt_J[M.POINT_HEAD, 1, c]
                             + u3z * W.pt_J[M.POINT_HEAD, 2, c])
            F[c] -= tension * W.row[c]
    F[i_load] = -tension * n * u3x
    F[i_load + 1] = -tension * n * u3y
    F[i_load + 2] = -tension * n * u3z - mL * g  # eq. (30)
    F[i_drum] = -tension * r6

    # luffing rope: frame apex -> boom head, haul-in lambda shortens it
    u2x, u2y, u2z, l2, r2 = _segment(W, M.POINT_APEX, M.POINT_HEAD)
    luff_len = run.sim[S_LUFF_L0] - y[i_luff]
    kl = par[M.P_LUFF_STIFFNESS]
    luff_elong = l2 - luff_len
    luff_tension = rope_tension(luff_elong, r2 + y[nq + i_luff], kl, par[M.P_LUFF_DAMPING_TIME] * kl)
    W.scal[C_LUFF_TENSION] = luff_tension
    W.scal[C_LUFF_ELONGATION] = luff_elong
    if luff_tension > 0.0:
        for c in range(ns):
            W.row[c] = 0.0
        _add_segment_row(W, M.POINT_APEX, M.POINT_HEAD, u2x, u2y, u2z, 1.0, ns)
        for c in range(ns):
            F[c] -= luff_tension * W.row[c]

    # deck contact: the load's depth below the deck plane, in the deck's frame
    fr = W.frames
    ex, ey, ez = hook_x - fr[1, 0, 0], hook_y - fr[1, 0, 1], hook_z - fr[1, 0, 2]
    nx, ny, nz = W.frame_R[1, 0, 2], W.frame_R[1, 1, 2], W.frame_R[1, 2, 2]
    pen = -(nx * ex + ny * ey + nz * ez)
    W.scal[C_PENETRATION] = pen
    W.scal[C_DECK_FORCE] = 0.0
    if pen > 0.0:
        # velocity of the load relative to the deck point beneath it
        rvx = hv_x - (fr[1, 1, 0] + fr[1, 2, 1] * ez - fr[1, 2, 2] * ey)
        rvy = hv_y - (fr[1, 1, 1] + fr[1, 2, 2] * ex - fr[1, 2, 0] * ez)
        rvz = hv_z - (fr[1, 1, 2] + fr[1, 2, 0] * ey - fr[1, 2, 1] * ex)
        vn = nx * rvx + ny * rvy + nz * rvz
        fn = contact_force(pen, -vn, par[M.P_DECK_STIFFNESS], par[M.P_DECK_DAMPING])
        mu = par[M.P_DECK_FRICTION]
        W.scal[C_DECK_FORCE] = fn
        F[i_load] += fn * nx - mu * (rvx - vn * nx)
        F[i_load + 1] += fn * ny - mu * (rvy - vn * ny)
        F[i_load + 2] += fn * nz - mu * (rvz - vn * nz)

    # hoist drum torque: motor characteristic (Fig. 5) or the brake stopping it
    torque = 0.0
    if drv[D_MOTOR_ON] > 0.0:
        torque = motor_torque(y[nq + i_drum], drv[D_MOTOR_W0], drv[D_MOTOR_SLOPE], drv[D_MOTOR_LO], drv[D_MOTOR_HI])
    else:
        torque = drv[D_BRAKE_TORQUE]
    W.scal[C_MOTOR_TORQUE] = torque
    F[i_drum] += torque


P_G = M.P_GRAVITY


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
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


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def mass_and_rhs(K, W, run, t, y, drv):
    """Evaluate A (W.A, structure block) and F (W.F, all coordinates) of eq. (32)."""
    ns = K.sde_stiffness.shape[0]
    nq = ns + 6
    g = K.par[P_G]
    moving_frames(K, W, run, t)
    chain_kinematics(K, W, y, nq, drv, ns)
    assemble_inertia(K, W, g, ns)
    for c in range(ns):  # sde springs and dampers, eqs. (14) and (17)
        W.F[c] -= W.stiffness[c] * y[c] + W.damping[c] * y[nq + c]
    for c in range(ns, nq):
        W.F[c] = 0.0
    if K.par[M.P_HAS_CRANE] > 0.0:
        attachment_points(K, W, ns)
        rope_and_contact_forces(K, W, run, y, nq, drv, ns)


@njit(cache=True, error_model="numpy", _nrt=False)
def evaluate(K, W, run, t, y, drv, ydot):
    """State derivative ``ydot = [q', q'']``; False if the mass matrix is not positive definite."""
    ns = K.sde_stiffness.shape[0]
    nq = ns + 6
    mass_and_rhs(K, W, run, t, y, drv)
    qdd = W.qdd
    for c in range(nq):
        qdd[c] = W.F[c]
    ok = cholesky_solve(W.A, W.L, qdd, ns)
    i_load = ns
    if K.par[M.P_HAS_CRANE] > 0.0:
        mL = run.sim[S_LOAD_MASS]
        for k in range(3):
            qdd[i_load + k] = W.F[i_load + k] / mL
    else:
        for k in range(3):
            qdd[i_load + k] = 0.0
    if drv[D_DRUM_DYNAMIC] > 0.0:
        qdd[ns + 3] = W.F[ns + 3] / K.par[M.P_DRUM_INERTIA]
    else:
        qdd[ns + 3] = drv[D_ACC_DRUM]
    qdd[ns + 4] = drv[D_ACC_SLEW]
    qdd[ns + 5] = drv[D_ACC_LUFF]
    for c in range(nq):
        ydot[c] = y[nq + c]
        ydot[nq + c] = qdd[c]
    return ok


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def update_equivalent_pedestal(K, W, y):
    """Section 4: set l(1,0) and the sde stiffness from the current pedestal-top
    bending angle through Table 1 (held over the coming step)."""
    if K.par[M.P_EQUIVALENT] <= 0.0:
        return
    phi = math.sqrt(y[0] * y[0] + y[1] * y[1])
    kp = K.eq_knots[0]
    km = K.eq_knots[1]
    kl = K.eq_knots[2]
    nk = kp.shape[0]
    if phi <= kp[0]:
        stiff = km[0] / kp[0]
        l10 = kl[0]
    elif phi >= kp[nk - 1]:
        stiff = km[nk - 1] / kp[nk - 1]
        l10 = kl[nk - 1]
    else:
        j = 0
        while kp[j + 1] < phi:
            j += 1
        s = (phi - kp[j]) / (kp[j + 1] - kp[j])
        stiff = (km[j] + s * (km[j + 1] - km[j])) / phi
        l10 = kl[j] + s * (kl[j + 1] - kl[j])
    par = K.par
    height = par[M.P_PEDESTAL_HEIGHT]
    upper = height - l10
    b = int(par[M.P_EQ_BODY])
    W.offset[b, 2] = l10
    W.mass[0] = par[M.P_PEDESTAL_LINEAR_DENSITY] * l10
    W.com[0, 2] = 0.5 * l10
    m = par[M.P_PEDESTAL_LINEAR_DENSITY] * upper
    W.mass[b] = m
    W.com[b, 2] = 0.5 * upper
    transverse = par[M.P_PEDESTAL_ROTARY] * upper + m * upper * upper / 12.0
    W.inertia[b, 0, 0] = transverse
    W.inertia[b, 1, 1] = transverse
    W.inertia[b, 2, 2] = par[M.P_PEDESTAL_POLAR] * upper
    king = int(par[M.P_EQ_KING])
    if king >= 0:
        W.offset[king, 2] = upper
    W.point_local[M.POINT_PEDESTAL_TOP, 2] = upper
    dt = par[M.P_SDE_DAMPING_TIME]
    W.stiffness[0] = stiff
    W.stiffness[1] = stiff
    W.stiffness[2] = par[M.P_EQ_TORSION]
    W.damping[0] = dt * stiff
    W.damping[1] = dt * stiff
    W.damping[2] = dt * par[M.P_EQ_TORSION]
