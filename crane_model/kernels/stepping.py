"""Compiled time stepping: drive logic, the fused RK4 loop, the rollout and the outputs.

The kernels take ``(model, data, ...)``: the model's read-only arrays (``KernelData``) and one
simulation's :class:`~crane_model.kernels.dynamics.SimData`.  :func:`rollout` runs a whole schedule of
commands over a time grid into arrays the caller owns, with no Python per step; ``Simulator`` is a
thin stateful convenience over it.  A step commits only when the new state is finite and sane
(architecture.md, "One time step"); otherwise the rollout stops, leaving the last good state in
``data.y``.
"""

from __future__ import annotations

import math

from numba import njit

from ..signals import INPUT_NAMES, OUTPUT_NAMES
from .dynamics import (
    body_mass_geometry,
    com_motion,
    deck_contact,
    deck_stick_offset,
    drum_axis,
    evaluate,
)
from .jit import KERNEL
from .layout import N_TAIL, Coord, Drive, Par, Point, Scal, Sim

LUFF_SLOWDOWN = 0.1  # rad before a luffing end stop where the winch slows down
LUFF_CREEP = 0.05  # the fraction of the demand left at the end stop
# m: the upper hoist limit switch, once tripped, resets only with the hook this much farther below the
# boom-head sheave than its trip point (hysteresis: the flexible boom's bounce after the stop must not
# release and re-trip it)
HOIST_RESET = 0.05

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
N_COMMANDS = 3  # the inputs before the base inputs: slew, luff and hoist speed demands
I_SLEW_CMD, I_LUFF_CMD, I_HOIST_CMD = (INPUT_NAMES.index(n) for n in ("slew_speed_cmd", "luff_speed_cmd",
                                                                      "hoist_speed_cmd"))
OUT = {name: i for i, name in enumerate(OUTPUT_NAMES)}
O_HOIST_FORCE, O_ETA, O_LOAD_X = OUT["hoist_rope_force"], OUT["dynamic_coefficient"], OUT["load_x"]
O_LOAD_VX, O_LOAD_AZ, O_ON_DECK = OUT["load_vx"], OUT["load_az"], OUT["load_on_deck"]
O_LUFF_FORCE, O_SLEW, O_BOOM = OUT["luff_rope_force"], OUT["slew_angle"], OUT["boom_angle"]
O_DRUM, O_DRUM_SPEED, O_ROPE_LEN = OUT["hoist_drum_angle"], OUT["hoist_drum_speed"], OUT["hoist_rope_length"]
O_HEAD_X, O_TILT, O_FORCE_X = OUT["boom_head_x"], OUT["pedestal_top_tilt"], OUT["base_force_x"]
O_TORQUE_X, O_ENERGY = OUT["base_torque_x"], OUT["energy_total"]
O_HEAVE, O_HEAVE_RATE = OUT["base_heave"], OUT["base_heave_rate"]
O_LUFF_LIMIT, O_HOIST_LIMIT = OUT["luff_limit"], OUT["hoist_limit"]
O_BOOM_LUFF, O_FORCE_LOCAL_X, O_TORQUE_LOCAL_X = OUT["boom_luff_angle"], OUT["base_force_local_x"], \
    OUT["base_torque_local_x"]


def _contiguous(first: str, *rest: str) -> None:
    start = OUT[first]
    assert [OUT[n] for n in (first, *rest)] == list(range(start, start + 1 + len(rest))), (first, rest)


# the kernels write these groups as first + k: the signal table must keep them together, in order
_contiguous("load_x", "load_y", "load_z")
_contiguous("load_vx", "load_vy", "load_vz")
_contiguous("boom_head_x", "boom_head_y", "boom_head_z")
_contiguous("base_force_x", "base_force_y", "base_force_z")
_contiguous("base_torque_x", "base_torque_y", "base_torque_z")
_contiguous("base_force_local_x", "base_force_local_y", "base_force_local_z")
_contiguous("base_torque_local_x", "base_torque_local_y", "base_torque_local_z")
assert (I_SLEW_CMD, I_LUFF_CMD, I_HOIST_CMD) == (0, 1, 2) and N_COMMANDS == 3
assert INPUT_NAMES[N_COMMANDS] == "base_x"  # the base inputs follow, as (pos, rate, acc) per dof


@njit(**KERNEL, inline="always")
def _limited(speed, demand, speed_limit, acc_limit, h):
    """Acceleration that moves ``speed`` toward the clipped ``demand`` within one step."""
    d = min(max(demand, -speed_limit), speed_limit)
    a = (d - speed) / h
    return min(max(a, -acc_limit), acc_limit)


@njit(**KERNEL, inline="always")
def luff_limit(model, y):
    """-1 at or past the lower luffing end stop, +1 at or past the upper one, else 0."""
    i_psi = int(model.par[Par.I_PSI])
    if i_psi < 0:
        return 0.0
    if y[i_psi] >= model.par[Par.PSI_MAX]:
        return 1.0
    if y[i_psi] <= model.par[Par.PSI_MIN]:
        return -1.0
    return 0.0


@njit(**KERNEL, inline="always")
def paid_out(model, data, y):
    """Unstretched hoist rope between drum and hook (m): the statics' rest length less what the drum hauled in."""
    return data.sim[Sim.HOIST_L0] - y[model.sde_stiffness.shape[0] + Coord.DRUM] * model.par[Par.DRUM_RADIUS]


@njit(**KERNEL, inline="always")
def hoist_limit(model, data, y):
    """-1 with the rope paid out to its last wraps on the drum, +1 with the hook within the two-block
    clearance of the boom-head sheave (as the limit switch last measured it), else 0."""
    if model.par[Par.I_PSI] < 0.0:
        return 0.0
    # tripped: stays so until the hook is HOIST_RESET below the trip point (the rollout keeps the switch)
    if data.sim[Sim.HOOK_CLEARANCE] <= model.par[Par.TWO_BLOCK] or data.sim[Sim.HOIST_TRIPPED] > 0.0:
        return 1.0
    if paid_out(model, data, y) >= model.par[Par.ROPE_MAX]:
        return -1.0
    return 0.0


@njit(**KERNEL, inline="always")
def brake_step(model, data, w, h):
    """The applied holding brake of finite torque T_b (``hoist.brake_torque_ratio`` M_n) with stick and
    slip, switched between steps: a still drum sticks (held, w = 0) while the hoist rope's torque on it
    (``Sim.ROPE_TORQUE``, at the end of the last step) is at most T_b, and slips, the drum dynamic under
    the rope's torque and T_b against it, when the torque exceeds T_b.  A turning drum gets T_b against
    its motion; it sticks again (stopped within the step, w = 0 after it) once its speed would cross zero
    within the step, i.e. when the rope's torque along the motion is below T_b.  Returns True then."""
    par = model.par
    drv = data.drv
    tb = par[Par.BRAKE_TORQUE]
    rope = data.sim[Sim.ROPE_TORQUE]
    if w == 0.0:
        if abs(rope) <= tb:
            return False  # stuck: the drum is held (prescribed, zero acceleration)
        drv[Drive.DRUM_DYNAMIC] = 1.0  # breaks away: the kinetic torque opposes the coming motion
        drv[Drive.BRAKE_TORQUE] = -tb if rope > 0.0 else tb
        return False
    sign = 1.0 if w > 0.0 else -1.0
    decel = (tb - sign * rope) / par[Par.DRUM_INERTIA]  # how fast the drum slows under brake and rope
    if decel > 0.0 and abs(w) <= decel * h:
        drv[Drive.ACC_DRUM] = -w / h
        return True
    drv[Drive.DRUM_DYNAMIC] = 1.0
    drv[Drive.BRAKE_TORQUE] = -sign * tb
    return False


@njit(**KERNEL, inline="always")
def deck_anchor_update(model, data, y, ns, nq):
    """Between steps, the Coulomb law's stick spring (``dynamics.deck_stick_force``): off the deck no
    anchor; at first contact the anchor is set under the load; while the spring's force would exceed
    mu N the anchor slides after the load until it equals mu N (the return map of an elastic-plastic
    spring).  The frames are those of the step's last stage, at the new state's time."""
    sim = data.sim
    i = ns + Coord.LOAD_X
    hx, hy, hz = y[i], y[i + 1], y[i + 2]
    pen, nx, ny, nz, _, _, _, _, fn = deck_contact(model, data, hx, hy, hz, y[nq + i], y[nq + i + 1], y[nq + i + 2])
    if pen <= 0.0 or fn <= 0.0:
        sim[Sim.DECK_STUCK] = 0.0
        return
    R = data.frame_R
    f = data.frames
    if sim[Sim.DECK_STUCK] > 0.0:
        sx, sy, sz = deck_stick_offset(data, hx, hy, hz, nx, ny, nz)
        s = math.sqrt(sx * sx + sy * sy + sz * sz)
        slip = s - model.par[Par.DECK_MU] * fn / model.par[Par.DECK_STICK_STIFFNESS]
        if slip <= 0.0:
            return  # sticking: the anchor stays
        # the anchor's new place in {0}: on the line to the load, mu N / k from it
        ax, ay, az = hx - sx * (1.0 - slip / s), hy - sy * (1.0 - slip / s), hz - sz * (1.0 - slip / s)
    else:
        ax, ay, az = hx, hy, hz
    ex, ey, ez = ax - f[1, 0, 0], ay - f[1, 0, 1], az - f[1, 0, 2]
    sim[Sim.DECK_ANCHOR_X] = R[1, 0, 0] * ex + R[1, 1, 0] * ey + R[1, 2, 0] * ez  # R^T (a - o)
    sim[Sim.DECK_ANCHOR_Y] = R[1, 0, 1] * ex + R[1, 1, 1] * ey + R[1, 2, 1] * ez
    sim[Sim.DECK_ANCHOR_Z] = R[1, 0, 2] * ex + R[1, 1, 2] * ey + R[1, 2, 2] * ez
    sim[Sim.DECK_STUCK] = 1.0


@njit(**KERNEL, inline="always")
def drive_step(model, data, y, h):
    """Drive values held over the coming step (eq. 31 and the hoist drive of section 2.3) into
    ``data.drv``, from the held commands ``data.inputs``.

    A drive at one of its limits (luffing end stops, hoist upper and lower limits) gets no demand
    beyond it: it decelerates within its acceleration limit (the hoist: brakes) and stays there,
    while a demand back away from the limit is followed as usual.  Returns True when the brake
    brings the drum to rest within this step.
    """
    par = model.par
    drv = data.drv
    ns = model.sde_stiffness.shape[0]
    nq = ns + N_TAIL
    for i in range(drv.shape[0]):
        drv[i] = 0.0
    has_crane = par[Par.I_PSI] >= 0.0
    luff_demand = data.inputs[I_LUFF_CMD]
    luff_stop = luff_limit(model, y)
    if luff_stop * luff_demand > 0.0:  # haul-in raises the boom: the stop blocks that way only
        luff_demand = 0.0
    elif luff_demand != 0.0 and has_crane:
        # the slow-down zone before an end stop: the demand falls in proportion to the angle left, to
        # LUFF_CREEP of itself, so the boom arrives slowly instead of overshooting (near vertical a
        # metre of luffing rope turns the boom far, and an overshooting boom can go over backwards)
        psi = y[int(par[Par.I_PSI])]
        left = par[Par.PSI_MAX] - psi if luff_demand > 0.0 else psi - par[Par.PSI_MIN]
        luff_demand *= min(1.0, max(LUFF_CREEP, left / LUFF_SLOWDOWN))
    hook_demand = data.inputs[I_HOIST_CMD]
    if hoist_limit(model, data, y) * hook_demand > 0.0:
        hook_demand = 0.0
    drv[Drive.ACC_SLEW] = _limited(y[nq + ns + Coord.SLEW], data.inputs[I_SLEW_CMD], par[Par.SLEW_SPEED],
                                   par[Par.SLEW_ACC], h)
    drv[Drive.ACC_LUFF] = _limited(y[nq + ns + Coord.LUFF], luff_demand, par[Par.LUFF_SPEED], par[Par.LUFF_ACC], h)
    n = par[Par.REEVING]
    r = par[Par.DRUM_RADIUS]
    w = y[nq + ns + Coord.DRUM]
    torque_mode = data.sim[Sim.HOIST_TORQUE_MODE] > 0.0
    # the holding brake: applied with zero demand once the drum has stopped (the torque drive: at once,
    # it stops the drum), released by a demand; kept in the data, so a second call at the same state
    # (outputs_into) finds the same
    if hook_demand != 0.0:
        data.sim[Sim.BRAKE_APPLIED] = 0.0
    elif w == 0.0 or torque_mode:
        data.sim[Sim.BRAKE_APPLIED] = 1.0
    if data.sim[Sim.BRAKE_APPLIED] > 0.0:
        return brake_step(model, data, w, h)
    if not torque_mode:  # kinematic hoist: the drum follows the hook demand
        # slowing down toward a limit so as to stop at it: v <= sqrt(2 a d) over the hook's room d
        acc = par[Par.HOOK_ACC]
        if hook_demand > 0.0:
            room = data.sim[Sim.HOOK_CLEARANCE] - par[Par.TWO_BLOCK]
            hook_demand = min(hook_demand, math.sqrt(2.0 * acc * max(room, 0.0)))
        elif hook_demand < 0.0 and has_crane:
            room = (par[Par.ROPE_MAX] - paid_out(model, data, y)) / n  # the hook moves 1/n of the rope
            hook_demand = max(hook_demand, -math.sqrt(2.0 * acc * max(room, 0.0)))
        drv[Drive.ACC_DRUM] = _limited(w, hook_demand * n / r, par[Par.HOOK_SPEED] * n / r, acc * n / r, h)
        # zero demand: the drive stops the drum exactly (w = 0 after the step), then the brake holds it
        return hook_demand == 0.0 and abs(w) <= acc * n / r * h
    demand = min(max(hook_demand, -par[Par.HOOK_SPEED]), par[Par.HOOK_SPEED])
    # motor characteristic toward the nominal drum speed w_n = n v / r
    wn = n * abs(demand) / r
    mn = par[Par.MOTOR_NOMINAL]
    ratio = par[Par.NO_LOAD_RATIO]
    sign = 1.0 if demand > 0.0 else -1.0
    drv[Drive.DRUM_DYNAMIC] = 1.0
    drv[Drive.MOTOR_ON] = 1.0
    drv[Drive.MOTOR_W0] = sign * ratio * wn
    drv[Drive.MOTOR_SLOPE] = mn / ((ratio - 1.0) * wn)
    top = par[Par.MAX_TORQUE_RATIO] * mn
    drv[Drive.MOTOR_HI] = top
    drv[Drive.MOTOR_LO] = 0.0 if sign > 0.0 else -top
    return False


@njit(**KERNEL, inline="always")
def state_status(model, y):
    """OK, or why the state ``y`` may not be committed (NOT_FINITE, BLOWN_UP)."""
    ns = model.sde_stiffness.shape[0]
    nq = ns + N_TAIL
    for i in range(y.shape[0]):
        if not math.isfinite(y[i]):
            return NOT_FINITE
    i_psi = int(model.par[Par.I_PSI])
    for c in range(ns):
        if c != i_psi and abs(y[c]) > MAX_SDE_ROTATION:
            return BLOWN_UP
    for k in range(3):
        if abs(y[ns + Coord.LOAD_X + k]) > MAX_LOAD_DISTANCE or abs(y[nq + ns + Coord.LOAD_X + k]) > MAX_LOAD_DISTANCE:
            return BLOWN_UP
    return OK


@njit(**KERNEL, inline="always")
def rk4_step(model, data, t, t_next, y, h, stage, tmp, out):
    """Classical RK4 with the drive values ``data.drv`` held; ``out`` = y(t + h).

    The four stages run in a loop so that the (inlined) evaluation of the
    equations of motion appears once in the compiled step.  The last stage is
    evaluated at ``t_next``, the next step's start as the caller counts it (t + h
    up to an ulp), so that stage and the next step's first share one time (the
    sea's motion is then computed once for both).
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
        ok &= evaluate(model, data, t_next if s == 3 else t + c * h, tmp, stage)
        wgt = h / 6.0 if (s == 0 or s == 3) else h / 3.0
        for i in range(n):
            out[i] += wgt * stage[i]
    return ok


@njit(**KERNEL, inline="always")
def _hook_clearance(data, y, ns):
    dx = data.pt_pos[Point.HEAD, 0] - y[ns + Coord.LOAD_X]
    dy = data.pt_pos[Point.HEAD, 1] - y[ns + Coord.LOAD_Y]
    dz = data.pt_pos[Point.HEAD, 2] - y[ns + Coord.LOAD_Z]
    return math.sqrt(dx * dx + dy * dy + dz * dz)


@njit(**KERNEL, inline="always")
def load_base_inputs(data, t_ref):
    """The held base inputs (signal order: position, rate, acceleration per dof) as ``input_motion``
    reads them (t_ref, all positions, all rates, all accelerations), extrapolated from ``t_ref``."""
    data.base_in[0] = t_ref
    for dof in range(6):
        for k in range(3):
            data.base_in[1 + 6 * k + dof] = data.inputs[N_COMMANDS + 3 * dof + k]


@njit(**KERNEL, inline="always")
def interval_steps(a, b, internal_step):
    """RK4 steps of an interval [a, b]: as few as keep each within ``internal_step``, all equal."""
    n = max(1, math.ceil((b - a) / internal_step * (1.0 - 1e-12)))
    return n, (b - a) / n


@njit(**KERNEL)
def rollout(model, data, grid, internal_step, change_row, change_inputs, rec):
    """Run the simulation ``data`` from its state ``data.y`` at ``grid[0]`` over the time grid.

    Row r is the interval [grid[r], grid[r + 1]], integrated in the fewest equal RK4 steps of at
    most ``internal_step`` (:func:`interval_steps`).  Before row r the inputs of every change k with
    ``change_row[k] == r`` (``change_inputs[k]``, every input, in the signal table's order) replace
    the held ones, and the base inputs are taken up with r's start as their reference time.  With
    ``rec.shape[0] > 1`` row ``r + 1`` of ``rec`` receives ``[grid[r + 1], outputs...]`` and, when
    ``rec`` is wider, the state.  No Python runs between the steps.

    Returns ``(status, rows_done, t_good)``: ``data.y`` holds the last good state, at ``t_good``
    (also ``data.sim[Sim.TIME]``).
    """
    n = data.y.shape[0]
    ns = model.sde_stiffness.shape[0]
    nq = ns + N_TAIL
    y = data.y
    stage = data.stage[0]
    tmp = data.stage[1]
    ynew = data.stage[2]
    k = 0
    for r in range(grid.shape[0] - 1):
        while k < change_row.shape[0] and change_row[k] <= r:
            for i in range(data.inputs.shape[0]):
                data.inputs[i] = change_inputs[k, i]
            k += 1
        a = grid[r]
        b = grid[r + 1]
        load_base_inputs(data, a)
        n_steps, h = interval_steps(a, b, internal_step)
        data.sim[Sim.SEA_HALF_STEP] = 0.5 * h  # the sea's phases advance by rotation within the row
        for step in range(n_steps):
            t = a + step * h
            stopping = drive_step(model, data, y, h)
            ok = rk4_step(model, data, t, a + (step + 1) * h, y, h, stage, tmp, ynew)
            if stopping:
                ynew[nq + ns + Coord.DRUM] = 0.0  # the brake holds the drum from here on
            status = state_status(model, ynew)
            if status == OK and not ok:
                status = SINGULAR
            if status != OK:
                data.sim[Sim.TIME] = a + step * h
                return status, r, a + step * h
            for i in range(n):
                y[i] = ynew[i]
            data.sim[Sim.LAST_STEP] = h
            # the upper hoist limit switch reads the geometry of the step's last stage (within one step of
            # the new state); kept in the data, it goes with the state so a restored run repeats exactly
            data.sim[Sim.HOOK_CLEARANCE] = _hook_clearance(data, y, ns)
            if data.sim[Sim.HOOK_CLEARANCE] <= model.par[Par.TWO_BLOCK]:
                data.sim[Sim.HOIST_TRIPPED] = 1.0
            elif data.sim[Sim.HOOK_CLEARANCE] > model.par[Par.TWO_BLOCK] + HOIST_RESET:
                data.sim[Sim.HOIST_TRIPPED] = 0.0
            if model.par[Par.HAS_CRANE] > 0.0:  # the brake's and the deck friction's switches, likewise
                data.sim[Sim.ROPE_TORQUE] = data.scal[Scal.ROPE_TORQUE]
                deck_anchor_update(model, data, y, ns, nq)
        if rec.shape[0] > 1:
            row = rec[r + 1]
            outputs_into(model, data, b, y, h, stage, row[1:])
            for i in range(1, 1 + N_OUT):
                if not math.isfinite(row[i]):
                    for j in range(row.shape[0]):
                        row[j] = math.nan  # the row is not part of the history
                    data.sim[Sim.TIME] = b
                    return OUTPUT_NOT_FINITE, r, b
            row[0] = b
            if rec.shape[1] > 1 + N_OUT:  # the state too (Simulator.run(record_state=True))
                for i in range(n):
                    row[1 + N_OUT + i] = y[i]
    data.sim[Sim.TIME] = grid[grid.shape[0] - 1]
    data.sim[Sim.SEA_HALF_STEP] = math.nan
    return OK, grid.shape[0] - 1, grid[grid.shape[0] - 1]


@njit(**KERNEL)
def outputs(model, data, t, out):
    """All outputs of the signal table at (t, data.y), in OUTPUT_NAMES order, with the drive values
    of a step as long as the last one taken."""
    outputs_into(model, data, t, data.y, data.sim[Sim.LAST_STEP], data.stage[0], out)


@njit(**KERNEL)
def outputs_into(model, data, t, y, h, ydot, out):
    """:func:`outputs` at the state ``y``, with the caller's scratch ``ydot`` (2 nq); leaves the
    drive values of a step of length ``h`` in ``data.drv``."""
    ns = model.sde_stiffness.shape[0]
    nq = ns + N_TAIL
    drive_step(model, data, y, h)
    evaluate(model, data, t, y, ydot)  # (the equivalent pedestal's law is taken at y in there)
    qdd = data.qdd
    par = model.par
    g = par[Par.GRAVITY]
    has_crane = par[Par.HAS_CRANE] > 0.0
    mL = data.sim[Sim.LOAD_MASS]
    reeving = par[Par.REEVING]
    hook_force = reeving * data.scal[Scal.HOIST_TENSION] if has_crane else 0.0
    out[O_HOIST_FORCE] = hook_force
    out[O_ETA] = hook_force / (mL * g)  # eq. (34)
    for k in range(3):
        out[O_LOAD_X + k] = y[ns + Coord.LOAD_X + k]
        out[O_LOAD_VX + k] = y[nq + ns + Coord.LOAD_X + k]
    out[O_LOAD_AZ] = qdd[ns + Coord.LOAD_Z]
    out[O_ON_DECK] = 1.0 if (has_crane and data.scal[Scal.DECK_FORCE] > 0.0) else 0.0  # the deck carries it
    out[O_LUFF_FORCE] = data.scal[Scal.LUFF_TENSION] if has_crane else 0.0
    out[O_SLEW] = y[ns + Coord.SLEW]
    i_psi = int(par[Par.I_PSI])
    out[O_BOOM_LUFF] = y[i_psi] if i_psi >= 0 else 0.0
    # the boom's angle above the horizontal of {0}: its root element's axis x (the boom's axis, eq. 23)
    # in {0}, so the base's roll and pitch and the deflections below the luffing pin count; an
    # inclinometer at the boom heel reads it (the chord to the head would add the boom's own sag)
    root = int(par[Par.BOOM_ROOT])
    if root >= 0:
        Rb = data.R
        out[O_BOOM] = math.atan2(Rb[root, 2, 0], math.sqrt(Rb[root, 0, 0] ** 2 + Rb[root, 1, 0] ** 2))
    else:
        out[O_BOOM] = 0.0
    out[O_DRUM] = y[ns + Coord.DRUM]
    out[O_DRUM_SPEED] = y[nq + ns + Coord.DRUM]
    out[O_ROPE_LEN] = paid_out(model, data, y)
    for k in range(3):
        out[O_HEAD_X + k] = data.pt_pos[Point.HEAD, k]
    # tilt of the pedestal's upper plane relative to the base
    top = int(par[Par.TOP_BODY])
    FR = data.frame_R
    R = data.R
    zx = FR[0, 0, 0] * R[top, 0, 2] + FR[0, 1, 0] * R[top, 1, 2] + FR[0, 2, 0] * R[top, 2, 2]
    zy = FR[0, 0, 1] * R[top, 0, 2] + FR[0, 1, 1] * R[top, 1, 2] + FR[0, 2, 1] * R[top, 2, 2]
    zz = FR[0, 0, 2] * R[top, 0, 2] + FR[0, 1, 2] * R[top, 1, 2] + FR[0, 2, 2] * R[top, 2, 2]
    out[O_TILT] = math.atan2(math.sqrt(zx * zx + zy * zy), zz)

    # wrench on the base about the pedestal foot and the total energy
    f = data.frames
    foot_x, foot_y, foot_z = f[0, 0, 0], f[0, 0, 1], f[0, 0, 2]
    fx = fy = fz = 0.0
    mx = my = mz = 0.0
    kinetic = 0.0
    potential = 0.0
    for b in range(model.body_parent.shape[0]):
        m = data.mass[b]
        cx, cy, cz, Iw00, Iw01, Iw02, Iw11, Iw12, Iw22 = body_mass_geometry(data, b)
        w0, w1, w2 = data.w[b, 0], data.w[b, 1], data.w[b, 2]
        al0, al1, al2 = data.al[b, 0], data.al[b, 1], data.al[b, 2]
        ux, uy, uz, acx, acy, acz = com_motion(data, b, cx, cy, cz)
        vx = data.v[b, 0] + ux
        vy = data.v[b, 1] + uy
        vz = data.v[b, 2] + uz
        for k in range(model.body_nchain[b]):  # add the q'' part of the accelerations
            c = model.body_chain[b, k]
            jx, jy, jz = data.Jw[b, 0, c], data.Jw[b, 1, c], data.Jw[b, 2, c]
            qc = qdd[c]
            al0 += jx * qc
            al1 += jy * qc
            al2 += jz * qc
            acx += (data.Jo[b, 0, c] + jy * cz - jz * cy) * qc
            acy += (data.Jo[b, 1, c] + jz * cx - jx * cz) * qc
            acz += (data.Jo[b, 2, c] + jx * cy - jy * cx) * qc
        Iwx = Iw00 * w0 + Iw01 * w1 + Iw02 * w2
        Iwy = Iw01 * w0 + Iw11 * w1 + Iw12 * w2
        Iwz = Iw02 * w0 + Iw12 * w1 + Iw22 * w2
        kinetic += 0.5 * m * (vx * vx + vy * vy + vz * vz) + 0.5 * (w0 * Iwx + w1 * Iwy + w2 * Iwz)
        px = data.pos[b, 0] + cx
        py = data.pos[b, 1] + cy
        pz = data.pos[b, 2] + cz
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
    first = 0
    if par[Par.EQUIVALENT] > 0.0:  # the equivalent pedestal's bending sde: V(phi), the integral of M dphi
        potential += data.scal[Scal.EQ_POTENTIAL]
        first = 2
    for c in range(first, ns):
        potential += 0.5 * data.stiffness[c] * y[c] * y[c]  # eq. (13)
    if has_crane:
        # the hoist rope pulls the boom head toward the hook with the hook force
        P = data.pt_pos
        ex = hook_force * data.scal[Scal.FALL_UX]
        ey = hook_force * data.scal[Scal.FALL_UY]
        ez = hook_force * data.scal[Scal.FALL_UZ]
        rx = P[Point.HEAD, 0] - foot_x
        ry = P[Point.HEAD, 1] - foot_y
        rz = P[Point.HEAD, 2] - foot_z
        fx += ex
        fy += ey
        fz += ez
        mx += ry * ez - rz * ey
        my += rz * ex - rx * ez
        mz += rx * ey - ry * ex
        v0, v1, v2 = y[nq + ns + Coord.LOAD_X], y[nq + ns + Coord.LOAD_Y], y[nq + ns + Coord.LOAD_Z]
        kinetic += 0.5 * mL * (v0 * v0 + v1 * v1 + v2 * v2)  # eq. (29)
        potential += mL * g * y[ns + Coord.LOAD_Z]  # eq. (30)
        e6 = data.scal[Scal.HOIST_ELONGATION]
        if e6 > 0.0:
            potential += 0.5 * data.scal[Scal.HOIST_STIFFNESS] * e6 * e6  # eq. (25)
        el = data.scal[Scal.LUFF_ELONGATION]
        if el > 0.0:
            potential += 0.5 * data.scal[Scal.LUFF_STIFFNESS] * el * el  # both legs, eq. (25)
        pen = data.scal[Scal.PENETRATION]
        if pen > 0.0:
            potential += 0.5 * par[Par.DECK_STIFFNESS] * pen * pen
            # the stick spring's elastic energy f^2 / 2k (capped at mu N while sliding)
            sfx, sfy, sfz = data.scal[Scal.DECK_STICK_X], data.scal[Scal.DECK_STICK_Y], data.scal[Scal.DECK_STICK_Z]
            potential += 0.5 * (sfx * sfx + sfy * sfy + sfz * sfz) / par[Par.DECK_STICK_STIFFNESS]
        # the hoist drum's spin s = theta' + w_b . e (dynamics.drum_spin): its kinetic energy 1/2 J s^2 and
        # its inertia torque -dH/dt = -J (s' e + s w_b x e) on the king frame, which pass to the base
        jd = par[Par.DRUM_INERTIA]
        b, e0, e1, e2 = drum_axis(model, data)
        w0, w1, w2 = data.w[b, 0], data.w[b, 1], data.w[b, 2]
        spin = y[nq + ns + Coord.DRUM] + w0 * e0 + w1 * e1 + w2 * e2
        spin_rate = qdd[ns + Coord.DRUM] + data.al[b, 0] * e0 + data.al[b, 1] * e1 + data.al[b, 2] * e2
        for k in range(model.body_nchain[b]):
            c = model.body_chain[b, k]
            spin_rate += (data.Jw[b, 0, c] * e0 + data.Jw[b, 1, c] * e1 + data.Jw[b, 2, c] * e2) * qdd[c]
        mx -= jd * (spin_rate * e0 + spin * (w1 * e2 - w2 * e1))
        my -= jd * (spin_rate * e1 + spin * (w2 * e0 - w0 * e2))
        mz -= jd * (spin_rate * e2 + spin * (w0 * e1 - w1 * e0))
        kinetic += 0.5 * jd * spin * spin
    out[O_FORCE_X] = fx
    out[O_FORCE_X + 1] = fy
    out[O_FORCE_X + 2] = fz
    out[O_TORQUE_X] = mx
    out[O_TORQUE_X + 1] = my
    out[O_TORQUE_X + 2] = mz
    # the same wrench in the base's own axes {A}: R_A^T times the {0} components (R_A = 0T's rotation,
    # kinematics.euler_frame), about the same point, the pedestal foot ({A}'s origin)
    for k in range(3):
        out[O_FORCE_LOCAL_X + k] = FR[0, 0, k] * fx + FR[0, 1, k] * fy + FR[0, 2, k] * fz
        out[O_TORQUE_LOCAL_X + k] = FR[0, 0, k] * mx + FR[0, 1, k] * my + FR[0, 2, k] * mz
    out[O_ENERGY] = kinetic + potential
    out[O_HEAVE] = f[0, 0, 2]  # the base frame's origin (the pedestal foot) and its velocity
    out[O_HEAVE_RATE] = f[0, 1, 2]
    out[O_LUFF_LIMIT] = luff_limit(model, y)
    out[O_HOIST_LIMIT] = hoist_limit(model, data, y)
