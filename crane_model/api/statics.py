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

from dataclasses import dataclass

import numpy as np

from ..errors import InputError, StaticsError
from ..kernels import dynamics as D
from ..kernels.init_kernels import BACKTRACKS, MAX_ITERATIONS, RESIDUAL_TOLERANCE, TOLERANCE
from ..kernels.layout import Par, Point, Scal, Sim
from .model import CraneModel


@dataclass(frozen=True)
class NewtonResult:
    """What Newton's method did: ``converged``, the ``iterations`` taken, the largest ``residual``
    left and, when it failed, ``reason``."""

    x: np.ndarray
    converged: bool
    iterations: int
    residual: float
    reason: str = ""


def state_rate(model: CraneModel, data: D.SimData, t: float, y: np.ndarray) -> np.ndarray:
    """y' at (t, y) with the drives at rest (drum held) and the equivalent pedestal's Table 1 law
    taken at y (inside every evaluation): the balance the statics solve and the linearisation
    differentiates."""
    ydot = np.empty_like(y)
    data.drv[:] = 0.0
    D.evaluate(model.kernel, data, t, y, ydot)
    return ydot


def _on_deck_under(data, head: np.ndarray, compression: float) -> np.ndarray:
    """The point of the deck plane as it is now (after an evaluation at t0) straight under the boom
    head, pressed ``compression`` into it: the load's start guess.  Placed anywhere off the deck the
    load would feel no contact, and the Jacobian of its vertical balance would be zero."""
    origin = data.frames[1, 0]
    normal = data.frame_R[1, :, 2]
    x, y = head[0], head[1]
    z = origin[2] - (normal[0] * (x - origin[0]) + normal[1] * (y - origin[1])) / normal[2]
    return np.array([x, y, z]) - compression * normal


def _follow_motion(model, data, t, y, hanging):
    """Velocity and acceleration of the point the load moves with at rest."""
    def velocity(time):
        state_rate(model, data, time, y)
        if hanging:
            return data.pt_vel[Point.HEAD].copy()
        # the deck point under the load
        p, v, w = data.frames[1, 0], data.frames[1, 1], data.frames[1, 2]
        rx, ry, rz = y[model.i_load : model.i_load + 3] - p
        return v + np.array([w[1] * rz - w[2] * ry, w[2] * rx - w[0] * rz, w[0] * ry - w[1] * rx])  # v + w x r

    dt = 1e-4
    v0 = velocity(t)
    acc = (velocity(t + dt) - velocity(t - dt)) / (2 * dt)
    return v0, acc


def static_state(model: CraneModel, data: D.SimData, t0: float, *, load_start: str, psi0: float,
                 rope_slack: float, hanging_length: float, slew0: float,
                 tol: float = TOLERANCE, max_iter: int = MAX_ITERATIONS) -> tuple[np.ndarray, NewtonResult]:
    """Newton's method for the initial state; returns (y0, what Newton did) and sets the rope
    lengths in ``data.sim``.  Raises StaticsError if it does not converge."""
    ns, nq = model.n_struct, model.nq
    y = np.zeros(2 * nq)
    y[model.i_slew] = slew0
    il = model.i_load
    if model.structure != "crane":  # a component alone: no ropes, no load
        return _structure_only(model, data, t0, y, tol, max_iter)
    ip = model.i_psi
    hanging = load_start == "hanging"
    y[ip] = psi0
    par = model.kernel.par
    # initial guess: geometry of the rigid crane, rope stretch from the load
    state_rate(model, data, t0, y)
    head = data.pt_pos[Point.HEAD].copy()
    g = par[Par.GRAVITY]
    mL = data.sim[Sim.LOAD_MASS]
    n = par[Par.REEVING]
    ef = par[Par.HOIST_EF]
    deck_under_head = _on_deck_under(data, head, mL * g / par[Par.DECK_STIFFNESS])
    if hanging and head[2] - hanging_length <= deck_under_head[2]:
        raise InputError(
            f"`hanging_rope_length`: the hook would hang in the supply-vessel deck, got {hanging_length!r}; "
            f"expected less than {head[2] - deck_under_head[2]:.4g} m, the height of the boom head above the "
            f"deck (or load_start = deck)"
        )
    y[il : il + 3] = head - np.array([0.0, 0.0, hanging_length]) if hanging else deck_under_head
    data.sim[Sim.HOIST_L0] = 1e9  # slack while the geometry is found
    data.sim[Sim.LUFF_L0] = 1e9
    state_rate(model, data, t0, y)
    luff_geometric = data.scal[Scal.LUFF_ELONGATION] + 1e9
    hoist_geometric = data.scal[Scal.HOIST_ELONGATION] + 1e9
    # both legs of the luffing rope (drum -> apex, falls x apex -> head), stretched by a 1 MN guess
    luff_stiffness = par[Par.LUFF_EF] / luff_geometric if par[Par.LUFF_ELASTIC] > 0 else par[Par.LUFF_STIFFNESS]
    data.sim[Sim.LUFF_L0] = luff_geometric - 1e6 / luff_stiffness
    data.sim[Sim.HOIST_L0] = hoist_geometric / (1 + mL * g / n / ef) if hanging else hoist_geometric + rope_slack

    def unpack(x):
        y[:ns] = x[:ns]
        y[il : il + 3] = x[ns : ns + 3]
        data.sim[Sim.HOIST_L0] = x[ns + 3]
        data.sim[Sim.LUFF_L0] = x[ns + 4]

    def residual(x):
        unpack(x)
        vel, acc = _follow_motion(model, data, t0, y, hanging)
        y[nq + il : nq + il + 3] = vel
        qdd = state_rate(model, data, t0, y)[nq:]
        r = np.empty(ns + 5)
        r[:ns] = qdd[:ns]
        r[ip] = y[ip] - psi0  # replaces psi's balance: the luffing rope length balances it
        head = data.pt_pos[Point.HEAD]
        if hanging:
            r[ns : ns + 3] = qdd[il : il + 3] - acc
            r[ns + 3] = np.linalg.norm(y[il : il + 3] - head) - hanging_length
        else:
            r[ns] = y[il] - head[0]
            r[ns + 1] = y[il + 1] - head[1]
            r[ns + 2] = qdd[il + 2] - acc[2]
            r[ns + 3] = data.scal[Scal.HOIST_ELONGATION] + rope_slack
        r[ns + 4] = qdd[ip]
        return r

    x = np.concatenate([y[:ns], y[il : il + 3], [data.sim[Sim.HOIST_L0], data.sim[Sim.LUFF_L0]]])
    result = _solved(newton(residual, x, tol, max_iter), f"{model.name}, load_start = {load_start}")
    unpack(result.x)
    vel, _ = _follow_motion(model, data, t0, y, hanging)
    y[nq + il : nq + il + 3] = vel
    return y, result


def _structure_only(model, data, t0, y, tol, max_iter):
    ns, nq = model.n_struct, model.nq

    def residual(x):
        y[:ns] = x
        return state_rate(model, data, t0, y)[nq : nq + ns]

    result = _solved(newton(residual, np.zeros(ns), tol, max_iter), model.name)
    y[:ns] = result.x
    return y, result


def _solved(result: NewtonResult, what: str) -> NewtonResult:
    if not result.converged:
        raise StaticsError(f"static initial state ({what}): {result.reason}")
    return result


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


def newton(residual, x: np.ndarray, tol: float = TOLERANCE, max_iter: int = MAX_ITERATIONS) -> NewtonResult:
    """Newton's method with backtracking for ``residual(x) = 0``; reports instead of raising."""
    r = residual(x)
    for iteration in range(1, max_iter + 1):
        jac = central_jacobian(residual, x, size=len(r))
        try:
            dx = np.linalg.solve(jac, -r)
        except np.linalg.LinAlgError as exc:
            return NewtonResult(x, False, iteration, float(np.max(np.abs(r))), f"singular Jacobian ({exc})")
        scale = 1.0
        norm0 = np.linalg.norm(r)
        for _ in range(BACKTRACKS):  # backtracking keeps Newton from overshooting past a slack rope
            r_new = residual(x + scale * dx)
            if np.all(np.isfinite(r_new)) and np.linalg.norm(r_new) <= max(norm0, 1e-300) * (1 - 1e-4 * scale):
                break
            scale *= 0.5
        x = x + scale * dx
        r = residual(x)
        largest = float(np.max(np.abs(r)))
        if np.max(np.abs(scale * dx) / np.maximum(1.0, np.abs(x))) < tol and largest < RESIDUAL_TOLERANCE:
            return NewtonResult(x, True, iteration, largest)
        if largest < 1e-12:
            return NewtonResult(x, True, iteration, largest)
    largest = float(np.max(np.abs(r)))
    return NewtonResult(x, False, max_iter, largest, f"Newton's method did not converge in {max_iter} iterations; "
                                                     f"largest residual {largest:.3g}")
