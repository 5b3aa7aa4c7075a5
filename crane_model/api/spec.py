"""Crane spec: the typed, validated parameter set of the offshore pedestal crane.

The schema is the built-in reference crane, ``crane_model/data/reference_crane.toml``
(values explained in ``docs/reference-crane.md``; the format in ``docs/spec-format.md``): its sections and keys are the
fields of :class:`CraneSpec` and of its section dataclasses, all frozen. SI units.

A user spec (a TOML file, a dict, and/or ``overrides``) is merged over that
default section by section, so it needs only the keys it changes. A value is
replaced whole: a list (a vector, ``harmonics``, ``fem_table``) given by the user
replaces the default list, it is not merged item by item.

Each key is declared once, as a dataclass field together with its :class:`Rule`
(kind, check, expected range): ``height: float = checked(LENGTH)``. The rules
table :data:`RULES` (section -> key -> Rule), which the loader and the generated
docs use, is derived from those fields (:func:`rules_of`); a field without a rule
is refused at import. A few checks need more than one value (:data:`CROSS_CHECKS`).
All problems are collected first and raised together as one
:class:`~crane_model.errors.SpecError`; each message reads
"`<key path>`: <what is wrong>, got <value>; expected <range>".

Public functions: :func:`load_spec`, :func:`spec_from_dict`, :func:`spec_to_dict`,
:func:`dumps_spec`; :func:`check_fem_table` and :func:`check_fem_flange`, the checks of
a FEM table, which the equivalent pedestal shares.
"""

from __future__ import annotations

import copy
import decimal
import math
import numbers
import os
import re
import stat
import tomllib
from collections.abc import Callable
from dataclasses import dataclass, field, fields, is_dataclass
from functools import lru_cache
from importlib.resources import files
from typing import Any, get_type_hints

from ..errors import InputError, SpecError, problem
from . import files as guarded_files

__all__ = [
    "CROSS_CHECKS",
    "RULES",
    "SECTION_TYPES",
    "BaseMotionSpec",
    "BoomSpec",
    "CraneSpec",
    "DeckMotionSpec",
    "DeckSpec",
    "EnvironmentSpec",
    "EquivalentPedestalSpec",
    "FrameSpec",
    "Harmonic",
    "HoistRopeSpec",
    "HoistSpec",
    "KingFrameSpec",
    "LuffingRopeSpec",
    "LuffingWinchSpec",
    "MotionSpec",
    "PedestalSpec",
    "Rule",
    "SdeSpec",
    "SlewSpec",
    "check_fem_flange",
    "check_fem_table",
    "checked",
    "dumps_spec",
    "load_spec",
    "rules_of",
    "spec_from_dict",
    "spec_to_dict",
]

Vec3 = tuple[float, float, float]
FemRow = tuple[float, float, float]


# --------------------------------------------------------------------------
# Rules: how one key is parsed and checked.
# --------------------------------------------------------------------------


@dataclass(frozen=True)
class Rule:
    """How one key is parsed and checked.

    ``kind`` picks the parser: "number", "integer", "string", "vector" (3 numbers,
    each checked by ``item``), "harmonics" or "fem_table". ``check`` is a predicate
    on the parsed value (``None``: anything of the right kind); ``what`` is the
    message when it fails and ``expected`` the allowed range, as printed.
    """

    kind: str
    check: Callable[[Any], bool] | None
    expected: str
    what: str = "out of range"
    item: Rule | None = None


_RULE = "rule"  # the dataclass field metadata entry that holds a key's Rule


def checked(rule: Rule) -> Any:
    """The dataclass field of one spec key, declared with the :class:`Rule` that checks it.

    ``height: float = checked(LENGTH)``: the key, its type and its rule in one place;
    :data:`RULES` is derived from these fields by :func:`rules_of`.
    """
    if not isinstance(rule, Rule):
        raise TypeError(f"checked() takes a Rule, got {rule!r}")
    return field(metadata={_RULE: rule})


def rules_of(cls: type) -> dict[str, Rule]:
    """key -> :class:`Rule` of a spec dataclass, in field order.

    Raises ``TypeError`` if a field was declared without its rule (not with :func:`checked`).
    """
    rules: dict[str, Rule] = {}
    for f in fields(cls):
        rule = f.metadata.get(_RULE)
        if not isinstance(rule, Rule):
            raise TypeError(f"{cls.__name__}.{f.name}: a spec key without a Rule; declare it as "
                            f"`{f.name}: ... = checked(<Rule>)`")
        rules[f.name] = rule
    return rules


def _triangle(v: Vec3) -> bool:
    """Principal moments of inertia: each <= the sum of the other two."""
    total = sum(v)
    return all(x <= (total - x) * (1.0 + 1e-12) for x in v)


FINITE = Rule("number", None, "a finite number")


def positive(upper: float, unit: str) -> Rule:
    """A number > 0 and <= ``upper``: the upper bound of what any crane of this class could have,
    so that a typo (1e200) is refused here rather than overflowing in the model."""
    return Rule("number", lambda v: 0 < v <= upper, f"a finite number > 0 and <= {upper:g}{unit and ' ' + unit}")


def within(lower: float, upper: float, unit: str) -> Rule:
    return Rule("number", lambda v: lower <= v <= upper,
                f"a finite number from {lower:g} to {upper:g}{unit and ' ' + unit}")


DAMPING_TIME = Rule("number", lambda v: 0 <= v < 1, "a finite number >= 0 and < 1 (s)")
MAX_COORDINATE = 1000.0  # m: any point of the crane, the deck height
POINT = Rule("vector", None, f"a list of 3 finite numbers from {-MAX_COORDINATE:g} to {MAX_COORDINATE:g} (m)",
             item=within(-MAX_COORDINATE, MAX_COORDINATE, "m"))
LENGTH = positive(1000.0, "m")  # heights, lengths of the structure
MODULUS = positive(1.0e13, "Pa")  # beyond any material's (diamond: 1.2e12)
BENDING = positive(1.0e15, "N m^2")
MASS_PER_LENGTH = positive(1.0e6, "kg/m")
GYRATION = positive(100.0, "m")
MAX_ROWS = 10000  # harmonics or FEM rows
WALL_EXPECTED = "a finite number > 0 and < outer_diameter/2"
DOFS = ("x", "y", "z", "roll", "pitch", "yaw")
LUFF_LAWS = ("constant", "elastic")  # luffing_rope.stiffness_law
TRANSLATIONS = ("x", "y", "z")
MAX_TRANSLATION = 50.0  # m
MAX_ROTATION = 0.5  # rad
AMPLITUDE_EXPECTED = (
    f"a finite number with |amplitude| <= {MAX_TRANSLATION:g} m for x, y, z"
    f" and <= {MAX_ROTATION:g} rad for roll, pitch, yaw"
)
FEM_ROW_EXPECTED = "3 finite numbers > 0: [M_k (N m) <= 1e+12, dU_y (m) <= 10, dU_z (m) <= 10]"
MIN_FEM_ROWS = 2  # at least this many rows in a spec's fem_table


def fem_table_expected(min_rows: int = MIN_FEM_ROWS) -> str:
    """The allowed values of a FEM table of at least ``min_rows`` rows, as printed."""
    rows = "row" if min_rows == 1 else "rows"
    return f"a list of at least {min_rows} {rows} of {FEM_ROW_EXPECTED}, M_k strictly increasing"


# --------------------------------------------------------------------------
# Dataclasses: one per TOML section, fields named exactly as the TOML keys,
# each declared with its rule.
# --------------------------------------------------------------------------


@dataclass(frozen=True)
class EnvironmentSpec:
    """``[environment]``."""

    gravity: float = checked(positive(100.0, "m/s^2"))  # m/s^2


@dataclass(frozen=True)
class PedestalSpec:
    """``[pedestal]``: component 1, "K", a steel tube."""

    height: float = checked(LENGTH)  # m
    outer_diameter: float = checked(positive(100.0, "m"))  # m
    wall_thickness: float = checked(Rule("number", lambda v: v > 0, WALL_EXPECTED))  # m; + a cross check
    youngs_modulus: float = checked(MODULUS)  # Pa
    shear_modulus: float = checked(MODULUS)  # Pa
    density: float = checked(positive(30000.0, "kg/m^3"))  # kg/m^3
    flange_radius: float = checked(positive(100.0, "m"))  # m, external radius of the upper flange


@dataclass(frozen=True)
class KingFrameSpec:
    """``[king_frame]``: component 2, rigid; points are in frame {2}."""

    mass: float = checked(positive(1.0e8, "kg"))  # kg
    center_of_mass: Vec3 = checked(POINT)  # m
    inertia: Vec3 = checked(Rule(  # kg m^2, central Ixx, Iyy, Izz
        "vector", _triangle,
        "3 finite numbers > 0 and <= 1e+13 (kg m^2), each <= the sum of the other two",
        what="principal moments violate the triangle inequality",
        item=positive(1.0e13, "kg m^2"),
    ))
    boom_heel: Vec3 = checked(POINT)  # m
    frame_foot: Vec3 = checked(POINT)  # m
    hoist_drum: Vec3 = checked(POINT)  # m
    luffing_drum: Vec3 = checked(POINT)  # m


@dataclass(frozen=True)
class FrameSpec:
    """``[frame]``: component 3, "W"."""

    height: float = checked(LENGTH)  # m
    bending_stiffness: float = checked(BENDING)  # N m^2
    mass_per_length: float = checked(MASS_PER_LENGTH)  # kg/m
    radius_of_gyration_transverse: float = checked(GYRATION)  # m
    radius_of_gyration_polar: float = checked(GYRATION)  # m


@dataclass(frozen=True)
class BoomSpec:
    """``[boom]``: component 4, "J"."""

    length: float = checked(LENGTH)  # m
    bending_stiffness_luffing: float = checked(BENDING)  # N m^2
    bending_stiffness_slewing: float = checked(BENDING)  # N m^2
    torsional_stiffness: float = checked(BENDING)  # N m^2
    mass_per_length: float = checked(MASS_PER_LENGTH)  # kg/m
    radius_of_gyration_transverse: float = checked(GYRATION)  # m
    radius_of_gyration_polar: float = checked(GYRATION)  # m


@dataclass(frozen=True)
class SdeSpec:
    """``[sde]``: structural damping of the spring-damping elements."""

    damping_time: float = checked(DAMPING_TIME)  # s, b = damping_time * c


@dataclass(frozen=True)
class HoistRopeSpec:
    """``[hoist_rope]``."""

    youngs_modulus: float = checked(MODULUS)  # Pa
    area: float = checked(positive(1.0, "m^2"))  # m^2
    # falls between boom head and hook
    reeving: int = checked(Rule("integer", lambda v: 1 <= v <= 12, "an integer in 1..12"))
    damping_time: float = checked(DAMPING_TIME)  # s


@dataclass(frozen=True)
class LuffingRopeSpec:
    """``[luffing_rope]``: luffing drum (king frame) -> frame apex sheave -> ``falls`` parts
    between apex and boom head; ``stiffness_law`` "constant" (the paper: ``stiffness`` of the whole
    rope) or "elastic" (like eq. 27: E F / L, L the unstretched length of both legs)."""

    stiffness: float = checked(positive(1.0e13, "N/m"))  # N/m
    damping_time: float = checked(DAMPING_TIME)  # s
    falls: int = checked(Rule("integer", lambda v: 1 <= v <= 12, "an integer in 1..12"))
    stiffness_law: str = checked(Rule("string", lambda v: v in LUFF_LAWS, "one of: " + ", ".join(LUFF_LAWS),
                                      what="unknown stiffness law"))
    youngs_modulus: float = checked(MODULUS)  # Pa, the elastic law only
    area: float = checked(positive(1.0, "m^2"))  # m^2, the elastic law only


@dataclass(frozen=True)
class HoistSpec:
    """``[hoist]``: the hoist winch."""

    drum_radius: float = checked(positive(10.0, "m"))  # m
    drum_inertia: float = checked(positive(1.0e9, "kg m^2"))  # kg m^2
    acceleration_limit: float = checked(positive(100.0, "m/s^2"))  # m/s^2 at the hook
    speed_limit: float = checked(positive(50.0, "m/s"))  # m/s at the hook
    rated_load: float = checked(positive(1.0e8, "kg"))  # kg
    torque_margin: float = checked(positive(100.0, ""))
    no_load_speed_ratio: float = checked(Rule("number", lambda v: 1 < v <= 100, "a finite number > 1 and <= 100"))
    max_torque_ratio: float = checked(Rule("number", lambda v: 1 <= v <= 100, "a finite number from 1 to 100"))
    brake_torque_ratio: float = checked(positive(100.0, ""))
    rope_length: float = checked(positive(1.0e5, "m"))  # m, the whole hoist rope (paid out + on the drum)
    # wraps that always stay on the drum: the lower hoist limit; + a cross check
    minimum_wraps: float = checked(within(0.0, 1000.0, ""))
    # m: the upper hoist limit stops the hook this far below the boom-head sheave
    two_block_clearance: float = checked(within(0.0, 100.0, "m"))


@dataclass(frozen=True)
class SlewSpec:
    """``[slew]``: kinematic slewing drive."""

    acceleration_limit: float = checked(positive(100.0, "rad/s^2"))  # rad/s^2
    speed_limit: float = checked(positive(100.0, "rad/s"))  # rad/s


@dataclass(frozen=True)
class LuffingWinchSpec:
    """``[luffing_winch]``: kinematic luffing drive."""

    acceleration_limit: float = checked(positive(100.0, "m/s^2"))  # m/s^2
    speed_limit: float = checked(positive(50.0, "m/s"))  # m/s
    # rad: the lower luffing end stop; + a cross check: below the maximum
    minimum_boom_angle: float = checked(within(-1.5, 1.5, "rad"))
    maximum_boom_angle: float = checked(within(-1.5, 1.5, "rad"))  # rad: the upper luffing end stop


@dataclass(frozen=True)
class DeckSpec:
    """``[deck]``: the supply-vessel deck."""

    height: float = checked(within(-MAX_COORDINATE, MAX_COORDINATE, "m"))  # m, in {0}
    stiffness: float = checked(positive(1.0e13, "N/m"))  # N/m
    damping: float = checked(within(0.0, 1.0e12, "N s/m"))  # N s/m
    friction: float = checked(within(0.0, 1.0e12, "N s/m"))  # N s/m, viscous damping of the tangential motion
    friction_coefficient: float = checked(within(0.0, 10.0, ""))  # Coulomb mu
    friction_stiffness: float = checked(positive(1.0e13, "N/m"))  # N/m, the stick spring of the Coulomb law


@dataclass(frozen=True)
class Harmonic:
    """One term ``amplitude * sin(omega t + phase)`` on one degree of freedom."""

    # x, y, z (m) or roll, pitch, yaw (rad)
    dof: str = checked(Rule("string", lambda v: v in DOFS, "one of: " + ", ".join(DOFS),
                            what="unknown degree of freedom"))
    amplitude: float = checked(Rule("number", None, AMPLITUDE_EXPECTED))  # the bound depends on dof
    omega: float = checked(Rule("number", lambda v: 0 <= v <= 100,
                                "a finite number >= 0 and <= 100 (rad/s)"))  # rad/s
    phase: float = checked(within(-1000.0, 1000.0, "rad"))  # rad


#: key -> Rule of one harmonic, derived from the fields of :class:`Harmonic`.
HARMONIC_RULES: dict[str, Rule] = rules_of(Harmonic)
HARMONICS = Rule(
    "harmonics", None,
    "a list of tables with keys: " + ", ".join(HARMONIC_RULES),
)


@dataclass(frozen=True)
class MotionSpec:
    """A prescribed motion: a sum of harmonics (common base of the motion sections)."""

    harmonics: tuple[Harmonic, ...] = checked(HARMONICS)


@dataclass(frozen=True)
class BaseMotionSpec(MotionSpec):
    """``[base_motion]``: prescribed motion of the crane base {A}."""


@dataclass(frozen=True)
class DeckMotionSpec(MotionSpec):
    """``[deck_motion]``: prescribed motion of the supply-vessel deck."""


@dataclass(frozen=True)
class EquivalentPedestalSpec:
    """``[equivalent_pedestal]``: FEM rows (M_k [N m], dU_y [m], dU_z [m])."""

    fem_table: tuple[FemRow, ...] = checked(Rule("fem_table", None, fem_table_expected()))


@dataclass(frozen=True)
class CraneSpec:
    """The whole crane: one field per TOML section."""

    environment: EnvironmentSpec
    pedestal: PedestalSpec
    king_frame: KingFrameSpec
    frame: FrameSpec
    boom: BoomSpec
    sde: SdeSpec
    hoist_rope: HoistRopeSpec
    luffing_rope: LuffingRopeSpec
    hoist: HoistSpec
    slew: SlewSpec
    luffing_winch: LuffingWinchSpec
    deck: DeckSpec
    base_motion: BaseMotionSpec
    deck_motion: DeckMotionSpec
    equivalent_pedestal: EquivalentPedestalSpec


#: section -> its dataclass, derived from the fields of :class:`CraneSpec`.
SECTION_TYPES: dict[str, type] = {f.name: get_type_hints(CraneSpec)[f.name] for f in fields(CraneSpec)}

#: section -> key -> Rule, derived from the section dataclasses' fields (each key is declared
#: once, with its rule, by :func:`checked`). Must hold exactly the sections and keys of the reference TOML.
RULES: dict[str, dict[str, Rule]] = {name: rules_of(cls) for name, cls in SECTION_TYPES.items()}


# --------------------------------------------------------------------------
# Parsers: (key path, raw value, rule, problems) -> clean value, or None if bad.
# --------------------------------------------------------------------------


class _Missing:
    def __repr__(self) -> str:
        return "nothing"


_MISSING = _Missing()


def _type_name(value: Any) -> str:
    return "nothing" if value is _MISSING else type(value).__name__


def _as_list(value: Any) -> Any:
    """Accept tuples and numpy arrays where a list is expected."""
    if isinstance(value, tuple):
        return list(value)
    if hasattr(value, "tolist") and not isinstance(value, (str, bytes)):
        return value.tolist()
    return value


def _is_number(value: Any) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def _parse_number(key: str, value: Any, rule: Rule, problems: list[str]) -> float | None:
    if not _is_number(value):
        problems.append(problem(key, f"wrong type, {_type_name(value)} is not a number", value,
                                rule.expected))
        return None
    try:
        x = float(value)
    except OverflowError:
        x = math.inf
    if not math.isfinite(x):
        problems.append(problem(key, "not finite", value, rule.expected))
        return None
    if rule.check is not None and not rule.check(x):
        problems.append(problem(key, rule.what, value, rule.expected))
        return None
    return x


def _parse_integer(key: str, value: Any, rule: Rule, problems: list[str]) -> int | None:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        problems.append(problem(key, f"wrong type, {_type_name(value)} is not an integer", value,
                                rule.expected))
        return None
    n = int(value)
    if rule.check is not None and not rule.check(n):
        problems.append(problem(key, rule.what, value, rule.expected))
        return None
    return n


def _parse_string(key: str, value: Any, rule: Rule, problems: list[str]) -> str | None:
    if not isinstance(value, str):
        problems.append(problem(key, f"wrong type, {_type_name(value)} is not a string", value,
                                rule.expected))
        return None
    if rule.check is not None and not rule.check(value):
        problems.append(problem(key, rule.what, value, rule.expected))
        return None
    return value


def _parse_vector(key: str, value: Any, rule: Rule, problems: list[str]) -> Vec3 | None:
    value = _as_list(value)
    if not isinstance(value, list):
        problems.append(problem(key, f"wrong type, {_type_name(value)} is not a list", value,
                                rule.expected))
        return None
    if len(value) != 3:
        problems.append(problem(key, f"wrong length, {len(value)} elements instead of 3", value,
                                rule.expected))
        return None
    item = rule.item or FINITE
    items = [_parse_number(f"{key}[{i}]", v, item, problems) for i, v in enumerate(value)]
    if any(x is None for x in items):
        return None
    vec = (items[0], items[1], items[2])
    if rule.check is not None and not rule.check(vec):
        problems.append(problem(key, rule.what, value, rule.expected))
        return None
    return vec


def _parse_harmonics(key: str, value: Any, rule: Rule,
                     problems: list[str]) -> tuple[Harmonic, ...] | None:
    value = _as_list(value)
    if not isinstance(value, list):
        problems.append(problem(key, f"wrong type, {_type_name(value)} is not a list", value,
                                rule.expected))
        return None
    if len(value) > MAX_ROWS:
        problems.append(problem(key, f"too many harmonics ({len(value)})", f"{len(value)} rows",
                                f"{rule.expected}, at most {MAX_ROWS}"))
        return None
    before = len(problems)
    out = []
    for i, item in enumerate(value):
        path = f"{key}[{i}]"
        if isinstance(item, Harmonic):
            item = _plain(item)
        if not isinstance(item, dict):
            problems.append(problem(path, f"wrong type, {_type_name(item)} is not a table", item,
                                    "a table with keys: " + ", ".join(HARMONIC_RULES)))
            continue
        h = _parse_table(path, item, HARMONIC_RULES, problems)
        if "dof" in h and "amplitude" in h:
            translation = h["dof"] in TRANSLATIONS
            limit = MAX_TRANSLATION if translation else MAX_ROTATION
            if abs(h["amplitude"]) > limit:
                problems.append(problem(f"{path}.amplitude", "out of range", item["amplitude"],
                                        AMPLITUDE_EXPECTED))
        if len(problems) == before:
            out.append(Harmonic(**h))
    return tuple(out) if len(problems) == before else None


def _fem_row_fault(row: Any) -> str | None:
    """What is wrong with one fem_table row, or None."""
    if not isinstance(row, list):
        return f"wrong type, {_type_name(row)} is not a list"
    if len(row) != 3:
        return f"wrong length, {len(row)} numbers instead of 3"
    for x in row:
        if not _is_number(x):
            return f"wrong type, {_type_name(x)} is not a number"
    if not all(math.isfinite(x) for x in row):
        return "not finite"
    if not all(x > 0 for x in row) or row[0] > 1.0e12 or row[1] > 10.0 or row[2] > 10.0:
        return "out of range"
    return None


def check_fem_table(key: str, value: Any, problems: list[str],
                    min_rows: int = MIN_FEM_ROWS) -> tuple[FemRow, ...] | None:
    """The rows ``(M_k, dU_y, dU_z)`` of a FEM table as float triples, or None if it is bad.

    The one check of a FEM table, for the spec's ``fem_table`` and for
    :func:`~crane_model.api.equivalent_pedestal.equivalent_pedestal`: a list (tuple, array) of
    ``min_rows`` to :data:`MAX_ROWS` rows, each as :func:`_fem_row_fault` allows, M_k strictly
    increasing. Every problem found is appended to ``problems``, the rows named ``key[i]``.
    """
    expected = fem_table_expected(min_rows)
    value = _as_list(value)
    if not isinstance(value, list):
        problems.append(problem(key, f"wrong type, {_type_name(value)} is not a list", value,
                                expected))
        return None
    before = len(problems)
    if len(value) > MAX_ROWS:
        problems.append(problem(key, f"too many rows ({len(value)})", f"{len(value)} rows",
                                f"{expected}, at most {MAX_ROWS} rows"))
        return None
    if len(value) < min_rows:
        problems.append(problem(key, f"too few rows ({len(value)})", value, expected))
    rows: list[FemRow] = []
    last: tuple[int, float] | None = None  # (index, M_k) of the last good row
    for i, raw in enumerate(value):
        raw = _as_list(raw)
        if isinstance(raw, list):  # numpy scalars as plain numbers, also in the messages
            raw = [_as_list(x) if _is_number(x) else x for x in raw]
        fault = _fem_row_fault(raw)
        if fault is not None:
            problems.append(problem(f"{key}[{i}]", fault, raw, FEM_ROW_EXPECTED))
            continue
        row = (float(raw[0]), float(raw[1]), float(raw[2]))
        if last is not None and not row[0] > last[1]:
            problems.append(problem(f"{key}[{i}]", "M_k not strictly increasing", raw,
                                    f"M_k > {last[1]!r} (the M_k of row {last[0]})"))
        last = (i, row[0])
        rows.append(row)
    return tuple(rows) if len(problems) == before else None


def check_fem_flange(key: str, table: tuple[FemRow, ...], radius: float, radius_key: str,
                     problems: list[str]) -> None:
    """Append a problem for every row of a good FEM ``table`` (from :func:`check_fem_table`) whose
    dU_z is not below the flange radius ``radius`` (named ``radius_key``): eq. (35) needs dU_z < r."""
    for i, row in enumerate(table):
        if not row[2] < radius:
            problems.append(problem(f"{key}[{i}]", "dU_z not below the flange radius", list(row),
                                    f"dU_z < {radius_key} = {radius!r}"))


def _parse_fem_table(key: str, value: Any, rule: Rule,
                     problems: list[str]) -> tuple[FemRow, ...] | None:
    return check_fem_table(key, value, problems)


_PARSERS: dict[str, Callable[[str, Any, Rule, list[str]], Any]] = {
    "number": _parse_number,
    "integer": _parse_integer,
    "string": _parse_string,
    "vector": _parse_vector,
    "harmonics": _parse_harmonics,
    "fem_table": _parse_fem_table,
}


def _parse_table(prefix: str, table: dict, rules: dict[str, Rule],
                 problems: list[str], noun: str = "key") -> dict[str, Any]:
    """Check one table against its rules; return the clean values of the good keys."""
    dot = f"{prefix}." if prefix else ""
    for k in table:
        if k not in rules:
            problems.append(problem(f"{dot}{k}", f"unknown {noun}", k,
                                    "one of: " + ", ".join(rules)))
    clean = {}
    for k, rule in rules.items():
        value = table.get(k, _MISSING)
        if value is _MISSING:
            problems.append(problem(f"{dot}{k}", f"missing {noun}", value, rule.expected))
            continue
        parsed = _PARSERS[rule.kind](f"{dot}{k}", value, rule, problems)
        if parsed is not None:
            clean[k] = parsed
    return clean


# --------------------------------------------------------------------------
# Checks that need more than one value; they run on the clean values only.
# --------------------------------------------------------------------------


def _check_wall_thickness(clean: dict[str, dict[str, Any]], problems: list[str]) -> None:
    p = clean.get("pedestal", {})
    if "wall_thickness" in p and "outer_diameter" in p:
        half = p["outer_diameter"] / 2
        if not p["wall_thickness"] < half:
            problems.append(problem("pedestal.wall_thickness", "out of range",
                                    p["wall_thickness"], f"{WALL_EXPECTED} = {half!r}"))


def _check_fem_flange(clean: dict[str, dict[str, Any]], problems: list[str]) -> None:
    radius = clean.get("pedestal", {}).get("flange_radius")
    table = clean.get("equivalent_pedestal", {}).get("fem_table")
    if radius is None or table is None:
        return
    check_fem_flange("equivalent_pedestal.fem_table", table, radius, "pedestal.flange_radius", problems)


def _check_end_stops(clean: dict[str, dict[str, Any]], problems: list[str]) -> None:
    winch = clean.get("luffing_winch", {})
    if "minimum_boom_angle" in winch and "maximum_boom_angle" in winch \
            and not winch["minimum_boom_angle"] < winch["maximum_boom_angle"]:
        problems.append(problem("luffing_winch.minimum_boom_angle", "not below the upper end stop",
                                winch["minimum_boom_angle"],
                                f"< luffing_winch.maximum_boom_angle = {winch['maximum_boom_angle']!r}"))


def _check_drum_holds_its_wraps(clean: dict[str, dict[str, Any]], problems: list[str]) -> None:
    hoist = clean.get("hoist", {})
    if {"rope_length", "minimum_wraps", "drum_radius"} <= set(hoist):
        on_drum = hoist["minimum_wraps"] * 2 * math.pi * hoist["drum_radius"]
        if not on_drum < hoist["rope_length"]:
            problems.append(problem("hoist.minimum_wraps", "the wraps take the whole rope", hoist["minimum_wraps"],
                                    f"minimum_wraps * 2 pi drum_radius < rope_length = {hoist['rope_length']!r} m"))


CROSS_CHECKS: tuple[Callable[[dict[str, dict[str, Any]], list[str]], None], ...] = (
    _check_wall_thickness,
    _check_fem_flange,
    _check_end_stops,
    _check_drum_holds_its_wraps,
)


# --------------------------------------------------------------------------
# Merging and building.
# --------------------------------------------------------------------------


@lru_cache(maxsize=1)
def _default_data() -> dict[str, Any]:
    resource = files(__package__.rpartition(".")[0]) / "data" / "reference_crane.toml"  # crane_model/data
    return tomllib.loads(resource.read_text(encoding="utf-8"))


def _merge(base: dict[str, Any], layer: Any, label: str, problems: list[str]) -> None:
    """Merge one user layer over ``base`` in place, section by section."""
    if not isinstance(layer, dict):
        problems.append(problem(label, f"wrong type, {_type_name(layer)} is not a table", layer,
                                "a table of sections: " + ", ".join(RULES)))
        return
    for name, section in layer.items():
        if isinstance(section, dict) and isinstance(base.get(name), dict):
            base[name] = {**base[name], **section}
        else:
            base[name] = section


def _build(layers: list[tuple[str, Any]]) -> CraneSpec:
    try:
        return _build_unguarded(layers)
    except RecursionError as e:  # a value nested hundreds deep: copying or printing it recursed
        raise SpecError([problem(layers[-1][0] if layers else "<spec>", "nested too deep", "a recursion limit",
                                 "a crane spec (tables and lists a few levels deep)")]) from e


def _build_unguarded(layers: list[tuple[str, Any]]) -> CraneSpec:
    problems: list[str] = []
    data = copy.deepcopy(_default_data())
    for label, layer in layers:
        _merge(data, layer, label, problems)
    for name in data:
        if name not in RULES:
            problems.append(problem(name, "unknown section", name,
                                    "one of: " + ", ".join(RULES)))
    clean: dict[str, dict[str, Any]] = {}
    for name, rules in RULES.items():
        section = data.get(name, _MISSING)
        if not isinstance(section, dict):
            what = "missing section" if section is _MISSING else (
                f"wrong type, {_type_name(section)} is not a table")
            problems.append(problem(name, what, section, "a table with keys: " + ", ".join(rules)))
            continue
        clean[name] = _parse_table(name, section, rules, problems)
    for check in CROSS_CHECKS:
        check(clean, problems)
    if problems:
        raise SpecError(problems)
    return CraneSpec(**{name: cls(**clean[name]) for name, cls in SECTION_TYPES.items()})


MAX_SPEC_BYTES = 10 * 1024**2  # a crane spec is a few kB


def _read_toml(path: str | os.PathLike) -> dict[str, Any]:
    """The spec file through the project's one guarded reader (crane_model.api.files), its refusals as the
    SpecError problems this loader has always given (a regular file, MAX_SPEC_BYTES, UTF-8, TOML)."""
    name = os.fspath(path)
    try:
        info = os.stat(name)
    except (OSError, ValueError) as e:
        reason = getattr(e, "strerror", None) or type(e).__name__
        raise SpecError([problem(str(name), "cannot read the spec file", reason, "a readable TOML file")]) from e
    if not stat.S_ISREG(info.st_mode):  # a FIFO or a device would block or never end
        raise SpecError([problem(str(name), "not a regular file", stat.filemode(info.st_mode),
                                 "a readable TOML file")])
    if info.st_size > MAX_SPEC_BYTES:
        raise SpecError([problem(str(name), "too large for a crane spec", f"{info.st_size} bytes",
                                 f"at most {MAX_SPEC_BYTES} bytes")])
    try:
        raw = guarded_files.read_bytes(name, what="crane spec", limit=MAX_SPEC_BYTES)
    except InputError as e:  # replaced or grown since the stat above
        raise SpecError([problem(str(name), "cannot read the spec file", str(e), "a readable TOML file")]) from e
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as e:
        raise SpecError([problem(str(name), "the spec file is not UTF-8 text", str(e),
                                 "a UTF-8 TOML file")]) from e
    try:
        return tomllib.loads(text)
    except RecursionError as e:
        raise SpecError([problem(str(name), "nested too deep", "a recursion limit",
                                 "a crane spec (tables and lists a few levels deep)")]) from e
    except tomllib.TOMLDecodeError as e:
        raise SpecError([problem(str(name), "TOML syntax error", str(e),
                                 "a valid TOML document")]) from e


def load_spec(path: str | os.PathLike | None = None,
              overrides: dict | None = None) -> CraneSpec:
    """Load a crane spec.

    ``path`` is a TOML file merged over the built-in reference crane (``None``: the
    reference crane alone); ``overrides`` is a nested dict such as
    ``{"luffing_rope": {"stiffness": 1e11}}`` merged after the file. Raises
    :class:`SpecError` listing every problem (or the one read/syntax problem).
    """
    layers: list[tuple[str, Any]] = []
    if path is not None:
        layers.append((os.fspath(path), _read_toml(path)))
    if overrides is not None:
        layers.append(("<overrides>", overrides))
    return _build(layers)


def spec_from_dict(data: dict) -> CraneSpec:
    """Build a validated spec from a (partial) nested dict merged over the defaults."""
    return _build([("<spec>", data)])


def _plain(value: Any) -> Any:
    if is_dataclass(value) and not isinstance(value, type):
        return {f.name: _plain(getattr(value, f.name)) for f in fields(value)}
    if isinstance(value, (tuple, list)):
        return [_plain(v) for v in value]
    return value


def spec_to_dict(spec: CraneSpec) -> dict[str, Any]:
    """The spec as nested dicts and lists of plain values (TOML/JSON-ready).

    ``spec_from_dict(spec_to_dict(spec)) == spec``.
    """
    return _plain(spec)


# --------------------------------------------------------------------------
# A tiny TOML emitter for the spec's value types.
# --------------------------------------------------------------------------

_BARE_KEY = re.compile(r"[A-Za-z0-9_-]+")


def _toml_string(s: str) -> str:
    escapes = {'"': '\\"', "\\": "\\\\", "\n": "\\n", "\t": "\\t", "\r": "\\r"}
    out = []
    for ch in s:
        if ch in escapes:
            out.append(escapes[ch])
        elif ord(ch) < 0x20 or ord(ch) == 0x7F:
            out.append(f"\\u{ord(ch):04X}")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


def _toml_key(key: str) -> str:
    return key if _BARE_KEY.fullmatch(key) else _toml_string(key)


def _toml_float(x: float) -> str:
    """Shortest round-trip form; large values in exponent form (2.1e+11, not 210000000000.0)."""
    text = repr(x)  # 31.9, 1e-05, 1e+16, inf, nan: all valid TOML floats
    if math.isfinite(x) and abs(x) >= 1e6 and "e" not in text:
        text = format(decimal.Decimal(text).normalize(), "e")
    return text


def _toml_value(value: Any, top: bool = False) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, numbers.Integral):
        return str(int(value))
    if isinstance(value, numbers.Real):
        return _toml_float(float(value))
    if isinstance(value, str):
        return _toml_string(value)
    if isinstance(value, dict):
        if not value:
            return "{}"
        return "{ " + ", ".join(f"{_toml_key(k)} = {_toml_value(v)}"
                                for k, v in value.items()) + " }"
    if isinstance(value, (list, tuple)):
        items = [_toml_value(v) for v in value]
        if top and value and all(isinstance(v, (list, tuple, dict)) for v in value):
            return "[\n" + "".join(f"  {item},\n" for item in items) + "]"
        return "[" + ", ".join(items) + "]"
    raise TypeError(f"cannot write {type(value).__name__} as TOML")


def dumps_spec(spec: CraneSpec) -> str:
    """The spec as a complete TOML document that :func:`load_spec` reads back equal."""
    lines = ["# Crane spec written by crane_model.api.spec.dumps_spec (SI units)."]
    for section, table in spec_to_dict(spec).items():
        lines += ["", f"[{_toml_key(section)}]"]
        lines += [f"{_toml_key(k)} = {_toml_value(v, top=True)}" for k, v in table.items()]
    return "\n".join(lines) + "\n"
