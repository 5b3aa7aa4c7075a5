"""A simulator's set-up as compiled kernels: the static state, the limit checks and the step choice.

The only set-up there is: ``Simulator`` (crane_model/api/simulate.py) calls :func:`setup_simulation`
and raises from its status through the one message table (crane_model/api/setup_messages.py), and
the native FMU (``native_entry``) runs the same kernel from object code with no Python and no numba
at run time, its messages generated from that table.  Written for numba without the NRT and without
LAPACK:

- Newton's method (paper, section 2.4) with a central-difference Jacobian and backtracking; the
  linear solve is Gaussian elimination with partial pivoting (what LAPACK's ``dgesv`` does, in another
  order of operations);
- the eigenvalues of the linearisation by balancing, reduction to Hessenberg form by stabilised
  elimination and the shifted (Francis double-shift) QR iteration: the textbook algorithms of
  EISPACK's ``balanc``/``elmhes``/``hqr``.  tests/crane_model/kernels/test_init_kernels.py holds both
  against independent routines (scipy's root finder on the same residual, numpy's ``eigvals``).

Every kernel answers a status (``INIT_OK`` or why not) and leaves the figures a message needs in
``info`` (``Info``); nothing raises.  Scratch comes from the caller (``work``, ``work_size``).
The parameters come in one index space, the signal table's (``Setup``): the FMU's P_* indices and
the order of ``signals.PARAMETERS``.
"""

from __future__ import annotations

import math
from enum import IntEnum

from numba import njit

from ..signals import BY_NAME, PARAMETER_NAMES
from .dynamics import evaluate
from .jit import KERNEL
from .layout import N_TAIL, Coord, Par, Point, Scal, Sim
from .stepping import deck_anchor_update, load_base_inputs

# The set-up's limits (crane_model.api.simulate imports those its own checks need)
STABILITY_MARGIN = 0.8  # internal_step = 0 picks this fraction of the stability limit
UNSTABLE_RATE = 1.0e-3  # 1/s: a static state whose linearisation grows faster than this is reported
# Stoppable by construction (issue 23, defect 2): a step that would need more RK4 steps than these is
# refused when it is set.  MAX_STEPS_PER_SECOND = 1e6 (internal_step >= 1 us) is 1000x the paper's 1 ms
# and far below any stable-step choice of the shipped models (~2 ms): a finer step buys no accuracy,
# only hours of wall time per simulated second (1e-12 s never ended).
MAX_STEPS_PER_SECOND = 1_000_000
MIN_INTERNAL_STEP = 1.0 / MAX_STEPS_PER_SECOND
MAX_ITERATIONS = 40  # the static Newton's iterations
TOLERANCE = 1e-11  # relative Newton step at convergence
RESIDUAL_TOLERANCE = 1e-6  # largest residual (accelerations, m and rad) accepted with a converged step
BACKTRACKS = 20  # halvings of a Newton step that would raise the residual

FOLLOW_DT = 1e-4  # s: the central difference of the followed point's velocity (_follow_motion)
JACOBIAN_STEP = 1e-7  # the relative step of the central-difference Jacobians (Newton and the linearisation)
QR_ITERATIONS = 60  # QR sweeps per eigenvalue before hqr gives up


class InitStatus(IntEnum):
    """Why a set-up failed; crane_model/api/setup_messages.py says it in words."""

    OK = 0
    BOOM_ANGLE = 1  # initial_boom_angle beyond the luffing end stops (info: PSI_MIN, PSI_MAX)
    HOOK_IN_DECK = 2  # hanging: the hook would hang in the deck (info: HEAD_ABOVE_DECK)
    NEWTON_SINGULAR = 3  # the statics: a singular Jacobian
    NEWTON_DIVERGED = 4  # the statics: no convergence in MAX_ITERATIONS (info: RESIDUAL)
    ROPE_TOO_LONG = 5  # the start needs more rope than the drum holds (info: PAID_OUT, ROPE_MAX)
    TWO_BLOCK = 6  # the hook starts within the two-block clearance (info: TWO_BLOCK)
    UNSTABLE = 7  # the static state's linearisation grows (info: GROWTH)
    EIGENVALUES = 8  # the QR iteration did not converge
    STEP_TOO_LARGE = 9  # internal_step beyond the stability limit (info: STABLE_STEP)
    STEP_TOO_SMALL = 10  # 0 < internal_step < MIN_INTERNAL_STEP (issue 23, defect 2)


class Info(IntEnum):
    """What the set-up leaves in ``info`` (float64, ``N_INFO``)."""

    INTERNAL_STEP = 0
    STABLE_STEP = 1
    ITERATIONS = 2
    RESIDUAL = 3
    HEAD_ABOVE_DECK = 4
    PAID_OUT = 5
    ROPE_MAX = 6
    TWO_BLOCK = 7
    GROWTH = 8
    PSI_MIN = 9
    PSI_MAX = 10
    DOUBLING = 11  # s: the time an unstable static state takes to double (log 2 / GROWTH)


N_INFO = len(Info)


# The simulation parameters the set-up reads (float64 vector ``setup``), in the signal table's order:
# a number as it is, a string of choices as the index of its value among them, a free-form string
# (the model's own: discretization, spec_file) as 0 (``api.simulate.setup_vector``); the start time
# after them.
Setup = IntEnum("Setup", {**{name.upper(): i for i, name in enumerate(PARAMETER_NAMES)},
                          "START_TIME": len(PARAMETER_NAMES)})
N_SETUP = len(Setup)
HANGING = BY_NAME["load_start"].choices.index("hanging")
TORQUE_DRIVE = BY_NAME["hoist_drive"].choices.index("torque")


def work_size(nq: int, ns: int) -> int:
    """Length of the float64 scratch ``work`` of :func:`setup_simulation` for a model of nq, ns (its
    ``mat`` is 2 nq x 2 nq, which holds Newton's (ns + 5) x (ns + 5) Jacobian too)."""
    n = 2 * nq
    m = ns + 5
    return n + max(6 * m + 18, 6 * n)


@njit(**KERNEL, inline="always")
def _rate(model, data, t, y, ydot):
    """y' at (t, y) with the drives at rest (drum held): the balance the statics solve and the
    linearisation differentiates."""
    for i in range(data.drv.shape[0]):
        data.drv[i] = 0.0
    evaluate(model, data, t, y, ydot)


@njit(**KERNEL, inline="always")
def _followed_velocity(model, data, t, y, ydot, hanging, il, out):
    """The velocity at t of the point the load moves with at rest: the boom head's (hanging) or the
    deck point's under the load."""
    _rate(model, data, t, y, ydot)
    if hanging:
        for k in range(3):
            out[k] = data.pt_vel[Point.HEAD, k]
        return
    f = data.frames
    rx = y[il] - f[1, 0, 0]
    ry = y[il + 1] - f[1, 0, 1]
    rz = y[il + 2] - f[1, 0, 2]
    w0, w1, w2 = f[1, 2, 0], f[1, 2, 1], f[1, 2, 2]
    out[0] = f[1, 1, 0] + (w1 * rz - w2 * ry)
    out[1] = f[1, 1, 1] + (w2 * rx - w0 * rz)
    out[2] = f[1, 1, 2] + (w0 * ry - w1 * rx)


@njit(**KERNEL, inline="always")
def _follow_motion(model, data, t, y, ydot, hanging, il, vel, acc, tmp):
    """Velocity and acceleration (central difference) of the point the load moves with at rest."""
    _followed_velocity(model, data, t, y, ydot, hanging, il, vel)
    _followed_velocity(model, data, t + FOLLOW_DT, y, ydot, hanging, il, acc)
    _followed_velocity(model, data, t - FOLLOW_DT, y, ydot, hanging, il, tmp)
    for k in range(3):
        acc[k] = (acc[k] - tmp[k]) / (2 * FOLLOW_DT)


@njit(**KERNEL, inline="always")
def _unpack(data, x, y, ns, il):
    for i in range(ns):
        y[i] = x[i]
    for k in range(3):
        y[il + k] = x[ns + k]
    data.sim[Sim.HOIST_L0] = x[ns + 3]
    data.sim[Sim.LUFF_L0] = x[ns + 4]


@njit(**KERNEL)
def static_residual(model, data, t0, x, r, y, ydot, small, hanging, psi0, rope_slack, hanging_length):
    """The static balance's residual at ``x`` into ``r``; ``y`` is the state it unpacks into, ``ydot``
    (2 nq) and ``small`` (9) scratch.  For the crane ``x`` (ns + 5) holds the structure's coordinates,
    the load's position and the two ropes' rest lengths; for a component alone (no ropes, no load)
    its ns coordinates, which its own balance sets."""
    ns = model.sde_stiffness.shape[0]
    nq = ns + N_TAIL
    if model.par[Par.HAS_CRANE] == 0.0:
        for i in range(ns):
            y[i] = x[i]
        _rate(model, data, t0, y, ydot)
        for i in range(ns):
            r[i] = ydot[nq + i]
        return
    il = ns + Coord.LOAD_X
    ip = int(model.par[Par.I_PSI])
    _unpack(data, x, y, ns, il)
    vel = small[0:3]
    acc = small[3:6]
    _follow_motion(model, data, t0, y, ydot, hanging, il, vel, acc, small[6:9])
    for k in range(3):
        y[nq + il + k] = vel[k]
    _rate(model, data, t0, y, ydot)
    for i in range(ns):
        r[i] = ydot[nq + i]
    r[ip] = y[ip] - psi0  # replaces psi's balance: the luffing rope length balances it
    head = data.pt_pos[Point.HEAD]
    if hanging:
        for k in range(3):
            r[ns + k] = ydot[nq + il + k] - acc[k]
        dx = y[il] - head[0]
        dy = y[il + 1] - head[1]
        dz = y[il + 2] - head[2]
        r[ns + 3] = math.sqrt(dx * dx + dy * dy + dz * dz) - hanging_length
    else:
        r[ns] = y[il] - head[0]
        r[ns + 1] = y[il + 1] - head[1]
        r[ns + 2] = ydot[nq + il + 2] - acc[2]
        r[ns + 3] = data.scal[Scal.HOIST_ELONGATION] + rope_slack
    r[ns + 4] = ydot[nq + ip]


@njit(**KERNEL, inline="always")
def _norm(v):
    s = 0.0
    for i in range(v.shape[0]):
        s += v[i] * v[i]
    return math.sqrt(s)


@njit(**KERNEL, inline="always")
def _largest(v):
    s = 0.0
    for i in range(v.shape[0]):
        a = abs(v[i])
        if a > s or a != a:
            s = a
    return s


@njit(**KERNEL)
def solve_in_place(a, b):
    """Solve a x = b by Gaussian elimination with partial pivoting (a and b overwritten, b becomes
    x); False when a pivot is exactly zero (LAPACK's dgesv: singular)."""
    n = b.shape[0]
    for k in range(n):
        p = k
        big = abs(a[k, k])
        for i in range(k + 1, n):
            if abs(a[i, k]) > big:
                big = abs(a[i, k])
                p = i
        if big == 0.0 or big != big:
            return False
        if p != k:
            for j in range(n):
                a[k, j], a[p, j] = a[p, j], a[k, j]
            b[k], b[p] = b[p], b[k]
        for i in range(k + 1, n):
            f = a[i, k] / a[k, k]
            if f != 0.0:
                for j in range(k + 1, n):
                    a[i, j] -= f * a[k, j]
                b[i] -= f * b[k]
    for i in range(n - 1, -1, -1):
        s = b[i]
        for j in range(i + 1, n):
            s -= a[i, j] * b[j]
        b[i] = s / a[i, i]
    return True


@njit(**KERNEL)
def static_newton(model, data, t0, x, y, ydot, hanging, psi0, rope_slack, hanging_length, mat, work, info):
    """Newton's method with backtracking on static_residual from ``x`` (ns + 5, or ns for a component
    alone; overwritten with the solution); ``mat`` at least m x m and ``work`` (5 m + 9) scratch."""
    m = x.shape[0]
    jac = mat[:m, :m]
    o = 0
    r = work[o : o + m]
    dx = work[o + m : o + 2 * m]
    xt = work[o + 2 * m : o + 3 * m]
    rt = work[o + 3 * m : o + 4 * m]
    fm = work[o + 4 * m : o + 5 * m]
    small = work[o + 5 * m : o + 5 * m + 9]
    static_residual(model, data, t0, x, r, y, ydot, small, hanging, psi0, rope_slack, hanging_length)
    for iteration in range(1, MAX_ITERATIONS + 1):
        info[Info.ITERATIONS] = iteration
        # the central-difference Jacobian: column j from x + step and x - step
        for j in range(m):
            step = JACOBIAN_STEP * max(1.0, abs(x[j]))
            for i in range(m):
                xt[i] = x[i]
            xt[j] += step
            static_residual(model, data, t0, xt, rt, y, ydot, small, hanging, psi0, rope_slack, hanging_length)
            for i in range(m):
                xt[i] = x[i]
            xt[j] -= step
            static_residual(model, data, t0, xt, fm, y, ydot, small, hanging, psi0, rope_slack, hanging_length)
            for i in range(m):
                jac[i, j] = (rt[i] - fm[i]) / (2 * step)
        for i in range(m):
            dx[i] = -r[i]
        if not solve_in_place(jac, dx):
            info[Info.RESIDUAL] = _largest(r)
            return InitStatus.NEWTON_SINGULAR
        scale = 1.0
        norm0 = _norm(r)
        for _ in range(BACKTRACKS):  # backtracking keeps Newton from overshooting past a slack rope
            for i in range(m):
                xt[i] = x[i] + scale * dx[i]
            static_residual(model, data, t0, xt, rt, y, ydot, small, hanging, psi0, rope_slack, hanging_length)
            finite = True
            for i in range(m):
                finite &= math.isfinite(rt[i])
            if finite and _norm(rt) <= max(norm0, 1e-300) * (1 - 1e-4 * scale):
                break
            scale *= 0.5
        for i in range(m):
            x[i] = x[i] + scale * dx[i]
        static_residual(model, data, t0, x, r, y, ydot, small, hanging, psi0, rope_slack, hanging_length)
        largest = _largest(r)
        info[Info.RESIDUAL] = largest
        relative = 0.0
        for i in range(m):
            relative = max(relative, abs(scale * dx[i]) / max(1.0, abs(x[i])))
        if relative < TOLERANCE and largest < RESIDUAL_TOLERANCE:
            return InitStatus.OK
        if largest < 1e-12:
            return InitStatus.OK
    return InitStatus.NEWTON_DIVERGED


@njit(**KERNEL)
def static_state(model, data, t0, setup, y, ydot, mat, work, info):
    """The static initial state at t0 (paper, section 2.4) into ``y`` (2 nq).  For the crane the flexible
    coordinates, psi and the load are put in equilibrium for the given drive positions: the luffing
    rope's rest length is chosen so that psi is the requested boom angle; for a hanging load the hoist
    rope's so that the hook hangs ``hanging_rope_length`` below the boom head; for a load on the deck
    the hoist rope is slack by ``rope_slack`` and the load rests on the deck as it is at t0, pressed
    into the contact spring by its weight; the deck is placed under the boom head of the undeformed
    crane and the rope rest lengths are left in ``data.sim``.  With a moving base the state is the
    quasi-static one at t0: the structure at rest relative to the base, the load moving with the boom
    head (hanging) or with the deck (on deck).  A component alone (no ropes, no load) is put in its
    own balance."""
    ns = model.sde_stiffness.shape[0]
    nq = ns + N_TAIL
    il = ns + Coord.LOAD_X
    ip = int(model.par[Par.I_PSI])
    i_slew = ns + Coord.SLEW
    par = model.par
    psi0 = setup[Setup.INITIAL_BOOM_ANGLE]
    slew0 = setup[Setup.INITIAL_SLEW_ANGLE]
    hanging = setup[Setup.LOAD_START] == HANGING
    rope_slack = setup[Setup.ROPE_SLACK]
    hanging_length = setup[Setup.HANGING_ROPE_LENGTH]
    load_base_inputs(data, t0)
    if par[Par.HAS_CRANE] == 0.0:  # a component alone, from its undeformed state
        for i in range(y.shape[0]):
            y[i] = 0.0
        y[i_slew] = slew0
        x = work[:ns]
        for i in range(ns):
            x[i] = 0.0
        status = static_newton(model, data, t0, x, y, ydot, hanging, psi0, rope_slack, hanging_length, mat,
                               work[ns:], info)
        for i in range(ns):
            y[i] = x[i]
        return status
    # the deck under the boom head of the undeformed crane
    for i in range(y.shape[0]):
        y[i] = 0.0
    y[ip] = psi0
    y[i_slew] = slew0
    _rate(model, data, t0, y, ydot)
    data.sim[Sim.DECK_X] = data.pt_pos[Point.HEAD, 0]
    data.sim[Sim.DECK_Y] = data.pt_pos[Point.HEAD, 1]
    # the initial guess from the rigid crane's geometry, the ropes' stretch from the load
    for i in range(y.shape[0]):
        y[i] = 0.0
    y[i_slew] = slew0
    y[ip] = psi0
    _rate(model, data, t0, y, ydot)
    hx, hy, hz = data.pt_pos[Point.HEAD, 0], data.pt_pos[Point.HEAD, 1], data.pt_pos[Point.HEAD, 2]
    g = par[Par.GRAVITY]
    mL = data.sim[Sim.LOAD_MASS]
    n = par[Par.REEVING]
    ef = par[Par.HOIST_EF]
    # the deck point under the head, pressed in by the load's weight: placed anywhere off the deck the
    # load would feel no contact, and the Jacobian of its vertical balance would be zero
    compression = mL * g / par[Par.DECK_STIFFNESS]
    o = data.frames[1, 0]
    nx, ny, nz = data.frame_R[1, 0, 2], data.frame_R[1, 1, 2], data.frame_R[1, 2, 2]
    dz = o[2] - (nx * (hx - o[0]) + ny * (hy - o[1])) / nz
    deck_x, deck_y, deck_z = hx - compression * nx, hy - compression * ny, dz - compression * nz
    info[Info.HEAD_ABOVE_DECK] = hz - deck_z
    if hanging and hz - hanging_length <= deck_z:
        return InitStatus.HOOK_IN_DECK
    if hanging:
        y[il], y[il + 1], y[il + 2] = hx - 0.0, hy - 0.0, hz - hanging_length
    else:
        y[il], y[il + 1], y[il + 2] = deck_x, deck_y, deck_z
    data.sim[Sim.HOIST_L0] = 1e9  # slack while the geometry is found
    data.sim[Sim.LUFF_L0] = 1e9
    _rate(model, data, t0, y, ydot)
    luff_geometric = data.scal[Scal.LUFF_ELONGATION] + 1e9
    hoist_geometric = data.scal[Scal.HOIST_ELONGATION] + 1e9
    # both legs of the luffing rope (drum -> apex, falls x apex -> head), stretched by a 1 MN guess
    luff_stiffness = par[Par.LUFF_EF] / luff_geometric if par[Par.LUFF_ELASTIC] > 0 else par[Par.LUFF_STIFFNESS]
    data.sim[Sim.LUFF_L0] = luff_geometric - 1e6 / luff_stiffness
    if hanging:
        data.sim[Sim.HOIST_L0] = hoist_geometric / (1 + mL * g / n / ef)
    else:
        data.sim[Sim.HOIST_L0] = hoist_geometric + rope_slack
    m = ns + 5
    x = work[:m]
    for i in range(ns):
        x[i] = y[i]
    for k in range(3):
        x[ns + k] = y[il + k]
    x[ns + 3] = data.sim[Sim.HOIST_L0]
    x[ns + 4] = data.sim[Sim.LUFF_L0]
    status = static_newton(model, data, t0, x, y, ydot, hanging, psi0, rope_slack, hanging_length, mat, work[m:],
                           info)
    if status != InitStatus.OK:
        return status
    _unpack(data, x, y, ns, il)
    small = work[m : m + 9]
    _follow_motion(model, data, t0, y, ydot, hanging, il, small[0:3], small[3:6], small[6:9])
    for k in range(3):
        y[nq + il + k] = small[k]
    return InitStatus.OK


@njit(**KERNEL)
def check_hoist_limits(model, data, t, y, ydot, info):
    """The start within the hoist's limits; the limit switch, the brake and the deck friction take
    their first readings."""
    ns = model.sde_stiffness.shape[0]
    nq = ns + N_TAIL
    il = ns + Coord.LOAD_X
    _rate(model, data, t, y, ydot)
    dx = data.pt_pos[Point.HEAD, 0] - y[il]
    dy = data.pt_pos[Point.HEAD, 1] - y[il + 1]
    dz = data.pt_pos[Point.HEAD, 2] - y[il + 2]
    clearance = math.sqrt(dx * dx + dy * dy + dz * dz)
    info[Info.PAID_OUT] = data.sim[Sim.HOIST_L0]
    info[Info.ROPE_MAX] = model.par[Par.ROPE_MAX]
    info[Info.TWO_BLOCK] = model.par[Par.TWO_BLOCK]
    if data.sim[Sim.HOIST_L0] > model.par[Par.ROPE_MAX]:
        return InitStatus.ROPE_TOO_LONG
    if clearance <= model.par[Par.TWO_BLOCK]:
        return InitStatus.TWO_BLOCK
    data.sim[Sim.HOOK_CLEARANCE] = clearance
    data.sim[Sim.ROPE_TORQUE] = data.scal[Scal.ROPE_TORQUE]
    deck_anchor_update(model, data, y, ns, nq)
    return InitStatus.OK


@njit(**KERNEL)
def linearization(model, data, t, y, jac, xp, fp, fm, eps):
    """d(y')/dy at (t, y) by central differences (a step of ``eps * max(1, |y_j|)`` per column), drives
    held: ``Simulator.linearize`` and the stability limit."""
    n = y.shape[0]
    for j in range(n):
        step = eps * max(1.0, abs(y[j]))
        for i in range(n):
            xp[i] = y[i]
        xp[j] += step
        _rate(model, data, t, xp, fp)
        for i in range(n):
            xp[i] = y[i]
        xp[j] -= step
        _rate(model, data, t, xp, fm)
        for i in range(n):
            jac[i, j] = (fp[i] - fm[i]) / (2 * step)


@njit(**KERNEL)
def balance(a, scale):
    """Scale rows and columns of ``a`` by powers of 2 so that each row and its column have similar
    norms (EISPACK balanc, without permutations): the eigenvalues are kept, their rounding errors
    shrink with the balanced norm."""
    n = a.shape[0]
    radix = 2.0
    sqrdx = radix * radix
    for i in range(n):
        scale[i] = 1.0
    done = False
    while not done:
        done = True
        for i in range(n):
            r = 0.0
            c = 0.0
            for j in range(n):
                if j != i:
                    c += abs(a[j, i])
                    r += abs(a[i, j])
            if c != 0.0 and r != 0.0:
                g = r / radix
                f = 1.0
                s = c + r
                while c < g:
                    f *= radix
                    c *= sqrdx
                g = r * radix
                while c > g:
                    f /= radix
                    c /= sqrdx
                if (c + r) / f < 0.95 * s:
                    done = False
                    g = 1.0 / f
                    scale[i] *= f
                    for j in range(n):
                        a[i, j] *= g
                    for j in range(n):
                        a[j, i] *= f


@njit(**KERNEL)
def hessenberg(a):
    """Reduce ``a`` to upper Hessenberg form by elimination with partial pivoting (EISPACK elmhes);
    the similarity keeps the eigenvalues.  The part below the subdiagonal is left as multipliers."""
    n = a.shape[0]
    for m in range(1, n - 1):
        x = 0.0
        i = m
        for j in range(m, n):
            if abs(a[j, m - 1]) > abs(x):
                x = a[j, m - 1]
                i = j
        if i != m:
            for j in range(m - 1, n):
                a[i, j], a[m, j] = a[m, j], a[i, j]
            for j in range(n):
                a[j, i], a[j, m] = a[j, m], a[j, i]
        if x != 0.0:
            for i2 in range(m + 1, n):
                y = a[i2, m - 1]
                if y != 0.0:
                    y /= x
                    a[i2, m - 1] = y
                    for j in range(m, n):
                        a[i2, j] -= y * a[m, j]
                    for j in range(n):
                        a[j, m] += y * a[j, i2]


@njit(**KERNEL)
def hessenberg_eigenvalues(a, wr, wi):
    """All eigenvalues (wr + i wi) of the upper Hessenberg ``a`` (destroyed) by the Francis
    double-shift QR iteration with exceptional shifts (EISPACK hqr); False if an eigenvalue takes
    more than QR_ITERATIONS sweeps."""
    n = a.shape[0]
    anorm = 0.0
    for i in range(n):
        for j in range(max(i - 1, 0), n):
            anorm += abs(a[i, j])
    nn = n - 1
    t = 0.0
    p = q = r = 0.0
    while nn >= 0:
        its = 0
        while True:
            # look for a single small subdiagonal element
            l_ = nn
            while l_ >= 1:
                s = abs(a[l_ - 1, l_ - 1]) + abs(a[l_, l_])
                if s == 0.0:
                    s = anorm
                if abs(a[l_, l_ - 1]) + s == s:
                    a[l_, l_ - 1] = 0.0
                    break
                l_ -= 1
            x = a[nn, nn]
            if l_ == nn:  # one root found
                wr[nn] = x + t
                wi[nn] = 0.0
                nn -= 1
                break
            y = a[nn - 1, nn - 1]
            w = a[nn, nn - 1] * a[nn - 1, nn]
            if l_ == nn - 1:  # two roots found
                p = 0.5 * (y - x)
                q = p * p + w
                z = math.sqrt(abs(q))
                x += t
                if q >= 0.0:
                    z = p + (abs(z) if p >= 0.0 else -abs(z))
                    wr[nn - 1] = wr[nn] = x + z
                    if z != 0.0:
                        wr[nn] = x - w / z
                    wi[nn - 1] = wi[nn] = 0.0
                else:
                    wr[nn - 1] = wr[nn] = x + p
                    wi[nn - 1] = -z
                    wi[nn] = z
                nn -= 2
                break
            if its == QR_ITERATIONS:
                return False
            if its == 10 or its == 20:  # exceptional shift
                t += x
                for i in range(nn + 1):
                    a[i, i] -= x
                s = abs(a[nn, nn - 1]) + abs(a[nn - 1, nn - 2])
                x = y = 0.75 * s
                w = -0.4375 * s * s
            its += 1
            # form the shift and look for two consecutive small subdiagonal elements
            m = nn - 2
            while m >= l_:
                z = a[m, m]
                r = x - z
                s = y - z
                p = (r * s - w) / a[m + 1, m] + a[m, m + 1]
                q = a[m + 1, m + 1] - z - r - s
                r = a[m + 2, m + 1]
                s = abs(p) + abs(q) + abs(r)
                p /= s
                q /= s
                r /= s
                if m == l_:
                    break
                u = abs(a[m, m - 1]) * (abs(q) + abs(r))
                v = abs(p) * (abs(a[m - 1, m - 1]) + abs(z) + abs(a[m + 1, m + 1]))
                if u + v == v:
                    break
                m -= 1
            for i in range(m + 2, nn + 1):
                a[i, i - 2] = 0.0
                if i != m + 2:
                    a[i, i - 3] = 0.0
            # the double QR step on rows l_..nn and columns m..nn
            k = m
            while k <= nn - 1:
                if k != m:
                    p = a[k, k - 1]
                    q = a[k + 1, k - 1]
                    r = 0.0
                    if k != nn - 1:
                        r = a[k + 2, k - 1]
                    x = abs(p) + abs(q) + abs(r)
                    if x != 0.0:
                        p /= x
                        q /= x
                        r /= x
                s = math.sqrt(p * p + q * q + r * r)
                if p < 0.0:
                    s = -s
                if s != 0.0:
                    if k == m:
                        if l_ != m:
                            a[k, k - 1] = -a[k, k - 1]
                    else:
                        a[k, k - 1] = -s * x
                    p += s
                    x = p / s
                    y = q / s
                    z = r / s
                    q /= p
                    r /= p
                    for j in range(k, nn + 1):  # row modification
                        p = a[k, j] + q * a[k + 1, j]
                        if k != nn - 1:
                            p += r * a[k + 2, j]
                            a[k + 2, j] -= p * z
                        a[k + 1, j] -= p * y
                        a[k, j] -= p * x
                    mmin = nn if nn < k + 3 else k + 3
                    for i in range(l_, mmin + 1):  # column modification
                        p = x * a[i, k] + y * a[i, k + 1]
                        if k != nn - 1:
                            p += z * a[i, k + 2]
                            a[i, k + 2] -= p * r
                        a[i, k + 1] -= p * q
                        a[i, k] -= p
                k += 1
    return True


@njit(**KERNEL, inline="always")
def _rk4_amplification(zr, zi):
    """|R(z)| of classical RK4, R(z) = 1 + z + z^2/2 + z^3/6 + z^4/24.  The modulus by sqrt, not abs() (libm's
    hypot, whose current symbol version would tie the native FMU to glibc 2.35 and later)."""
    z = complex(zr, zi)
    z2 = z * z
    w = 1 + z + z2 / 2 + z2 * z / 6 + z2 * z2 / 24
    return math.sqrt(w.real * w.real + w.imag * w.imag)


@njit(**KERNEL)
def rk4_stability_limit(wr, wi, ignore_below):
    """The largest step h for which every eigenvalue wr + i wi has h lambda in RK4's stability region.
    Eigenvalues with |lambda| below ``ignore_below`` (rigid-body drift) or with a positive real part (a
    physical instability no step size cures) are skipped; inf when nothing limits the step."""
    limit = math.inf
    for e in range(wr.shape[0]):
        re, im = wr[e], wi[e]
        size = math.sqrt(re * re + im * im)  # eigenvalues far from overflow; no hypot (see above)
        if size < ignore_below or re > 1e-9 * size:
            continue
        lo, hi = 0.0, 3.0 / size  # RK4's region lies within |z| < 2.8
        if _rk4_amplification(hi * re, hi * im) <= 1.0:
            limit = min(limit, hi)
            continue
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            if _rk4_amplification(mid * re, mid * im) <= 1.0:
                lo = mid
            else:
                hi = mid
        limit = min(limit, lo)
    return limit


@njit(**KERNEL)
def stability_limit(model, data, t, y, jac, work, info):
    """The largest stable RK4 step at the static state (info STABLE_STEP); UNSTABLE when the
    linearisation grows faster than UNSTABLE_RATE (info GROWTH, DOUBLING).  ``jac`` (2 nq x
    2 nq) and ``work`` (12 nq) scratch."""
    n = y.shape[0]
    o = 0
    xp = work[o : o + n]
    fp = work[o + n : o + 2 * n]
    fm = work[o + 2 * n : o + 3 * n]
    wr = work[o + 3 * n : o + 4 * n]
    wi = work[o + 4 * n : o + 5 * n]
    scale = work[o + 5 * n : o + 6 * n]
    linearization(model, data, t, y, jac, xp, fp, fm, JACOBIAN_STEP)
    balance(jac, scale)
    hessenberg(jac)
    if not hessenberg_eigenvalues(jac, wr, wi):
        return InitStatus.EIGENVALUES
    growth = -math.inf
    for e in range(n):
        growth = max(growth, wr[e])
    info[Info.GROWTH] = growth
    if growth > UNSTABLE_RATE:
        info[Info.DOUBLING] = math.log(2.0) / growth
        return InitStatus.UNSTABLE
    info[Info.STABLE_STEP] = rk4_stability_limit(wr, wi, 1e-6)
    return InitStatus.OK


@njit(**KERNEL)
def choose_step(requested, stable):
    """The RK4 step for a requested ``internal_step``: itself when stable, for 0 (the simulator's
    choice) STABILITY_MARGIN of the ``stable`` limit and at most 10 ms; -1 when beyond the limit."""
    if requested == 0.0:
        return STABILITY_MARGIN * min(stable, 0.01 / STABILITY_MARGIN)
    if requested > stable:
        return -1.0
    return requested


# nogil: the caller may run it in a thread of its own and stay able to take a signal meanwhile (the set-up of
# K40W40J40 takes about 10 s; api/simulate.py _without_the_gil)
@njit(**KERNEL, nogil=True)
def setup_simulation(model, data, setup, mat, work, info):
    """A simulator's whole set-up (``Simulator.__init__`` after the parameter checks) on ``data`` made
    by ``dynamics.make_data`` with its inputs held, scratch ``mat`` (2 nq x 2 nq) and ``work``
    (``work_size``): modes, static state at the start time into
    ``data.y``, the hoist limits, the stability limit and the internal step (info INTERNAL_STEP,
    also ``data.sim[Sim.LAST_STEP]``).  Returns an InitStatus."""
    ns = model.sde_stiffness.shape[0]
    nq = ns + N_TAIL
    n = 2 * nq
    t0 = setup[Setup.START_TIME]
    requested = setup[Setup.INTERNAL_STEP]
    if 0.0 < requested < MIN_INTERNAL_STEP:  # refused before any work (issue 23, defect 2)
        return InitStatus.STEP_TOO_SMALL
    has_crane = model.par[Par.HAS_CRANE] > 0.0
    info[Info.PSI_MIN] = model.par[Par.PSI_MIN]
    info[Info.PSI_MAX] = model.par[Par.PSI_MAX]
    if has_crane and not model.par[Par.PSI_MIN] <= setup[Setup.INITIAL_BOOM_ANGLE] <= model.par[Par.PSI_MAX]:
        return InitStatus.BOOM_ANGLE
    data.sim[Sim.LOAD_MASS] = setup[Setup.LOAD_MASS]
    data.sim[Sim.BASE_MODE] = setup[Setup.BASE_MOTION]
    data.sim[Sim.HOIST_TORQUE_MODE] = 1.0 if setup[Setup.HOIST_DRIVE] == TORQUE_DRIVE else 0.0
    data.sim[Sim.TIME] = t0
    y = data.y
    ydot = work[:n]
    rest = work[n:]
    status = static_state(model, data, t0, setup, y, ydot, mat, rest, info)
    if status != InitStatus.OK:
        return status
    if has_crane:
        status = check_hoist_limits(model, data, t0, y, ydot, info)
        if status != InitStatus.OK:
            return status
    status = stability_limit(model, data, t0, y, mat, rest, info)
    if status != InitStatus.OK:
        return status
    _rate(model, data, t0, y, ydot)  # the scratch at the state itself, not a perturbed one
    step = choose_step(requested, info[Info.STABLE_STEP])
    if step < 0.0:
        return InitStatus.STEP_TOO_LARGE
    info[Info.INTERNAL_STEP] = step
    data.sim[Sim.LAST_STEP] = step
    return InitStatus.OK
