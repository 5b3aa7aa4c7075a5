"""Issue 23, defects 2, 3 and 10: the vessel FMU discards a communication step it could not finish in a
bounded time (``doStep(0, 1e9)`` had not returned after 100 s), as the crane FMU does; ``build-fmu``
whose warm-up outlasts its timeout says so in one ``crane-sim: error:`` line (it was an uncaught
``subprocess.TimeoutExpired``); every crane FMU (native and pythonfmu, FMI 2.0 and 3.0) applies the
core's floor on the RK4 step (``init_kernels.MIN_INTERNAL_STEP``, 1 us: at most 1e6 steps per simulated
second) at set time and again at initialization, where the native FMU took 1e-9 s and each doStep was
bounded only by its 1e7 sub-steps (about 75 s of wall time per call at 1 us)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from crane_model.apps.cli import main
from crane_model.kernels import init_kernels as IK
from fmu import build, vessel

ROOT = Path(__file__).resolve().parents[2]

# FMPy in a process of its own, so that a hang is a timeout of the test and not of the suite
_HOST = textwrap.dedent("""
    import sys, time
    from fmpy import extract, read_model_description
    from fmpy.fmi1 import FMICallException
    from fmpy.fmi2 import FMU2Slave
    path, unzip = sys.argv[1], sys.argv[2]
    description = read_model_description(path)
    messages = []
    fmu = FMU2Slave(guid=description.guid, unzipDirectory=extract(path, unzipdir=unzip),
                    modelIdentifier=description.coSimulation.modelIdentifier, instanceName="vessel")
    fmu.instantiate(loggingOn=True, callbacks=None)
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    for size in (1e9, 1000.000001 * 1.0):
        start = time.monotonic()
        try:
            fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=size)
            status = 0
        except FMICallException as err:
            status = err.status
        print(f"step {size!r}: status {status} in {time.monotonic() - start:.3f} s", flush=True)
    fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.01)  # the state was untouched
    print("then ok", flush=True)
    fmu.terminate()
    fmu.freeInstance()
""")


def test_defect3_the_vessel_fmu_discards_a_huge_step_at_once(vessel_fmu, tmp_path):
    run = subprocess.run([sys.executable, "-c", _HOST, str(vessel_fmu), str(tmp_path / "x")], capture_output=True,
                         text=True, timeout=120, env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert run.returncode == 0, run.stderr[-3000:]
    lines = [line for line in run.stdout.splitlines() if line.startswith(("step ", "then "))]  # not the log
    for line in lines[:2]:  # fmi2Discard (2), at once: more than MAX_SUBSTEPS steps of 10 ms
        assert ": status 2 in " in line and float(line.split(" in ")[1].split()[0]) < 1.0, lines
    assert lines[2] == "then ok"
    assert f"more than {vessel.MAX_SUBSTEPS} RK4 steps of 0.01 s" in run.stdout + run.stderr


def test_defect10_a_warm_up_that_times_out_is_one_error_line(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(build, "WARM_UP_TIMEOUT", 0.01)
    assert main(["build-fmu", "--no-cache", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("crane-sim: error: build-fmu: compiling the FMU's kernels (the warm-up step") \
        and "did not finish within 0.01 s" in err and "retry" in err and "Traceback" not in err
    assert not list(tmp_path.iterdir())  # nothing written


# --- defect 2 in the FMUs: the core's 1 us floor on internal_step

# FMPy in a process of its own (a hang is the test's timeout, not the suite's); prints one JSON object
_FLOOR_HOST = textwrap.dedent("""
    import hashlib, json, struct, sys, time
    sys.path.insert(0, sys.argv[2])  # tests/fmu, for fmpy_instance
    from fmpy.fmi1 import FMICallException
    from fmpy_instance import Instance

    def attempt(fmu, call, *args):
        fmu.messages.clear()
        start = time.monotonic()
        try:
            call(*args)
            status = 0
        except FMICallException as exc:
            status = exc.status
        errors = [m for s, m in fmu.messages if s >= 2]
        return {"status": status, "wall": time.monotonic() - start, "message": errors[-1] if errors else ""}

    out = {}
    fmu = Instance(sys.argv[1], "floor")
    fmu.enter()
    for value in (1e-9, 1e-7):
        out[repr(value)] = {**attempt(fmu, fmu.set_real, "internal_step", value), "held": fmu.get_real("internal_step")}
    out["1e-06"] = {**attempt(fmu, fmu.set_real, "internal_step", 1e-6), "held": fmu.get_real("internal_step")}
    out["exit"] = attempt(fmu, fmu.fmu.exitInitializationMode)
    out["huge"] = attempt(fmu, fmu.step, 0.0, 1e9)  # 1e15 RK4 steps of 1 us: discarded at once
    out["step"] = attempt(fmu, fmu.step, 0.0, 0.01)  # 10,000 of them: taken
    fmu.close()
    if sys.argv[3] == "native":  # the initialization's own check, reached by a state that carries 1e-9
        fmu = Instance(sys.argv[1], "forged")
        fmu.enter()
        fmu.set_real("internal_step", 0.00123456789)
        data = bytearray(fmu.save())
        mark = struct.pack("<d", 0.00123456789)
        out["marks"] = data.count(mark)
        at = data.find(mark)
        data[at:at + 8] = struct.pack("<d", 1e-9)
        data[-32:] = hashlib.sha256(bytes(data[:-32])).digest()  # a state the checksum takes
        out["restore"] = attempt(fmu, fmu.restore, bytes(data))
        out["forged_held"] = fmu.get_real("internal_step")
        out["forged_exit"] = attempt(fmu, fmu.fmu.exitInitializationMode)
        out["forged_step"] = attempt(fmu, fmu.step, 0.0, 0.01)
        out["fixed"] = attempt(fmu, fmu.set_real, "internal_step", 0.001)
        out["fixed_exit"] = attempt(fmu, fmu.fmu.exitInitializationMode)
        out["fixed_step"] = attempt(fmu, fmu.step, 0.0, 0.01)
        fmu.close()
    print("RESULT " + json.dumps(out), flush=True)
""")
FLOOR = (f"expected 0 (the simulator's choice) or at least {IK.MIN_INTERNAL_STEP:g} s: a smaller step needs "
         f"more than {IK.MAX_STEPS_PER_SECOND:d} RK4 steps per simulated second")
OK, DISCARD, ERROR = 0, 2, 3


@pytest.mark.parametrize("name", ["native2", "native3", "python2", "python3"])
def test_defect2_every_crane_fmu_refuses_an_internal_step_below_1_us(unzipped, name):
    """1e-9 and 1e-7 s refused by the setter with fmi2Error / fmi3Error and the core's message (the
    value held as it was), 1e-6 s taken; then doStep(0, 1e9) is discarded within a second and a
    0.01 s step (10,000 RK4 steps of 1 us) is taken.  The native FMU's initialization refuses the
    step on its own too (a state that carries 1e-9 s, with a valid checksum), after which doStep is
    refused cleanly and the instance recovers with a good step.  Before the fix the native FMU took
    1e-9 s at set time and at initialization."""
    setter = "fmi2SetReal" if name.endswith("2") else "fmi3SetFloat64"
    run = subprocess.run([sys.executable, "-c", _FLOOR_HOST, unzipped(name), str(Path(__file__).parent),
                          name[:-1]], capture_output=True, text=True, timeout=300,
                         env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-3000:]
    out = json.loads(next(line for line in run.stdout.splitlines() if line.startswith("RESULT "))[7:])
    for value in ("1e-09", "1e-07"):
        got = out[value]
        assert got["status"] == ERROR, (value, got)
        message = got["message"]
        assert f"`internal_step`: too small, got {value}; {FLOOR}" in message, message
        assert "refused" in message and message.endswith("`internal_step` keeps 0.001"), message
        if name.startswith("native"):  # its message names the C function it answers for (FMI 3.0's delegate)
            assert message.startswith("fmi2SetReal refused: "), message
        else:
            assert message.startswith(f"{setter} refused: "), message
        assert got["held"] == 0.001
    assert out["1e-06"]["status"] == OK and out["1e-06"]["held"] == 1e-6, out["1e-06"]
    assert out["exit"]["status"] == OK, out["exit"]
    huge = out["huge"]
    assert huge["status"] == DISCARD and huge["wall"] < 1.0, huge
    assert "step of 1000000000" in huge["message"] and "discarded" in huge["message"], huge
    assert out["step"]["status"] == OK, out["step"]
    print(f"{name}: doStep(0, 1e9) at internal_step = 1e-6: status {huge['status']} in {huge['wall'] * 1e3:.2f} ms; "
          f"a 0.01 s step of 10,000 RK4 steps in {out['step']['wall'] * 1e3:.1f} ms")
    if not name.startswith("native"):
        return
    assert out["marks"] == 1 and out["restore"]["status"] == OK and out["forged_held"] == 1e-9, out
    forged = out["forged_exit"]
    assert forged["status"] == ERROR and forged["wall"] < 5.0, forged
    assert forged["message"] == ("OffshoreCrane initialization failed: `internal_step`: too small, got 1e-09; "
                                 f"{FLOOR} (the paper takes 1 ms)"), forged
    step = out["forged_step"]
    assert step["status"] == ERROR and step["wall"] < 1.0 and "fmi2DoStep" in step["message"], step
    assert [out[k]["status"] for k in ("fixed", "fixed_exit", "fixed_step")] == [OK, OK, OK], out
    print(f"{name}: forged 1e-9 refused by the initialization in {forged['wall'] * 1e3:.2f} ms, doStep after it "
          f"refused in {step['wall'] * 1e3:.3f} ms")
