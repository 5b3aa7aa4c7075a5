"""The report's tables as rows of plain values, and their CSV files.

Each ``*_rows`` function turns job results (or Table 1) into a list of dicts
with the same keys in every row; :func:`write_rows` writes such a list as CSV.
"""

from __future__ import annotations

import csv
import math
import os
import statistics
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

from ...api.equivalent_pedestal import PAPER_TABLE1, PAPER_TABLE1_PRINTED, equivalent_pedestal
from ...api.spec import CraneSpec
from ..report import write_csv_metadata
from .cases import CONVERGENCE_SERIES, SECTION4_CASES, JobResult, convergence_case

__all__ = [
    "PAPER_TIMES",
    "convergence_rows",
    "section3_rows",
    "table1_rows",
    "timing_rows",
    "write_rows",
]

# Section 4.2: computation times [s] on a Core 2 Duo P8600 @ 2.40 GHz (printed as mm:ss)
PAPER_TIMES = {"zast": 83.0, "cyl_0": 51.0, "cyl_1": 85.0, "cyl_3": 237.0}


def section3_rows(results: Mapping[str, JobResult], cases: Iterable[str]) -> list[dict[str, Any]]:
    """One row per section-3 case (a discretization name in ``results``)."""
    rows = []
    for case in cases:
        r = results[case]
        m = r.metrics
        rows.append(dict(
            case=case, coordinates=r.nq, step=r.internal_step,
            rope_taut_time=m["rope_taut_time"], lift_off_time=m["lift_off_time"],
            peak_eta=m["peak_eta"], peak_eta_time=m["peak_eta_time"], peak_abs_az=m["peak_abs_az"],
            peak_luff_rope_force=m["peak_luff_rope_force"], max_pedestal_top_tilt=m["max_pedestal_top_tilt"],
            hook_speed=m["hook_speed"], late_eta_min=m["late_eta_min"], late_eta_max=m["late_eta_max"],
        ))
    return rows


def table1_rows(spec: CraneSpec) -> list[dict[str, Any]]:
    """Table 1 recomputed from its FEM columns (eqs. 35-37) next to the printed values.

    ``c_printed_units`` is the printed stiffness column read as kN m/rad (the paper prints
    "N/m"); ``c_as_printed`` is eq. (37) with phi_k rounded to 0.01 deg as the paper evidently
    computed it; ``c`` is eq. (37) with the exact angle.
    """
    ours = equivalent_pedestal(PAPER_TABLE1, height=spec.pedestal.height, flange_radius=spec.pedestal.flange_radius)
    rows = []
    for no, (row, (phi_p, l10_p, c_p)) in enumerate(zip(ours, PAPER_TABLE1_PRINTED, strict=True), start=1):
        c_printed = c_p * 1e3  # kN m/rad -> N m/rad
        rows.append(dict(
            no=no, M_k=row.moment, dU_y=row.du_y, dU_z=row.du_z,
            phi_deg=math.degrees(row.phi), phi_deg_rounded=row.phi_deg_rounded, phi_deg_printed=phi_p,
            l10=row.l10, l10_printed=l10_p * 1e-3, l10_rel=row.l10 / (l10_p * 1e-3) - 1.0,
            c=row.stiffness, c_as_printed=row.stiffness_as_printed, c_printed=c_printed,
            c_as_printed_rel=row.stiffness_as_printed / c_printed - 1.0, c_rel=row.stiffness / c_printed - 1.0,
        ))
    return rows


def timing_rows(results: Mapping[str, JobResult], walls_of: Mapping[str, Sequence[float]]) -> list[dict[str, Any]]:
    """Section 4's computation-time list: our median wall time per case next to the paper's."""
    rows = []
    for name in SECTION4_CASES:
        r = results[name]
        walls = list(walls_of[name])
        wall = statistics.median(walls)
        t_end = float(r.history["time"][-1]) if r.history is not None else math.nan
        rows.append(dict(case=name, discretization=r.job.discretization, pedestal_model=r.job.pedestal_model,
                         coordinates=r.nq, step=r.internal_step, simulated=t_end, runs=len(walls), wall=wall,
                         real_time_factor=t_end / wall if wall > 0 else math.inf, paper_wall=PAPER_TIMES[name]))
    base = {row["case"]: row for row in rows}
    for row in rows:
        row["relative_to_cyl_0"] = row["wall"] / base["cyl_0"]["wall"]
        row["paper_relative_to_cyl_0"] = row["paper_wall"] / PAPER_TIMES["cyl_0"]
    return rows


def convergence_rows(results: Mapping[str, JobResult], max_sdes: int) -> dict[str, list[dict[str, Any]]]:
    """Per series (``CONVERGENCE_SERIES``) one row per number of sdes n = 0..max_sdes."""
    table: dict[str, list[dict[str, Any]]] = {}
    for series in CONVERGENCE_SERIES:
        rows = []
        for n in range(max_sdes + 1):
            case = convergence_case(series, n)
            r = results[case]
            freqs = list(r.frequencies) + [math.nan, math.nan]
            rows.append(dict(series=series, n=n, case=case, coordinates=r.nq, step=r.internal_step,
                             stable_step=r.stable_step, wall=r.wall, peak_eta=r.metrics.get("peak_eta", math.nan),
                             peak_abs_az=r.metrics.get("peak_abs_az", math.nan),
                             f1=freqs[0], f2=freqs[1], sway_frequency=r.sway_frequency))
        table[series] = rows
    return table


# unit ("" = a label, "1" = dimensionless) and meaning of every column the tables above write
COLUMNS: dict[str, tuple[str, str]] = {
    "case": ("", "case name (a discretization, or a section-4 pedestal model)"),
    "series": ("", "convergence series: the component(s) divided into n sdes"),
    "discretization": ("", "the paper's KxWyJz"),
    "pedestal_model": ("", "rfem or equivalent"),
    "n": ("1", "number of sdes per divided component"),
    "no": ("1", "row of the paper's Table 1"),
    "coordinates": ("1", "number of generalized coordinates nq"),
    "step": ("s", "RK4 step"),
    "stable_step": ("s", "largest stable RK4 step of the model linearised at the static state"),
    "rope_taut_time": ("s", "time the hoist rope tightens"),
    "lift_off_time": ("s", "time the load leaves the deck"),
    "peak_eta": ("1", "largest dynamic coefficient eta, eq. (34)"),
    "peak_eta_time": ("s", "time of the largest eta"),
    "peak_abs_az": ("m/s2", "largest |z''| of the load"),
    "peak_luff_rope_force": ("N", "largest luffing rope force"),
    "max_pedestal_top_tilt": ("rad", "largest inclination of the pedestal's upper plane"),
    "hook_speed": ("m/s", "steady hook speed after lift-off"),
    "late_eta_min": ("1", "smallest eta in the last 10 s of the run"),
    "late_eta_max": ("1", "largest eta in the last 10 s of the run"),
    "load_z_min": ("m", "lowest load z"),
    "load_z_max": ("m", "highest load z"),
    "hoist_rope_force_min": ("N", "smallest hoist rope force"),
    "hoist_rope_force_max": ("N", "largest hoist rope force"),
    "M_k": ("N.m", "moment on the pedestal top in the FEM model"),
    "dU_y": ("m", "horizontal displacement of the pedestal top (FEM)"),
    "dU_z": ("m", "vertical displacement of the flange edge (FEM)"),
    "phi_deg": ("deg", "pedestal-top angle phi_k, eq. (35)"),
    "phi_deg_rounded": ("deg", "phi_k rounded to 0.01 deg"),
    "phi_deg_printed": ("deg", "phi_k as printed in Table 1"),
    "l10": ("m", "length l(1,0) of the first element, eq. (36)"),
    "l10_printed": ("m", "l(1,0) as printed in Table 1"),
    "l10_rel": ("1", "l10 / l10_printed - 1"),
    "c": ("N.m/rad", "sde stiffness, eq. (37), from the exact angle"),
    "c_as_printed": ("N.m/rad", "eq. (37) from phi_k rounded to 0.01 deg"),
    "c_printed": ("N.m/rad", "stiffness as printed in Table 1, read as kN m/rad"),
    "c_as_printed_rel": ("1", "c_as_printed / c_printed - 1"),
    "c_rel": ("1", "c / c_printed - 1"),
    "simulated": ("s", "simulated time of a timed run"),
    "runs": ("1", "timed runs"),
    "wall": ("s", "wall time (median over the timed runs)"),
    "real_time_factor": ("1", "simulated time / wall time"),
    "paper_wall": ("s", "computation time printed in the paper, section 4.2"),
    "relative_to_cyl_0": ("1", "wall time / wall time of cyl_0"),
    "paper_relative_to_cyl_0": ("1", "the paper's time / the paper's time of cyl_0"),
    "f1": ("Hz", "first natural frequency of structure and ropes"),
    "f2": ("Hz", "second natural frequency of structure and ropes"),
    "sway_frequency": ("Hz", "pendulum frequency of the load"),
}


def write_rows(rows: Sequence[Mapping[str, Any]], path: str | os.PathLike, title: str = "") -> Path:
    """``rows`` as CSV with a header of their keys; floats as ``%.10g``; the units and meanings of
    the columns (:data:`COLUMNS`) in the sidecar ``<file>-metadata.json``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    names = list(rows[0]) if rows else []
    undeclared = [name for name in names if name not in COLUMNS]
    if undeclared:
        raise KeyError(f"no unit declared for the column(s) {', '.join(undeclared)}; add them to tables.COLUMNS")
    with open(path, "w", newline="") as f:
        if not rows:
            return path
        writer = csv.writer(f)
        writer.writerow(names)
        for row in rows:
            writer.writerow([f"{v:.10g}" if isinstance(v, float) else v for v in row.values()])
    write_csv_metadata(path, [(name, *COLUMNS[name]) for name in names], title or path.stem.replace("_", " "))
    return path
