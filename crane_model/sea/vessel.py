"""Vessel motions from response amplitude operators (RAOs): tables, readers, and the motion of a point.

Conventions (docs/sea.md has them in full):

* Vessel axes: x forward, y to port, z up; rotations roll, pitch, yaw are right-handed about x, y, z
  (positive pitch puts the bow down). The six degrees of freedom are ordered surge, sway, heave, roll,
  pitch, yaw.
* ``Raos.heading``: the direction the waves travel toward, relative to the vessel's x axis, counter-
  clockwise (0 = following waves, pi = head waves, pi/2 = waves travelling toward port, i.e. coming
  from starboard).
* Phase lead: with the wave elevation at the vessel's reference point eta(t) = a cos(omega t + phi), the
  response of degree of freedom d is |RAO_d| a cos(omega t + phi + phase_d).
* Capytaine writes complex amplitudes with the time factor exp(-i omega t): x(t) = Re(X exp(-i omega t)),
  and its incoming wave has the complex elevation exp(i k (x cos beta + y sin beta)), so unit
  amplitude and zero phase at the origin, travelling toward beta (its ``wave_direction`` is our
  heading). Then x(t) = |X| cos(omega t - arg X): our phase_d = -arg(X_d). The reader does this sign
  flip; ``tests/crane_model/sea/test_vessel.py`` checks it on a dataset with a known complex value.

Interpolation (``vessel_response``): the complex RAO is interpolated linearly in omega and periodically
(linearly between the two neighbouring tabulated headings, across 2 pi) in heading. Above the highest
tabulated omega it is zero (short waves do not move the hull). Below the lowest tabulated omega_1 it
blends into its long-wave limit L(omega, beta) (``long_wave_limit``: the hull follows the water surface
of a wave much longer than itself), for the relative heading beta, with this module's phase lead:

* surge -i cos(beta), sway -i sin(beta): the horizontal particle motion a sin(omega t) at the surface
  under the elevation a cos(omega t), amplitude 1 along the travel direction, 90 deg behind it;
* heave 1 (in phase: the hull rides the wave up and down);
* roll -i k sin(beta), pitch +i k cos(beta), k = omega^2 / g: the wave slope. The surface
  a cos(omega t - k (x cos beta + y sin beta)) has the slopes d eta/dx = a k cos(beta) sin(omega t)
  and d eta/dy = a k sin(beta) sin(omega t); positive roll lifts the port side (+y), so roll = d eta/dy,
  and positive pitch puts the bow (+x) down, so pitch = -d eta/dx;
* yaw 0.

The blend is RAO(omega) = L(omega) + (RAO(omega_1) - L(omega_1)) (omega / omega_1)^p, with p = 2 for
surge, sway, heave and yaw and p = 4 for roll and pitch: continuous at omega_1, and the departure from the
limit relative to it falls as omega^2, as a quasi-static response's dynamic amplification
1 / (1 - omega^2 / omega_n^2) - 1 ~ omega^2 / omega_n^2 does.

Extras: reading Capytaine's NetCDF needs xarray (and h5netcdf or netCDF4), the ``raos`` extra; they are
imported inside the functions that need them, through ``require_extra``, which names the extra.
"""

from __future__ import annotations

import csv
import functools
import importlib
import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..api import files
from ..errors import InputError

G = 9.81
DOFS = ("surge", "sway", "heave", "roll", "pitch", "yaw")
CAPYTAINE_DOFS = ("Surge", "Sway", "Heave", "Roll", "Pitch", "Yaw")
COLUMNS = ("dof", "omega", "heading_deg", "amplitude", "phase_deg")
DATA = Path(__file__).with_name("data")
BUILT_IN = ("psv", "crane_vessel")
# an RAO table of 6 dofs x 200 frequencies x 72 headings is ~4 MB of CSV; a table a hundred times that is
# no vessel's, and the reader holds the whole file in memory (NetCDF: the dataset is loaded whole)
MAX_RAO_BYTES = 64 * 1024 * 1024
TOML_KEYS = ("name", "reference_point", "rao")  # the top level of an RAO TOML table (docs/sea.md)
# a decimal number in ASCII (float() also takes "1_0", non-ASCII digits such as "１" and "nan"/"inf")
_NUMBER = re.compile(r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?", re.ASCII)
_NON_FINITE = re.compile(r"[+-]?(?:inf|infinity|nan)", re.ASCII | re.IGNORECASE)
EXTRA_OF = {"xarray": "raos", "capytaine": "raos", "h5netcdf": "raos"}


def require_extra(module: str) -> Any:
    """Import ``module``, an optional dependency, or fail with an ImportError naming its extra."""
    try:
        return importlib.import_module(module)
    except ImportError as error:
        extra = EXTRA_OF.get(module.partition(".")[0], "raos")
        raise ImportError(f"{module} is needed here: it comes with the `{extra}` extra "
                          f"(pip install 'offshore-crane-sim[{extra}]')") from error


def strict_float(text: str, *, finite: bool = True) -> float | None:
    """The number a table cell spells in ASCII (``1``, ``-2.5e3``; with ``finite=False`` also inf and nan),
    else None: what ``float`` would coerce (``1_0``, ``１``, surrounding junk) is not a number here."""
    text = text.strip()
    if _NUMBER.fullmatch(text) or (not finite and _NON_FINITE.fullmatch(text)):
        value = float(text)
        return value if math.isfinite(value) or not finite else None
    return None


@dataclass(frozen=True)
class Raos:
    """A vessel's RAO table.

    omega (F,) rad/s, strictly increasing; heading (H,) rad in [0, 2 pi), strictly increasing (wave
    heading relative to the vessel x axis, travelling toward); amplitude (6, F, H), m/m for surge, sway,
    heave, rad/m for roll, pitch, yaw; phase (6, F, H) rad, a phase lead on the wave elevation at
    ``reference_point`` (3,) m, in vessel axes, the point whose translations the table gives and about
    which the rotations are taken.
    """

    omega: np.ndarray
    heading: np.ndarray
    amplitude: np.ndarray
    phase: np.ndarray
    reference_point: np.ndarray
    name: str = ""

    def __post_init__(self):
        # copies, frozen below: the caller's arrays stay theirs
        omega = np.array(self.omega, dtype=float).reshape(-1)
        heading = np.array(self.heading, dtype=float).reshape(-1)
        amplitude = np.array(self.amplitude, dtype=float)
        phase = np.array(self.phase, dtype=float)
        ref = np.array(self.reference_point, dtype=float).reshape(-1)
        where = f"RAOs {self.name!r}" if self.name else "RAOs"
        if omega.size and (not np.all(np.isfinite(omega)) or np.any(omega <= 0) or np.any(np.diff(omega) <= 0)):
            raise InputError(f"{where}: `omega` must be positive and strictly increasing, got {omega}")
        if heading.size == 0 and omega.size:
            raise InputError(f"{where}: `heading` is empty; expected at least one heading")
        if heading.size and (np.any(heading < 0) or np.any(heading >= 2 * math.pi) or np.any(np.diff(heading) <= 0)):
            raise InputError(f"{where}: `heading` must be strictly increasing in [0, 2 pi) rad, got {heading}")
        shape = (6, omega.size, heading.size)
        for key, value in (("amplitude", amplitude), ("phase", phase)):
            if value.shape != shape:
                raise InputError(f"{where}: `{key}` has shape {value.shape}; expected {shape}")
            if not np.all(np.isfinite(value)):
                raise InputError(f"{where}: `{key}` has non-finite values")
        if np.any(amplitude < 0):
            raise InputError(f"{where}: `amplitude` has negative values; expected >= 0")
        if ref.shape != (3,) or not np.all(np.isfinite(ref)):
            raise InputError(f"{where}: `reference_point` must be 3 finite numbers, got {self.reference_point}")
        for key, value in (("omega", omega), ("heading", heading), ("amplitude", amplitude), ("phase", phase),
                           ("reference_point", ref)):
            value.flags.writeable = False
            object.__setattr__(self, key, value)

    @property
    def complex(self) -> np.ndarray:
        """amplitude * exp(i phase), (6, F, H): response = Re(RAO a exp(i (omega t + phi)))."""
        return self.amplitude * np.exp(1j * self.phase)


def fixed(name: str = "fixed") -> Raos:
    """A vessel that does not move (no frequencies tabulated: every response is zero)."""
    return Raos(np.zeros(0), np.zeros(1), np.zeros((6, 0, 1)), np.zeros((6, 0, 1)), np.zeros(3), name)


# --------------------------------------------------------------------------- readers


def load_raos(source: Any, *, reference_point: Any = None, name: str | None = None) -> Raos:
    """RAOs from ``source``: a built-in name ("psv", "crane_vessel"), "fixed", a CSV or TOML table
    (docs/sea.md), a NetCDF file of Capytaine (``.nc``) or an xarray Dataset from Capytaine's
    ``assemble_dataset`` / ``fill_dataset`` (with an ``RAO`` variable, or excitation and radiation
    results plus ``inertia_matrix`` and ``hydrostatic_stiffness``). A Raos is returned as it is."""
    if isinstance(source, Raos):
        return source
    if isinstance(source, str) and source == "fixed":
        return fixed()
    if isinstance(source, str) and source in BUILT_IN:
        return built_in_raos(source)
    if hasattr(source, "data_vars"):  # an xarray Dataset
        return raos_from_capytaine(source, name=name or "", reference_point=reference_point)
    path = Path(source)
    if not path.exists():
        raise InputError(f"RAO source {str(source)!r}: no such file and not a built-in vessel; expected one of "
                         f"{', '.join(('fixed', *BUILT_IN))} or a .csv, .toml or .nc file")
    if not files.is_regular(path):  # a FIFO or a device: refused by name before any reader (or xarray) opens it
        files.read_bytes(path, what="RAO file", limit=MAX_RAO_BYTES)
    suffix = path.suffix.lower()
    if suffix == ".csv":
        return read_raos_csv(path)
    if suffix == ".toml":
        return read_raos_toml(path)
    if suffix in (".nc", ".nc4", ".h5", ".netcdf"):
        xr = require_extra("xarray")
        size = path.stat().st_size
        if size > MAX_RAO_BYTES:
            raise InputError(f"`RAO file`: too large, got {str(path)!r} of {size} bytes; expected at most "
                             f"{MAX_RAO_BYTES} bytes")
        try:
            with xr.open_dataset(path) as dataset:
                dataset = dataset.load()
        except Exception as error:  # noqa: BLE001 - any reader failure is a bad file
            raise InputError(f"{path}: not a readable NetCDF dataset ({error})") from error
        return raos_from_capytaine(dataset, name=name or path.stem, reference_point=reference_point, where=str(path))
    raise InputError(f"{path}: unknown RAO file type {suffix!r}; expected .csv, .toml or .nc")


def _from_rows(rows: list[tuple[int, dict[str, Any]]], where: str, name: str, reference_point: Any,
               row_label: str) -> Raos:
    """A Raos from table rows with the COLUMNS keys, checking every value and the grid. A row's values are
    the CSV's cells (text: each must spell a finite number in ASCII) or the TOML's values (each a number,
    never a bool or a string: nothing is coerced); a key or column outside COLUMNS is refused by name."""
    if not rows:
        raise InputError(f"{where}: no rows; expected columns {', '.join(COLUMNS)}")
    parsed = []
    for number, row in rows:
        unknown = [c for c in row if c not in COLUMNS]
        if unknown:
            raise InputError(f"{where}: {row_label} {number}: unknown key `{unknown[0]}`; expected only "
                             f"{', '.join(COLUMNS)}")
        missing = [c for c in COLUMNS if c not in row or row[c] is None or row[c] == ""]
        if missing:
            raise InputError(f"{where}: {row_label} {number}: column `{missing[0]}` is missing")
        if not isinstance(row["dof"], str):
            raise InputError(f"{where}: {row_label} {number}: column `dof` is {row['dof']!r}; "
                             f"expected a string, one of {', '.join(DOFS)}")
        dof = row["dof"].strip().lower()
        if dof not in DOFS:
            raise InputError(f"{where}: {row_label} {number}: column `dof` is {row['dof']!r}; "
                             f"expected one of {', '.join(DOFS)}")
        values = []
        for column in COLUMNS[1:]:
            cell = row[column]
            if isinstance(cell, str):
                value = strict_float(cell) if row_label == "line" else None
            elif isinstance(cell, (int, float)) and not isinstance(cell, bool):
                try:
                    value = float(cell)  # an integer beyond a float's range: OverflowError
                except OverflowError:
                    value = None
                value = value if value is not None and math.isfinite(value) else None
            else:
                value = None
            if value is None:
                raise InputError(f"{where}: {row_label} {number}: column `{column}` is {cell!r}; "
                                 f"expected a finite number{' (not a string)' if row_label != 'line' else ''}")
            values.append(value)
        omega, heading_deg, amplitude, phase_deg = values
        if omega <= 0:
            raise InputError(f"{where}: {row_label} {number}: column `omega` is {omega:g}; expected > 0 rad/s")
        if amplitude < 0:
            raise InputError(f"{where}: {row_label} {number}: column `amplitude` is {amplitude:g}; expected >= 0")
        parsed.append((DOFS.index(dof), omega, heading_deg % 360.0, amplitude, phase_deg))
    omegas = np.unique([p[1] for p in parsed])
    headings = np.unique([p[2] for p in parsed])
    amplitude = np.full((6, omegas.size, headings.size), np.nan)
    phase = np.zeros_like(amplitude)
    for d, omega, heading_deg, amp, ph in parsed:
        i, j = np.searchsorted(omegas, omega), np.searchsorted(headings, heading_deg)
        if not np.isnan(amplitude[d, i, j]):
            raise InputError(f"{where}: two rows for dof {DOFS[d]}, omega {omega:g}, heading_deg {heading_deg:g}")
        amplitude[d, i, j], phase[d, i, j] = amp, math.radians(ph)
    holes = np.argwhere(np.isnan(amplitude))
    if holes.size:
        d, i, j = holes[0]
        raise InputError(f"{where}: the table is not a full grid: no row for dof {DOFS[d]}, omega {omegas[i]:g}, "
                         f"heading_deg {headings[j]:g} ({len(holes)} missing); every dof needs every omega and "
                         f"heading")
    try:
        return Raos(omegas, np.radians(headings), amplitude, phase,
                    np.zeros(3) if reference_point is None else reference_point, name)
    except InputError as error:
        raise InputError(f"{where}: {error}") from None


@functools.cache
def built_in_raos(name: str) -> Raos:
    """A built-in vessel's RAO table, read once per process: a host that loads an FMU again imports the
    bundled package's cached copy, whose files it may have deleted with the first extraction."""
    return read_raos_csv(DATA / f"{name}.csv")


def read_raos_csv(path: str | Path) -> Raos:
    """The CSV table of docs/sea.md: ``# name = ...`` and ``# reference_point = x y z`` comment lines,
    then a header row with the columns dof, omega, heading_deg, amplitude, phase_deg (any order)."""
    path = Path(path)
    meta: dict[str, str] = {}
    lines = []
    text = files.read_text(path, what="RAO file", limit=MAX_RAO_BYTES)
    for number, line in enumerate(text.splitlines(), start=1):
        if line.lstrip().startswith("#"):
            key, eq, value = line.lstrip()[1:].partition("=")
            if eq:
                meta[key.strip()] = value.strip()
        elif line.strip():
            lines.append((number, line))
    if not lines:
        raise InputError(f"{path}: no header row; expected columns {', '.join(COLUMNS)}")
    try:
        table = list(csv.reader([line for _, line in lines]))
    except csv.Error as error:
        raise InputError(f"{path}: not a CSV table ({error})") from None
    header = [h.strip() for h in table[0]]
    twice = sorted({h for h in header if header.count(h) > 1})
    if twice:
        raise InputError(f"{path}: column `{twice[0]}` is given twice in the header {header}; expected each of "
                         f"{', '.join(COLUMNS)} once")
    missing = [c for c in COLUMNS if c not in header]
    if missing:
        raise InputError(f"{path}: column `{missing[0]}` is missing from the header {header}; expected columns "
                         f"{', '.join(COLUMNS)}")
    unknown = [h for h in header if h not in COLUMNS]
    if unknown:
        raise InputError(f"{path}: unknown column `{unknown[0]}` in the header {header}; expected only "
                         f"{', '.join(COLUMNS)}")
    if len(table) != len(lines):  # a quote left open joins lines into one record
        raise InputError(f"{path}: {len(lines)} lines but {len(table)} CSV records (an unclosed quote?); "
                         f"expected one record per line")
    rows = []
    for (number, _), cells in zip(lines[1:], table[1:], strict=True):
        if len(cells) != len(header):
            raise InputError(f"{path}: line {number}: {len(cells)} cells; the header has {len(header)}")
        rows.append((number, dict(zip(header, (c.strip() for c in cells), strict=True))))
    ref = None
    if "reference_point" in meta:
        ref = [strict_float(v) for v in meta["reference_point"].replace(",", " ").split()]
        if len(ref) != 3 or None in ref:
            raise InputError(f"{path}: `reference_point` is {meta['reference_point']!r}; expected three numbers x y z")
    return _from_rows(rows, str(path), meta.get("name", path.stem), ref, "line")


def read_raos_toml(path: str | Path) -> Raos:
    """The TOML table of docs/sea.md: optional ``name`` and ``reference_point``, then one ``[[rao]]``
    table per row with the keys dof, omega, heading_deg, amplitude, phase_deg."""
    path = Path(path)
    data = files.read_toml(path, what="RAO file", limit=MAX_RAO_BYTES)
    unknown = [k for k in data if k not in TOML_KEYS]
    if unknown:
        raise InputError(f"{path}: unknown key `{unknown[0]}`; expected only {', '.join(TOML_KEYS)}")
    rows = data.get("rao")
    if not isinstance(rows, list) or not all(isinstance(r, dict) for r in rows):
        raise InputError(f"{path}: key `rao` must be an array of tables ([[rao]]), got {type(rows).__name__}")
    ref = data.get("reference_point")
    if ref is not None and (not isinstance(ref, list) or len(ref) != 3
                            or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in ref)):
        raise InputError(f"{path}: key `reference_point` is {ref!r}; expected [x, y, z], three numbers")
    name = data.get("name", path.stem)
    if not isinstance(name, str):
        raise InputError(f"{path}: key `name` is {name!r}; expected a string")
    return _from_rows(list(enumerate(rows, start=1)), str(path), name, ref, "[[rao]]")


def write_raos_csv(raos: Raos, path: str | Path, comment: str = "") -> None:
    """Write ``raos`` as the CSV table of docs/sea.md (amplitudes to 6 significant digits)."""
    path = Path(path)
    lines = []
    if comment:
        lines += [f"# {line}" for line in comment.splitlines()]
    lines.append(f"# name = {raos.name}")
    lines.append("# reference_point = " + " ".join(f"{v:g}" for v in raos.reference_point))
    lines.append("# amplitude: m/m (surge, sway, heave), rad/m (roll, pitch, yaw); phase_deg: lead on the wave "
                 "elevation at the reference point")
    lines.append(",".join(COLUMNS))
    for d, dof in enumerate(DOFS):
        for i, omega in enumerate(raos.omega):
            for j, heading in enumerate(raos.heading):
                phase_deg = (math.degrees(raos.phase[d, i, j]) + 180.0) % 360.0 - 180.0
                lines.append(f"{dof},{omega:.6g},{math.degrees(heading):.6g},{raos.amplitude[d, i, j]:.6g},"
                             f"{phase_deg:.4f}")
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")


def raos_from_capytaine(dataset: Any, *, name: str = "", reference_point: Any = None, where: str = "dataset") -> Raos:
    """RAOs from a Capytaine dataset: its ``RAO`` variable, or, without one, the RAO solved from
    ``excitation_force``, ``added_mass``, ``radiation_damping``, ``inertia_matrix`` and
    ``hydrostatic_stiffness`` ((-omega^2 (M + A) - i omega B + C) X = F). The complex values may be
    split along a ``complex`` dimension (re, im) as Capytaine writes them to NetCDF. The reference point
    (the rotation centre of the dofs, which the dataset does not hold) is ``reference_point``, else the
    dataset's attribute ``reference_point``, else (0, 0, 0)."""
    def complex_of(key: str):
        if key not in dataset.variables:
            return None
        da = dataset[key]
        if "complex" in da.dims:
            da = da.sel(complex="re") + 1j * da.sel(complex="im")
        return da

    for key in ("omega", "wave_direction"):
        if key not in dataset.coords:
            raise InputError(f"{where}: coordinate `{key}` is missing; expected a Capytaine dataset")
    rao = complex_of("RAO")
    if rao is None:
        needed = ("excitation_force", "added_mass", "radiation_damping", "inertia_matrix", "hydrostatic_stiffness")
        absent = [k for k in needed if k not in dataset.variables]
        if absent:
            raise InputError(f"{where}: variable `RAO` is missing and so is `{absent[0]}`; expected `RAO` or all of "
                             f"{', '.join(needed)}")
        rao = _solve_rao(dataset, complex_of, where)
    dof_dim = "radiating_dof" if "radiating_dof" in rao.dims else "influenced_dof"
    if dof_dim not in rao.dims:
        raise InputError(f"{where}: variable `RAO` has no `radiating_dof` dimension (dims {rao.dims})")
    dofs = [str(d) for d in rao.coords[dof_dim].values]
    index = {d.lower(): n for n, d in enumerate(dofs)}
    missing = [d for d in DOFS if d not in index]
    if missing:
        raise InputError(f"{where}: `{dof_dim}` has no `{missing[0].capitalize()}`; "
                         f"expected {', '.join(CAPYTAINE_DOFS)}")
    extra = [d for d in rao.dims if d not in ("omega", "wave_direction", dof_dim)]
    for dim in extra:
        if rao.sizes[dim] != 1:
            raise InputError(f"{where}: variable `RAO` varies along `{dim}` ({rao.sizes[dim]} values); select one")
        rao = rao.isel({dim: 0})
    values = np.asarray(rao.transpose(dof_dim, "omega", "wave_direction").values, dtype=complex)
    values = values[[index[d] for d in DOFS]]
    omega = np.asarray(rao.coords["omega"].values, dtype=float)
    heading = np.mod(np.asarray(rao.coords["wave_direction"].values, dtype=float), 2 * math.pi)
    heading[np.isclose(heading, 2 * math.pi)] = 0.0
    o, h = np.argsort(omega), np.argsort(heading)
    values = values[:, o][:, :, h]
    if reference_point is None:
        reference_point = np.asarray(dataset.attrs.get("reference_point", np.zeros(3)), dtype=float).reshape(-1)
    try:
        return Raos(omega[o], heading[h], np.abs(values), -np.angle(values), reference_point,
                    name or str(dataset.attrs.get("hull", "")))
    except InputError as error:
        raise InputError(f"{where}: {error}") from None


def _solve_rao(dataset, complex_of, where):
    xr = require_extra("xarray")
    omega = dataset.coords["omega"]
    force = complex_of("excitation_force")
    h = (-omega**2 * (dataset["inertia_matrix"] + dataset["added_mass"]) - 1j * omega * dataset["radiation_damping"]
         + dataset["hydrostatic_stiffness"])
    h, force = xr.broadcast(h, force, exclude=["radiating_dof", "influenced_dof"])
    h = h.transpose(..., "influenced_dof", "radiating_dof")
    force = force.transpose(..., "influenced_dof")
    dims = [d for d in h.dims if d != "influenced_dof"]
    coords = {c: h.coords[c] for c in h.coords if c != "influenced_dof" and set(h.coords[c].dims) <= set(dims)}
    try:
        solution = np.linalg.solve(h.values, force.values[..., np.newaxis])[..., 0]
    except np.linalg.LinAlgError as error:
        raise InputError(f"{where}: the equation of motion is singular ({error})") from None
    return xr.DataArray(solution, coords=coords, dims=dims)


# --------------------------------------------------------------------------- motion


def rao_at(raos: Raos, omega: np.ndarray, heading: np.ndarray) -> np.ndarray:
    """The complex RAO (N, 6) at the frequencies ``omega`` (N,) and relative headings ``heading`` (N,)
    rad, interpolated as the module docstring says."""
    omega = np.asarray(omega, dtype=float).reshape(-1)
    heading = np.mod(np.asarray(heading, dtype=float).reshape(-1), 2 * math.pi)
    if raos.omega.size == 0:
        return np.zeros((omega.size, 6), dtype=complex)
    table = raos.complex  # (6, F, H)
    hs = raos.heading
    if hs.size == 1:
        def by_heading_of(values):  # (6, X, H) -> (6, X, N)
            return np.repeat(values[:, :, :1], omega.size, axis=2)
    else:
        ext = np.concatenate([hs, [hs[0] + 2 * math.pi]])
        j = np.clip(np.searchsorted(ext, heading, side="right") - 1, 0, hs.size - 1)
        # headings below the first tabulated one wrap to the last interval
        below = heading < hs[0]
        j = np.where(below, hs.size - 1, j)
        lo = np.where(below, hs[-1] - 2 * math.pi, ext[j])
        hi = np.where(below, hs[0], ext[j + 1])
        wh = (heading - lo) / (hi - lo)
        jn = (j + 1) % hs.size

        def by_heading_of(values):
            return values[:, :, j] * (1 - wh) + values[:, :, jn] * wh

    by_heading = by_heading_of(table)  # (6, F, N)
    i = np.clip(np.searchsorted(raos.omega, omega, side="right") - 1, 0, max(raos.omega.size - 2, 0))
    n = np.arange(omega.size)
    if raos.omega.size == 1:
        result = by_heading[:, 0, :].copy()
    else:
        w = np.clip((omega - raos.omega[i]) / (raos.omega[i + 1] - raos.omega[i]), 0.0, 1.0)
        result = by_heading[:, i, n] * (1 - w) + by_heading[:, i + 1, n] * w  # (6, N)
    low = omega < raos.omega[0]
    if np.any(low):
        # the gap to the limit at omega_1 on the table's own headings, interpolated in heading: the
        # limit itself is exact at every heading, only the decaying gap is interpolated
        w1 = raos.omega[0]
        gap = table[:, 0, :] - long_wave_limit(np.full(hs.size, w1), hs).T  # (6, H)
        gap = by_heading_of(gap[:, None, :])[:, 0, :]  # (6, N)
        power = np.array([2, 2, 2, 4, 4, 2])[:, None]
        result[:, low] = long_wave_limit(omega[low], heading[low]).T + gap[:, low] * (omega[low] / w1) ** power
    result[:, omega > raos.omega[-1]] = 0.0
    result[:, omega < 0] = 0.0
    return result.T


def long_wave_limit(omega: np.ndarray, heading: np.ndarray) -> np.ndarray:
    """The complex RAO (N, 6) of a wave much longer than the hull at ``omega`` (N,) rad/s and relative
    headings ``heading`` (N,) rad: the motion of the water surface (module docstring)."""
    omega = np.asarray(omega, dtype=float).reshape(-1)
    heading = np.asarray(heading, dtype=float).reshape(-1)
    k = omega**2 / G
    out = np.zeros((omega.size, 6), dtype=complex)
    out[:, 0] = -1j * np.cos(heading)
    out[:, 1] = -1j * np.sin(heading)
    out[:, 2] = 1.0
    out[:, 3] = -1j * k * np.sin(heading)
    out[:, 4] = 1j * k * np.cos(heading)
    return out


def vessel_response(raos: Raos, waves: Any, point: Any, location: Any = (0.0, 0.0),
                    vessel_heading: float = 0.0) -> np.ndarray:
    """Coefficients (N, 6, 2) of the motion of ``point`` on the vessel driven by the wave components
    ``waves`` (crane_model.sea.waves.WaveComponents, headings in frame {0}).

    ``point`` (3,) m is in vessel axes (origin and axes of the RAO table); ``location`` (x, y) m is where
    the vessel's reference point is in frame {0}, and ``vessel_heading`` rad the angle of the vessel's x
    axis from the x axis of frame {0}, counter-clockwise. The motion (surge, sway, heave of the point,
    then roll, pitch, yaw) is given in the axes of frame {0} (for vessel_heading = 0 the vessel's own),
    linearised: translation of the point = translation of the reference point + rotation x (point -
    reference point). With A = out[..., 0] and B = out[..., 1]:

        motion_d(t) = sum_i A[i, d] sin(omega_i t + phi_i) + B[i, d] cos(omega_i t + phi_i)

    where phi_i are the waves' own phases (the location's phase shift, deep water k = omega^2 / g, is in
    A and B), so every vessel shares the waves' phase table.
    """
    omega = np.asarray(waves.omega, dtype=float)
    amplitude = np.asarray(waves.amplitude, dtype=float)
    beta = np.asarray(waves.heading, dtype=float)
    point = np.asarray(point, dtype=float).reshape(-1)
    if point.shape != (3,) or not np.all(np.isfinite(point)):
        raise InputError(f"`point` must be 3 finite numbers (m, vessel axes), got {point}")
    x, y = (float(v) for v in np.asarray(location, dtype=float).reshape(-1)[:2])
    psi = float(vessel_heading)
    if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(psi)):
        raise InputError(f"`location` and `vessel_heading` must be finite, got {location}, {vessel_heading}")
    rao = rao_at(raos, omega, beta - psi)  # (N, 6)
    k = omega**2 / G
    shift = np.exp(-1j * k * (x * np.cos(beta) + y * np.sin(beta)))
    z = rao * (amplitude * shift)[:, None]  # complex amplitude: motion = Re(z exp(i(omega t + phi)))
    rot = z[:, 3:]
    r = point - raos.reference_point
    trans = z[:, :3] + np.cross(rot, r)
    c, s = math.cos(psi), math.sin(psi)
    to0 = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    z = np.concatenate([trans @ to0.T, rot @ to0.T], axis=1)
    # Re(z e^{i theta}) = Re z cos theta - Im z sin theta
    return np.stack([-z.imag, z.real], axis=-1)


def point_motion(response: np.ndarray, waves: Any, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Position (6,), velocity (6,) and acceleration (6,) at time ``t`` of the motion ``response``
    (vessel_response's coefficients), with the derivatives taken analytically."""
    omega = np.asarray(waves.omega, dtype=float)
    theta = omega * float(t) + np.asarray(waves.phase, dtype=float)
    s, c = np.sin(theta), np.cos(theta)
    a, b = response[..., 0], response[..., 1]
    pos = s @ a + c @ b
    vel = (omega * c) @ a - (omega * s) @ b
    acc = -(omega**2 * s) @ a - (omega**2 * c) @ b
    return pos, vel, acc
