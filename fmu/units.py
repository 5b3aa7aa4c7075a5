"""The FMI units of the crane's signals: ``UnitDefinitions`` for the FMI 2.0 and FMI 3.0 model descriptions.

Owns the SI base-unit exponents of every unit in the signal table (``BASE_UNITS``), the display unit a
tool shows each in by default (``DISPLAY_UNITS``), how a number is written in a model description
(``fmi_number``) and the ``UnitDefinitions`` element both standards share (``unit_definitions``).  It
imports no core: the slave (``offshore_crane.py``), the FMI 3.0 description (``description.py``) and the
vessel (``vessel.py``) hand it their signals.  Bundled in every built FMU as ``crane_core_<hash>.fmu.units``
(``core.py`` says why).
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from typing import Any
from xml.etree.ElementTree import Element, SubElement

# FMI unit definitions: SI base-unit exponents of every unit in the signal table
BASE_UNITS: dict[str, dict[str, int]] = {
    "1": {},
    "m": {"m": 1},
    "rad": {"rad": 1},
    "s": {"s": 1},
    "kg": {"kg": 1},
    "m/s": {"m": 1, "s": -1},
    "rad/s": {"rad": 1, "s": -1},
    "m/s2": {"m": 1, "s": -2},
    "rad/s2": {"rad": 1, "s": -2},
    "N": {"kg": 1, "m": 1, "s": -2},
    "N.m": {"kg": 1, "m": 2, "s": -2},
    "J": {"kg": 1, "m": 2, "s": -2},
}
# what a tool shows by default: (display unit, factor), display value = factor * value in the unit
DEGREE = 180.0 / math.pi
DISPLAY_UNITS: dict[str, tuple[str, float]] = {
    "rad": ("deg", DEGREE),
    "rad/s": ("deg/s", DEGREE),
    "rad/s2": ("deg/s2", DEGREE),
    "N": ("kN", 1e-3),
    "N.m": ("kN.m", 1e-3),
    "J": ("MJ", 1e-6),  # the crane's energy is tens of MJ
}


def fmi_number(value: float) -> str:
    """A number as a model description writes it: Python's repr, which reads back to the same double."""
    return repr(float(value))


def unit_definitions(sigs: Iterable[Any]) -> Element:
    """``UnitDefinitions`` of the real signals ``sigs``, the same in FMI 2.0 and 3.0: each unit's SI base-unit
    exponents and the display unit tools show it in."""
    units = sorted({s.unit for s in sigs if s.unit and s.kind == "real"})
    unknown = [u for u in units if u not in BASE_UNITS]
    if unknown:
        raise ValueError(f"no FMI base units for {unknown}; add them to BASE_UNITS")
    unit_defs = Element("UnitDefinitions")
    for unit in units:
        unit_def = SubElement(unit_defs, "Unit", name=unit)
        SubElement(unit_def, "BaseUnit", {k: str(v) for k, v in BASE_UNITS[unit].items()})
        if unit in DISPLAY_UNITS:
            name, factor = DISPLAY_UNITS[unit]
            SubElement(unit_def, "DisplayUnit", name=name, factor=fmi_number(factor))
    return unit_defs
