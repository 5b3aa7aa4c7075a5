"""FMU speed benchmark: FMPy co-simulation of the section-3 lift against the core doing the same work
(the FMI 2.0 and the FMI 3.0 FMU), and the FMUs' start in a fresh host process.

Both sides run the paper's section-3 lift (``paper_section3`` parameters) for
``t_end`` simulated seconds with a 10 ms communication step and a 1 ms RK4
step.  Per communication step the FMPy master sets the hoist command, calls
``fmi2DoStep`` and reads every output; the core side calls
``Simulator.advance`` with the same command, which also returns every output.
A timed run includes instantiation and initialization (Newton statics).

The FMPy side runs in a process of its own, as a co-simulation host does: a
process that also runs ``crane_model`` directly holds two copies of the
kernels, and numba's dispatcher keys its fast path on the argument layout,
which the copies share, so the copy loaded second dispatches about 1 ms slower
per call.
"""

from __future__ import annotations

import argparse
import json
import re
import statistics
import subprocess
import sys
import tempfile
import time
import zipfile
from ctypes import byref
from pathlib import Path
from typing import Any

import crane_model as cm
from crane_model.api.scenarios import SCENARIOS

from .build import build_fmu, fmu3_from
from .native_build import DEFAULT_CPU, build_native_fmu

CASE = "K1W1J1"
COMM_STEP = 0.01
INTERNAL_STEP = 0.001
TARGET_RATIO = 0.8  # FMU speed / core speed


def _params() -> dict[str, Any]:
    return {**SCENARIOS["paper_section3"].params, "internal_step": INTERNAL_STEP}


def core_run(t_end: float, case: str = CASE) -> float:
    start = time.perf_counter()
    # the builder's model cache, as the FMU's instances share it: a timed run on either side is
    # the statics and the stepping, the model compiled by the warm-up run
    sim = cm.build_simulator({**_params(), "discretization": case})
    for _ in range(round(t_end / COMM_STEP)):
        sim.advance(sim.t + COMM_STEP, hoist_speed_cmd=0.7)
    return time.perf_counter() - start


def fmu_run(fmu: Path, unzipped: str, t_end: float, case: str = CASE) -> float:
    """One timed FMPy co-simulation of the lift with ``fmu``, FMI 2.0 or 3.0 (its model description says)."""
    from fmpy import read_model_description  # FMPy, the `fmu` extra's co-simulation host

    md = read_model_description(str(fmu))
    three = md.fmiVersion.startswith("3")
    if three:
        # FMPy's classes of the FMU's FMI version (the `fmu` extra)
        from fmpy.fmi3 import FMU3Slave as Slave
        from fmpy.fmi3 import fmi3Boolean as Bool
        from fmpy.fmi3 import fmi3Float64 as Real
        from fmpy.fmi3 import fmi3ValueReference as Reference
    else:
        # FMPy's classes of the FMU's FMI version (the `fmu` extra)
        from fmpy.fmi2 import FMU2Slave as Slave
        from fmpy.fmi2 import fmi2Boolean as Bool
        from fmpy.fmi2 import fmi2Real as Real
        from fmpy.fmi2 import fmi2ValueReference as Reference
    vr = {v.name: v.valueReference for v in md.modelVariables}
    outputs = [v for v in md.modelVariables if v.causality == "output"]
    real_out = [v.valueReference for v in outputs if v.type in ("Real", "Float64")]
    bool_out = [v.valueReference for v in outputs if v.type == "Boolean"]
    start = time.perf_counter()
    slave = Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier=md.coSimulation.modelIdentifier,
                  instanceName="bench")
    slave.instantiate()
    if three:
        slave.enterInitializationMode(startTime=0.0)
    else:
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
    set_real_values = slave.setFloat64 if three else slave.setReal
    for name, value in {**_params(), "discretization": case}.items():
        if isinstance(value, str):
            slave.setString([vr[name]], [value])
        else:
            set_real_values([vr[name]], [float(value)])
    slave.exitInitializationMode()
    # a master that steps often builds its value-reference and value buffers once
    hoist_vr = (Reference * 1)(vr["hoist_speed_cmd"])
    hoist_value = (Real * 1)(0.7)
    real_vr = (Reference * len(real_out))(*real_out)
    real_values = (Real * len(real_out))()
    bool_vr = (Reference * len(bool_out))(*bool_out)
    bool_values = (Bool * len(bool_out))()
    c = slave.component
    # FMPy's bound FMI functions, called directly; the master checks every status itself
    prefix, real = ("fmi3", "Float64") if three else ("fmi2", "Real")
    set_real, do_step, get_real, get_boolean = (slave._functions[prefix + name] for name in (
        f"Set{real}", "DoStep", f"Get{real}", "GetBoolean"))
    n_real, n_bool = len(real_out), len(bool_out)
    event, terminate, early, last = Bool(), Bool(), Bool(), Real()  # fmi3DoStep's outputs
    t = 0.0
    for _ in range(round(t_end / COMM_STEP)):
        if three:
            status = set_real(c, hoist_vr, 1, hoist_value, 1)
            status |= do_step(c, t, COMM_STEP, False, byref(event), byref(terminate), byref(early), byref(last))
            t += COMM_STEP
            status |= get_real(c, real_vr, n_real, real_values, n_real)
            status |= get_boolean(c, bool_vr, n_bool, bool_values, n_bool)
        else:
            status = set_real(c, hoist_vr, 1, hoist_value)
            status |= do_step(c, t, COMM_STEP, 1)
            t += COMM_STEP
            status |= get_real(c, real_vr, n_real, real_values)
            status |= get_boolean(c, bool_vr, n_bool, bool_values)
        if status != 0:
            raise OSError(f"an FMI call failed at t = {t:.2f} s (status bits {status})")
    wall = time.perf_counter() - start
    slave.terminate()
    slave.freeInstance()
    return wall


FMU_SCRIPT = """
import sys, json
from fmu.bench import fmu_run
fmu, unzipped, t_end, repeat = sys.argv[1], sys.argv[2], float(sys.argv[3]), int(sys.argv[4])
fmu_run(fmu, unzipped, 1.0)  # warm-up: numba compiles the bundled kernels once per process
print(json.dumps([fmu_run(fmu, unzipped, t_end) for _ in range(repeat)]))
"""


def run_fmu_bench(t_end: float = 40.0, repeat: int = 5, log=None) -> dict[str, Any]:
    """Median wall times of both sides and the speed ratio (core wall / FMU wall)."""
    from fmpy import extract  # FMPy, the `fmu` extra's co-simulation host

    walls = {}
    with tempfile.TemporaryDirectory(prefix="crane_fmu_bench_") as tmp:
        fmu2 = build_fmu(tmp)
        for version, fmu in ((2, fmu2), (3, fmu3_from(fmu2, Path(tmp) / "fmi3"))):
            unzipped = str(extract(str(fmu), unzipdir=str(Path(tmp) / f"unzipped{version}")))
            if log is not None:
                log(f"FMI {version}.0 FMU {CASE}: FMPy host process (the kernels load from the FMU's numba cache; "
                    "where that is stale, they compile first, about 45 s)")
            run = subprocess.run([sys.executable, "-c", FMU_SCRIPT, str(fmu), unzipped, str(t_end), str(repeat)],
                                 capture_output=True, text=True, check=False)
            if run.returncode != 0:
                raise OSError(f"the FMPy host process failed: {run.stderr.strip()[-2000:]}")
            walls[version] = json.loads(run.stdout.strip().splitlines()[-1])
    core_run(1.0)  # warm-up
    core_walls = []
    for i in range(repeat):
        core_walls.append(core_run(t_end))
        if log is not None:
            log(f"FMU {CASE}: run {i + 1}/{repeat}: core {core_walls[-1]:.3f} s, FMI 2.0 FMU {walls[2][i]:.3f} s, "
                f"FMI 3.0 FMU {walls[3][i]:.3f} s")
    core, fmu_wall, fmu3_wall = (statistics.median(w) for w in (core_walls, walls[2], walls[3]))
    ratio, ratio3 = core / fmu_wall, core / fmu3_wall
    return {"case": CASE, "t_end": t_end, "core_wall": core, "fmu_wall": fmu_wall, "ratio": ratio,
            "fmu3_wall": fmu3_wall, "ratio3": ratio3, "target": TARGET_RATIO,
            "status": "PASS" if min(ratio, ratio3) >= TARGET_RATIO else "FAIL"}


def format_row(row: dict[str, Any]) -> str:
    return (f"FMU co-simulation (FMPy), section-3 lift, {row['case']}, {row['t_end']:g} s, 10 ms communication / "
            f"1 ms RK4 step: core {row['core_wall']:.3f} s, FMU {row['fmu_wall']:.3f} s, FMU speed "
            f"{row['ratio']:.2f} x core; FMI 3.0 FMU {row['fmu3_wall']:.3f} s, {row['ratio3']:.2f} x core "
            f"(target {row['target']:g}) {row['status']}\n")


# --- start-up in a fresh host process (issue 15, part 2)

START_TARGET = 3.0  # s: instantiate + initialize + first step in a fresh host process
STARTS = 10

# One fresh host: unzip the FMU anew (as FMPy's simulate_fmu does for every run), then time each phase up
# to the end of the first communication step.  The project is hidden, as on a host that has only the FMU
# and its requirements; the bundled kernels' numba dispatchers say whether they came from the cache.
START_SCRIPT = r"""
import json, shutil, sys, tempfile, time
sys.modules["crane_model"] = None
t_process = time.perf_counter()
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave
fmu, where = sys.argv[1], tempfile.mkdtemp(prefix="crane_fmu_start_")
t0 = time.perf_counter()
unzipped = str(extract(fmu, unzipdir=where))
md = read_model_description(unzipped)
t1 = time.perf_counter()
Slave = FMU2Slave if md.fmiVersion == "2.0" else FMU3Slave
slave = Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier=md.coSimulation.modelIdentifier,
              instanceName="start")
slave.instantiate()
t2 = time.perf_counter()
if md.fmiVersion == "2.0":
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
else:
    slave.enterInitializationMode(startTime=0.0)
slave.exitInitializationMode()
t3 = time.perf_counter()
slave.doStep(0.0, 0.01)
t4 = time.perf_counter()
package = open(unzipped + "/resources/crane_core_package.txt").read().strip()
stats = sys.modules[package + ".crane_model.kernels.stepping"].rollout.stats
slave.terminate()
slave.freeInstance()
shutil.rmtree(where)
print(json.dumps({"import": t0 - t_process, "unzip": t1 - t0, "instantiate": t2 - t1, "initialize": t3 - t2,
                  "first_step": t4 - t3, "start": t4 - t1, "cache_hits": sum(stats.cache_hits.values()),
                  "cache_misses": sum(stats.cache_misses.values())}))
"""


def fresh_start(fmu: Path, timeout: float = 600.0) -> dict[str, Any]:
    """One start of ``fmu`` in a fresh FMPy host process: the phases' wall times (s), the process's own
    wall time, and whether the kernels came from the cache.  Raises OSError if the process exits with
    anything but 0 or writes to standard error (glibc reports a corrupted heap there)."""
    start = time.perf_counter()
    run = subprocess.run([sys.executable, "-c", START_SCRIPT, str(fmu)], capture_output=True, text=True,
                         timeout=timeout, check=False)
    wall = time.perf_counter() - start
    if run.returncode != 0 or run.stderr.strip():
        raise OSError(f"a fresh host process exited with status {run.returncode}: {run.stderr.strip()[-2000:]}")
    return {**json.loads(run.stdout.strip().splitlines()[-1]), "process": wall}


def run_start_bench(starts: int = STARTS, fmu: Path | None = None, log=None) -> list[dict[str, Any]]:
    """``starts`` fresh host processes, each unzipping the FMU anew, for the FMI 2.0 FMU (``fmu``, or one
    built now) and the FMI 3.0 FMU made of it: median and maximum of each phase, one row per FMU."""
    with tempfile.TemporaryDirectory(prefix="crane_fmu_start_bench_") as tmp:
        if fmu is None:
            fmu = build_fmu(tmp)
        return [_start_row(path, version, starts, log) for version, path in ((2, fmu), (3, fmu3_from(fmu, tmp)))]


def _start_row(fmu: Path, version: int, starts: int, log) -> dict[str, Any]:
    runs = []
    for i in range(starts):
        runs.append(fresh_start(fmu))
        if log is not None:
            r = runs[-1]
            log(f"FMI {version} FMU start {i + 1}/{starts}: unzip {r['unzip']:.3f} s, instantiate "
                f"{r['instantiate']:.3f} s, initialize {r['initialize']:.3f} s, first step {r['first_step']:.3f} s, "
                f"exit 0; kernels from the cache: {r['cache_hits']} hit(s), {r['cache_misses']} miss(es)")
    phases = ("unzip", "instantiate", "initialize", "first_step", "start", "process")
    row: dict[str, Any] = {"fmi_version": version, "starts": starts, "target": START_TARGET,
                           "cache_misses": sum(r["cache_misses"] for r in runs)}
    for phase in phases:
        values = [r[phase] for r in runs]
        row[phase] = {"median": statistics.median(values), "max": max(values)}
    row["status"] = "PASS" if row["start"]["max"] < START_TARGET and row["cache_misses"] == 0 else "FAIL"
    return row


def format_start_row(row: dict[str, Any]) -> str:
    def figure(phase: str) -> str:
        return f"{row[phase]['median']:.3f} / {row[phase]['max']:.3f}"

    return (f"FMI {row['fmi_version']}.0 FMU start in a fresh FMPy host process, {row['starts']} processes, each "
            f"unzipping the FMU anew (median / max s): unzip {figure('unzip')}, instantiate {figure('instantiate')}, "
            f"initialize {figure('initialize')}, first step {figure('first_step')}; instantiate + initialize + first "
            f"step {figure('start')} (target < {row['target']:g}) {row['status']}; whole process {figure('process')}; "
            f"0 aborts, {row['cache_misses']} numba cache miss(es)\n")


# --- the native FMU (fmu/native_build.py): start-up in fresh processes, step cost, build time

NATIVE_MASTER = Path(__file__).resolve().parents[1] / "tests" / "fmu" / "native_master.c"
NATIVE_CASES = ("K1W1J1", "K3W3J3")
STARTUP_TARGET_MS = 50.0
STEP_TARGET = 1.10  # native step cost / core step cost


def _core_step_us(case: str, t_end: float) -> float:
    """``Simulator.advance`` per 10 ms communication step of the section-3 lift (statics excluded)."""
    sim = cm.build_simulator({**_params(), "discretization": case}, inputs={"hoist_speed_cmd": 0.7})
    n = round(t_end / COMM_STEP)
    start = time.perf_counter()
    for _ in range(n):
        sim.advance(sim.t + COMM_STEP)
    return 1e6 * (time.perf_counter() - start) / n


def run_native_bench(t_end: float = 40.0, repeat: int = 5, starts: int = 10, cpu: str | None = None,
                     log=None) -> list[dict[str, Any]]:
    """Rows: the native build's time, instantiate + initialise + first step in ``starts`` fresh C
    processes (median), and the step cost of each case against the core's (best of ``repeat`` runs
    of each, taken in turn)."""
    cpu = cpu or DEFAULT_CPU
    rows: list[dict[str, Any]] = []
    with tempfile.TemporaryDirectory(prefix="crane_native_bench_") as tmp:
        tmp = Path(tmp)
        started = time.perf_counter()
        fmu = build_native_fmu(tmp, discretizations=NATIVE_CASES, cpu=cpu, log=lambda msg: None)
        rows.append({"what": "build", "cpu": cpu, "seconds": time.perf_counter() - started})
        root = tmp / "unzipped"
        with zipfile.ZipFile(fmu) as z:
            z.extractall(root)
        guid = re.search(r'guid="([^"]+)"', (root / "modelDescription.xml").read_text()).group(1)
        vr = dict(re.findall(r'name="([^"]+)" valueReference="(\d+)"', (root / "modelDescription.xml").read_text()))
        master = tmp / "native_master"
        subprocess.run(["cc", "-O2", "-o", str(master), str(NATIVE_MASTER), "-ldl"], check=True)
        base = [str(master), str(root / "binaries/linux64/OffshoreCrane.so"), (root / "resources").as_uri(), guid]
        settings = ["--set", f"{vr['hoist_speed_cmd']}=0.7",
                    "--set", f"{vr['initial_boom_angle']}={_params()['initial_boom_angle']!r}"]

        def native(case: str, end: float) -> dict[str, float]:
            run = subprocess.run([*base, repr(end), repr(COMM_STEP), *settings, "--str",
                                  f"{vr['discretization']}={case}", "--time"], capture_output=True, text=True,
                                 check=True)
            return {k: float(v) for k, v in re.findall(r"(startup_ms|step_us) (\S+)", run.stdout)}

        for case in NATIVE_CASES:
            startup = statistics.median(native(case, COMM_STEP)["startup_ms"] for _ in range(starts))
            rows.append({"what": "startup", "case": case, "ms": startup, "starts": starts,
                         "status": "PASS" if startup < STARTUP_TARGET_MS else "FAIL"})
            _core_step_us(case, 1.0)  # warm-up (numba cache)
            cores, steps = [], []
            for _ in range(repeat):  # in turn, so that a busy spell of the machine hits both sides
                cores.append(_core_step_us(case, t_end))
                steps.append(native(case, t_end)["step_us"])
            core, step = min(cores), min(steps)
            rows.append({"what": "step", "case": case, "core_us": core, "native_us": step, "ratio": step / core,
                         "status": "PASS" if step / core <= STEP_TARGET else "FAIL"})
            if log is not None:
                log(f"native {case}: start-up {startup:.2f} ms, step {step:.1f} us against the core's {core:.1f} us")
    return rows


def format_native_rows(rows: list[dict[str, Any]], t_end: float, repeat: int) -> str:
    out = []
    for row in rows:
        if row["what"] == "build":
            out.append(f"Native FMU build (--native, {row['cpu']}, cases {', '.join(NATIVE_CASES)}, numba cache "
                       f"warm): {row['seconds']:.1f} s\n")
        elif row["what"] == "startup":
            out.append(f"Native FMU start-up, {row['case']}: dlopen + instantiate + initialise (statics, stability "
                       f"limit) + first 10 ms step in a fresh C process, median of {row['starts']}: "
                       f"{row['ms']:.2f} ms (target {STARTUP_TARGET_MS:g}) {row['status']}\n")
        else:
            out.append(f"Native FMU step, section-3 lift, {row['case']}, {t_end:g} s, 10 ms communication / 1 ms RK4: "
                       f"fmi2DoStep {row['native_us']:.1f} us against Simulator.advance {row['core_us']:.1f} us "
                       f"(best of {repeat}): {row['ratio']:.2f} x core (target <= {STEP_TARGET:g}) {row['status']}\n")
    return "".join(out)


def main(argv: list[str] | None = None) -> int:
    """``python -m fmu.bench --native [--t-end S] [--repeat N] [--cpu CPU]``: the native FMU's rows."""
    parser = argparse.ArgumentParser(prog="python -m fmu.bench")
    parser.add_argument("--native", action="store_true", help="the native FMU's rows (start-up, step, build)")
    parser.add_argument("--t-end", type=float, default=40.0)
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--cpu", default=None)
    args = parser.parse_args(argv)
    if args.native:
        rows = run_native_bench(args.t_end, args.repeat, cpu=args.cpu, log=lambda msg: print(msg, flush=True))
        print(format_native_rows(rows, args.t_end, args.repeat), end="")
    else:
        print(format_row(run_fmu_bench(args.t_end, args.repeat, log=print)), end="")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
