"""Core speed benchmark: wall time of the paper's section-3 lift per discretization.

For each case the scenario runs once to warm up (numba compiles on the first
run of a process, or loads its on-disk cache), then ``repeat`` more times, each
timed with :func:`time.perf_counter`.  A timed run is one whole
:func:`crane_model.run_scenario` call: static initial state, RK4 stability
check and the integration with output recording every 0.01 s.  The real-time
factor is simulated seconds over the median wall seconds.

The step cost is the integration alone: the fastest of ``repeat`` advances of
``STEP_SPAN`` s from the same state of the scenario (0.5 s in, the hoist
running), without recording, per RK4 step.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Iterable, Iterator, Sequence
from pathlib import Path
from typing import Any

from ..api.build import model_for
from ..api.model import CraneModel
from ..api.scenarios import SCENARIOS, run_scenario, scenario_simulator
from ..api.spec import CraneSpec, load_spec
from ..errors import InputError
from .sweep.case import run_case
from .sweep.run import dask_client, run_sweep
from .sweep.sweep_file import expand_cases, parse_sweep

__all__ = ["DEFAULT_CASES", "SCENARIO", "TARGETS", "format_table", "run_core_bench", "status", "step_cost"]

SCENARIO = "paper_section3"
DEFAULT_CASES: tuple[str, ...] = ("K0W0J0", "K1W1J1", "K3W3J3")
# Required real-time factor (simulated s / wall s) per case; cases not listed have no target.
TARGETS: dict[str, float] = {"K0W0J0": 200.0, "K3W3J3": 20.0}
STEP_SPAN = 5.0  # s of simulated time per timed advance of the step cost


def status(rtf: float, target: float | None) -> str:
    """``PASS`` / ``FAIL`` against the target real-time factor, ``-`` without a target."""
    if target is None:
        return "-"
    return "PASS" if rtf >= target else "FAIL"


def run_core_bench(
    cases: Sequence[str] = DEFAULT_CASES,
    t_end: float = 40.0,
    repeat: int = 5,
    *,
    spec: CraneSpec | None = None,
    log: Callable[[str], None] | None = None,
) -> list[dict[str, Any]]:
    """Time the section-3 scenario for each case; one dict per case.

    Each row: ``case``, ``nq`` (number of generalized coordinates), ``t_end``,
    ``repeat``, ``walls`` (every timed wall time, s), ``wall_median`` (s),
    ``rtf`` (t_end / wall_median), ``target`` (float or None) and ``status``.
    """
    if isinstance(repeat, bool) or not isinstance(repeat, int) or repeat < 1:
        raise InputError(f"`repeat`: not a whole number >= 1, got {repeat!r}; expected 1 or more timed runs")
    if not isinstance(t_end, (int, float)) or not t_end > 0 or t_end == float("inf"):
        raise InputError(f"`t_end`: not positive, got {t_end!r}; expected a finite time > 0 s")
    spec = load_spec() if spec is None else spec
    models = [model_for(spec, case) for case in cases]  # reject every bad name before timing anything
    rows = []
    for case, model in zip(cases, models, strict=True):
        if log is not None:
            log(f"{case}: warming up (compiles on the first run of a process)")
        run_scenario(model, SCENARIO, t_end=t_end)
        walls = []
        for i in range(repeat):
            start = time.perf_counter()
            run_scenario(model, SCENARIO, t_end=t_end)
            walls.append(time.perf_counter() - start)
            if log is not None:
                log(f"{case}: run {i + 1}/{repeat}: {walls[-1]:.3f} s")
        wall = statistics.median(walls)
        rtf = t_end / wall if wall > 0 else float("inf")
        target = TARGETS.get(case)
        rows.append(dict(case=case, nq=model.nq, t_end=float(t_end), repeat=repeat, walls=walls,
                         wall_median=wall, rtf=rtf, target=target, status=status(rtf, target),
                         step_us=step_cost(model, repeat)))
    return rows


def step_cost(model: CraneModel, repeat: int = 5) -> float:
    """Microseconds of one RK4 step of the section-3 lift (drives, four evaluations, the checks),
    the fastest of ``repeat`` advances of ``STEP_SPAN`` s from one state, nothing recorded."""
    sim = scenario_simulator(model, SCENARIO)
    for _, inputs in SCENARIOS[SCENARIO].schedule:
        sim.set_inputs(**inputs)
    sim.advance(sim.t + 0.5)
    start = sim.get_state()
    best = float("inf")
    for _ in range(repeat):
        sim.set_state(start)
        begin = time.perf_counter()
        sim.advance(sim.t + STEP_SPAN)
        best = min(best, time.perf_counter() - begin)
    return best / (STEP_SPAN / sim.internal_step) * 1e6


def format_table(rows: Iterable[dict[str, Any]]) -> str:
    """A plain-text table of benchmark rows (``case``, ``nq``, ``wall_median``, ``rtf``, ``target``,
    ``step_us``).

    The PASS/FAIL column is computed here from ``rtf`` and ``target``.
    """
    header = ("case", "coordinates", "median wall [s]", "real-time factor", "RK4 step [us]", "target", "result")
    body = []
    for row in rows:
        target = row.get("target")
        body.append((
            str(row["case"]),
            str(row["nq"]),
            f"{row['wall_median']:.4f}",
            f"{row['rtf']:.1f}",
            f"{row['step_us']:.2f}" if "step_us" in row else "-",
            "-" if target is None else f"{target:g}",
            status(row["rtf"], target),
        ))
    widths = [max(len(h), *(len(r[i]) for r in body)) if body else len(h) for i, h in enumerate(header)]

    def line(cells: Sequence[str]) -> str:
        first = cells[0].ljust(widths[0])
        rest = [c.rjust(w) for c, w in zip(cells[1:], widths[1:], strict=True)]
        return "  ".join([first, *rest]).rstrip()

    out = [line(header), "  ".join("-" * w for w in widths)]
    out += [line(r) for r in body]
    return "\n".join(out) + "\n"


# --------------------------------------------------------------------------- crane-sim bench --sweep

SWEEP_CASES = ("K1W1J1", "K3W3J3")
SWEEP_LIFTS = 16  # timed lifts per configuration (8 let the sweep's start and its last lift weigh in)
SWEEP_REPEATS = 5  # timed sweeps per row, the best reported: this machine's neighbours slow single runs
SWEEP_DURATION = 60.0  # s simulated per lift (the target: 1600 lifts of 60 s at K3W3J3)
SWEEP_OUTPUT_STEP = 0.02  # s: the lift's history at 50 Hz (a snatch rises over some 0.2 s)
# the benchmark's sea state: a lift from the built-in supply vessel alongside the built-in crane vessel
# (examples/sweeps' geometry: both bows along +y of {0}, so 240 deg in {0} is 150 deg relative to them)
SWEEP_SEA = {"hs": [2.5], "tp": [8.0], "heading_deg": [240.0], "load_mass": [10000.0]}


def _bench_cases(discretization: str, count: int, first_seed: int) -> list[Any]:

    data = {"sweep": {"discretization": discretization, "duration": SWEEP_DURATION, "hoist_start": 5.0,
                      "hook_speed": 0.5, "seeds": list(range(first_seed, first_seed + count)), "grid": SWEEP_SEA,
                      "output_step": SWEEP_OUTPUT_STEP},
            "sea": {"spectrum": "jonswap"},
            "crane_vessel": {"raos": "crane_vessel", "point": [0.0, -16.0, 4.0], "location": [-16.0, 0.0],
                             "heading_deg": 90.0},
            "supply_vessel": {"raos": "psv", "point": [-25.0, 0.0, 1.5], "location": [53.58, 25.0],
                              "heading_deg": 90.0},
            "criteria": {"design_dynamic_coefficient": 1.6, "max_offlead_deg": 6.0, "max_sidelead_deg": 3.0}}
    return expand_cases(parse_sweep(data))


@contextlib.contextmanager
def _tcp_cluster(tmp: Any, workers: int) -> Iterator[str]:
    """A ``dask scheduler`` and ``workers`` ``dask worker`` processes on 127.0.0.1 (one thread each), as
    a user starts them by hand; yields the scheduler's address and kills them all on leaving."""

    dask = Path(sys.executable).with_name("dask")
    file = Path(tmp) / "scheduler.json"
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(filter(None, [str(Path(__file__).resolve().parents[2]),
                                                                      os.environ.get("PYTHONPATH")])))
    procs: list[subprocess.Popen] = []
    try:
        procs.append(subprocess.Popen([str(dask), "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                                       "--scheduler-file", str(file)], env=env, cwd=tmp,
                                      stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        deadline = time.monotonic() + 60
        while not file.exists() and time.monotonic() < deadline:
            time.sleep(0.1)
        for i in range(workers):
            procs.append(subprocess.Popen([str(dask), "worker", "--scheduler-file", str(file), "--nworkers", "1",
                                           "--nthreads", "1", "--host", "127.0.0.1", "--no-dashboard",
                                           "--local-directory", str(Path(tmp) / f"w{i}")], env=env, cwd=tmp,
                                          stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        yield json.loads(file.read_text())["address"]
    finally:
        for proc in procs:
            proc.kill()
            proc.wait(timeout=30)


def run_sweep_bench(log: Callable[[str], None] = print) -> int:
    """Lifts per second and simulated s per wall s, per discretization, on 1 and 2 local workers and on
    a scheduler with 2 worker processes over TCP (all on 127.0.0.1); prints a table.  Each configuration
    runs a warm-up sweep (numba kernels compiled or loaded in every worker) before the timed ones."""


    rows = []
    seed = 0
    tmp = Path(tempfile.mkdtemp(prefix="crane-bench-sweep-"))
    try:
        for label, workers, tcp in (("local, 1 worker", 1, False), ("local, 2 workers", 2, False),
                                    ("TCP scheduler, 2 workers", 2, True)):
            # the TCP cluster starts only now: booting processes beside a timed sweep would slow it
            with _tcp_cluster(tmp, workers) if tcp else contextlib.nullcontext(None) as address, \
                    dask_client(address, workers) as client:
                client.wait_for_workers(workers, timeout=120)
                there = client.scheduler.address
                for disc in SWEEP_CASES:
                    log(f"--sweep: {label}, {disc}")
                    warm = _bench_cases(disc, 2 * workers, seed)
                    seed += len(warm)
                    run_sweep(warm, tmp / f"warm{seed}", run_case=run_case, scheduler=there)
                    walls = []
                    for _ in range(SWEEP_REPEATS):
                        cases = _bench_cases(disc, SWEEP_LIFTS, seed)
                        seed += len(cases)
                        walls.append(run_sweep(cases, tmp / f"run{seed}", run_case=run_case, scheduler=there)["wall"])
                    best = min(walls)
                    rows.append({"configuration": label, "case": disc, "lifts": SWEEP_LIFTS,
                                 "lifts/s": SWEEP_LIFTS / best, "sim s / wall s": SWEEP_LIFTS * SWEEP_DURATION / best,
                                 "spread": max(walls) / best - 1.0})
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    print(f"lifts of {SWEEP_DURATION:g} s from the built-in supply vessel alongside the built-in crane vessel in "
          f"JONSWAP Hs 2.5 m, Tp 8 s (crane_model.apps.sweep.case.run_case, 64 wave components, internal_step = 0, "
          f"output every {SWEEP_OUTPUT_STEP:g} s); "
          f"{SWEEP_LIFTS} timed lifts per sweep after a warm-up sweep; the best of {SWEEP_REPEATS} sweeps "
          f"(spread: the slowest against the best)")
    print(f"{'configuration':28} {'case':8} {'lifts':>5} {'lifts/s':>9} {'sim s / wall s':>15} {'spread':>7}")
    for r in rows:
        print(f"{r['configuration']:28} {r['case']:8} {r['lifts']:5d} {r['lifts/s']:9.3f} {r['sim s / wall s']:15.1f} "
              f"{100 * r['spread']:6.0f}%")
    return 0
