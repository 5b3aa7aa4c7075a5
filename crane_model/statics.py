"""Static initial state by Newton's method (paper, section 2.4).

The flexible coordinates, psi and the load are put in equilibrium for the
given drive positions.  The luffing rope's unstretched length is chosen so
that psi equals the requested boom angle; for a hanging load the hoist rope's
length so that the hook hangs ``hanging_rope_length`` below the boom head; for
a load on the deck the hoist rope is slack by ``rope_slack`` and the load
rests on the deck where the deck is at t0 (its prescribed heave, roll and
pitch evaluated there), pressed into the contact spring by its weight.

With a moving base the state is the quasi-static one at t0: the structure at
rest relative to the base (q' = q'' = 0 for its coordinates), the load moving
with the boom head (hanging) or with the deck (on deck).
"""

from __future__ import annotations

import numpy as np

from . import dynamics as D
from . import model as M
from .errors import InputError, StaticsError
from .model import POINT_HEAD, CraneModel
from .stepping import N_DRV


def _derivative(model: CraneModel, W, run, t: float, y: np.ndarray) -> np.ndarray:
    ydot = np.empty_like(y)
    drv = np.zeros(N_DRV)  # drives at rest, drum held
    D.update_equivalent_pedestal(model.kernel, W, y)  # the Table 1 law is part of the balance
    D.evaluate(model.kernel, W, run, t, y, drv, ydot)
    return ydot


def _on_deck_under(W, head: np.ndarray, compression: float) -> np.ndarray:
    """The point of the deck plane as it is now (after an evaluation at t0) straight under the boom
    head, pressed ``compression`` into it: the load's start guess.  Placed anywhere off the deck the
    load would feel no contact, and the Jacobian of its vertical balance would be zero."""
    origin = W.frames[1, 0]
    normal = W.frame_R[1, :, 2]
    x, y = head[0], head[1]
    z = origin[2] - (normal[0] * (x - origin[0]) + normal[1] * (y - origin[1])) / normal[2]
    return np.array([x, y, z]) - compression * normal


def _follow_motion(model, W, run, t, y, hanging):
    """Velocity and acceleration of the point the load moves with at rest."""
    def velocity(time):
        _derivative(model, W, run, time, y)
        if hanging:
            return W.pt_vel[POINT_HEAD].copy()
        # the deck point under the load
        p, v, w = W.frames[1, 0], W.frames[1, 1], W.frames[1, 2]
        rx, ry, rz = y[model.i_load : model.i_load + 3] - p
        return v + np.array([w[1] * rz - w[2] * ry, w[2] * rx - w[0] * rz, w[0] * ry - w[1] * rx])  # v + w x r

    dt = 1e-4
    v0 = velocity(t)
    acc = (velocity(t + dt) - velocity(t - dt)) / (2 * dt)
    return v0, acc


def static_state(model: CraneModel, W, run, t0: float, *, load_start: str, psi0: float,
                 rope_slack: float, hanging_length: float, slew0: float,
                 tol: float = 1e-11, max_iter: int = 40) -> np.ndarray:
    """Newton's method for the initial state; returns y0 and sets the rope
    lengths in ``run.sim``.  Raises StaticsError if it does not converge."""
    ns, nq = model.n_struct, model.nq
    y = np.zeros(2 * nq)
    y[model.i_slew] = slew0
    il = model.i_load
    if model.structure == "pedestal":
        return _structure_only(model, W, run, t0, y, tol, max_iter)
    ip = model.i_psi
    hanging = load_start == "hanging"
    y[ip] = psi0
    k = model.kernel
    # initial guess: geometry of the rigid crane, rope stretch from the load
    _derivative(model, W, run, t0, y)
    head = W.pt_pos[POINT_HEAD].copy()
    g = k.par[M.P_GRAVITY]
    mL = run.sim[D.S_LOAD_MASS]
    n = k.par[M.P_REEVING]
    ef = k.par[M.P_HOIST_EF]
    deck_under_head = _on_deck_under(W, head, mL * g / k.par[M.P_DECK_STIFFNESS])
    if hanging and head[2] - hanging_length <= deck_under_head[2]:
        raise InputError(
            f"`hanging_rope_length`: the hook would hang in the supply-vessel deck, got {hanging_length!r}; "
            f"expected less than {head[2] - deck_under_head[2]:.4g} m, the height of the boom head above the "
            f"deck (or load_start = deck)"
        )
    y[il : il + 3] = head - np.array([0.0, 0.0, hanging_length]) if hanging else deck_under_head
    run.sim[D.S_HOIST_L0] = 1e9  # slack while the geometry is found
    run.sim[D.S_LUFF_L0] = 1e9
    _derivative(model, W, run, t0, y)
    luff_geometric = W.scal[D.C_LUFF_ELONGATION] + 1e9
    hoist_geometric = W.scal[D.C_HOIST_ELONGATION] + 1e9
    run.sim[D.S_LUFF_L0] = luff_geometric - 1e6 / k.par[M.P_LUFF_STIFFNESS]
    run.sim[D.S_HOIST_L0] = hoist_geometric / (1 + mL * g / n / ef) if hanging else hoist_geometric + rope_slack

    def unpack(x):
        y[:ns] = x[:ns]
        y[il : il + 3] = x[ns : ns + 3]
        run.sim[D.S_HOIST_L0] = x[ns + 3]
        run.sim[D.S_LUFF_L0] = x[ns + 4]

    def residual(x):
        unpack(x)
        vel, acc = _follow_motion(model, W, run, t0, y, hanging)
        y[nq + il : nq + il + 3] = vel
        qdd = _derivative(model, W, run, t0, y)[nq:]
        r = np.empty(ns + 5)
        r[:ns] = qdd[:ns]
        r[ip] = y[ip] - psi0  # replaces psi's balance: the luffing rope length balances it
        head = W.pt_pos[POINT_HEAD]
        if hanging:
            r[ns : ns + 3] = qdd[il : il + 3] - acc
            r[ns + 3] = np.linalg.norm(y[il : il + 3] - head) - hanging_length
        else:
            r[ns] = y[il] - head[0]
            r[ns + 1] = y[il + 1] - head[1]
            r[ns + 2] = qdd[il + 2] - acc[2]
            r[ns + 3] = W.scal[D.C_HOIST_ELONGATION] + rope_slack
        r[ns + 4] = qdd[ip]
        return r

    x = np.concatenate([y[:ns], y[il : il + 3], [run.sim[D.S_HOIST_L0], run.sim[D.S_LUFF_L0]]])
    x = _newton(residual, x, tol, max_iter, what=f"{model.name}, load_start = {load_start}")
    unpack(x)
    vel, _ = _follow_motion(model, W, run, t0, y, hanging)
    y[nq + il : nq + il + 3] = vel
    return y


def _structure_only(model, W, run, t0, y, tol, max_iter):
    ns, nq = model.n_struct, model.nq

    def residual(x):
        y[:ns] = x
        return _derivative(model, W, run, t0, y)[nq : nq + ns]

    y[:ns] = _newton(residual, np.zeros(ns), tol, max_iter, what=model.name)
    return y


def central_jacobian(f, x: np.ndarray, rel_step: float = 1e-7, size: int | None = None) -> np.ndarray:
    """d f / d x by central differences, a step of ``rel_step * max(1, |x_j|)`` per column; ``f`` is
    called at x + step then x - step for each column in turn.  The statics' Newton method and
    ``Simulator.linearize`` share it."""
    jac = np.empty((len(f(x)) if size is None else size, len(x)))
    for j in range(len(x)):
        step = rel_step * max(1.0, abs(x[j]))
        xp = x.copy()
        xp[j] += step
        fp = f(xp)
        xm = x.copy()
        xm[j] -= step
        jac[:, j] = (fp - f(xm)) / (2 * step)
    return jac


def _newton(residual, x, tol, max_iter, what):
    r = residual(x)
    for _ in range(max_iter):
        jac = central_jacobian(residual, x, size=len(r))
        try:
            dx = np.linalg.solve(jac, -r)
        except np.linalg.LinAlgError as exc:
            raise StaticsError(f"static initial state ({what}): singular Jacobian ({exc})") from exc
        scale = 1.0
        norm0 = np.linalg.norm(r)
        for _ in range(20):  # backtracking keeps Newton from overshooting past a slack rope
            r_new = residual(x + scale * dx)
            if np.all(np.isfinite(r_new)) and np.linalg.norm(r_new) <= max(norm0, 1e-300) * (1 - 1e-4 * scale):
                break
            scale *= 0.5
        x = x + scale * dx
        r = residual(x)
        if np.max(np.abs(scale * dx) / np.maximum(1.0, np.abs(x))) < tol and np.max(np.abs(r)) < 1e-6:
            return x
        if np.max(np.abs(r)) < 1e-12:
            return x
    raise StaticsError(
        f"static initial state ({what}): Newton's method did not converge in {max_iter} iterations; "
        f"largest residual {np.max(np.abs(r)):.3g}"
    )
