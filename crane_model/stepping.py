"""Compiled time stepping: drive logic, the fused RK4 loop and the outputs.

One call integrates many steps without returning to Python.  A step commits
only when the new state is finite and sane (architecture.md, "One time step");
otherwise the loop stops, leaving the last good state in place.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from . import model as M
from .dynamics import (
    C_DECK_FORCE,
    C_FALL_UX,
    C_FALL_UY,
    C_FALL_UZ,
    C_HOIST_ELONGATION,
    C_HOIST_STIFFNESS,
    C_HOIST_TENSION,
    C_LUFF_ELONGATION,
    C_LUFF_TENSION,
    C_PENETRATION,
    D_ACC_DRUM,
    D_ACC_LUFF,
    D_ACC_SLEW,
    D_BRAKE_TORQUE,
    D_DRUM_DYNAMIC,
    D_MOTOR_HI,
    D_MOTOR_LO,
    D_MOTOR_ON,
    D_MOTOR_SLOPE,
    D_MOTOR_W0,
    N_DRV,
    S_HOIST_L0,
    S_LOAD_MASS,
    evaluate,
    update_equivalent_pedestal,
)
from .signals import OUTPUT_NAMES

# --- drive configuration (cfg)
(
    G_HOIST_TORQUE_MODE,
    G_HOOK_ACC,
    G_HOOK_SPEED,
    G_SLEW_ACC,
    G_SLEW_SPEED,
    G_LUFF_ACC,
    G_LUFF_SPEED,
    G_MOTOR_NOMINAL,
    G_NO_LOAD_RATIO,
    G_MAX_TORQUE_RATIO,
    G_BRAKE_TORQUE,
    G_I_PSI,
    N_CFG,
) = range(13)

# --- step status
OK, NOT_FINITE, BLOWN_UP, SINGULAR = 0, 1, 2, 3
STATUS_TEXT = {
    NOT_FINITE: "the state became non-finite (NaN or inf)",
    BLOWN_UP: "the state blew up (an sde rotation beyond 0.5 rad or the load beyond 10 km)",
    SINGULAR: "the mass matrix lost positive definiteness",
}

N_OUT = len(OUTPUT_NAMES)
OUT = {name: i for i, name in enumerate(OUTPUT_NAMES)}
O_HOIST_FORCE, O_ETA, O_LOAD_X = OUT["hoist_rope_force"], OUT["dynamic_coefficient"], OUT["load_x"]
O_LOAD_VX, O_LOAD_AZ, O_ON_DECK = OUT["load_vx"], OUT["load_az"], OUT["load_on_deck"]
O_LUFF_FORCE, O_SLEW, O_BOOM = OUT["luff_rope_force"], OUT["slew_angle"], OUT["boom_angle"]
O_DRUM, O_DRUM_SPEED, O_ROPE_LEN = OUT["hoist_drum_angle"], OUT["hoist_drum_speed"], OUT["hoist_rope_length"]
O_HEAD_X, O_TILT, O_FORCE_X = OUT["boom_head_x"], OUT["pedestal_top_tilt"], OUT["base_force_x"]
O_TORQUE_X, O_ENERGY = OUT["base_torque_x"], OUT["energy_total"]


@njit(cache=True, error_model="numpy")
def _limited(speed, demand, speed_limit, acc_limit, h):
    """Acceleration that moves ``speed`` toward the clipped ``demand`` within one step."""
    d = min(max(demand, -speed_limit), speed_limit)
    a = (d - speed) / h
    return min(max(a, -acc_limit), acc_limit)


@njit(cache=True, error_model="numpy")
def drive_step(K, y, cmds, cfg, h, drv):
    """Drive values held over the coming step (eq. 31 and the hoist drive of section 2.3).

    Returns True when the brake brings the drum to rest within this step.
    """
    ns = K.sde_stiffness.shape[0]
    nq = ns + 6
    qd = y[nq:]
    for i in range(N_DRV):
        drv[i] = 0.0
    drv[D_ACC_SLEW] = _limited(qd[ns + 4], cmds[0], cfg[G_SLEW_SPEED], cfg[G_SLEW_ACC], h)
    drv[D_ACC_LUFF] = _limited(qd[ns + 5], cmds[1], cfg[G_LUFF_SPEED], cfg[G_LUFF_ACC], h)
    n = K.par[M.P_REEVING]
    r = K.par[M.P_DRUM_RADIUS]
    w = qd[ns + 3]
    if cfg[G_HOIST_TORQUE_MODE] <= 0.0:  # kinematic hoist: the drum follows the hook demand
        drv[D_ACC_DRUM] = _limited(w, cmds[2] * n / r, cfg[G_HOOK_SPEED] * n / r, cfg[G_HOOK_ACC] * n / r, h)
        return False
    demand = min(max(cmds[2], -cfg[G_HOOK_SPEED]), cfg[G_HOOK_SPEED])
    if demand == 0.0:  # holding brake applied
        if w == 0.0:
            return False
        decel = cfg[G_BRAKE_TORQUE] / K.par[M.P_DRUM_INERTIA]
        if abs(w) <= decel * h:
            drv[D_ACC_DRUM] = -w / h
            return True
        drv[D_DRUM_DYNAMIC] = 1.0
        drv[D_BRAKE_TORQUE] = -cfg[G_BRAKE_TORQUE] if w > 0.0 else cfg[G_BRAKE_TORQUE]
        return False
    # motor characteristic toward the nominal drum speed w_n = n v / r
    wn = n * abs(demand) / r
    mn = cfg[G_MOTOR_NOMINAL]
    ratio = cfg[G_NO_LOAD_RATIO]
    sign = 1.0 if demand > 0.0 else -1.0
    drv[D_DRUM_DYNAMIC] = 1.0
    drv[D_MOTOR_ON] = 1.0
    drv[D_MOTOR_W0] = sign * ratio * wn
    drv[D_MOTOR_SLOPE] = mn / ((ratio - 1.0) * wn)
    top = cfg[G_MAX_TORQUE_RATIO] * mn
    drv[D_MOTOR_HI] = top
    drv[D_MOTOR_LO] = 0.0 if sign > 0.0 else -top
    return False


@njit(cache=True, error_model="numpy")
def state_status(K, y, cfg):
    ns = K.sde_stiffness.shape[0]
    nq = ns + 6
    for i in range(y.shape[0]):
        if not math.isfinite(y[i]):
            return NOT_FINITE
    i_psi = int(cfg[G_I_PSI])
    for c in range(ns):
        if c != i_psi and abs(y[c]) > 0.5:
            return BLOWN_UP
    for k in range(3):
        if abs(y[ns + k]) > 1.0e4 or abs(y[nq + ns + k]) > 1.0e4:
            return BLOWN_UP
    return OK


@njit(cache=True, error_model="numpy")
def rk4_step(K, W, run, t, y, h, drv, k1, k2, k3, k4, tmp, out):
    """Classical RK4 (the paper's integrator) with the drive values held."""
    n = y.shape[0]
    ok = evaluate(K, W, run, t, y, drv, k1)
    for i in range(n):
        tmp[i] = y[i] + 0.5 * h * k1[i]
    ok &= evaluate(K, W, run, t + 0.5 * h, tmp, drv, k2)
    for i in range(n):
        tmp[i] = y[i] + 0.5 * h * k2[i]
    ok &= evaluate(K, W, run, t + 0.5 * h, tmp, drv, k3)
    for i in range(n):
        tmp[i] = y[i] + h * k3[i]
    ok &= evaluate(K, W, run, t + h, tmp, drv, k4)
    for i in range(n):
        out[i] = y[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
    return ok


@njit(cache=True, error_model="numpy")
def run_steps(K, W, run, t0, y, h, n_steps, cmds, cfg, rec_every, rec, rec_start):
    """Integrate ``n_steps`` RK4 steps of length h from (t0, y), in place.

    Every ``rec_every`` steps (0 = never) a row ``[t, outputs...]`` goes into
    ``rec`` from row ``rec_start`` on.  Returns ``(status, steps_done, rows)``;
    ``y`` always holds the last good state.
    """
    n = y.shape[0]
    nq = n // 2
    ns = nq - 6
    k1 = np.empty(n)
    k2 = np.empty(n)
    k3 = np.empty(n)
    k4 = np.empty(n)
    tmp = np.empty(n)
    ynew = np.empty(n)
    drv = np.zeros(N_DRV)
    rows = 0
    for step in range(n_steps):
        t = t0 + step * h
        update_equivalent_pedestal(K, W, y)
        stopping = drive_step(K, y, cmds, cfg, h, drv)
        ok = rk4_step(K, W, run, t, y, h, drv, k1, k2, k3, k4, tmp, ynew)
        if stopping:
            ynew[nq + ns + 3] = 0.0  # the brake holds the drum from here on
        status = state_status(K, ynew, cfg)
        if status == OK and not ok:
            status = SINGULAR
        if status != OK:
            return status, step, rows
        for i in range(n):
            y[i] = ynew[i]
        if rec_every > 0 and (step + 1) % rec_every == 0:
            outputs(K, W, run, t0 + (step + 1) * h, y, cmds, cfg, h, rec[rec_start + rows, 1:])
            rec[rec_start + rows, 0] = t0 + (step + 1) * h
            rows += 1
    return OK, n_steps, rows


@njit(cache=True, error_model="numpy")
def outputs(K, W, run, t, y, cmds, cfg, h, out):
    """All outputs of the signal table at (t, y), in OUTPUT_NAMES order."""
    ns = K.sde_stiffness.shape[0]
    nq = ns + 6
    n = y.shape[0]
    ydot = np.empty(n)
    drv = np.zeros(N_DRV)
    update_equivalent_pedestal(K, W, y)
    drive_step(K, y, cmds, cfg, h, drv)
    evaluate(K, W, run, t, y, drv, ydot)
    qdd = W.qdd
    par = K.par
    g = par[M.P_GRAVITY]
    has_crane = par[M.P_HAS_CRANE] > 0.0
    mL = run.sim[S_LOAD_MASS]
    reeving = par[M.P_REEVING]
    hook_force = reeving * W.scal[C_HOIST_TENSION] if has_crane else 0.0
    out[O_HOIST_FORCE] = hook_force
    out[O_ETA] = hook_force / (mL * g)  # eq. (34)
    for k in range(3):
        out[O_LOAD_X + k] = y[ns + k]
        out[O_LOAD_VX + k] = y[nq + ns + k]
    out[O_LOAD_AZ] = qdd[ns + 2]
    out[O_ON_DECK] = 1.0 if (has_crane and W.scal[C_DECK_FORCE] > 0.0) else 0.0  # the deck carries it
    out[O_LUFF_FORCE] = W.scal[C_LUFF_TENSION] if has_crane else 0.0
    out[O_SLEW] = y[ns + 4]
    i_psi = int(cfg[G_I_PSI])
    out[O_BOOM] = y[i_psi] if i_psi >= 0 else 0.0
    out[O_DRUM] = y[ns + 3]
    out[O_DRUM_SPEED] = y[nq + ns + 3]
    out[O_ROPE_LEN] = run.sim[S_HOIST_L0] - y[ns + 3] * par[M.P_DRUM_RADIUS]
    for k in range(3):
        out[O_HEAD_X + k] = W.pt_pos[M.POINT_HEAD, k]
    # tilt of the pedestal's upper plane relative to the base
    top = int(par[M.P_TOP_BODY])
    RA = W.frame_R[0]
    Rt = W.R[top]
    zx = RA[0, 0] * Rt[0, 2] + RA[1, 0] * Rt[1, 2] + RA[2, 0] * Rt[2, 2]
    zy = RA[0, 1] * Rt[0, 2] + RA[1, 1] * Rt[1, 2] + RA[2, 1] * Rt[2, 2]
    zz = RA[0, 2] * Rt[0, 2] + RA[1, 2] * Rt[1, 2] + RA[2, 2] * Rt[2, 2]
    out[O_TILT] = math.atan2(math.sqrt(zx * zx + zy * zy), zz)

    # wrench on the base about the pedestal foot and the total energy
    foot = W.frames[0, 0]
    fx = fy = fz = 0.0
    mx = my = mz = 0.0
    kinetic = 0.0
    potential = 0.0
    for b in range(K.body_parent.shape[0]):
        R = W.R[b]
        lc = W.com[b]
        m = W.mass[b]
        cx = R[0, 0] * lc[0] + R[0, 1] * lc[1] + R[0, 2] * lc[2]
        cy = R[1, 0] * lc[0] + R[1, 1] * lc[1] + R[1, 2] * lc[2]
        cz = R[2, 0] * lc[0] + R[2, 1] * lc[1] + R[2, 2] * lc[2]
        w = W.w[b].copy()
        al = W.al[b].copy()
        a = W.acc[b]
        ux = w[1] * cz - w[2] * cy
        uy = w[2] * cx - w[0] * cz
        uz = w[0] * cy - w[1] * cx
        vx = W.v[b, 0] + ux
        vy = W.v[b, 1] + uy
        vz = W.v[b, 2] + uz
        ac = np.empty(3)
        ac[0] = a[0] + al[1] * cz - al[2] * cy + w[1] * uz - w[2] * uy
        ac[1] = a[1] + al[2] * cx - al[0] * cz + w[2] * ux - w[0] * uz
        ac[2] = a[2] + al[0] * cy - al[1] * cx + w[0] * uy - w[1] * ux
        for k in range(K.body_nchain[b]):
            c = K.body_chain[b, k]
            jx, jy, jz = W.Jw[b, 0, c], W.Jw[b, 1, c], W.Jw[b, 2, c]
            al[0] += jx * qdd[c]
            al[1] += jy * qdd[c]
            al[2] += jz * qdd[c]
            ac[0] += (W.Jo[b, 0, c] + jy * cz - jz * cy) * qdd[c]
            ac[1] += (W.Jo[b, 1, c] + jz * cx - jx * cz) * qdd[c]
            ac[2] += (W.Jo[b, 2, c] + jx * cy - jy * cx) * qdd[c]
        Iw = R @ W.inertia[b] @ R.T
        Iwv = Iw @ w
        kinetic += 0.5 * m * (vx * vx + vy * vy + vz * vz) + 0.5 * (w[0] * Iwv[0] + w[1] * Iwv[1] + w[2] * Iwv[2])
        px = W.pos[b, 0] + cx
        py = W.pos[b, 1] + cy
        pz = W.pos[b, 2] + cz
        potential += m * g * pz  # eq. (10)
        # force on the base from this element: m (g - a_c); moment adds -(I alpha + w x I w)
        ex, ey, ez = -m * ac[0], -m * ac[1], m * (-g - ac[2])
        fx += ex
        fy += ey
        fz += ez
        rx, ry, rz = px - foot[0], py - foot[1], pz - foot[2]
        h_dot = Iw @ al + np.cross(w, Iwv)
        mx += ry * ez - rz * ey - h_dot[0]
        my += rz * ex - rx * ez - h_dot[1]
        mz += rx * ey - ry * ex - h_dot[2]
    for c in range(ns):
        potential += 0.5 * W.stiffness[c] * y[c] * y[c]  # eq. (13)
    if has_crane:
        # the hoist rope pulls the boom head toward the hook with the hook force
        head = W.pt_pos[M.POINT_HEAD]
        ex = hook_force * W.scal[C_FALL_UX]
        ey = hook_force * W.scal[C_FALL_UY]
        ez = hook_force * W.scal[C_FALL_UZ]
        rx, ry, rz = head[0] - foot[0], head[1] - foot[1], head[2] - foot[2]
        fx += ex
        fy += ey
        fz += ez
        mx += ry * ez - rz * ey
        my += rz * ex - rx * ez
        mz += rx * ey - ry * ex
        vL = y[nq + ns : nq + ns + 3]
        kinetic += 0.5 * mL * (vL[0] * vL[0] + vL[1] * vL[1] + vL[2] * vL[2])  # eq. (29)
        potential += mL * g * y[ns + 2]  # eq. (30)
        e6 = W.scal[C_HOIST_ELONGATION]
        if e6 > 0.0:
            potential += 0.5 * W.scal[C_HOIST_STIFFNESS] * e6 * e6  # eq. (25)
        el = W.scal[C_LUFF_ELONGATION]
        if el > 0.0:
            potential += 0.5 * par[M.P_LUFF_STIFFNESS] * el * el
        pen = W.scal[C_PENETRATION]
        if pen > 0.0:
            potential += 0.5 * par[M.P_DECK_STIFFNESS] * pen * pen
        kinetic += 0.5 * par[M.P_DRUM_INERTIA] * y[nq + ns + 3] ** 2
    out[O_FORCE_X] = fx
    out[O_FORCE_X + 1] = fy
    out[O_FORCE_X + 2] = fz
    out[O_TORQUE_X] = mx
    out[O_TORQUE_X + 1] = my
    out[O_TORQUE_X + 2] = mz
    out[O_ENERGY] = kinetic + potential
