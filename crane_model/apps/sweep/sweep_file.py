"""The sweep file (TOML): load, validate, expand into cases, key every case (docs/sweep.md).

Every problem of a file is found before any case runs and reported together as one
:class:`SweepFileError` (a :class:`~crane_model.errors.SpecError`), each problem naming the key, the
value and the allowed range; keys the format does not know are refused by name.
Only the standard library at module level.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import os
import warnings
from collections.abc import Iterable, Mapping
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from ...api import files
from ...api.build import spec_digest
from ...api.compile import MAX_SEA_COMPONENTS
from ...api.discretization import parse_discretization
from ...api.spec import load_spec
from ...errors import InputError, SpecError, problem
from ...sea import geometry
from ...sea.vessel import MAX_RAO_BYTES, load_raos

CASE_FORMAT = "crane-sim-sweep-case/2"  # 2: deck height from the geometry, boom-tip V_C, C at lift-off
# changes whenever what a case computes changes: old results rerun
KEY_LENGTH = 20  # hex characters of a case key (80 bits)
# wave components per realisation: a lift of T s resolves frequencies 2 pi / T apart, so a 60 s lift
# tells apart about 20 across a spectrum's band (0.5 to 3 omega_p at Tp 8 s: 1.96 rad/s); 64 random
# ones give a Gaussian sea and that resolution three times over, at a third of the cost of 200
DEFAULT_COMPONENTS = 64
BUILT_IN_RAOS = ("psv", "crane_vessel", "fixed")
SPECTRA = ("jonswap", "pierson_moskowitz")
# a sweep file is settings and grid lists: a few hundred bytes, a grid of thousands of values a few tens of
# kB; 1 MB is far beyond any sweep and small enough that reading and parsing it takes milliseconds
MAX_SWEEP_BYTES = 1024 * 1024
# cells x seeds (the largest number of seeds for adaptive ones): about 0.8 s of a core each, so a
# million lifts are days on a workstation; refused before the grid is expanded (a 9 kB file of
# 58 million cells x 100000 seeds ended in a MemoryError)
MAX_CASES = 1_000_000
DISCRETIZATION_HINT = "a string KxWyJz, e.g. 'K3W3J3'"

# section -> key -> (required, description of the allowed range) ; the order here is the order of docs/sweep.md
KEYS: dict[str, tuple[str, ...]] = {
    "": ("sweep", "sea", "crane_vessel", "supply_vessel", "criteria"),
    "sweep": ("discretization", "duration", "seeds", "hook_speed", "hoist_start", "n_components",
              "output_step", "spec", "grid"),
    "sweep.grid": ("hs", "tp", "heading_deg", "load_mass"),
    "sea": ("spectrum", "gamma", "spreading_s"),
    "vessel": ("raos", "point", "location", "heading_deg", "length", "beam", "freeboard"),
    "criteria": ("design_dynamic_coefficient", "max_offlead_deg", "max_sidelead_deg", "alpha",
                 "characteristic_quantile", "confidence", "max_event_probability", "min_tension_fraction",
                 "hook_speed_rule"),
    "sweep.seeds": ("min", "max", "batch", "until"),
}
HOOK_SPEED_RULES = ("en13852", "dnv", "api2c", "none")  # the case rows' v_hook_required_<rule>; none: no H
SEED_STOP = ("criteria", "verdict")  # adaptive seeds stop when every criterion / the verdict is decided


class SweepFileError(SpecError):
    """A sweep file has one or more bad values; ``problems`` lists them, each naming the key, the value
    and the allowed range."""

    def __init__(self, problems: list[str], path: str = "<sweep>"):
        self.problems = list(problems)
        count = len(self.problems)
        head = f"{count} problem{'s' if count != 1 else ''} in the sweep file {path}:"
        Exception.__init__(self, "\n  ".join([head, *self.problems]))


@dataclass(frozen=True)
class Vessel:
    """One vessel of a sweep: ``raos`` is a built-in set name or an absolute file path; ``raos_digest``
    the SHA-256 of that file (empty for a built-in set); ``point`` (m, vessel axes) the pedestal foot or
    the landing spot; ``location`` (m) the vessel's reference point in the crane frame's x, y;
    ``heading_deg`` the vessel's heading (deg); ``length``, ``beam``, ``freeboard`` (m) the hull's box where
    the table gives them (None: the built-in set's, crane_model.sea.geometry, or unknown for a file)."""

    raos: str
    raos_digest: str = ""
    point: tuple[float, float, float] = (0.0, 0.0, 0.0)
    location: tuple[float, float] = (0.0, 0.0)
    heading_deg: float = 0.0
    length: float | None = None
    beam: float | None = None
    freeboard: float | None = None


@dataclass(frozen=True)
class Criteria:
    """The ``[criteria]`` of a sweep (docs/sweep.md; crane_model.apps.sweep.operability decides with them)."""

    design_dynamic_coefficient: float
    max_offlead_deg: float  # deg, on the absolute offlead
    max_sidelead_deg: float  # deg, on the absolute sidelead
    alpha: float = 1.0
    characteristic_quantile: float = 0.9  # the Gumbel quantile of the peak eta that E bounds
    confidence: float = 0.9  # of every one-sided bound (characteristic eta, Clopper-Pearson)
    max_event_probability: float = 0.1  # per lift, for C, S, O and L
    min_tension_fraction: float = 0.1  # of the static hook load m g, after lift-off (S)
    hook_speed_rule: str = "en13852"  # one of HOOK_SPEED_RULES (H)


@dataclass(frozen=True)
class AdaptiveSeeds:
    """``[sweep] seeds = { min, max, batch, until }``: every cell runs the seeds 0 .. min-1, then each
    cell not yet decided adds the next ``batch`` seeds until it is decided or has ``max``; ``until``:
    ``criteria`` (every criterion decided) or ``verdict`` (the verdict decided: cheaper)."""

    min: int
    max: int
    batch: int
    until: str = "criteria"


@dataclass(frozen=True)
class Case:
    """One lift of a sweep: the grid point and seed, and every shared setting, as plain values
    (picklable, so a Dask worker anywhere can run it)."""

    hs: float
    tp: float
    heading_deg: float
    load_mass: float
    hook_speed: float
    seed: int
    discretization: str
    duration: float
    hoist_start: float
    n_components: int
    output_step: float
    spectrum: str
    gamma: float | None
    spreading_s: float | None
    crane_vessel: Vessel
    supply_vessel: Vessel
    spec: str | None = None  # crane spec TOML (absolute path) merged over the reference crane; None: the reference
    spec_digest: str = ""  # SHA-256 of the crane spec's canonical JSON (crane_model.api.build.spec_digest)


@dataclass(frozen=True)
class Sweep:
    path: str
    discretization: str
    duration: float
    seeds: tuple[int, ...]
    hook_speed: tuple[float, ...]
    hoist_start: float
    n_components: int
    output_step: float
    spec: str | None
    hs: tuple[float, ...]
    tp: tuple[float, ...]
    heading_deg: tuple[float, ...]
    load_mass: tuple[float, ...]
    spectrum: str
    gamma: float | None
    spreading_s: float | None
    crane_vessel: Vessel
    supply_vessel: Vessel
    criteria: Criteria
    raw: dict[str, Any] = field(default_factory=dict, compare=False, repr=False)
    adaptive: AdaptiveSeeds | None = None  # seeds until decided; then ``seeds`` is the first round 0 .. min-1
    notes: tuple[str, ...] = field(default=(), compare=False)  # what the checks could not check (geometry)


# --------------------------------------------------------------------------- validation helpers


class _Checker:
    def __init__(self) -> None:
        self.problems: list[str] = []

    def bad(self, key: str, what: str, value: Any, expected: str) -> None:
        self.problems.append(problem(key, what, value, expected))

    def table(self, data: Mapping[str, Any], key: str, required: bool = True) -> Mapping[str, Any]:
        value = data.get(key.rpartition(".")[2])
        if value is None:
            if required:
                self.bad(key, "missing section", None, f"a [{key}] table")
            return {}
        if not isinstance(value, Mapping):
            self.bad(key, "not a table", value, f"a [{key}] table")
            return {}
        return value

    def unknown(self, data: Mapping[str, Any], prefix: str, allowed: tuple[str, ...]) -> None:
        for name in data:
            if name not in allowed:
                key = f"{prefix}.{name}" if prefix else name
                self.bad(key, "unknown key", data[name], "one of " + ", ".join(allowed))

    def number(self, data: Mapping[str, Any], key: str, low: float, high: float, *, default: Any = ...,
               low_open: bool = False, integer: bool = False, unit: str = "", high_open: bool = False) -> Any:
        name = key.rpartition(".")[2]
        if name not in data:
            if default is ...:
                self.bad(key, "missing key", None, _range(low, high, low_open, integer, unit, high_open))
                return None
            return default
        return self.check_number(data[name], key, low, high, low_open=low_open, integer=integer, unit=unit,
                                 high_open=high_open)

    def check_number(self, value: Any, key: str, low: float, high: float, *, low_open: bool = False,
                     integer: bool = False, unit: str = "", high_open: bool = False) -> Any:
        expected = _range(low, high, low_open, integer, unit, high_open)
        if isinstance(value, bool) or not isinstance(value, int if integer else (int, float)):
            self.bad(key, "not an integer" if integer else "not a number", value, expected)
            return None
        if (not math.isfinite(value) or value < low or value > high or (low_open and value == low)
                or (high_open and value == high)):
            self.bad(key, "out of range", value, expected)
            return None
        return int(value) if integer else float(value)

    def numbers(self, data: Mapping[str, Any], key: str, low: float, high: float, *, low_open: bool = False,
                unit: str = "", integer: bool = False, default: Any = ...) -> tuple | None:
        """A non-empty list of numbers (a single number is a list of one), no repeats."""
        name = key.rpartition(".")[2]
        if name not in data:
            if default is ...:
                self.bad(key, "missing key", None, "a list of " + _range(low, high, low_open, integer, unit))
                return None
            return default
        raw = data[name]
        values = raw if isinstance(raw, list) else [raw]
        if not values:
            self.bad(key, "empty list", raw, "a list of " + _range(low, high, low_open, integer, unit))
            return None
        out = []
        for i, v in enumerate(values):
            checked = self.check_number(v, f"{key}[{i}]" if isinstance(raw, list) else key, low, high,
                                        low_open=low_open, integer=integer, unit=unit)
            if checked is None:
                return None
            out.append(checked)
        if len(set(out)) != len(out):
            self.bad(key, "repeated values", raw, "distinct values")
            return None
        return tuple(out)

    def choice(self, data: Mapping[str, Any], key: str, allowed: tuple[str, ...], default: str) -> str:
        name = key.rpartition(".")[2]
        value = data.get(name, default)
        if value not in allowed:
            self.bad(key, "not one of the choices", value, "one of " + ", ".join(allowed))
            return default
        return value

    def vector(self, data: Mapping[str, Any], key: str, size: int, limit: float, default: tuple) -> tuple:
        name = key.rpartition(".")[2]
        if name not in data:
            return default
        raw = data[name]
        expected = f"a list of {size} numbers in m, each within +/-{limit:g}"
        if not isinstance(raw, list) or len(raw) != size:
            self.bad(key, f"not a list of {size} numbers", raw, expected)
            return default
        out = []
        for v in raw:
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or abs(v) > limit:
                self.bad(key, "bad component", raw, expected)
                return default
            out.append(float(v))
        return tuple(out)


def _range(low: float, high: float, low_open: bool, integer: bool, unit: str, high_open: bool = False) -> str:
    kind = "an integer" if integer else "a number"
    unit = f" {unit}" if unit else ""
    return f"{kind} in {'(' if low_open else '['}{low:g}, {high:g}{')' if high_open else ']'}{unit}"


def _resolved(base: Path, name: str) -> Path | None:
    """``base / name`` resolved when something exists there (a file, or a FIFO the reader refuses by name);
    None for nothing there or a name no path can have (a NUL byte, too long)."""
    try:
        path = (base / name).resolve()
        os.stat(path)
    except (OSError, ValueError, RuntimeError):  # RuntimeError: a symlink loop (Python 3.11)
        return None
    return path


def _checked_raos(c: _Checker, key: str, raos: str, path: Path) -> str:
    """The SHA-256 of the RAO file ``path``, read and validated now (crane_model.sea.vessel.load_raos) so a
    bad table is a problem of the sweep file, reported before any case runs; "" (and a problem) when bad."""

    try:
        data = files.read_bytes(path, what=key, limit=MAX_RAO_BYTES)
        load_raos(path)
    except InputError as err:
        c.bad(key, f"not a valid RAO table ({err})", raos, "an RAO table as docs/sea.md describes")
        return ""
    return hashlib.sha256(data).hexdigest()


def _vessel(c: _Checker, data: Mapping[str, Any], section: str, base: Path) -> Vessel:
    table = c.table(data, section)
    c.unknown(table, section, KEYS["vessel"])
    raos = table.get("raos")
    expected = f"a built-in set ({', '.join(BUILT_IN_RAOS)}) or an RAO file path relative to the sweep file"
    digest = ""
    if not table:
        return Vessel("fixed")
    if not isinstance(raos, str) or not raos:
        c.bad(f"{section}.raos", "missing key" if raos is None else "not a string", raos, expected)
        raos = "fixed"
    elif raos not in BUILT_IN_RAOS:
        path = _resolved(base, raos)
        if path is None:
            c.bad(f"{section}.raos", "no such file", raos, expected + f" (looked for {path})")
            raos = "fixed"
        else:
            digest = _checked_raos(c, f"{section}.raos", raos, path)
            raos = str(path) if digest else "fixed"
    return Vessel(raos=raos, raos_digest=digest,
                  point=c.vector(table, f"{section}.point", 3, 500.0, (0.0, 0.0, 0.0)),
                  location=c.vector(table, f"{section}.location", 2, 5000.0, (0.0, 0.0)),
                  heading_deg=c.number(table, f"{section}.heading_deg", -360.0, 360.0, default=0.0, unit="deg")
                  or 0.0,
                  length=c.number(table, f"{section}.length", 0.0, 1000.0, default=None, low_open=True, unit="m"),
                  beam=c.number(table, f"{section}.beam", 0.0, 500.0, default=None, low_open=True, unit="m"),
                  freeboard=c.number(table, f"{section}.freeboard", -50.0, 100.0, default=None, unit="m"))


def _reference_xy(vessel: Vessel) -> tuple[float, float]:
    """The x, y of the RAO reference point in vessel axes: on the origin's vertical for the built-in sets
    and ``fixed``; read from an RAO file."""
    if vessel.raos in BUILT_IN_RAOS:
        return 0.0, 0.0

    ref = load_raos(vessel.raos).reference_point
    return float(ref[0]), float(ref[1])


FOOT_TOLERANCE = 0.01  # m: the pedestal foot may sit this far from {0}'s origin (rounding of the file's numbers)


def _check_geometry(c: _Checker, crane: Vessel, supply: Vessel) -> list[str]:
    """The pedestal foot at {0}'s origin and the two hulls apart (crane_model.sea.geometry); returns notes on
    what could not be checked (a hull of unknown dimensions)."""

    def reference(name: str, vessel: Vessel) -> tuple[float, float] | None:
        try:
            return _reference_xy(vessel)
        except (InputError, OSError) as err:
            c.bad(f"{name}.raos", "RAO file unreadable", str(err)[:300], "an RAO table (docs/sea.md)")
            return None

    refs: dict[str, tuple[float, float] | None] = {"crane_vessel": reference("crane_vessel", crane)}
    if refs["crane_vessel"] is None:
        return []
    offset = geometry.foot_offset(crane, refs["crane_vessel"])
    if offset > FOOT_TOLERANCE:
        x, y = geometry.to_frame0(crane, crane.point[:2], refs["crane_vessel"])
        c.bad("crane_vessel.location", "the pedestal foot is not at the crane frame's origin", list(crane.location),
              f"a location that puts crane_vessel.point at (0, 0) of the crane frame (it is at ({x:.3g}, {y:.3g}) m)")
    hulls = {"crane_vessel": geometry.hull_of(crane), "supply_vessel": geometry.hull_of(supply)}
    unknown = [name for name, hull in hulls.items() if hull is None]
    if unknown:
        return [f"hull overlap not checked: the hull of {' and '.join(unknown)} is unknown (give length, beam and "
                f"freeboard in its table)"]
    refs["supply_vessel"] = reference("supply_vessel", supply)  # read only where the hull is known
    if refs["supply_vessel"] is None:
        return []
    prints = {name: geometry.footprint(v, hulls[name], refs[name])
              for name, v in (("crane_vessel", crane), ("supply_vessel", supply))}
    if geometry.overlap(prints["crane_vessel"], prints["supply_vessel"]):
        c.bad("supply_vessel.location", "the hulls of crane_vessel and supply_vessel overlap", list(supply.location),
              "a location and heading_deg that keep the two hulls' footprints apart in the crane frame (crane_vessel "
              f"{hulls['crane_vessel'].length:g} x {hulls['crane_vessel'].beam:g} m at {list(crane.location)}, "
              f"heading {crane.heading_deg:g} deg; supply_vessel {hulls['supply_vessel'].length:g} x "
              f"{hulls['supply_vessel'].beam:g} m at {list(supply.location)}, heading {supply.heading_deg:g} deg)")
    return []


# --------------------------------------------------------------------------- the file


def load_sweep(path: str | os.PathLike) -> Sweep:
    """Load and validate a sweep file; :class:`SpecError` lists every problem (key, value, range);
    :class:`InputError` for a file that cannot be read or is not TOML."""
    path = Path(path)
    data = files.read_toml(path, what="sweep file", limit=MAX_SWEEP_BYTES)  # regular, bounded, UTF-8 TOML
    return parse_sweep(data, base=path.resolve().parent, path=str(path))


def parse_sweep(data: Mapping[str, Any], base: str | os.PathLike = ".", path: str = "<sweep>") -> Sweep:
    """Validate the parsed TOML ``data`` of a sweep file (file paths relative to ``base``)."""
    base = Path(base)
    c = _Checker()
    c.unknown(data, "", KEYS[""])
    sweep = c.table(data, "sweep")
    c.unknown(sweep, "sweep", KEYS["sweep"])
    discretization = sweep.get("discretization", "K3W3J3")
    try:

        discretization = parse_discretization(discretization).name if isinstance(discretization, str) else None
    except (InputError, SpecError, ValueError):
        discretization = None
    if discretization is None:
        c.bad("sweep.discretization", "not a discretization", sweep.get("discretization"), DISCRETIZATION_HINT)
    duration = c.number(sweep, "sweep.duration", 0.0, 3600.0, low_open=True, unit="s")
    hoist_start = c.number(sweep, "sweep.hoist_start", 0.0, 3600.0, default=0.0, unit="s")
    if duration is not None and hoist_start is not None and hoist_start >= duration:
        c.bad("sweep.hoist_start", "not before the end of the lift", hoist_start,
              f"a number in [0, {duration:g}) s (below sweep.duration)")
    seeds_raw = sweep.get("seeds")
    seeds: tuple[int, ...] | None
    adaptive: AdaptiveSeeds | None = None
    if isinstance(seeds_raw, list):
        seeds = c.numbers(sweep, "sweep.seeds", 0, 2**63 - 1, integer=True)
    elif isinstance(seeds_raw, Mapping):
        adaptive = _adaptive_seeds(c, seeds_raw)
        seeds = tuple(range(adaptive.min)) if adaptive else None
    else:
        count = c.number(sweep, "sweep.seeds", 1, 100000, integer=True)
        seeds = tuple(range(count)) if count is not None else None
    hook_speed = c.numbers(sweep, "sweep.hook_speed", 0.0, 5.0, low_open=True, unit="m/s")
    n_components = c.number(sweep, "sweep.n_components", 1, MAX_SEA_COMPONENTS, default=DEFAULT_COMPONENTS,
                            integer=True)
    output_step = c.number(sweep, "sweep.output_step", 0.0, 1.0, default=0.01, low_open=True, unit="s")
    spec = sweep.get("spec")
    spec_path: str | None = None
    if spec is not None:
        candidate = _resolved(base, spec) if isinstance(spec, str) and spec else None
        if candidate is None:
            c.bad("sweep.spec", "no such file", spec, "a crane spec TOML path relative to the sweep file")
        else:

            try:
                load_spec(candidate)
            except (SpecError, InputError) as err:
                c.bad("sweep.spec", f"not a valid crane spec ({err})", spec, "a crane spec TOML (docs/spec-format.md)")
            else:
                spec_path = str(candidate)

    grid = c.table(sweep, "sweep.grid")
    c.unknown(grid, "sweep.grid", KEYS["sweep.grid"])
    hs = c.numbers(grid, "sweep.grid.hs", 0.0, 20.0, unit="m") if grid else None
    tp = c.numbers(grid, "sweep.grid.tp", 1.0, 30.0, unit="s") if grid else None
    heading = c.numbers(grid, "sweep.grid.heading_deg", -360.0, 360.0, unit="deg", default=(0.0,)) if grid else None
    load_mass = c.numbers(grid, "sweep.grid.load_mass", 0.0, 1.0e6, low_open=True, unit="kg") if grid else None

    sea = c.table(data, "sea")
    c.unknown(sea, "sea", KEYS["sea"])
    spectrum = sea.get("spectrum", "jonswap")
    if spectrum not in SPECTRA:
        c.bad("sea.spectrum", "unknown spectrum", spectrum, " or ".join(SPECTRA))
    gamma = c.number(sea, "sea.gamma", 1.0, 10.0, default=None)
    if gamma is not None and spectrum == "pierson_moskowitz":
        c.bad("sea.gamma", "given for a Pierson-Moskowitz sea", gamma, "no gamma (it is JONSWAP's)")
    spreading = c.number(sea, "sea.spreading_s", 0.0, 100.0, default=None, low_open=True)

    crane_vessel = _vessel(c, data, "crane_vessel", base)
    supply_vessel = _vessel(c, data, "supply_vessel", base)
    geometry_notes = [] if c.problems else _check_geometry(c, crane_vessel, supply_vessel)
    for note in geometry_notes:
        warnings.warn(f"{path}: {note}", stacklevel=2)

    crit = c.table(data, "criteria")
    c.unknown(crit, "criteria", KEYS["criteria"])
    design = c.number(crit, "criteria.design_dynamic_coefficient", 1.0, 5.0, low_open=True) if crit else None
    offlead = c.number(crit, "criteria.max_offlead_deg", 0.0, 90.0, low_open=True, unit="deg") if crit else None
    sidelead = c.number(crit, "criteria.max_sidelead_deg", 0.0, 90.0, low_open=True, unit="deg") if crit else None
    alpha = c.number(crit, "criteria.alpha", 1.0, 3.0, default=1.0) if crit else None
    defaults = Criteria(1.0, 1.0, 1.0)
    quantile = c.number(crit, "criteria.characteristic_quantile", 0.5, 0.999, low_open=True,
                        default=defaults.characteristic_quantile)
    confidence = c.number(crit, "criteria.confidence", 0.5, 0.999, default=defaults.confidence)
    max_event = c.number(crit, "criteria.max_event_probability", 0.0, 0.5, low_open=True,
                         default=defaults.max_event_probability)
    min_tension = c.number(crit, "criteria.min_tension_fraction", 0.0, 1.0, high_open=True,
                           default=defaults.min_tension_fraction)
    rule = c.choice(crit, "criteria.hook_speed_rule", HOOK_SPEED_RULES, defaults.hook_speed_rule)
    if rule == "dnv":
        # accepted (the interface names it) but never silently passed: no public text of DNV-ST-0378 gave a
        # minimum hoisting speed (crane_model.sea.standards), so the rows carry none and H stays undecided
        geometry_notes.append("criteria.hook_speed_rule = 'dnv': DNV-ST-0378's minimum hoisting speed could not "
                              "be checked against a public source, so the rows carry none and H is undecided "
                              "(U) in every cell; choose en13852 or api2c for a decided hook-speed criterion")
        warnings.warn(f"{path}: {geometry_notes[-1]}", stacklevel=2)

    if hook_speed and hs and tp and heading and load_mass and seeds:
        runs = adaptive.max if adaptive else len(seeds)
        cases = math.prod(map(len, (hs, tp, heading, load_mass, hook_speed))) * runs
        if cases > MAX_CASES:
            c.bad("sweep.grid", "too many cases", f"{cases} (cells x {runs} seeds)",
                  f"at most {MAX_CASES} cases; split the sweep or take fewer values or seeds")
    if c.problems:
        raise SweepFileError(c.problems, path)
    assert discretization and duration and seeds and hook_speed and hs and tp and heading and load_mass
    return Sweep(path=path, discretization=discretization, duration=duration, seeds=seeds, hook_speed=hook_speed,
                 hoist_start=hoist_start, n_components=n_components, output_step=output_step, spec=spec_path,
                 hs=hs, tp=tp, heading_deg=heading, load_mass=load_mass, spectrum=spectrum, gamma=gamma,
                 spreading_s=spreading, crane_vessel=crane_vessel, supply_vessel=supply_vessel,
                 criteria=Criteria(design, offlead, sidelead, alpha, characteristic_quantile=quantile,
                                   confidence=confidence, max_event_probability=max_event,
                                   min_tension_fraction=min_tension, hook_speed_rule=rule),
                 raw=dict(data), adaptive=adaptive, notes=tuple(geometry_notes))


def _adaptive_seeds(c: _Checker, table: Mapping[str, Any]) -> AdaptiveSeeds | None:
    """``[sweep] seeds = { min, max, batch = min, until = "criteria" }`` (docs/sweep.md)."""
    c.unknown(table, "sweep.seeds", KEYS["sweep.seeds"])
    low = c.number(table, "sweep.seeds.min", 1, 100000, integer=True)
    high = c.number(table, "sweep.seeds.max", 1, 100000, integer=True)
    if low is not None and high is not None and high < low:
        c.bad("sweep.seeds.max", "below sweep.seeds.min", high, f"an integer in [{low}, 100000] (>= sweep.seeds.min)")
        return None
    batch = c.number(table, "sweep.seeds.batch", 1, 100000, integer=True, default=low)
    until = c.choice(table, "sweep.seeds.until", SEED_STOP, SEED_STOP[0])
    if low is None or high is None or batch is None:
        return None
    return AdaptiveSeeds(min=low, max=high, batch=batch, until=until)


# --------------------------------------------------------------------------- cases and their keys


def _spec_digest(spec_path: str | None) -> str:

    return spec_digest(load_spec(spec_path))


def grid_cells(sweep: Sweep) -> list[tuple[float, float, float, float, float]]:
    """The sweep's cells (hs, tp, heading_deg, load_mass, hook_speed) in grid order."""
    return list(itertools.product(sweep.hs, sweep.tp, sweep.heading_deg, sweep.load_mass, sweep.hook_speed))


def cell_cases(sweep: Sweep, cell: tuple[float, float, float, float, float], seeds: Iterable[int],
               spec_digest: str | None = None) -> list[Case]:
    """The cases of one cell for ``seeds`` (``spec_digest``: the crane spec's, computed when None)."""
    digest = _spec_digest(sweep.spec) if spec_digest is None else spec_digest
    hs, tp, heading, mass, speed = cell
    return [Case(hs=hs, tp=tp, heading_deg=heading, load_mass=mass, hook_speed=speed, seed=seed,
                 discretization=sweep.discretization, duration=sweep.duration, hoist_start=sweep.hoist_start,
                 n_components=sweep.n_components, output_step=sweep.output_step, spectrum=sweep.spectrum,
                 gamma=sweep.gamma, spreading_s=sweep.spreading_s, crane_vessel=sweep.crane_vessel,
                 supply_vessel=sweep.supply_vessel, spec=sweep.spec, spec_digest=digest)
            for seed in seeds]


def expand_cases(sweep: Sweep, seeds: Iterable[int] | None = None) -> list[Case]:
    """Every case of the sweep in grid order: hs, then tp, heading, load mass, hook speed, seed
    (``seeds``: these instead of the sweep's; for adaptive seeds the sweep's are the first round)."""
    digest = _spec_digest(sweep.spec)
    chosen = tuple(sweep.seeds if seeds is None else seeds)
    return [case for cell in grid_cells(sweep) for case in cell_cases(sweep, cell, chosen, digest)]


def case_values(case: Case) -> dict[str, Any]:
    """What fixes a case's result, as plain JSON values: every field but the file paths, whose
    contents count through their digests (a moved file keeps its cases' keys), and the hulls' dimensions,
    which only the overlap check reads (the deck height is in the points' z)."""
    values = asdict(case)
    values.pop("spec")
    for vessel in ("crane_vessel", "supply_vessel"):
        if values[vessel]["raos_digest"]:
            values[vessel]["raos"] = "file"
        for key in ("length", "beam", "freeboard"):  # the hull's box only feeds the overlap check
            values[vessel].pop(key)
    values["format"] = CASE_FORMAT
    return values


def case_key(case: Case) -> str:
    """The case's key: the first KEY_LENGTH hex characters of the SHA-256 of its values' canonical JSON."""
    text = json.dumps(case_values(case), sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()[:KEY_LENGTH]
