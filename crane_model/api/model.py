"""The frozen, compiled crane model.

A :class:`CraneModel` is built once by :func:`crane_model.api.compile.compile_model`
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

from ..kernels.data import KernelData
from ..kernels.layout import N_TAIL, Coord, Point
from .discretization import Discretization
from .spec import CraneSpec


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

    def carrier(self, point: str) -> int:
        """The rigid element (index into ``bodies``) that carries the rope point ``point``: "drum", "apex"
        (the frame's top), "head" (the boom head), "pedestal_top" or "luff_drum"."""
        try:
            return int(self.kernel.point_body[Point[point.upper()]])
        except KeyError:
            raise ValueError(f"`point`: no such rope point, got {point!r}; expected one of: "
                             f"{', '.join(p.name.lower() for p in Point)}") from None

    @property
    def name(self) -> str:
        suffix = "" if self.pedestal_model == "rfem" else f"-{self.pedestal_model}"
        return f"{self.discretization.name}{suffix}"
