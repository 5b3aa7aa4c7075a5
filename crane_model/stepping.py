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
    S_HOOK_CLEARANCE,
    S_LOAD_MASS,
    body_mass_geometry,
    com_motion,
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
    G_PSI_MIN,  # luffing end stops (rad)
    G_PSI_MAX,
    G_ROPE_MAX,  # the longest rope the drum can pay out (m): the lower hoist limit
    G_TWO_BLOCK,  # the hook's least distance below the boom-head sheave (m): the upper hoist limit
    N_CFG,
) = range(17)

LUFF_SLOWDOWN = 0.1  # rad before a luffing end stop where the winch slows down
LUFF_CREEP = 0.05  # the fraction of the demand left at the end stop

# divergence: a step whose new state passes either limit is not committed
MAX_SDE_ROTATION = 0.5  # rad: far past any elastic deflection of an sde
MAX_LOAD_DISTANCE = 1.0e4  # m (and m/s for the load's speed): 10 km from the crane

# --- step status
OK, NOT_FINITE, BLOWN_UP, SINGULAR, OUTPUT_NOT_FINITE = 0, 1, 2, 3, 4
STATUS_TEXT = {
    NOT_FINITE: "the state became non-finite (NaN or inf)",
    OUTPUT_NOT_FINITE: "an output became non-finite (NaN or inf) from a finite state: a value out of any "
                       "physical range overflowed (see the spec's bounds)",
    BLOWN_UP: f"the state blew up (an sde rotation beyond {MAX_SDE_ROTATION:g} rad or the load beyond "
              f"{MAX_LOAD_DISTANCE / 1e3:g} km)",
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
O_HEAVE, O_HEAVE_RATE = OUT["base_heave"], OUT["base_heave_rate"]
O_LUFF_LIMIT, O_HOIST_LIMIT = OUT["luff_limit"], OUT["hoist_limit"]


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _limited(speed, demand, speed_limit, acc_limit, h):
    """Acceleration that moves ``speed`` toward the clipped ``demand`` within one step."""
    d = min(max(demand, -speed_limit), speed_limit)
    a = (d - speed) / h
    return min(max(a, -acc_limit), acc_limit)


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def luff_limit(y, cfg):
    """-1 at or past the lower luffing end stop, +1 at or past the upper one, else 0."""
    i_psi = int(cfg[G_I_PSI])
    if i_psi < 0:
        return 0.0
    if y[i_psi] >= cfg[G_PSI_MAX]:
        return 1.0
    if y[i_psi] <= cfg[G_PSI_MIN]:
        return -1.0
    return 0.0


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def paid_out(K, run, y):
    """Unstretched hoist rope between drum and hook (m): the statics' rest length less what the drum hauled in."""
    return run.sim[S_HOIST_L0] - y[K.sde_stiffness.shape[0] + 3] * K.par[M.P_DRUM_RADIUS]


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def hoist_limit(K, run, y, cfg):
    """-1 with the rope paid out to its last wraps on the drum, +1 with the hook within the two-block
    clearance of the boom-head sheave (as the limit switch last measured it), else 0."""
    if cfg[G_I_PSI] < 0.0:
        return 0.0
    if run.sim[S_HOOK_CLEARANCE] <= cfg[G_TWO_BLOCK]:
        return 1.0
    if paid_out(K, run, y) >= cfg[G_ROPE_MAX]:
        return -1.0
    return 0.0


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def drive_step(K, run, y, cmds, cfg, h, drv):
    """Drive values held over the coming step (eq. 31 and the hoist drive of section 2.3).

    A drive at one of its limits (luffing end stops, hoist upper and lower limits) gets no demand
    beyond it: it decelerates within its acceleration limit (the hoist: brakes) and stays there,
    while a demand back away from the limit is followed as usual.  Returns True when the brake
    brings the drum to rest within this step.
    """
    ns = K.sde_stiffness.shape[0]
    nq = ns + 6
    qd = y[nq:]
    for i in range(N_DRV):
        drv[i] = 0.0
    luff_demand = cmds[1]
    luff_stop = luff_limit(y, cfg)
    if luff_stop * luff_demand > 0.0:  # haul-in raises the boom: the stop blocks that way only
        luff_demand = 0.0
    elif luff_demand != 0.0 and cfg[G_I_PSI] >= 0.0:
        # the slow-down zone before an end stop: the demand falls in proportion to the angle left, to
        # LUFF_CREEP of itself, so the boom arrives slowly instead of overshooting (near vertical a
        # metre of luffing rope turns the boom far, and an overshooting boom can go over backwards)
        psi = y[int(cfg[G_I_PSI])]
        left = cfg[G_PSI_MAX] - psi if luff_demand > 0.0 else psi - cfg[G_PSI_MIN]
        luff_demand *= min(1.0, max(LUFF_CREEP, left / LUFF_SLOWDOWN))
    hook_demand = cmds[2]
    if hoist_limit(K, run, y, cfg) * hook_demand > 0.0:
        hook_demand = 0.0
    drv[D_ACC_SLEW] = _limited(qd[ns + 4], cmds[0], cfg[G_SLEW_SPEED], cfg[G_SLEW_ACC], h)
    drv[D_ACC_LUFF] = _limited(qd[ns + 5], luff_demand, cfg[G_LUFF_SPEED], cfg[G_LUFF_ACC], h)
    n = K.par[M.P_REEVING]
    r = K.par[M.P_DRUM_RADIUS]
    w = qd[ns + 3]
    if cfg[G_HOIST_TORQUE_MODE] <= 0.0:  # kinematic hoist: the drum follows the hook demand
        # slowing down toward a limit so as to stop at it: v <= sqrt(2 a d) over the hook's room d
        acc = cfg[G_HOOK_ACC]
        if hook_demand > 0.0:
            room = run.sim[S_HOOK_CLEARANCE] - cfg[G_TWO_BLOCK]
            hook_demand = min(hook_demand, math.sqrt(2.0 * acc * max(room, 0.0)))
        elif hook_demand < 0.0 and cfg[G_I_PSI] >= 0.0:
            room = (cfg[G_ROPE_MAX] - paid_out(K, run, y)) / n  # the hook moves 1/n of the rope
            hook_demand = max(hook_demand, -math.sqrt(2.0 * acc * max(room, 0.0)))
        drv[D_ACC_DRUM] = _limited(w, hook_demand * n / r, cfg[G_HOOK_SPEED] * n / r, acc * n / r, h)
        return False
    demand = min(max(hook_demand, -cfg[G_HOOK_SPEED]), cfg[G_HOOK_SPEED])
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


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def state_status(K, y, cfg):
    ns = K.sde_stiffness.shape[0]
    nq = ns + 6
    for i in range(y.shape[0]):
        if not math.isfinite(y[i]):
            return NOT_FINITE
    i_psi = int(cfg[G_I_PSI])
    for c in range(ns):
        if c != i_psi and abs(y[c]) > MAX_SDE_ROTATION:
            return BLOWN_UP
    for k in range(3):
        if abs(y[ns + k]) > MAX_LOAD_DISTANCE or abs(y[nq + ns + k]) > MAX_LOAD_DISTANCE:
            return BLOWN_UP
    return OK


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def rk4_step(K, W, run, t, y, h, drv, stage, tmp, out):
    """Classical RK4 with the drive values held; ``out`` = y(t + h).

    The four stages run in a loop so that the (inlined) evaluation of the
    equations of motion appears once in the compiled step.
    """
    n = y.shape[0]
    ok = True
    for i in range(n):
        out[i] = y[i]
        tmp[i] = y[i]
    for s in range(4):
        c = 0.0 if s == 0 else (0.5 if s < 3 else 1.0)
        if s > 0:
            for i in range(n):
                tmp[i] = y[i] + c * h * stage[i]
        ok &= evaluate(K, W, run, t + c * h, tmp, drv, stage)
        wgt = h / 6.0 if (s == 0 or s == 3) else h / 3.0
        for i in range(n):
            out[i] += wgt * stage[i]
    return ok


@njit(cache=True, error_model="numpy")
def run_steps(K, W, run, t0, y, h, n_steps, cmds, cfg, rec_every, rec, rec_start):
    """Integrate ``n_steps`` RK4 steps of length h from (t0, y), in place.

    Every ``rec_every`` steps (0 = never) a row ``[t, outputs...]`` goes into
    ``rec`` from row ``rec_start`` on.  Returns ``(status, steps_done, rows)``;
    ``y`` always holds the last good state.
    """
    n = y.shape[0]
    scratch = np.empty((3, n))
    return _run_steps(K, W, run, t0, y, h, n_steps, cmds, cfg, rec_every, rec, rec_start, scratch,
                      np.zeros(N_DRV), np.zeros(N_DRV))


@njit(cache=True, error_model="numpy", _nrt=False)
def _run_steps(K, W, run, t0, y, h, n_steps, cmds, cfg, rec_every, rec, rec_start, scratch, drv, drv_out):
    # Compiled without numba's reference counting (_nrt=False): every array
    # here is owned by the caller and outlives the call, and the counting of
    # the named-tuple fields cost more than the arithmetic.  Nothing in here
    # may allocate.
    n = y.shape[0]
    nq = n // 2
    ns = nq - 6
    stage = scratch[0]
    tmp = scratch[1]
    ynew = scratch[2]
    rows = 0
    for step in range(n_steps):
        t = t0 + step * h
        update_equivalent_pedestal(K, W, y)
        stopping = drive_step(K, run, y, cmds, cfg, h, drv)
        ok = rk4_step(K, W, run, t, y, h, drv, stage, tmp, ynew)
        if stopping:
            ynew[nq + ns + 3] = 0.0  # the brake holds the drum from here on
        status = state_status(K, ynew, cfg)
        if status == OK and not ok:
            status = SINGULAR
        if status != OK:
            return status, step, rows
        for i in range(n):
            y[i] = ynew[i]
        # the upper hoist limit switch reads the geometry of the step's last stage (within one step of
        # the new state); kept in the run data, it goes with the state so a restored run repeats exactly
        run.sim[S_HOOK_CLEARANCE] = _hook_clearance(W, y, ns)
        if rec_every > 0 and (step + 1) % rec_every == 0:
            row = rec[rec_start + rows]
            outputs_into(K, W, run, t0 + (step + 1) * h, y, cmds, cfg, h, stage, drv_out, row[1:])
            for i in range(1, 1 + N_OUT):
                if not math.isfinite(row[i]):
                    for j in range(row.shape[0]):
                        row[j] = math.nan  # the row is not part of the history
                    return OUTPUT_NOT_FINITE, step + 1, rows
            row[0] = t0 + (step + 1) * h
            if rec.shape[1] > 1 + N_OUT:  # the state too (Simulator.run(record_state=True))
                for i in range(n):
                    rec[rec_start + rows, 1 + N_OUT + i] = y[i]
            rows += 1
    return OK, n_steps, rows


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _hook_clearance(W, y, ns):
    dx = W.pt_pos[M.POINT_HEAD, 0] - y[ns]
    dy = W.pt_pos[M.POINT_HEAD, 1] - y[ns + 1]
    dz = W.pt_pos[M.POINT_HEAD, 2] - y[ns + 2]
    return math.sqrt(dx * dx + dy * dy + dz * dz)


@njit(cache=True, error_model="numpy")
def outputs(K, W, run, t, y, cmds, cfg, h, out):
    """All outputs of the signal table at (t, y), in OUTPUT_NAMES order."""
    outputs_into(K, W, run, t, y, cmds, cfg, h, np.empty(y.shape[0]), np.zeros(N_DRV), out)


@njit(cache=True, error_model="numpy", _nrt=False)
def outputs_into(K, W, run, t, y, cmds, cfg, h, ydot, drv, out):
    """:func:`outputs` with the caller's scratch ``ydot`` (2 nq) and ``drv`` (N_DRV)."""
    ns = K.sde_stiffness.shape[0]
    nq = ns + 6
    update_equivalent_pedestal(K, W, y)
    drive_step(K, run, y, cmds, cfg, h, drv)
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
    out[O_ROPE_LEN] = paid_out(K, run, y)
    for k in range(3):
        out[O_HEAD_X + k] = W.pt_pos[M.POINT_HEAD, k]
    # tilt of the pedestal's upper plane relative to the base
    top = int(par[M.P_TOP_BODY])
    FR = W.frame_R
    R = W.R
    zx = FR[0, 0, 0] * R[top, 0, 2] + FR[0, 1, 0] * R[top, 1, 2] + FR[0, 2, 0] * R[top, 2, 2]
    zy = FR[0, 0, 1] * R[top, 0, 2] + FR[0, 1, 1] * R[top, 1, 2] + FR[0, 2, 1] * R[top, 2, 2]
    zz = FR[0, 0, 2] * R[top, 0, 2] + FR[0, 1, 2] * R[top, 1, 2] + FR[0, 2, 2] * R[top, 2, 2]
    out[O_TILT] = math.atan2(math.sqrt(zx * zx + zy * zy), zz)

    # wrench on the base about the pedestal foot and the total energy
    f = W.frames
    foot_x, foot_y, foot_z = f[0, 0, 0], f[0, 0, 1], f[0, 0, 2]
    fx = fy = fz = 0.0
    mx = my = mz = 0.0
    kinetic = 0.0
    potential = 0.0
    for b in range(K.body_parent.shape[0]):
        m = W.mass[b]
        cx, cy, cz, Iw00, Iw01, Iw02, Iw11, Iw12, Iw22 = body_mass_geometry(W, b)
        w0, w1, w2 = W.w[b, 0], W.w[b, 1], W.w[b, 2]
        al0, al1, al2 = W.al[b, 0], W.al[b, 1], W.al[b, 2]
        ux, uy, uz, acx, acy, acz = com_motion(W, b, cx, cy, cz)
        vx = W.v[b, 0] + ux
        vy = W.v[b, 1] + uy
        vz = W.v[b, 2] + uz
        for k in range(K.body_nchain[b]):  # add the q'' part of the accelerations
            c = K.body_chain[b, k]
            jx, jy, jz = W.Jw[b, 0, c], W.Jw[b, 1, c], W.Jw[b, 2, c]
            qc = qdd[c]
            al0 += jx * qc
            al1 += jy * qc
            al2 += jz * qc
            acx += (W.Jo[b, 0, c] + jy * cz - jz * cy) * qc
            acy += (W.Jo[b, 1, c] + jz * cx - jx * cz) * qc
            acz += (W.Jo[b, 2, c] + jx * cy - jy * cx) * qc
        Iwx = Iw00 * w0 + Iw01 * w1 + Iw02 * w2
        Iwy = Iw01 * w0 + Iw11 * w1 + Iw12 * w2
        Iwz = Iw02 * w0 + Iw12 * w1 + Iw22 * w2
        kinetic += 0.5 * m * (vx * vx + vy * vy + vz * vz) + 0.5 * (w0 * Iwx + w1 * Iwy + w2 * Iwz)
        px = W.pos[b, 0] + cx
        py = W.pos[b, 1] + cy
        pz = W.pos[b, 2] + cz
        potential += m * g * pz  # eq. (10)
        # force on the base from this element: m (g - a_c); moment adds -(I alpha + w x I w)
        ex, ey, ez = -m * acx, -m * acy, m * (-g - acz)
        fx += ex
        fy += ey
        fz += ez
        rx, ry, rz = px - foot_x, py - foot_y, pz - foot_z
        hx = Iw00 * al0 + Iw01 * al1 + Iw02 * al2 + w1 * Iwz - w2 * Iwy
        hy = Iw01 * al0 + Iw11 * al1 + Iw12 * al2 + w2 * Iwx - w0 * Iwz
        hz = Iw02 * al0 + Iw12 * al1 + Iw22 * al2 + w0 * Iwy - w1 * Iwx
        mx += ry * ez - rz * ey - hx
        my += rz * ex - rx * ez - hy
        mz += rx * ey - ry * ex - hz
    for c in range(ns):
        potential += 0.5 * W.stiffness[c] * y[c] * y[c]  # eq. (13)
    if has_crane:
        # the hoist rope pulls the boom head toward the hook with the hook force
        P = W.pt_pos
        ex = hook_force * W.scal[C_FALL_UX]
        ey = hook_force * W.scal[C_FALL_UY]
        ez = hook_force * W.scal[C_FALL_UZ]
        rx = P[M.POINT_HEAD, 0] - foot_x
        ry = P[M.POINT_HEAD, 1] - foot_y
        rz = P[M.POINT_HEAD, 2] - foot_z
        fx += ex
        fy += ey
        fz += ez
        mx += ry * ez - rz * ey
        my += rz * ex - rx * ez
        mz += rx * ey - ry * ex
        v0, v1, v2 = y[nq + ns], y[nq + ns + 1], y[nq + ns + 2]
        kinetic += 0.5 * mL * (v0 * v0 + v1 * v1 + v2 * v2)  # eq. (29)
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
    out[O_HEAVE] = f[0, 0, 2]  # the base frame's origin (the pedestal foot) and its velocity
    out[O_HEAVE_RATE] = f[0, 1, 2]
    out[O_LUFF_LIMIT] = luff_limit(y, cfg)
    out[O_HOIST_LIMIT] = hoist_limit(K, run, y, cfg)
