"""A sweep's tables as a user queries them: cases.parquet's field metadata and nulls (read back with
pyarrow, as DuckDB, pandas and polars read it), cases.csv's empty fields, and the leads in degrees
through the whole path (lift metrics -> crane-sim sweep -> operability.csv)."""

from __future__ import annotations

import csv
import dataclasses
import math
import tomllib
from pathlib import Path

import numpy as np
import pytest

from crane_model.apps.sweep import run as sweep_module
from crane_model.apps.sweep.columns import CASE_COLUMNS
from crane_model.apps.sweep.run import write_tables
from crane_model.apps.sweep.sweep_file import case_key, parse_sweep
from crane_model.sea.lift import lift_metrics

ROOT = Path(__file__).resolve().parents[4]

DEMO = ROOT / "examples" / "sweeps" / "demo.toml"


def sweep_data(seeds: int = 1) -> dict:
    """The demo's sea, vessels and criteria (a geometry the sweep's checks accept), one short calm cell:
    Hs 0.5 m, Tp 8 s, 12 s lifts at K0W0J0."""
    data = tomllib.loads(DEMO.read_text())
    data["sweep"].update(discretization="K0W0J0", duration=12.0, seeds=seeds, hook_speed=0.5, hoist_start=2.0)
    data["sweep"]["grid"] = {"hs": [0.5], "tp": [8.0], "heading_deg": [180.0], "load_mass": [10000.0]}
    return data


def toml_text(data: dict) -> str:
    """``data`` (sections of numbers, strings, booleans and lists, and sub-tables such as [sweep.grid])
    as TOML."""
    def value(v):
        if isinstance(v, str):
            return f'"{v}"'
        if isinstance(v, bool):
            return "true" if v else "false"
        return "[" + ", ".join(map(value, v)) + "]" if isinstance(v, list) else repr(v)

    lines = []
    for section, table in data.items():
        lines.append(f"[{section}]")
        lines += [f"{k} = {value(v)}" for k, v in table.items() if not isinstance(v, dict)]
        for sub, inner in ((k, v) for k, v in table.items() if isinstance(v, dict)):
            lines.append(f"[{section}.{sub}]")
            lines += [f"{k} = {value(v)}" for k, v in inner.items()]
    return "\n".join(lines) + "\n"


def test_cases_parquet_has_unit_and_description_on_every_column_and_nulls_where_nothing_applies(tmp_path):
    import pyarrow.parquet as pq

    from crane_model.apps.sweep.case import run_case
    from crane_model.apps.sweep.sweep_file import expand_cases

    case = expand_cases(parse_sweep(sweep_data(), base=ROOT))[0]
    lifted = run_case(case)  # the real row, with every column the case code writes
    failed = {"hs": 1.0, "tp": 6.0, "heading_deg": 0.0, "load_mass": 1e4, "hook_speed": 0.5, "seed": 1,
              "key": "0" * 20, "error": "NoStaticState: did not converge", "wall_time": 0.1}
    write_tables([lifted, failed], tmp_path)

    table = pq.read_table(tmp_path / "cases.parquet")
    undescribed = [n for n in table.column_names if n not in CASE_COLUMNS]
    assert not undescribed, f"columns without an entry in crane_model.apps.sweep.columns.CASE_COLUMNS: {undescribed}"
    for field in table.schema:
        assert set(field.metadata) == {b"unit", b"description"}, field.name
        assert field.metadata[b"unit"] == CASE_COLUMNS[field.name].unit.encode()
        assert field.metadata[b"description"] == CASE_COLUMNS[field.name].description.encode()
        assert str(field.type) == {"float64": "double", "int64": "int64", "bool": "bool",
                                   "string": "string"}[CASE_COLUMNS[field.name].type], field.name
    rows = table.to_pylist()
    # no error: null, not '' (issue 22 defect 9); the failed case: null metrics, not NaN
    assert rows[0]["error"] is None and table["error"].null_count == 1
    assert rows[1]["error"].startswith("NoStaticState")
    assert rows[0]["lifted"] is True and rows[0]["recontacted"] is False  # booleans, not 0/1 counts
    assert rows[0]["max_impact_velocity"] is None  # no re-contact in a calm lift: nothing to measure
    assert rows[1]["peak_eta"] is None and rows[1]["recontacted"] is None
    for name in table.column_names:  # NaN nowhere: a null is the one way to say "does not apply"
        assert not any(isinstance(v, float) and math.isnan(v) for v in table[name].to_pylist()), name
    assert table["peak_eta"].null_count == 1 and table["lift_off_time"].null_count == 1

    with open(tmp_path / "cases.csv", newline="") as f:
        back = list(csv.DictReader(f))
    assert back[0]["error"] == "" and back[1]["peak_eta"] == "" and back[0]["max_impact_velocity"] == ""
    assert float(back[0]["peak_eta"]) == rows[0]["peak_eta"]  # round-trip form


def test_an_all_null_column_keeps_its_declared_type(tmp_path):
    import pyarrow.parquet as pq

    write_tables([{"hs": 1.0, "error": ""}, {"hs": 2.0, "error": None}], tmp_path)
    table = pq.read_table(tmp_path / "cases.parquet")
    assert str(table.schema.field("error").type) == "string" and table["error"].null_count == 2


# --- the leads through the sweep: a synthetic lift whose falls lean by a known angle ------------------

DT = 0.01
HEAD = np.array([50.0, 0.0, 30.0])  # slew 0: offlead is the x lean


def leaning_lift(lead_rad: float, seed: int) -> dict[str, np.ndarray]:
    """A calm lift: hoist from 1 s, rope taut at 2 s, lift-off at 3 s, eta rises to a peak of
    1.05 + 0.01 * (seed % 7) and settles at 1.0; no re-contact, no slack; the falls lean by ``lead_rad``
    from 4 s on (0.01 rad before: a small lead of the other sign beside the large one)."""
    t = np.round(np.arange(0.0, 12.0 + DT / 2, DT), 10)
    eta = np.clip((t - 2.0) / 1.0, 0.0, 1.0)
    peak = 1.05 + 0.01 * (seed % 7)
    eta = np.where((t >= 3.2) & (t < 3.5), peak, eta)
    lean = np.where(t >= 4.0, lead_rad, -0.01 * np.sign(lead_rad))
    n = len(t)
    h = {"time": t, "hoist_rope_force": eta * 1e4 * 9.81, "dynamic_coefficient": eta,
         "load_on_deck": (t < 3.0 - 1e-9).astype(float), "load_vx": np.zeros(n), "load_vy": np.zeros(n),
         "load_vz": np.full(n, 0.5), "slew_angle": np.zeros(n)}
    for i, c in enumerate("xyz"):
        h[f"boom_head_{c}"] = np.full(n, HEAD[i])
    h["load_x"] = HEAD[0] + 20.0 * np.tan(lean)
    h["load_y"] = np.full(n, HEAD[1])
    h["load_z"] = np.full(n, HEAD[2] - 20.0)
    return h


LEAD_RAD = {0.0: -0.2, 180.0: 0.05}  # heading -> lead: a 0.2 rad (11.46 deg) lead and a 2.86 deg one


def leaning_case(case) -> dict:
    """crane_model.apps.sweep.case.run_case's row for a synthetic lift: the real lift metrics of
    :func:`leaning_lift`, the standards' values of a slow, safe hoist."""
    metrics = lift_metrics(leaning_lift(LEAD_RAD[case.heading_deg], case.seed), hoist_start=1.0)
    row = {"hs": case.hs, "tp": case.tp, "heading_deg": case.heading_deg, "load_mass": case.load_mass,
           "hook_speed": case.hook_speed, "seed": case.seed, "key": case_key(case),
           **dataclasses.asdict(metrics), "psi_en13852": 1.5, "dnv_dynamic_factor": 1.5,
           "v_hook_required_en13852": 0.1, "v_hook_required_dnv": 0.1, "v_hook_required_api2c": 0.1,
           "v_hook_required_simulated": 0.1, "error": None, "wall_time": 0.0}
    return row


def test_a_lead_of_0_2_rad_against_a_6_deg_limit_is_not_operable_through_crane_sim_sweep(tmp_path, monkeypatch):
    """Issue 22 defect 1: 0.2 rad (11.46 deg) against max_offlead_deg = 6 came out operable (radians
    compared with degrees, and the signed max dropped -0.2 beside +0.01).  Through `crane-sim sweep`
    (in this process, the lift replaced by the synthetic one): rows in, operability.csv out."""
    from crane_model.apps import cli

    data = sweep_data(seeds=30)  # 0 events in 30 lifts: the event criteria decide (Clopper-Pearson)
    data["sweep"]["grid"]["heading_deg"] = [0.0, 180.0]
    path = tmp_path / "leads.toml"
    path.write_text(toml_text(data))
    monkeypatch.setattr(sweep_module, "_default_run_case", leaning_case)
    assert cli.main(["sweep", str(path), "--out", str(tmp_path / "out"), "--workers", "0", "--no-progress"]) == 0
    with open(tmp_path / "out" / "operability.csv", newline="") as f:
        cells = {float(c["heading_deg"]): c for c in csv.DictReader(f)}
    steep, slight = cells[0.0], cells[180.0]
    # atan2(20 tan(a), 20) = a exactly up to rounding: 1e-9 deg
    assert float(steep["max_offlead_deg"]) == pytest.approx(math.degrees(0.2), abs=1e-9)
    assert float(slight["max_offlead_deg"]) == pytest.approx(math.degrees(0.05), abs=1e-9)
    assert steep["operable"] == "False" and "O" in steep["failed"]
    assert "O" not in slight["failed"] and slight["limiting"] != "O"


def test_operability_parquet_carries_the_cell_columns_metadata(tmp_path):
    import pyarrow.parquet as pq

    from crane_model.apps.sweep.columns import CELL_COLUMNS
    from crane_model.apps.sweep.sweep_file import expand_cases

    data = sweep_data(seeds=3)
    data["sweep"]["grid"]["heading_deg"] = [0.0, 180.0]
    sweep = parse_sweep(data, base=ROOT)
    rows = [leaning_case(c) for c in expand_cases(sweep)]
    write_tables(rows, tmp_path, sweep)
    table = pq.read_table(tmp_path / "operability.parquet")
    assert table.num_rows == 2 and str(table.schema.field("operable").type) == "bool"
    undescribed = [n for n in table.column_names if n not in CELL_COLUMNS]
    assert not undescribed, f"cell columns without an entry in apps.sweep.columns.CELL_COLUMNS: {undescribed}"
    for name in table.column_names:
        assert table.schema.field(name).metadata[b"unit"] == CELL_COLUMNS[name].unit.encode(), name
    with open(tmp_path / "operability.csv", newline="") as f:
        csv_cells = list(csv.DictReader(f))
    assert [c["limiting"] for c in csv_cells] == table["limiting"].to_pylist()  # '' stays '' (operable)
