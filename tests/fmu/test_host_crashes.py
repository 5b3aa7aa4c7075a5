"""Hosts that crashed with pythonfmu 0.7's library, each run as a process of its own: the exit
status is the assertion.  Runs are repeated to catch the rates measured before the fix (see the
README's "The FMU"): a segfault after 7-9 fatal cycles, an abort at exit in 1 of 8 legal sessions.
"""

from __future__ import annotations

import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor

RUNS = 16  # legal sessions: 1 in 8 aborted before, so 16 clean runs are evidence (p = 0.12 by chance)


def _run(script: str, *args: str, timeout: float = 600) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", script, *args], capture_output=True, text=True, timeout=timeout)


SESSION = r"""
import sys
from fmpy import read_model_description
from fmpy.fmi2 import FMU2Slave
d = sys.argv[1]
md = read_model_description(d)
s = FMU2Slave(guid=md.guid, unzipDirectory=d, modelIdentifier=md.coSimulation.modelIdentifier, instanceName="c")
s.instantiate()
s.setupExperiment(startTime=0.0)
s.enterInitializationMode()
s.exitInitializationMode()
for k in range(100):
    s.doStep(k * 0.01, 0.01)
s.terminate()
s.freeInstance()
print("done")
"""


def test_legal_sessions_exit_cleanly(unzipped_fmu):
    first = _run(SESSION, unzipped_fmu)  # compiles the kernels and fills the cache
    assert first.returncode == 0, first.stderr[-2000:]
    with ThreadPoolExecutor(2) as pool:
        runs = list(pool.map(lambda _: _run(SESSION, unzipped_fmu), range(RUNS)))
    codes = [r.returncode for r in runs]
    assert codes == [0] * RUNS, [r.stderr[-500:] for r in runs if r.returncode]
    assert all(r.stdout.strip() == "done" for r in runs)


CYCLES = r"""
import sys
from pathlib import Path
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave
d, spec = sys.argv[1], sys.argv[2]
md = read_model_description(d)
vr = {v.name: v.valueReference for v in md.modelVariables}
statuses = []
for mode in ("set_output", "huge_step", "bad_spec"):
    for k in range(16):
        s = FMU2Slave(guid=md.guid, unzipDirectory=d, modelIdentifier=md.coSimulation.modelIdentifier,
                      instanceName=f"{mode}{k}")
        s.instantiate()
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        if mode == "bad_spec":
            s.setString([vr["spec_file"]], [spec])
        try:
            s.exitInitializationMode()
            if mode == "set_output":
                s.setReal([vr["load_z"]], [1.0])
            else:
                s.doStep(0.0, 1e20)
            statuses.append(0)
        except FMICallException as exc:
            statuses.append(exc.status)
        s.freeInstance()  # all FMI allows after fmi2Fatal, and fine after fmi2Error
print(*statuses)
"""


def test_failed_calls_repeated_never_crash_the_host(unzipped_fmu, tmp_path):
    spec = tmp_path / "huge.toml"
    spec.write_text("[boom]\nlength = 1e200\n")  # fails outside the core's own errors
    run = _run(CYCLES, unzipped_fmu, str(spec))
    assert run.returncode == 0, run.stderr[-3000:]
    statuses = [int(s) for s in run.stdout.splitlines()[-1].split()]  # FMPy prints log messages before
    # an output set: fmi2Error; a step too long to compute: fmi2Discard; a spec that breaks
    # the model: fmi2Error from fmi2ExitInitializationMode; never fmi2Fatal
    assert statuses == [3] * 16 + [2] * 16 + [3] * 16


TWICE = r"""
import sys
sys.modules["crane_model"] = None  # a host without the project installed, as in a fresh venv
from fmpy import simulate_fmu
for discretization in ("K1W1J1", "K0W0J0"):  # the second compiles a model after FMPy deleted the first copy
    r = simulate_fmu(sys.argv[1], stop_time=0.1, step_size=0.01, output=["dynamic_coefficient"],
                     start_values={"load_start": "hanging", "base_motion": "none", "discretization": discretization})
    print(abs(r["dynamic_coefficient"][-1] - 1.0) < 1e-4)
"""


def test_fmpy_simulates_twice_in_one_process(fmu_path):
    run = _run(TWICE, str(fmu_path))
    assert run.returncode == 0, run.stderr[-3000:]
    assert run.stdout.split() == ["True", "True"]
