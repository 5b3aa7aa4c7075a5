"""The FMU in real FMI hosts (FMPy, libcosim) against the core it wraps."""

from __future__ import annotations

import math
import re
import shutil
import subprocess
import sys
import zipfile

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu
from fmu_driver import as_array

import crane_model as cm
from crane_model.signals import INPUTS, OUTPUT_NAMES, OUTPUTS, PARAMETERS

HANGING = {"load_start": "hanging", "base_motion": "none"}


def test_model_description_is_valid_and_complete(fmu_path):
    assert validate_fmu(str(fmu_path)) == []
    from fmpy import read_model_description

    md = read_model_description(str(fmu_path))
    assert md.modelName == "OffshoreCrane" and md.coSimulation.canGetAndSetFMUstate
    by_name = {v.name: v for v in md.modelVariables}
    assert [v.name for v in md.modelVariables if v.causality == "output"] == list(OUTPUT_NAMES)
    assert {v.name for v in md.modelVariables if v.causality == "input"} == {s.name for s in INPUTS}
    assert {v.name for v in md.modelVariables if v.causality == "parameter"} == {s.name for s in PARAMETERS}
    assert by_name["hoist_speed_cmd"].unit == "m/s" and float(by_name["hoist_speed_cmd"].max) == 5.0
    assert by_name["load_mass"].unit == "kg" and float(by_name["load_mass"].start) == 10000.0
    assert by_name["discretization"].start == "K1W1J1"
    assert {u.name for u in md.unitDefinitions} >= {"m", "m/s", "N", "N.m", "rad", "kg", "J"}
    assert len(md.initialUnknowns) == len(OUTPUT_NAMES)


def test_display_units(fmu_path):
    md = read_model_description(str(fmu_path))
    shown = {u.name: {d.name: d.factor for d in u.displayUnits} for u in md.unitDefinitions}
    degree = 180.0 / math.pi
    assert shown["rad"] == {"deg": pytest.approx(degree, rel=1e-15)}
    assert shown["rad/s"] == {"deg/s": pytest.approx(degree, rel=1e-15)}
    assert shown["rad/s2"] == {"deg/s2": pytest.approx(degree, rel=1e-15)}
    assert shown["N"] == {"kN": 1e-3} and shown["N.m"] == {"kN.m": 1e-3} and shown["J"] == {"MJ": 1e-6}
    assert shown["m"] == {} and shown["kg"] == {}
    by_name = {v.name: v for v in md.modelVariables}
    expected = {"slew_angle": "deg", "initial_boom_angle": "deg", "base_roll": "deg", "slew_speed_cmd": "deg/s",
                "base_pitch_ddot": "deg/s2", "hoist_rope_force": "kN", "base_torque_z": "kN.m",
                "energy_total": "MJ", "load_z": None, "load_mass": None}
    assert {name: by_name[name].displayUnit for name in expected} == expected
    assert all(v.displayUnit in shown[v.unit] for v in md.modelVariables if v.displayUnit)
    assert validate_fmu(str(fmu_path)) == []


def test_outputs_declare_their_direct_dependencies(fmu_path):
    md = read_model_description(str(fmu_path))
    declared = {u.variable.name: sorted(v.name for v in u.dependencies) for u in md.outputs}
    assert declared == {s.name: sorted(s.depends_on) for s in OUTPUTS}
    assert declared["base_force_x"] == ["hoist_speed_cmd", "slew_speed_cmd"] and declared["load_az"] == []
    assert all(v.causality == "input" for u in md.outputs for v in u.dependencies)


def test_outputs_follow_the_inputs_they_depend_on_before_the_step(driver):
    d = driver(**{**HANGING, "base_motion": "input"})
    d.initialize()
    for _ in range(30):
        d.set(slew_speed_cmd=0.02, base_z_dot=0.1)
        d.step(0.01)
    before = d.read()
    d.set(slew_speed_cmd=-0.3, hoist_speed_cmd=0.5, luff_speed_cmd=0.2, base_z=0.5, base_roll_ddot=1.0)
    after = d.read()  # same communication point, no step
    changed = {n for n in before if not math.isclose(after[n], before[n], rel_tol=1e-12, abs_tol=1e-9)}
    # the pedestal's torsion sde carries the slew drive's reaction: at an instant the torque about z at the
    # foot is that spring's, whatever the slew acceleration (the king frame turns against the pedestal top);
    # the base has not rolled or pitched (its inputs act from the next step), so its own z is {0}'s
    assert changed == {s.name for s in OUTPUTS if s.depends_on} - {"base_torque_z", "base_torque_local_z"}
    d.set(slew_speed_cmd=0.02, hoist_speed_cmd=0.0, luff_speed_cmd=0.0, base_z=0.0, base_roll_ddot=0.0)
    assert d.read() == before  # back to the inputs the outputs were computed with


def test_bundled_core_has_a_build_unique_name(fmu_path):
    names = zipfile.ZipFile(fmu_path).namelist()
    package = zipfile.ZipFile(fmu_path).read("resources/crane_core_package.txt").decode().strip()
    assert package.startswith("crane_core_") and len(package) == len("crane_core_") + 12
    assert f"resources/{package}/crane_model/kernels/dynamics.py" in names
    assert f"resources/{package}/crane_model/data/reference_crane.toml" in names
    assert not any(n.startswith("resources/crane_model/") for n in names)
    # the applications stay out (fmu/build_cache.py, NOT_BUNDLED): an edit of a command rebuilds no FMU
    assert not any(n.startswith(f"resources/{package}/crane_model/apps/") for n in names)
    module = zipfile.ZipFile(fmu_path).read("resources/slavemodule.txt").decode().strip()
    assert module == "offshore_crane_" + package.removeprefix("crane_core_")
    # the FMI layer is in the same package, and the script imports that copy (fmu/build.py, bundle_script)
    assert {f"resources/{package}/fmu/{name}.py" for name in ("core", "units", "state_bytes", "bridge")} <= set(names)
    assert not any(n.startswith("resources/fmu/") for n in names)
    script = zipfile.ZipFile(fmu_path).read(f"resources/{module}.py").decode()
    assert f"\nfrom {package}.fmu import bridge, core, units\n" in script and "\nfrom fmu import" not in script


def test_the_library_answers_integer_calls_itself(driver):
    """The crane has no Integer variable: our library answers fmi2GetInteger and fmi2SetInteger without
    calling Python (issue 24; the wording is the C library's, the bridge has no Integer methods), fmi2OK
    for no value references and fmi2Error naming the first otherwise, a Real's as unknown as any."""
    d = driver(**HANGING)
    d.initialize()
    assert d.fmu.getInteger([]) == []
    d.fmu.setInteger([], [])
    for call, args in (("getInteger", ([d.vr["load_z"]],)), ("setInteger", ([d.vr["load_mass"], 7], [1, 2]))):
        d.messages.clear()
        with pytest.raises(FMICallException) as refused:
            getattr(d.fmu, call)(*args)
        assert refused.value.status == 3
        assert d.messages == [(3, f"fmi2{call[0].upper()}{call[1:]} refused: unknown value reference "
                                  f"{args[0][0]}: this FMU has no Integer variables")]


def test_hanging_load_at_rest_keeps_dynamic_coefficient_one(fmu_path):
    res = simulate_fmu(str(fmu_path), stop_time=5.0, step_size=0.01, output_interval=0.01,
                       start_values=HANGING, output=["dynamic_coefficient"])
    assert len(res) == 501
    assert np.abs(res["dynamic_coefficient"] - 1.0).max() < 1e-4


def test_default_experiment_is_the_section3_lift(fmu_path):
    ex = read_model_description(str(fmu_path)).defaultExperiment
    assert (float(ex.startTime), float(ex.stopTime), float(ex.stepSize)) == (
        0.0, cm.SCENARIOS["paper_section3"].t_end, 0.01)
    assert ex.tolerance is None  # fixed-step RK4: nothing a tolerance could set


def test_fmpy_default_run_covers_the_whole_lift(fmu_path):
    res = simulate_fmu(str(fmu_path), output=["load_z", "dynamic_coefficient"])  # every setting by default
    assert res["time"][0] == 0.0 and res["time"][-1] == pytest.approx(40.0)
    assert np.all(np.diff(res["time"]) > 0)
    assert np.all(np.isfinite(res["load_z"]))


def test_fmpy_run_from_a_later_start_time_advances(fmu_path):
    res = simulate_fmu(str(fmu_path), start_time=5.0, stop_time=6.0, step_size=0.01, output_interval=0.01,
                       start_values=HANGING, output=["load_z", "dynamic_coefficient"])
    assert res["time"] == pytest.approx(5.0 + 0.01 * np.arange(101))
    # a hanging load under a still base stays at rest, whenever it starts
    assert np.abs(res["dynamic_coefficient"] - 1.0).max() < 1e-4
    assert np.ptp(res["load_z"]) < 1e-6


def test_fmu_started_later_equals_the_core_started_then(driver):
    start = {**HANGING, "base_motion": "paper_eq38"}  # the base heave's phase depends on the start time
    rows = _fmu_run(driver(**start), _lift, 0.01, 50, t0=5.0)
    core = _core_run(start, _lift, 0.01, 50, t0=5.0)
    assert rows == core
    assert core[0]["base_heave"] != pytest.approx(_core_run(start, _lift, 0.01, 1)[0]["base_heave"], abs=1e-3)


def test_input_table_hoists_the_load_two_metres(fmu_path):
    # hoist up at 0.5 m/s for 4 s; the kinematic drive's acceleration ramps at the start and the
    # stop are mirror images, so the hook ends 2 m higher once the rope's oscillation has settled
    table = np.array([(0.0, 0.5), (4.0, 0.5), (4.0, 0.0), (8.0, 0.0)],
                     dtype=[("time", np.float64), ("hoist_speed_cmd", np.float64)])
    res = simulate_fmu(str(fmu_path), stop_time=8.0, step_size=0.01, output_interval=0.01,
                       start_values={**HANGING, "hoist_drive": "kinematic"}, input=table, output=["load_z"])
    z = res["load_z"]
    rise = z[res["time"] >= 7.0].mean() - z[0]
    assert rise == pytest.approx(2.0, rel=0.02)


def _core_run(start, schedule, h, n, t0=0.0):
    model = cm.compile_model(cm.load_spec(), start.get("discretization", "K1W1J1"))
    params = {k: v for k, v in start.items() if k != "discretization"}
    sim = cm.Simulator(model, start_time=t0, **params)
    rows = []
    for k in range(n):  # to t + h, as an FMI master steps (not to (k + 1) h)
        rows.append(sim.advance(sim.t + h, **schedule(k * h)))
    return rows


def _fmu_run(d, schedule, h, n, t0=0.0):
    d.initialize(start_time=t0)
    rows = []
    for k in range(n):
        d.set(**schedule(k * h))
        d.step(h)
        rows.append(d.read())
    return rows


def _lift(t):
    return {"hoist_speed_cmd": 0.7 if t >= 0.2 else 0.0, "slew_speed_cmd": 0.02}


def test_fmu_outputs_equal_the_core_simulator(driver):
    start = {"discretization": "K1W1J1", "hoist_drive": "torque", "base_motion": "paper_eq33", "rope_slack": 0.05}
    core = _core_run(start, _lift, 0.01, 360)  # lift-off at about 3.25 s
    fmu = _fmu_run(driver(**start), _lift, 0.01, 360)
    names = [n for n in OUTPUT_NAMES if n != "load_on_deck"]
    a, b = as_array(core, names), as_array(fmu, names)
    scale = np.maximum(np.abs(a).max(axis=0), 1.0)
    assert np.abs(a - b).max(axis=0).max() <= 1e-12 * scale.max()
    assert np.all(np.abs(a - b) <= 1e-12 * scale)
    assert [r["load_on_deck"] for r in core] == [r["load_on_deck"] for r in fmu]
    assert not fmu[-1]["load_on_deck"] and fmu[0]["load_on_deck"]  # the lift-off happened in the window


def test_state_round_trip_is_bit_identical(driver):
    d = driver(**{**HANGING, "base_motion": "paper_eq38"})
    d.initialize()
    for _ in range(20):
        d.set(hoist_speed_cmd=0.3)
        d.step(0.01)
    state = d.fmu.getFMUstate()
    t_saved = d.t
    first = []
    for _ in range(30):
        d.step(0.01)
        first.append(d.read())
    d.fmu.setFMUstate(state)
    d.t = t_saved
    again = []
    for _ in range(30):
        d.step(0.01)
        again.append(d.read())
    d.fmu.freeFMUstate(state)
    assert first == again  # exact equality, every output of every step


def test_state_saved_between_setting_inputs_and_stepping_keeps_those_inputs(driver):
    d = driver(**{**HANGING, "hoist_drive": "kinematic"})
    d.initialize()
    d.step(0.01)
    d.set(hoist_speed_cmd=0.5)  # set, not yet stepped with: the state must carry it
    state = d.fmu.getFMUstate()
    t_saved = d.t
    first = []
    for _ in range(20):
        d.step(0.01)
        first.append(d.read())
    d.fmu.setFMUstate(state)
    d.t = t_saved
    again = []
    for _ in range(20):
        d.step(0.01)
        again.append(d.read())
    d.fmu.freeFMUstate(state)
    assert again == first
    assert first[-1]["load_z"] > first[0]["load_z"] + 0.005  # the hoist ran (the restored state has its command)


def test_reset_returns_to_the_freshly_initialized_state(driver):
    start = {**HANGING, "base_motion": "paper_eq38", "discretization": "K0W1J1"}
    d = driver(**start)
    fresh = _fmu_run(d, _lift, 0.01, 40)
    d.fmu.reset()
    d.t = 0.0
    assert _fmu_run(d, _lift, 0.01, 40) == fresh


FMI2_ERROR, FMI2_FATAL = 3, 4


@pytest.mark.parametrize("logging_on", [True, False])
@pytest.mark.parametrize("name, value, expected", [  # the parameter, its value and what is allowed
    ("discretization", "K9", ["`discretization`", "'K9'", "KxWyJz", "from 0 to 40"]),
    # a Real out of range (load_mass = -5) is refused by fmi2SetReal before initialization since
    # issue 23's defect 11: tests/fmu/test_fmu_checks.py
    ("spec_file", "/nonexistent/crane.toml", ["`spec_file`", "'/nonexistent/crane.toml'", "readable TOML file"]),
])
def test_bad_parameter_fails_initialization_with_a_message(driver, capfd, logging_on, name, value, expected):
    d = driver(logging_on=logging_on, **{name: value})
    with pytest.raises(FMICallException) as info:
        d.initialize()
    assert info.value.status == FMI2_ERROR  # a bad parameter is an error, the instance is not lost
    # the host's logger gets the reason whatever the logging level (errors are not debug logging),
    # and so does standard error
    logged = [m for status, m in d.messages if status == FMI2_ERROR]
    assert len(logged) == 1 and all(part in logged[0] for part in expected), d.messages
    stderr = capfd.readouterr().err
    assert "crane: OffshoreCrane initialization failed" in stderr
    assert all(part in stderr for part in expected), stderr
    d.close()  # the host frees the failed instance (fmi2FreeInstance only, after fmi2Fatal)
    good = driver("after", **HANGING)  # the process survives and a new instance works
    good.initialize()
    good.step(0.01)
    assert good.read()["dynamic_coefficient"] == pytest.approx(1.0, abs=1e-4)


@pytest.mark.parametrize("value", [float("nan"), 99.0])
def test_bad_input_is_refused_at_set_time_and_keeps_the_state(driver, value):
    # issue 23, defect 11: refused by fmi2SetReal at once (before, the next step discarded it)
    d = driver(**HANGING)
    d.initialize()
    d.step(0.01)
    before = d.read()
    with pytest.raises(FMICallException) as info:
        d.set(hoist_speed_cmd=value)
    assert info.value.status == 3  # fmi2Error
    assert any("`hoist_speed_cmd`: out of range" in m for _, m in d.messages)
    assert d.read() == before
    d.step(0.01)  # the instance goes on from the untouched state
    assert d.read()["load_z"] == pytest.approx(before["load_z"], abs=1e-6)


def test_instances_side_by_side_are_independent(driver):
    start_a = {**HANGING, "base_motion": "paper_eq38", "discretization": "K0W0J0"}
    start_b = {**HANGING, "base_motion": "paper_eq38", "discretization": "K2W2J2"}
    a, b = driver("a", **start_a), driver("b", **start_b)
    a.initialize()
    b.initialize()
    rows_a, rows_b = [], []
    for k in range(50):  # interleaved stepping
        for d, rows in ((a, rows_a), (b, rows_b)):
            d.set(**_lift(k * 0.01))
            d.step(0.01)
            rows.append(d.read())
    assert rows_a == _core_run(start_a, _lift, 0.01, 50)
    assert rows_b == _core_run(start_b, _lift, 0.01, 50)


COSIM_SCRIPT = r"""
import sys
from libcosimpy.CosimEnums import CosimExecutionState
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
from libcosimpy.CosimObserver import CosimObserver
from libcosimpy.CosimSlave import CosimLocalSlave

log_output_level(CosimLogLevel.ERROR)
fmu = sys.argv[1]
ex = CosimExecution.from_step_size(step_size=10_000_000)  # 10 ms
observer = CosimObserver.create_last_value()
ex.add_observer(observer)
slaves = {}
for name, disc in (("rigid", "K0W0J0"), ("flexible", "K2W2J2")):
    i = ex.add_local_slave(CosimLocalSlave(fmu_path=fmu, instance_name=name))
    refs = {v.name.decode(): v.reference for v in ex.slave_variables(i)}
    ex.string_initial_value(i, refs["discretization"], disc)
    ex.string_initial_value(i, refs["load_start"], "hanging")
    ex.string_initial_value(i, refs["base_motion"], "paper_eq38")
    slaves[name] = (i, refs)
assert ex.simulate_until(target_time=10_000_000_000)
status = ex.status()
assert status.current_time == 10_000_000_000, status
for name, (i, refs) in slaves.items():
    z, eta = observer.last_real_values(i, [refs["load_z"], refs["dynamic_coefficient"]])
    print(name, z, eta)
"""


def test_libcosim_runs_two_instances_for_ten_seconds(fmu_path, tmp_path):
    script = tmp_path / "cosim.py"
    script.write_text(COSIM_SCRIPT)
    run = subprocess.run([sys.executable, str(script), str(fmu_path)], capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr[-3000:]
    values = {line.split()[0]: [float(x) for x in line.split()[1:]] for line in run.stdout.splitlines()}
    assert set(values) == {"rigid", "flexible"}
    for name, start in (("rigid", "K0W0J0"), ("flexible", "K2W2J2")):
        core = _core_run({**HANGING, "base_motion": "paper_eq38", "discretization": start},
                         lambda t: {}, 0.01, 1000)[-1]
        assert values[name] == pytest.approx([core["load_z"], core["dynamic_coefficient"]], rel=1e-9)


OSP_LATE_START = """<?xml version="1.0" encoding="utf-8"?>
<OspSystemStructure xmlns="http://opensimulationplatform.com/MSMI/OSPSystemStructure" version="0.1">
  <StartTime>5.0</StartTime>
  <BaseStepSize>0.01</BaseStepSize>
  <Algorithm>fixedStep</Algorithm>
  <Simulators>
    <Simulator name="crane" source="OffshoreCrane.fmu" stepSize="0.01">
      <InitialValues>
        <InitialValue variable="load_start"><String value="hanging"/></InitialValue>
        <InitialValue variable="base_motion"><String value="paper_eq38"/></InitialValue>
      </InitialValues>
    </Simulator>
  </Simulators>
</OspSystemStructure>
"""

COSIM_LATE_START_SCRIPT = r"""
import sys
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
from libcosimpy.CosimObserver import CosimObserver

log_output_level(CosimLogLevel.ERROR)
ex = CosimExecution.from_osp_config_file(osp_path=sys.argv[1])
observer = CosimObserver.create_last_value()
ex.add_observer(observer)
refs = {v.name.decode(): v.reference for v in ex.slave_variables(0)}
assert ex.simulate_until(target_time=6_000_000_000), "simulate_until failed"
status = ex.status()
assert status.current_time == 6_000_000_000, status
print(*observer.last_real_values(0, [refs["load_z"], refs["dynamic_coefficient"], refs["base_heave"]]))
"""


def test_libcosim_runs_from_a_start_time_of_five_seconds(fmu_path, tmp_path):
    shutil.copy(fmu_path, tmp_path / "OffshoreCrane.fmu")
    (tmp_path / "OspSystemStructure.xml").write_text(OSP_LATE_START)
    script = tmp_path / "cosim.py"
    script.write_text(COSIM_LATE_START_SCRIPT)
    run = subprocess.run([sys.executable, str(script), str(tmp_path)], capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr[-3000:]
    values = [float(x) for x in run.stdout.split()]
    core = _core_run({"load_start": "hanging", "base_motion": "paper_eq38"}, lambda t: {}, 0.01, 100, t0=5.0)[-1]
    assert values == pytest.approx([core["load_z"], core["dynamic_coefficient"], core["base_heave"]], rel=1e-9)


def test_requirements_install_and_import_in_a_clean_venv(fmu_path, tmp_path):
    reqs = zipfile.ZipFile(fmu_path).read("resources/requirements.txt").decode().split()
    names = [re.split(r"[<>=!~]", r, maxsplit=1)[0] for r in reqs]
    assert set(names) == {"numpy", "numba"}  # all the bundled core imports
    assert all(">=" in r and "<" in r for r in reqs)  # every one with version bounds
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True, timeout=300)
    py = venv / "bin" / "python"
    (tmp_path / "requirements.txt").write_text("\n".join(reqs) + "\n")
    subprocess.run([str(py), "-m", "pip", "install", "--quiet", "-r", str(tmp_path / "requirements.txt")],
                   check=True, timeout=900, capture_output=True)
    check = subprocess.run([str(py), "-c", f"import {', '.join(names)}"], capture_output=True, text=True, timeout=300)
    assert check.returncode == 0, check.stderr


def test_a_fresh_extraction_loads_the_kernels_from_the_cache_the_fmu_carries(fmu_path, tmp_path):
    """Every host that unzips the FMU anew (FMPy's simulate_fmu does, for every run) would compile the
    kernels for half a minute; the FMU carries their numba cache, which a fresh extraction must hit."""
    script = f"""
import sys
sys.modules["crane_model"] = None  # a host without the project installed
from fmpy import extract, simulate_fmu
where = extract({str(fmu_path)!r}, unzipdir={str(tmp_path / "x")!r})
simulate_fmu(where, stop_time=0.1, step_size=0.01, output=["load_z"])
package = open(str(where) + "/resources/crane_core_package.txt").read().strip()
rollout = sys.modules[package + ".crane_model.kernels.stepping"].rollout
print(sum(rollout.stats.cache_hits.values()), sum(rollout.stats.cache_misses.values()))
"""
    run = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr[-3000:]
    hits, misses = map(int, run.stdout.split()[-2:])
    assert (hits, misses) == (1, 0)


def test_build_fmu_command_writes_the_fmu(tmp_path, capsys):
    from crane_model.apps.cli import main

    assert main(["build-fmu", "--out", str(tmp_path / "out")]) == 0
    path = tmp_path / "out" / "OffshoreCrane.fmu"
    assert f"wrote {path}" in capsys.readouterr().out
    assert validate_fmu(str(path)) == []


def test_readme_fmu_table_is_generated_from_the_signal_table():
    from pathlib import Path

    from fmu.build import variable_table_markdown

    readme = (Path(__file__).resolve().parents[2] / "README.md").read_text()
    assert variable_table_markdown() in readme


def test_reaching_the_upper_hoist_limit_stops_the_hook_and_warns_the_master_once(driver):
    """Full speed up from 6 m below the boom head: the limit output goes to +1, the hook stops short
    of the sheave, and the master's log gets one warning (fmi2Warning) naming the limit."""
    d = driver(load_start="hanging", base_motion="none", hoist_drive="kinematic", hanging_rope_length=6.0)
    d.initialize()
    d.set(hoist_speed_cmd=2.0)
    rows = []
    for _ in range(400):
        d.step(0.01)
        rows.append(d.read())
    assert rows[0]["hoist_limit"] == 0.0 and rows[-1]["hoist_limit"] == 1.0
    gap = [((r["boom_head_x"] - r["load_x"]) ** 2 + (r["boom_head_y"] - r["load_y"]) ** 2
            + (r["boom_head_z"] - r["load_z"]) ** 2) ** 0.5 for r in rows]
    assert min(gap) > cm.load_spec().hoist.two_block_clearance - 0.01
    warnings = [m for status, m in d.messages if status == 1 and "upper hoist limit" in m]
    assert len(warnings) == 1
