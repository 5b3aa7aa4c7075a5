"""Natural frequencies and mode shapes of the crane, from the linearised equations of motion.

At a state of rest the linearised eq. (32) reads ``A dq'' + B dq' + K dq = 0``
for the free coordinates: the structure's (pedestal, frame and boom sdes, the
luffing angle psi) and the load's three.  The drives (slew, luffing winch and
hoist drum) are held, as a braked crane's are.  The undamped natural
frequencies are ``omega_i = sqrt(lambda_i)`` for the eigenvalues ``lambda_i``
of ``A^-1 K``; ``A^-1 K`` is the negated position block of the Jacobian that
:meth:`Simulator.linearize` returns (central differences of the compiled
equations, so every force of the model is in it, the ropes' included).

Each mode also gets the share of its kinetic energy ``dq^T A dq`` that is
horizontal motion of the load.  The two pendulum (sway) modes of a hanging
load have a share near 1 and a frequency near ``sqrt(g / l)/(2 pi)`` whatever
the structure; the modes of the structure and of the load bouncing on the
rope have a share near 0.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .simulate import Simulator

__all__ = ["Mode", "natural_modes", "structural_modes"]

SWAY_SHARE = 0.5  # a mode whose kinetic energy is more than half horizontal load motion is a sway mode


@dataclass(frozen=True)
class Mode:
    """One undamped mode: ``frequency`` [Hz], ``omega`` [rad/s], ``sway_share`` (0..1, the
    kinetic-energy share of horizontal load motion) and ``shape`` (over the free
    coordinates, structure then load x, y, z; normalised to unit modal mass)."""

    frequency: float
    omega: float
    sway_share: float
    shape: np.ndarray

    @property
    def is_sway(self) -> bool:
        return self.sway_share > SWAY_SHARE


def natural_modes(sim: Simulator) -> list[Mode]:
    """Every undamped mode of the free coordinates at ``sim``'s current state, lowest first.

    The state should be one of rest (a static state, drives still); elsewhere the
    result is the linearisation about a moving state and has no modal meaning.
    """
    model = sim.model
    nq, ns = model.nq, model.n_struct
    free = np.arange(ns + 3)  # structure, then load x, y, z
    jac = sim.linearize()
    stiffness_over_mass = -jac[nq + free][:, free]  # A^-1 K

    mass = np.zeros((ns + 3, ns + 3))
    mass[:ns, :ns] = sim.mass_matrix()
    mass[ns:, ns:] = np.eye(3) * sim.params["load_mass"]

    eigenvalues, vectors = np.linalg.eig(stiffness_over_mass)
    order = np.argsort(eigenvalues.real)
    modes = []
    for k in order:
        lam = eigenvalues[k].real
        shape = vectors[:, k].real
        modal_mass = float(shape @ mass @ shape)
        if modal_mass <= 0.0:
            continue
        shape = shape / np.sqrt(modal_mass)
        sway = float(sim.params["load_mass"] * (shape[ns] ** 2 + shape[ns + 1] ** 2))
        omega = float(np.sqrt(max(lam, 0.0)))
        modes.append(Mode(omega / (2 * np.pi), omega, min(max(sway, 0.0), 1.0), shape))
    return modes


def structural_modes(sim: Simulator) -> list[Mode]:
    """The modes of :func:`natural_modes` without the load's sway (pendulum) modes."""
    return [m for m in natural_modes(sim) if not m.is_sway]
