"""The paper's KxWyJz notation and the classical RFEM division of a beam.

``KxWyJz``: x, y, z spring-damping elements (sdes) in the pedestal (K), the
frame (W) and the boom (J); 0 means the component is rigid (paper, section 3).

Classical division (reference-crane.md): a beam of length L with n sdes is cut
into n equal segments; an sde sits at the middle of each, so there are n + 1
rigid finite elements (rfes): two end ones of length L/(2n), inner ones of
length L/n.  Each sde has stiffness EI/(L/n) (bending) or GJ/(L/n) (torsion).
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from ..errors import InputError

MAX_SDES = 40
# ASCII digits only: \d (and int()) also take other scripts' digits, e.g. the fullwidth "K１W1J1"
_PATTERN = re.compile(r"K([0-9]{1,6})W([0-9]{1,6})J([0-9]{1,6})", re.ASCII)  # 6 digits: int() stays cheap


@dataclass(frozen=True)
class Discretization:
    """Numbers of sdes in the pedestal, the frame and the boom (0 = rigid)."""

    pedestal: int
    frame: int
    boom: int

    @property
    def name(self) -> str:
        return f"K{self.pedestal}W{self.frame}J{self.boom}"

    def __str__(self) -> str:
        return self.name


def parse_discretization(text: str | Discretization) -> Discretization:
    """Parse ``"K3W3J3"`` (case-insensitive) into a :class:`Discretization`."""
    if isinstance(text, Discretization):
        return text
    match = _PATTERN.fullmatch(text.strip().upper()) if isinstance(text, str) else None
    if match is None:
        raise InputError(
            f"`discretization`: not of the form KxWyJz, got {text!r}; "
            f"expected e.g. 'K3W3J3' with x, y, z whole numbers from 0 to {MAX_SDES}"
        )
    counts = [int(g) for g in match.groups()]
    for label, count in zip(("pedestal (K)", "frame (W)", "boom (J)"), counts, strict=True):
        if count > MAX_SDES:
            raise InputError(
                f"`discretization`: too many sdes in the {label}, got {count}; "
                f"expected 0 to {MAX_SDES}"
            )
    return Discretization(*counts)


@dataclass(frozen=True)
class BeamSegment:
    """One rigid finite element of a divided beam, measured along the beam axis."""

    start: float  # distance of the element's near end from the beam's start
    length: float


def divide_beam(length: float, n_sdes: int) -> tuple[list[BeamSegment], list[float]]:
    """Classical RFEM division: the rfes and the positions of the sdes along the beam.

    Returns ``(elements, sde_positions)``: ``n_sdes + 1`` elements and ``n_sdes``
    positions (distances from the beam's start).
    """
    if n_sdes == 0:
        return [BeamSegment(0.0, length)], []
    segment = length / n_sdes
    positions = [segment * (i + 0.5) for i in range(n_sdes)]
    bounds = [0.0, *positions, length]
    elements = [BeamSegment(a, b - a) for a, b in zip(bounds[:-1], bounds[1:], strict=True)]
    return elements, positions


def sde_stiffness(rigidity: float, length: float, n_sdes: int) -> float:
    """Stiffness of one sde of the classical division: EI/(L/n) or GJ/(L/n)."""
    return rigidity * n_sdes / length
