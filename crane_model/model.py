"""The frozen, compiled crane model.

A :class:`CraneModel` is built once by :func:`crane_model.compile.compile_model`
and never changes.  It holds the rigid-element chain (``bodies``, used by the
reference equations of motion), the attachment points of the ropes, the
coordinate layout, and the flat arrays (``kernel``) the compiled equations of
motion read.

Generalized coordinates ``q`` (size ``nq``), in this order:
``[pedestal sdes (3 n_K) | frame sdes (n_W) | psi | boom sdes (3 n_J) |
load x, y, z | hoist drum alpha | slew angle | luffing winch haul-in]``.
The first ``n_struct`` are the structure's (solved from ``A q'' = F``, eq. 32),
the load's three follow eqs. (28)-(30); the drum is dynamic in torque mode
and prescribed otherwise; slew and luffing are always prescribed (kinematic
drives, eq. 31).  The ODE state is ``y = [q, q']`` (size ``2 nq``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from .discretization import Discretization
from .layout import N_TAIL, Coord
from .spec import CraneSpec


class KernelData(NamedTuple):
    """Flat arrays of the compiled model, read by the numba kernels: every constant of a compiled
    crane (chain, springs, rope points, scalars and drive limits, prescribed motions, the
    equivalent-pedestal law).  ``compile_model`` makes every array read-only, so models can be
    shared between simulators (FMU instances, sweeps) and a kernel that tried to write one would
    not compile.  Indices: ``layout``.

    Bodies are in topological order (a parent before its children).
    """

    body_parent: np.ndarray  # (nb,) int64: parent body, -1 = crane base {A}
    body_offset: np.ndarray  # (nb, 3): joint origin in the parent's frame
    body_nrot: np.ndarray  # (nb,) int64: number of joint rotations (0..3)
    body_axes: np.ndarray  # (nb, 3, 3): unit axis of each joint rotation, in the joint frame
    body_coord: np.ndarray  # (nb, 3) int64: coordinate index of each rotation
    body_mass: np.ndarray  # (nb,)
    body_com: np.ndarray  # (nb, 3): centre of mass in the body frame
    body_inertia: np.ndarray  # (nb, 3, 3): central inertia in the body frame
    body_chain: np.ndarray  # (nb, n_struct) int64: structure coordinates moving the body
    body_nchain: np.ndarray  # (nb,) int64
    sde_stiffness: np.ndarray  # (n_struct,): c of eqs. (12)-(14) per coordinate (0 for psi)
    sde_damping: np.ndarray  # (n_struct,): b of eqs. (15)-(17)
    point_body: np.ndarray  # (N_POINTS,) int64
    point_local: np.ndarray  # (N_POINTS, 3)
    par: np.ndarray  # (N_PAR,): layout.Par
    eq_knots: np.ndarray  # (3, nk): equivalent pedestal law (phi, M, l10)
    base_harmonics: np.ndarray  # (k, 4): every prescribed base motion's harmonics, one table after another
    base_harmonic_start: np.ndarray  # (len(BaseMotion) + 1,) int64: base motion m is rows start[m]:start[m + 1]
    deck_harmonics: np.ndarray  # (k, 4): the supply-vessel deck's motion
    # a sea state's waves moving both frames (crane_model.with_sea; none by default): component i,
    # of frequency sea_omega[i] and phase sea_phase[i], moves dof d of frame f (0 the base, 1 the deck)
    # by sea_response[f, d, 0, i] sin(omega t + phase) + sea_response[f, d, 1, i] cos(omega t + phase)
    sea_omega: np.ndarray  # (N,) rad/s
    sea_phase: np.ndarray  # (N,) rad
    sea_response: np.ndarray  # (2, 6, 2, N): m (x, y, z) and rad (roll, pitch, yaw); components last, so
    # the sums over them run through contiguous memory


@dataclass(frozen=True)
class RigidBody:
    """One rigid element (or the king frame) of the chain.

    Its frame is ``parent frame * Trans(offset) * Rot(axis_1, q_1) * ...``.
    ``rotations`` holds ``(axis, coordinate index)`` pairs; ``inertia`` is the
    central inertia tensor in the body frame (row-major 3x3).
    """

    name: str
    parent: int
    offset: tuple[float, float, float]
    rotations: tuple[tuple[tuple[float, float, float], int], ...]
    mass: float
    com: tuple[float, float, float]
    inertia: tuple[float, ...]
    component: int


@dataclass(frozen=True)
class CraneModel:
    """Immutable compiled crane.  Build it with ``compile_model``."""

    spec: CraneSpec
    discretization: Discretization
    pedestal_model: str
    structure: str  # "crane", or "pedestal", "frame", "boom": that component alone, a cantilever (verification)
    bodies: tuple[RigidBody, ...]
    coordinate_names: tuple[str, ...]
    n_struct: int
    kernel: KernelData

    @property
    def nq(self) -> int:
        return self.n_struct + N_TAIL

    @property
    def i_load(self) -> int:
        return self.n_struct + Coord.LOAD_X

    @property
    def i_drum(self) -> int:
        return self.n_struct + Coord.DRUM

    @property
    def i_slew(self) -> int:
        return self.n_struct + Coord.SLEW

    @property
    def i_luff(self) -> int:
        return self.n_struct + Coord.LUFF

    @property
    def i_psi(self) -> int:
        return 3 * self.discretization.pedestal + self.discretization.frame

    @property
    def name(self) -> str:
        suffix = "" if self.pedestal_model == "rfem" else f"-{self.pedestal_model}"
        return f"{self.discretization.name}{suffix}"
