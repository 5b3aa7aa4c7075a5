"""The CSV's sidecar carries the run record (``record_fields``), read back by ``read_csv_record``."""

from __future__ import annotations

import json

import numpy as np
import pytest

from crane_model.api.build import build_simulator
from crane_model.api.run_record import make_record
from crane_model.apps.report import CSV_COLUMNS, RUN_KEY, csv_metadata_path, read_csv_record, write_csv
from crane_model.errors import InputError


@pytest.fixture(scope="module")
def run():
    params = {"load_start": "hanging", "base_motion": "none", "discretization": "K0W0J0", "load_mass": 8000.0}
    sim = build_simulator(params)
    history = sim.run(0.2, output_step=0.05, schedule=[(0.0, {"hoist_speed_cmd": 0.5})])
    record = make_record("crane-sim run", sim, params, planned_t_end=0.2, output_step=0.05,
                         commands=[(0.0, {"hoist_speed_cmd": 0.5})], scenario=None, complete=True)
    return history, record


def test_the_run_record_round_trips_through_the_csv_sidecar(run, tmp_path):
    history, record = run
    path = write_csv(history, tmp_path / "results.csv", record=record)
    meta = json.loads(csv_metadata_path(path).read_text())
    assert meta["@context"] == "http://www.w3.org/ns/csvw" and len(meta["tableSchema"]["columns"]) == len(CSV_COLUMNS)
    stored = meta[RUN_KEY]
    assert stored["parameters"]["load_mass"] == 8000.0 and stored["parameters"]["discretization"] == "K0W0J0"
    assert isinstance(stored["spec"], dict)  # JSON values, not JSON text inside strings: readable
    back = read_csv_record(path)
    assert back == record
    again = build_simulator(back.parameters)  # the record repeats the run
    np.testing.assert_array_equal(again.run(0.2, output_step=0.05, schedule=list(back.commands))["load_z"],
                                  history["load_z"])


def test_a_csv_without_a_record_says_so(run, tmp_path):
    history, _ = run
    path = write_csv(history, tmp_path / "plain.csv")
    assert RUN_KEY not in json.loads(csv_metadata_path(path).read_text())
    with pytest.raises(InputError, match=f"no run record, got no `{RUN_KEY}`"):
        read_csv_record(path)
    with pytest.raises(InputError, match="cannot be read"):
        read_csv_record(tmp_path / "missing.csv")


def test_a_damaged_record_is_refused_naming_the_key(run, tmp_path):
    history, record = run
    path = write_csv(history, tmp_path / "results.csv", record=record)
    sidecar = csv_metadata_path(path)
    meta = json.loads(sidecar.read_text())
    meta[RUN_KEY]["parameters"]["load_mas"] = 1.0
    meta[RUN_KEY]["output_step"] = "fast"
    sidecar.write_text(json.dumps(meta))
    with pytest.raises(InputError) as info:
        read_csv_record(path)
    assert "`parameters.load_mas`: unknown parameter" in str(info.value)
    assert "`output_step`: not a finite number" in str(info.value)
    sidecar.write_text("{not json")
    with pytest.raises(InputError, match="not JSON"):
        read_csv_record(path)
