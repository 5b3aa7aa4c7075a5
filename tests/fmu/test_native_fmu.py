"""The native FMU (``crane-sim build-fmu --native``): a C host, FMPy and libcosim against the core.

The FMU is built once per session for this machine's CPU (``cpu="host"``: its kernels come from
the numba cache the core's tests fill, so the build costs seconds, not a fresh compile); the
default x86-64-v3 build differs only in the target handed to LLVM.  The C master
(``native_master.c``) is compiled with the system ``cc``.
"""

from __future__ import annotations

import math
import re
import subprocess
import sys
import zipfile
from pathlib import Path

import fmpy
import numpy as np
import pytest

import crane_model as cm
from crane_model.signals import OUTPUTS

MASTER = Path(__file__).with_name("native_master.c")
DT = 0.01
LIFT = cm.SCENARIOS["paper_section3"]
LIFT_END = LIFT.t_end  # the whole 40 s section-3 lift: the native run costs 0.3 s, the core's 1 s
REAL_OUTPUTS = [s.name for s in OUTPUTS if s.kind == "real"]
# the native FMU and the core run the same kernels, set-up included, compiled twice (the FMU's object code
# apart from the core's JIT, whose fused multiply-adds may fall elsewhere): measured 2e-11 relative over the lift
TOLERANCE = 1e-9


# `native` (the built FMU, its C master, value references) is tests/fmu/conftest.py's: shared with
# test_native_state_and_guards.py


def _lift_settings(native: dict, **extra: float) -> list[str]:
    vr = native["vr"]
    settings = {"hoist_speed_cmd": 0.7, "initial_boom_angle": LIFT.params["initial_boom_angle"], **extra}
    args = []
    for name, value in settings.items():
        args += ["--set", f"{vr[name]}={value!r}"]
    return args


def master(native: dict, t_end: float, *args: str, check: bool = True) -> subprocess.CompletedProcess:
    outputs = ",".join(str(native["vr"][n]) for n in REAL_OUTPUTS)
    run = subprocess.run([str(native["master"]), str(native["so"]), (native["root"] / "resources").as_uri(),
                          native["guid"], repr(t_end), repr(DT), "--out", outputs, *args],
                         capture_output=True, text=True, timeout=300)
    if check:
        assert run.returncode == 0, run.stdout[-2000:] + run.stderr[-2000:]
    return run


def rows(run: subprocess.CompletedProcess, tag: str = "A") -> np.ndarray:
    return np.array([[float(x) for x in line.split()[1:]] for line in run.stdout.splitlines()
                     if line.startswith(tag + " ")])


def core_lift(t_end: float, **params: float) -> np.ndarray:
    """The core's Simulator advanced as the FMU steps, with the lift's parameters and commands."""
    hoist = params.pop("hoist_speed_cmd", 0.7)
    sim = cm.build_simulator({"initial_boom_angle": LIFT.params["initial_boom_angle"], **params},
                             inputs={"hoist_speed_cmd": hoist})
    out = [[sim.t, *(sim.outputs()[n] for n in REAL_OUTPUTS)]]
    for _ in range(round(t_end / DT)):
        values = sim.advance(sim.t + DT, rollback=True)
        out.append([sim.t, *(values[n] for n in REAL_OUTPUTS)])
    return np.array(out)


@pytest.fixture(scope="session")
def lift(native) -> np.ndarray:
    return rows(master(native, LIFT_END, *_lift_settings(native)))


def test_the_lift_parameters_are_the_fmu_defaults():
    """The C master sets only the hoist command and the boom angle: the rest of section 3 is the default."""
    defaults = {p.name: p.default for p in cm.signals.PARAMETERS}
    for name, value in LIFT.params.items():
        if name != "initial_boom_angle":
            assert defaults[name] == value, name
    assert LIFT.schedule == ((0.0, {"hoist_speed_cmd": 0.7}),)


def test_binary_needs_no_python_and_no_numba(native):
    ldd = subprocess.run(["ldd", str(native["so"])], capture_output=True, text=True, check=True).stdout
    assert "python" not in ldd.lower()
    libraries = {line.split()[0] for line in ldd.splitlines() if line.strip()}
    assert all(re.match(r"(linux-vdso|libc\.|libm\.|/lib64/ld-linux)", lib) for lib in libraries), libraries
    undefined = subprocess.run(["nm", "-D", "--undefined-only", str(native["so"])], capture_output=True, text=True,
                               check=True).stdout.split()
    assert not [s for s in undefined if s.startswith(("Py", "_Py", "numba", "NRT"))], undefined
    exported = subprocess.run(["nm", "-D", "--defined-only", str(native["so"])], capture_output=True, text=True,
                              check=True).stdout.split()[2::3]
    assert exported and all(name.startswith("fmi2") for name in exported), exported
    # the newest glibc symbol version it needs: old enough for any Linux of the last decade
    versions = re.findall(r"GLIBC_(\d+)\.(\d+)", subprocess.run(["objdump", "-T", str(native["so"])],
                                                                 capture_output=True, text=True, check=True).stdout)
    assert max((int(a), int(b)) for a, b in versions) <= (2, 17), sorted(set(versions))


def test_model_description_is_the_pythonfmu_one(native):
    """Same variables, value references, causalities, units and starts as the pythonfmu FMU's
    description (both come from offshore_crane.OffshoreCrane.to_xml); state serialisable."""
    from fmu import offshore_crane

    slave = offshore_crane.OffshoreCrane(instance_name="x", resources="", visible=False)
    reference = slave.to_xml({"canGetAndSetFMUstate": "true"})
    from xml.etree.ElementTree import fromstring

    ours = fromstring(native["description"].encode())
    assert [v.attrib for v in ours.find("ModelVariables")] == [v.attrib for v in reference.find("ModelVariables")]
    assert [[c.attrib for c in v] for v in ours.find("ModelVariables")] == \
        [[c.attrib for c in v] for v in reference.find("ModelVariables")]
    cosim = ours.find("CoSimulation").attrib
    assert cosim["canSerializeFMUstate"] == "true" and cosim["needsExecutionTool"] == "false"
    assert cosim["modelIdentifier"] == "OffshoreCrane"


def test_c_master_runs_the_section3_lift_as_the_core(native, lift):
    core = core_lift(LIFT_END)
    assert lift.shape == core.shape
    # relative to each output's largest value over the lift: a torque about the vertical, near 0, is a
    # sum of terms of 1e5 N m and carries their rounding
    scale = np.maximum(1.0, np.max(np.abs(core), axis=0))
    worst = np.max(np.abs(lift - core) / scale, axis=0)
    assert np.all(worst <= TOLERANCE), dict(zip(["t", *REAL_OUTPUTS], worst, strict=True))
    eta = lift[:, 1 + REAL_OUTPUTS.index("dynamic_coefficient")]
    assert eta.max() > 1.1  # the lift happened: the load left the deck with a dynamic overshoot


def test_two_instances_in_one_process_are_independent(native, lift):
    vr = native["vr"]
    run = master(native, 5.0, *_lift_settings(native), "--twin", f"{vr['hoist_speed_cmd']}=0.3")
    a, b = rows(run, "A"), rows(run, "B")
    assert np.array_equal(a, lift[: len(a)])  # bit for bit the single instance's rows
    alone = rows(master(native, 5.0, *_lift_settings(native, hoist_speed_cmd=0.3)))
    assert np.array_equal(b, alone[1:])


def test_get_and_set_state_are_exact(native):
    run = master(native, 8.0, *_lift_settings(native), "--getset", "3.0")
    first, second = run.stdout.split("pass 2\n")
    one = rows(subprocess.CompletedProcess([], 0, first))
    two = rows(subprocess.CompletedProcess([], 0, second))
    assert len(two) == round(5.0 / DT)
    assert np.array_equal(one[-len(two):], two)


def test_a_serialised_state_continues_bit_for_bit_in_another_process(native, lift, tmp_path):
    state = tmp_path / "state.bin"
    master(native, 12.0, *_lift_settings(native), "--save", "6.0", str(state))
    resumed = rows(master(native, 12.0, *_lift_settings(native), "--load", str(state)))
    start = round(6.0 / DT)
    assert resumed[0, 0] == pytest.approx(6.0)
    assert np.array_equal(resumed[:, 1:], lift[start : start + len(resumed), 1:])


@pytest.mark.parametrize(("settings", "message"), [
    ({"--str": ("discretization", "K2W2J2")}, "carries no compiled model K2W2J2-rfem"),
    ({"--str": ("discretization", "K1X1J1")}, "`discretization`: not of the form KxWyJz"),
    ({"--str": ("spec_file", "other.toml")}, "crane-sim build-fmu --native --spec FILE"),
    ({"--str": ("base_motion", "wild")}, "`base_motion`: not allowed"),
    ({"--set": ("internal_step", 0.05)}, "`internal_step`: too large for RK4 stability"),
])
def test_a_bad_parameter_fails_initialisation_with_a_message(native, settings, message):
    (option, (name, value)), = settings.items()
    run = master(native, 1.0, option, f"{native['vr'][name]}={value}", check=False)
    assert run.returncode == 3 and "init_status 3" in run.stdout, run.stdout + run.stderr  # fmi2Error, no crash
    assert message in run.stderr, run.stderr


@pytest.mark.parametrize("params", [
    {"initial_boom_angle": 1.44},
    {"load_start": "hanging", "hanging_rope_length": 199.0},
    {"load_start": "hanging", "hanging_rope_length": 1.0},
    {"rope_slack": 20.0, "load_mass": 1.0},
    {"internal_step": 0.05},
])
def test_a_refused_set_up_says_the_cores_words(native, params):
    """One set-up, one message table: the native FMU's C layer says what the Simulator raises, word
    for word (its messages are generated from crane_model/api/setup_messages.py)."""
    with pytest.raises(cm.CraneError) as refused:
        cm.build_simulator(params)
    words = str(refused.value)
    args = []
    for name, value in params.items():
        args += ["--str" if isinstance(value, str) else "--set", f"{native['vr'][name]}={value}"]
    run = master(native, 1.0, *args, check=False)
    assert run.returncode == 3 and "init_status 3" in run.stdout, run.stdout + run.stderr
    assert f"OffshoreCrane initialization failed: {words}" in run.stderr, (words, run.stderr)


def test_starts_in_milliseconds(native):
    run = master(native, 0.1, *_lift_settings(native), "--time")
    startup = float(re.search(r"startup_ms (\S+)", run.stdout).group(1))
    assert startup < 500.0  # target 50 ms (fmu/bench.py --native: 1-2 ms); generous for a loaded machine


def test_fmpy_validates_and_simulates_it(native):
    from fmpy.validation import validate_fmu

    assert validate_fmu(str(native["fmu"])) == []
    result = fmpy.simulate_fmu(str(native["fmu"]), stop_time=2.0, output_interval=DT, step_size=DT,
                               start_values={"hoist_speed_cmd": 0.7,
                                             "initial_boom_angle": LIFT.params["initial_boom_angle"]},
                               output=["load_z", "hoist_rope_force"])
    assert len(result) == round(2.0 / DT) + 1
    core = core_lift(2.0)
    for name in ("load_z", "hoist_rope_force"):
        assert np.allclose(result[name], core[:, 1 + REAL_OUTPUTS.index(name)], rtol=TOLERANCE, atol=TOLERANCE)


COSIM_SCRIPT = r"""
import sys
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
from libcosimpy.CosimObserver import CosimObserver
from libcosimpy.CosimSlave import CosimLocalSlave

log_output_level(CosimLogLevel.ERROR)
ex = CosimExecution.from_step_size(step_size=10_000_000)  # 10 ms
observer = CosimObserver.create_last_value()
ex.add_observer(observer)
i = ex.add_local_slave(CosimLocalSlave(fmu_path=sys.argv[1], instance_name="crane"))
refs = {v.name.decode(): v.reference for v in ex.slave_variables(i)}
ex.real_initial_value(i, refs["hoist_speed_cmd"], 0.7)
ex.real_initial_value(i, refs["initial_boom_angle"], float(sys.argv[2]))
assert ex.simulate_until(target_time=3_000_000_000)
print(*observer.last_real_values(i, [refs["load_z"], refs["hoist_rope_force"]]))
"""


def test_libcosim_runs_it(native, lift, tmp_path):
    script = tmp_path / "cosim.py"
    script.write_text(COSIM_SCRIPT)
    run = subprocess.run([sys.executable, str(script), str(native["fmu"]), repr(LIFT.params["initial_boom_angle"])],
                         capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr[-3000:]
    z, force = (float(x) for x in run.stdout.split())
    at = round(3.0 / DT)
    assert z == pytest.approx(lift[at, 1 + REAL_OUTPUTS.index("load_z")], rel=TOLERANCE)
    assert force == pytest.approx(lift[at, 1 + REAL_OUTPUTS.index("hoist_rope_force")], rel=TOLERANCE, abs=1e-6)
    assert math.isfinite(z)


# --- FMI 3.0 from the same native layer (--fmi-version 3)


def test_fmi3_has_the_fmi2_variables(native, native3):
    from xml.etree.ElementTree import fromstring

    with zipfile.ZipFile(native3) as z:
        ours = fromstring(z.read("modelDescription.xml"))
        assert "binaries/x86_64-linux/OffshoreCrane.so" in z.namelist()
    assert ours.get("fmiVersion") == "3.0"
    fmi3 = {v.get("name"): (int(v.get("valueReference")), v.get("causality"), v.get("unit"))
            for v in ours.find("ModelVariables")}
    fmi2 = fromstring(native["description"].encode())
    for v in fmi2.find("ModelVariables"):
        typed = next(iter(v))
        expected = (int(v.get("valueReference")), v.get("causality"), typed.get("unit"))
        assert fmi3[v.get("name")] == expected, v.get("name")
    assert fmi3["time"][1] == "independent"


def test_fmi3_validates_and_simulates_as_the_core(native3):
    from fmpy.validation import validate_fmu

    assert validate_fmu(str(native3)) == []
    result = fmpy.simulate_fmu(str(native3), stop_time=2.0, output_interval=DT, step_size=DT,
                               start_values={"hoist_speed_cmd": 0.7,
                                             "initial_boom_angle": LIFT.params["initial_boom_angle"]},
                               output=["load_z", "hoist_rope_force", "base_force_z"])
    core = core_lift(2.0)
    for name in ("load_z", "hoist_rope_force", "base_force_z"):
        assert np.allclose(result[name], core[:, 1 + REAL_OUTPUTS.index(name)], rtol=TOLERANCE, atol=TOLERANCE)


def test_fmi3_serialised_state_continues_bit_for_bit_in_another_instance(native3, tmp_path):
    from fmpy import extract, read_model_description
    from fmpy.fmi3 import FMU3Slave

    md = read_model_description(str(native3))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unzipped = extract(str(native3), unzipdir=str(tmp_path / "fmu"))
    outputs = [vr[n] for n in REAL_OUTPUTS]

    def start(name):
        fmu = FMU3Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier="OffshoreCrane", instanceName=name)
        fmu.instantiate()
        fmu.enterInitializationMode(startTime=0.0)
        fmu.setFloat64([vr["hoist_speed_cmd"], vr["initial_boom_angle"]], [0.7, LIFT.params["initial_boom_angle"]])
        fmu.exitInitializationMode()
        return fmu

    a = start("a")
    for k in range(300):
        a.doStep(k * DT, DT)
    blob = a.serializeFMUState(a.getFMUState())
    b = start("b")
    b.setFMUState(b.deserializeFMUState(blob))
    assert b.getFloat64([vr["time"]]) == pytest.approx([3.0])
    for k in range(300, 500):
        a.doStep(k * DT, DT)
        b.doStep(k * DT, DT)
        assert a.getFloat64(outputs) == b.getFloat64(outputs)
    for fmu in (a, b):
        fmu.terminate()
        fmu.freeInstance()


def _refusals_alike(instantiation, token_argument: str, libraries: dict, cases: dict) -> dict[str, str]:
    """Each case's one refusal message, the same from every library (``name: (library, its GUID or
    token)``, the token written <token>): the native one's, by case.  ``instantiation(library, **asked)``
    is _fmi2_instantiation or _fmi3_instantiation."""
    refusals = {}
    for case, asked in cases.items():
        answers = {}
        for name, (library, token) in libraries.items():
            made, messages = instantiation(library, **{token_argument: token.encode(), **asked})
            assert not made and len(messages) == 1, (case, name, messages)
            answers[name] = messages[0].replace(token, "<token>")
        assert answers["native"] == answers["python"], (case, answers)
        refusals[case] = answers["native"]
    return refusals


def _fmi2_instantiation(library: Path, **asked) -> tuple[bool, list[str]]:
    """fmi2Instantiate of ``library`` called with ``asked`` over the defaults, through ctypes; (made an
    instance, the messages logged).  The logger is FMI 2.0's, called here with the message as its format."""
    import ctypes

    log = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_char_p)
    messages: list[str] = []
    logger = log(lambda _env, _name, _status, _category, text: messages.append(text.decode()))

    class Callbacks(ctypes.Structure):  # fmi2CallbackFunctions
        _fields_ = [("logger", log), ("allocateMemory", ctypes.c_void_p), ("freeMemory", ctypes.c_void_p),
                    ("stepFinished", ctypes.c_void_p), ("componentEnvironment", ctypes.c_void_p)]

    callbacks = Callbacks(logger, None, None, None, None)
    lib = ctypes.CDLL(str(library))
    instantiate = lib.fmi2Instantiate
    instantiate.argtypes = [ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_char_p, ctypes.POINTER(Callbacks),
                            ctypes.c_int, ctypes.c_int]
    instantiate.restype = ctypes.c_void_p
    args = {"name": b"crane", "fmu_type": 1, "guid": b"", "resources": b"file:///nowhere/resources", **asked}
    instance = instantiate(args["name"], args["fmu_type"], args["guid"], args["resources"], ctypes.byref(callbacks),
                           0, 0)
    if instance:
        lib.fmi2FreeInstance(ctypes.c_void_p(instance))
    return bool(instance), messages


def test_both_fmi2_fmus_refuse_the_same_instantiations_alike(native, unzipped_fmu):
    """One set of instantiation checks (fmu/native/fmi_machine.h) for the native and the Python FMI 2.0
    libraries: the same refusals, in the same order, with the same messages (each FMU names its GUID)."""
    libraries = {"native": (native["so"], native["guid"]),
                 "python": (Path(unzipped_fmu) / "binaries" / "linux64" / "OffshoreCrane.so",
                            fmpy.read_model_description(str(unzipped_fmu)).guid)}
    cases = {
        "no name": {"name": b""},
        "NULL name": {"name": None},
        "model exchange": {"fmu_type": 0},
        "wrong GUID": {"guid": b"{not-this-one}"},
        "NULL GUID": {"guid": None},
        "no resources": {"resources": None},
        "empty name and model exchange": {"name": b"", "fmu_type": 0},  # the order: the name first
    }
    refusals = _refusals_alike(_fmi2_instantiation, "guid", libraries, cases)
    assert all(text.startswith("fmi2Instantiate: ") for text in refusals.values()), refusals
    assert refusals["empty name and model exchange"] == "fmi2Instantiate: the instance name must not be empty"


def _fmi3_instantiation(library: Path, **asked) -> tuple[bool, list[str]]:
    """fmi3InstantiateCoSimulation (or, ``interface=...``, another instantiate function) of ``library``
    called with ``asked`` over the defaults, through ctypes; (made an instance, the messages logged)."""
    import ctypes

    log = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_char_p)
    messages: list[str] = []
    logger = log(lambda _env, _status, _category, text: messages.append(text.decode()))
    lib = ctypes.CDLL(str(library))
    interface = asked.pop("interface", "CoSimulation")
    args = {"name": b"crane", "token": b"", "resources": b"/nowhere/resources/", "event_mode": False,
            "n_intermediate": 0, **asked}
    if interface == "CoSimulation":
        instantiate = lib.fmi3InstantiateCoSimulation
        instantiate.argtypes = [ctypes.c_char_p, ctypes.c_char_p, ctypes.c_char_p, ctypes.c_bool, ctypes.c_bool,
                                ctypes.c_bool, ctypes.c_bool, ctypes.c_void_p, ctypes.c_size_t, ctypes.c_void_p,
                                log, ctypes.c_void_p]
        call = (args["name"], args["token"], args["resources"], False, False, args["event_mode"], False, None,
                args["n_intermediate"], None, logger, None)
    else:
        clock_callbacks = 3 if interface == "ScheduledExecution" else 0  # clock update, lock and unlock preemption
        instantiate = getattr(lib, f"fmi3Instantiate{interface}")
        instantiate.argtypes = [ctypes.c_char_p, ctypes.c_char_p, ctypes.c_char_p, ctypes.c_bool, ctypes.c_bool,
                                ctypes.c_void_p, log] + [ctypes.c_void_p] * clock_callbacks
        call = (args["name"], args["token"], args["resources"], False, False, None, logger) + (None,) * clock_callbacks
    instantiate.restype = ctypes.c_void_p
    instance = instantiate(*call)
    if instance:
        lib.fmi3FreeInstance(ctypes.c_void_p(instance))
    return bool(instance), messages


def test_both_fmi3_fmus_refuse_the_same_instantiations_alike(native3, unzipped_fmu3, tmp_path):
    """One set of instantiation checks (fmu/native/fmi_machine.h) for the native and the Python FMI 3.0
    libraries: the same refusals, in the same order, with the same messages (each FMU names its token)."""
    unzipped = fmpy.extract(str(native3), unzipdir=str(tmp_path / "native3"))
    libraries = {}
    for name, root in (("native", Path(unzipped)), ("python", Path(unzipped_fmu3))):
        token = fmpy.read_model_description(str(root)).guid
        libraries[name] = (root / "binaries" / "x86_64-linux" / "OffshoreCrane.so", token)
    cases = {
        "no name": {"name": b""},
        "wrong token": {"token": b"{not-this-one}"},
        "event mode": {"event_mode": True},
        "intermediate variables": {"n_intermediate": 2},
        "no resources": {"resources": None},
        "empty name and event mode": {"name": b"", "event_mode": True},  # the order: the name first
        "model exchange": {"interface": "ModelExchange"},
        "scheduled execution": {"interface": "ScheduledExecution"},
    }
    refusals = _refusals_alike(_fmi3_instantiation, "token", libraries, cases)
    assert all(text.startswith("fmi3Instantiate") for text in refusals.values()), refusals
    assert refusals["empty name and event mode"].endswith(": the instance name must not be empty"), refusals


def test_fmi3_resource_path_is_a_path_not_a_uri(native3, tmp_path):
    """FMI 3.0 passes resourcePath as a file path: a folder named with a URI escape ("%20") is found as
    it is, not decoded to a space (the shared resource_path keeps plain paths)."""
    from fmpy.fmi3 import FMU3Slave

    md = fmpy.read_model_description(str(native3))
    unzipped = fmpy.extract(str(native3), unzipdir=str(tmp_path / "crane%20fmu"))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu = FMU3Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier="OffshoreCrane", instanceName="a")
    fmu.instantiate()
    fmu.enterInitializationMode(startTime=0.0)
    fmu.exitInitializationMode()  # reads resources/models/<case>.img under the escaped folder's name
    fmu.doStep(0.0, DT)
    assert fmu.getFloat64([vr["time"]]) == pytest.approx([DT])
    fmu.terminate()
    fmu.freeInstance()


@pytest.mark.parametrize(("argv", "message"), [
    (["--cpu", "host"], "`--cpu` is an option of --native builds"),
    (["--native", "--model", "vessel"], "--native builds the crane FMU"),
    (["--fmi-version", "3", "--model", "vessel"], "--fmi-version 3 builds the crane FMU"),
    (["--native", "--cpu", "pentium"], "`cpu`: not a target, got 'pentium'"),
    (["--native", "--discretizations", "K1W1"], "`discretization`: not of the form KxWyJz"),
])
def test_build_fmu_refuses_bad_native_options(argv, message, tmp_path, capsys):
    from crane_model.apps.cli import main

    assert main(["build-fmu", "--out", str(tmp_path), *argv]) == 2
    assert message in capsys.readouterr().err
