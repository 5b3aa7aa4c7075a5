"""The FMI 3.0 FMU (issue 15, part 3): the same component as the FMI 2.0 one, from the same Python
slave through our FMI 3.0 library; validated and simulated by FMPy against the FMI 2.0 FMU."""

from __future__ import annotations

import math

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi3 import FMU3Slave
from fmpy.validation import validate_fmu
from test_fmu_state_bytes import _variants, continues_bit_for_bit

from crane_model.signals import OUTPUT_NAMES
from fmu.build import FMI3_PLATFORM

FMI3_ERROR = 3
LIFT = {"load_start": "deck", "rope_slack": 0.05, "hoist_drive": "torque", "base_motion": "paper_eq33"}


def test_fmpy_validates_the_fmi3_fmu(fmu3_path):
    assert validate_fmu(str(fmu3_path)) == []
    md = read_model_description(str(fmu3_path))
    assert md.fmiVersion == "3.0" and md.modelName == "OffshoreCrane"
    cs = md.coSimulation
    assert cs.modelIdentifier == "OffshoreCrane" and cs.canGetAndSetFMUstate and cs.canSerializeFMUstate
    import zipfile

    names = zipfile.ZipFile(fmu3_path).namelist()
    assert f"binaries/{FMI3_PLATFORM}/OffshoreCrane.so" in names
    assert not any(n.startswith("binaries/linux64/") or n.startswith("binaries/win64/") for n in names)


def test_same_variables_units_causality_and_start_values_as_the_fmi2_fmu(fmu_path, fmu3_path):
    md2, md3 = read_model_description(str(fmu_path)), read_model_description(str(fmu3_path))
    kind = {"Real": "Float64", "Boolean": "Boolean", "String": "String"}

    def described(v, fmi2: bool):
        start = v.start
        if v.type == "Boolean" and start is not None:
            start = str(start).lower() in ("true", "1")
        elif v.type in ("Real", "Float64") and start is not None:
            start = float(start)
        return (v.name, v.valueReference, kind[v.type] if fmi2 else v.type, v.causality, v.variability,
                v.unit, v.displayUnit, None if v.min is None else float(v.min),
                None if v.max is None else float(v.max), start, v.description)

    independent = [v for v in md3.modelVariables if v.causality == "independent"]
    assert [(v.name, v.type, v.unit) for v in independent] == [("time", "Float64", "s")]
    assert [described(v, True) for v in md2.modelVariables] == [
        described(v, False) for v in md3.modelVariables if v.causality != "independent"]
    units2 = {u.name: {d.name: d.factor for d in u.displayUnits} for u in md2.unitDefinitions}
    units3 = {u.name: {d.name: d.factor for d in u.displayUnits} for u in md3.unitDefinitions}
    assert units2 == units3
    deps2 = {u.variable.name: sorted(v.name for v in u.dependencies) for u in md2.outputs}
    deps3 = {u.variable.name: sorted(v.name for v in u.dependencies) for u in md3.outputs}
    assert deps2 == deps3 and list(deps3) == list(OUTPUT_NAMES)
    assert (md3.defaultExperiment.startTime, md3.defaultExperiment.stopTime, md3.defaultExperiment.stepSize) == (
        md2.defaultExperiment.startTime, md2.defaultExperiment.stopTime, md2.defaultExperiment.stepSize)


def test_fmpy_simulates_the_same_lift_with_both_fmus(fmu_path, fmu3_path):
    # hoist at 0.7 m/s from 0.2 s: the rope tightens and the load lifts off the deck at about 3.2 s
    table = np.array([(0.0, 0.0), (0.2, 0.0), (0.2, 0.7), (4.0, 0.7)],
                     dtype=[("time", np.float64), ("hoist_speed_cmd", np.float64)])
    runs = [simulate_fmu(str(path), stop_time=4.0, step_size=0.01, output_interval=0.01, start_values=LIFT,
                         input=table, output=list(OUTPUT_NAMES)) for path in (fmu_path, fmu3_path)]
    a, b = runs
    assert len(a) == len(b) == 401 and np.array_equal(a["time"], b["time"])
    assert a["load_on_deck"][0] and not a["load_on_deck"][-1]  # the lift-off is in the window
    for name in OUTPUT_NAMES:
        x, y = a[name].astype(float), b[name].astype(float)
        # the same slave, core and kernels behind both: 1e-12 of the output's scale leaves room only for
        # a different order of operations, which there is none of (measured: the runs agree bit for bit)
        scale = max(np.abs(x).max(), 1.0)
        assert np.abs(x - y).max() <= 1e-12 * scale, name


def _slave(unzipped: str, messages: list) -> FMU3Slave:
    md = read_model_description(unzipped)
    fmu = FMU3Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier="OffshoreCrane", instanceName="crane3")
    fmu.instantiate(loggingOn=False,
                    logMessage=lambda _env, status, _cat, msg: messages.append((status, msg.decode())))
    fmu.vr = {v.name: v.valueReference for v in md.modelVariables}
    return fmu


def test_a_bad_parameter_is_fmi3_error_with_a_message(unzipped_fmu3):
    messages: list = []
    fmu = _slave(unzipped_fmu3, messages)
    fmu.enterInitializationMode(startTime=0.0)
    with pytest.raises(FMICallException) as info:  # refused at set time (issue 23, defect 11)
        fmu.setFloat64([fmu.vr["load_mass"]], [-5.0])
    assert info.value.status == FMI3_ERROR
    errors = [m for s, m in messages if s == FMI3_ERROR]
    assert len(errors) == 1 and "fmi3SetFloat64 refused: `load_mass`" in errors[0], errors
    assert "from 1 to 1e+06 (kg)" in errors[0]
    fmu.setFloat64([fmu.vr["load_mass"]], [5000.0])  # still in initialization mode: correct it and go on
    fmu.exitInitializationMode()
    fmu.doStep(0.0, 0.01)
    t, mass = fmu.getFloat64([fmu.vr["time"], fmu.vr["load_mass"]])
    assert (t, mass) == (0.01, 5000.0)
    messages.clear()
    with pytest.raises(FMICallException):
        fmu.setFloat64([fmu.vr["load_z"]], [1.0])  # an output
    assert any("`load_z` is an output" in m for _, m in messages)
    messages.clear()
    with pytest.raises(FMICallException):
        fmu.getInt32([fmu.vr["load_z"]])  # no Int32 variables: the library answers, naming the reference
    assert messages == [(FMI3_ERROR, f"fmi3GetInt32 refused: unknown value reference {fmu.vr['load_z']}: this FMU "
                                     "has no variable of this type (only Float64, Boolean and String)")]
    with pytest.raises(FMICallException):
        fmu.enterInitializationMode()  # the state machine: not again
    fmu.terminate()
    fmu.freeInstance()


def test_the_start_time_is_enter_initialization_modes(unzipped_fmu3, unzipped_fmu):
    messages: list = []
    fmu = _slave(unzipped_fmu3, messages)
    fmu.enterInitializationMode(startTime=5.0)
    fmu.setString([fmu.vr["load_start"], fmu.vr["base_motion"]], ["hanging", "paper_eq38"])
    fmu.exitInitializationMode()
    assert fmu.getFloat64([fmu.vr["time"]]) == [5.0]
    result = fmu.doStep(5.0, 0.01)
    assert not result[0] and not result[1] and not result[2] and math.isclose(result[3], 5.01)
    heave = fmu.getFloat64([fmu.vr["base_heave"]])[0]
    with pytest.raises(FMICallException):
        fmu.doStep(0.0, 0.01)  # not the crane's time
    fmu.terminate()
    fmu.freeInstance()
    res = simulate_fmu(unzipped_fmu, start_time=5.0, stop_time=5.01, step_size=0.01, output=["base_heave"],
                       start_values={"load_start": "hanging", "base_motion": "paper_eq38"})
    assert res["base_heave"][-1] == heave  # the FMI 2.0 FMU started at 5 s: the same base motion


def test_a_state_serialized_in_one_process_continues_bit_for_bit_in_another(unzipped_fmu3, tmp_path):
    data = continues_bit_for_bit(3, unzipped_fmu3, tmp_path)
    messages: list = []
    fmu = _slave(unzipped_fmu3, messages)
    fmu.enterInitializationMode(startTime=0.0)
    fmu.exitInitializationMode()
    for name, (bad, reason) in _variants(data).items():
        messages.clear()
        with pytest.raises(FMICallException) as info:
            fmu.deserializeFMUState(bad)
        assert info.value.status == FMI3_ERROR, name
        errors = [m for s, m in messages if s == FMI3_ERROR]
        assert len(errors) == 1 and reason in errors[0] and "fmi3DeserializeFMUState" in errors[0], (name, errors)
    fmu.doStep(0.0, 0.01)  # nothing changed: the instance steps on
    fmu.terminate()
    fmu.freeInstance()


def test_an_fmi2_state_is_refused_by_the_fmi3_fmu(unzipped_fmu, unzipped_fmu3, tmp_path):
    from test_fmu_state_bytes import host

    state = tmp_path / "state2.bin"
    host(2, unzipped_fmu, "save", state, tmp_path / "a.json")
    refused = host(3, unzipped_fmu3, "refuse", state, tmp_path / "b.json")
    assert refused["status"] == FMI3_ERROR
    assert any("saved by the FMI 2 FMU; this one is FMI 3" in m for _, m in refused["messages"])


def test_build_fmu_command_passes_the_fmi_version(tmp_path, capsys, monkeypatch):
    import fmu.build
    from crane_model.apps.cli import main

    asked = []
    monkeypatch.setattr(fmu.build, "build_fmu",
                        lambda out, fmi_version=2, **cache: asked.append(fmi_version) or tmp_path)
    assert main(["build-fmu", "--fmi-version", "3", "--out", str(tmp_path)]) == 0
    assert main(["build-fmu", "--out", str(tmp_path)]) == 0
    assert asked == [3, 2]
    assert main(["build-fmu", "--fmi-version", "4"]) == 2  # argparse's usage error
    assert "invalid choice: 4" in capsys.readouterr().err


def test_a_fresh_host_process_starts_the_fmi3_fmu_from_the_cache_and_exits_cleanly(fmu3_path):
    from fmu import bench

    run = bench.fresh_start(fmu3_path)  # raises on an exit status other than 0 or anything on stderr
    assert (run["cache_hits"], run["cache_misses"]) == (1, 0)
    assert run["start"] < 30.0  # s: a compile instead of the cache load takes about 45 s
