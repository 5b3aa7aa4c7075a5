"""FMU speed benchmark: FMPy co-simulation of the section-3 lift against the core doing the same work.

Both sides run the paper's section-3 lift (``paper_section3`` parameters) for
``t_end`` simulated seconds with a 10 ms communication step and a 1 ms RK4
step.  Per communication step the FMPy master sets the hoist command, calls
``fmi2DoStep`` and reads every output; the core side calls
``Simulator.advance`` with the same command, which also returns every output.
A timed run includes instantiation and initialization (Newton statics).
"""

from __future__ import annotations

import statistics
import tempfile
import time
from pathlib import Path
from typing import Any

import crane_model as cm
from crane_model.scenarios import SCENARIOS

from .build import build_fmu

CASE = "K1W1J1"
COMM_STEP = 0.01
INTERNAL_STEP = 0.001
TARGET_RATIO = 0.8  # FMU speed / core speed


def _params() -> dict[str, Any]:
    return {**SCENARIOS["paper_section3"].params, "internal_step": INTERNAL_STEP}


def core_run(t_end: float, case: str = CASE) -> float:
    start = time.perf_counter()
    sim = cm.Simulator(cm.compile_model(cm.load_spec(), case), **_params())
    for _ in range(round(t_end / COMM_STEP)):
        sim.advance(sim.t + COMM_STEP, hoist_speed_cmd=0.7)
    return time.perf_counter() - start


def fmu_run(fmu: Path, unzipped: str, t_end: float, case: str = CASE) -> float:
    from fmpy import read_model_description
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    outputs = [v for v in md.modelVariables if v.causality == "output"]
    real_out = [v.valueReference for v in outputs if v.type == "Real"]
    bool_out = [v.valueReference for v in outputs if v.type == "Boolean"]
    start = time.perf_counter()
    slave = FMU2Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier=md.coSimulation.modelIdentifier,
                      instanceName="bench")
    slave.instantiate()
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    for name, value in {**_params(), "discretization": case}.items():
        if isinstance(value, str):
            slave.setString([vr[name]], [value])
        else:
            slave.setReal([vr[name]], [float(value)])
    slave.exitInitializationMode()
    t = 0.0
    hoist = [vr["hoist_speed_cmd"]]
    for _ in range(round(t_end / COMM_STEP)):
        slave.setReal(hoist, [0.7])
        slave.doStep(currentCommunicationPoint=t, communicationStepSize=COMM_STEP)
        t += COMM_STEP
        slave.getReal(real_out)
        slave.getBoolean(bool_out)
    wall = time.perf_counter() - start
    slave.terminate()
    slave.freeInstance()
    return wall


def run_fmu_bench(t_end: float = 40.0, repeat: int = 5, log=None) -> dict[str, Any]:
    """Median wall times of both sides and the speed ratio (core wall / FMU wall)."""
    from fmpy import extract

    with tempfile.TemporaryDirectory(prefix="crane_fmu_bench_") as tmp:
        fmu = build_fmu(tmp)
        unzipped = extract(str(fmu), unzipdir=str(Path(tmp) / "unzipped"))
        fmu_run(fmu, unzipped, 1.0)  # warm-up: numba compilation or its cache
        core_run(1.0)
        core_walls, fmu_walls = [], []
        for i in range(repeat):
            core_walls.append(core_run(t_end))
            fmu_walls.append(fmu_run(fmu, unzipped, t_end))
            if log is not None:
                log(f"FMU {CASE}: run {i + 1}/{repeat}: core {core_walls[-1]:.3f} s, FMU {fmu_walls[-1]:.3f} s")
    core, fmu_wall = statistics.median(core_walls), statistics.median(fmu_walls)
    ratio = core / fmu_wall
    return {"case": CASE, "t_end": t_end, "core_wall": core, "fmu_wall": fmu_wall, "ratio": ratio,
            "target": TARGET_RATIO, "status": "PASS" if ratio >= TARGET_RATIO else "FAIL"}


def format_row(row: dict[str, Any]) -> str:
    return (f"FMU co-simulation (FMPy), section-3 lift, {row['case']}, {row['t_end']:g} s, 10 ms communication / "
            f"1 ms RK4 step: core {row['core_wall']:.3f} s, FMU {row['fmu_wall']:.3f} s, FMU speed "
            f"{row['ratio']:.2f} x core (target {row['target']:g}) {row['status']}\n")
