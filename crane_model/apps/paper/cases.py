"""What the paper reproduction runs: its cases as jobs, and one job's execution.

A :class:`Job` is one simulation of a paper scenario for one discretization; a
:class:`JobResult` is what comes back from it (history, figures of merit,
natural frequencies, wall times).  Jobs are plain data so that a process pool
can run them (:mod:`crane_model.apps.paper.parallel`).

The cases (section numbers are the paper's):

* section 3, Figs. 7-8: every component discretized alike (``ALL_FLEXIBLE``);
  Fig. 9 and the companion cases of ref. [19]: one component flexible at a time
  (``ONE_FLEXIBLE``), each against the rigid crane;
* section 4, Fig. 13 and the timing list: ``SECTION4_CASES``;
* the convergence study: 0..``max_sdes`` sdes in the pedestal, the frame, the
  boom, and all three at once (``CONVERGENCE_SERIES``).
"""

from __future__ import annotations

import math
import time
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, replace

import numpy as np

from ...api.compile import compile_model
from ...api.discretization import parse_discretization
from ...api.modal import natural_modes
from ...api.scenarios import SCENARIOS
from ...api.simulate import Simulator
from ...api.spec import CraneSpec
from ...errors import StepError
from .metrics import section3_metrics, section4_metrics

__all__ = [
    "ALL_FLEXIBLE",
    "CONVERGENCE_SERIES",
    "DEFAULT_MAX_SDES",
    "Job",
    "JobResult",
    "ONE_FLEXIBLE",
    "PAPER_STEP",
    "PARTS",
    "SECTION3",
    "SECTION4",
    "SECTION4_CASES",
    "TIMED_RUNS",
    "convergence_case",
    "plan",
    "run_job",
    "time_cases",
]

SECTION3 = "paper_section3"
SECTION4 = "paper_section4"
PARTS = ("section3", "section4", "convergence")

ALL_FLEXIBLE = ("K0W0J0", "K1W1J1", "K3W3J3", "K5W5J5")  # Figs. 7 and 8
ONE_FLEXIBLE = {  # Fig. 9 (pedestal) and its frame and boom companions
    "pedestal": ("K0W0J0", "K1W0J0", "K3W0J0", "K5W0J0"),
    "frame": ("K0W0J0", "K0W1J0", "K0W3J0", "K0W5J0"),
    "boom": ("K0W0J0", "K0W0J1", "K0W0J3", "K0W0J5"),
}
# Fig. 13: the paper's case name -> (discretization, pedestal model); frame and boom rigid
SECTION4_CASES = {
    "zast": ("K1W0J0", "equivalent"),
    "cyl_0": ("K0W0J0", "rfem"),
    "cyl_1": ("K1W0J0", "rfem"),
    "cyl_3": ("K3W0J0", "rfem"),
}
CONVERGENCE_SERIES = ("pedestal", "frame", "boom", "all")
DEFAULT_MAX_SDES = 10

# The RK4 step of every run: 1 ms, or 0.8 of the stability limit where that is smaller
# (the frame from 6 sdes on, everything from K5W5J5 on).
PAPER_STEP = 1e-3  # s
TIMED_RUNS = 5  # section 4: timed runs per case after an untimed one; the median is reported
# The natural frequencies are those of the load hanging this far above the deck (just after lift-off).
MODAL_CLEARANCE = 1.0  # m


def convergence_case(series: str, n: int) -> str:
    """The discretization of point ``n`` of a convergence series (``"all"``: KnWnJn)."""
    k, w, j = {"pedestal": (n, 0, 0), "frame": (0, n, 0), "boom": (0, 0, n), "all": (n, n, n)}[series]
    return f"K{k}W{w}J{j}"


@dataclass(frozen=True)
class Job:
    """One run: ``scenario`` for ``discretization`` with ``pedestal_model``.

    ``keep_history`` returns the whole history (for the figures and CSV files);
    ``modes`` adds the natural frequencies at the hanging static state.
    """

    scenario: str
    discretization: str
    pedestal_model: str = "rfem"
    keep_history: bool = False
    modes: bool = False

    @property
    def key(self) -> tuple[str, str, str]:
        return (self.scenario, self.discretization, self.pedestal_model)

    def cost(self) -> float:
        """A rough relative cost (wall time ~ steps x nq^2), to start the longest jobs first and to
        weight the progress bar."""
        d = parse_discretization(self.discretization)
        k, w, j = d.pedestal, d.frame, d.boom
        nq = 3 * k + w + 3 * j + 7
        step_factor = max(1.0, w / 3.0, (k + w + j) / 12.0)  # the stable step shrinks past W3 and K5W5J5
        return SCENARIOS[self.scenario].t_end * step_factor * (1.0 + (nq / 10.0) ** 2)


@dataclass
class JobResult:
    """What one :class:`Job` produced.  ``error`` is set (and ``history`` holds the rows
    up to it) if the run stopped on a :class:`StepError`."""

    job: Job
    nq: int
    internal_step: float
    stable_step: float
    wall: float  # s: the first run (statics, stability check, integration)
    metrics: dict[str, float]
    frequencies: tuple[float, ...] = ()  # Hz: the lowest modes of the structure and rope, sway aside
    sway_frequency: float = math.nan  # Hz: the load's pendulum modes
    history: dict[str, np.ndarray] | None = None
    error: str | None = None


def plan(parts: Iterable[str] = PARTS, max_sdes: int = DEFAULT_MAX_SDES) -> list[Job]:
    """The jobs of the chosen parts, each run once (a case needed twice is merged), longest first."""
    parts = set(parts)
    jobs: list[Job] = []
    if "section3" in parts:
        cases = list(ALL_FLEXIBLE) + [c for group in ONE_FLEXIBLE.values() for c in group]
        jobs += [Job(SECTION3, case, keep_history=True) for case in cases]
    if "section4" in parts:
        jobs += [Job(SECTION4, d, pm, keep_history=True) for d, pm in SECTION4_CASES.values()]
    if "convergence" in parts:
        jobs += [Job(SECTION3, convergence_case(s, n), modes=True)
                 for s in CONVERGENCE_SERIES for n in range(max_sdes + 1)]
    merged: dict[tuple[str, str, str], Job] = {}
    for job in jobs:
        old = merged.get(job.key)
        merged[job.key] = job if old is None else replace(
            old, keep_history=old.keep_history or job.keep_history, modes=old.modes or job.modes)
    return sorted(merged.values(), key=lambda j: -j.cost())


def _simulator(model, scenario: str, step: float | None = None) -> Simulator:
    """The scenario's simulator at ``step``; by default at ``PAPER_STEP``, or at the simulator's own
    choice where that is smaller."""
    params = SCENARIOS[scenario].params
    if step is not None:
        return Simulator(model, **params, internal_step=step)
    sim = Simulator(model, **params, internal_step=0.0)
    sim.set_internal_step(min(PAPER_STEP, sim.internal_step))
    return sim


def _run(model, scenario: str, progress, step: float | None = None) -> tuple[Simulator, dict[str, np.ndarray]]:
    sim = _simulator(model, scenario, step)
    sc = SCENARIOS[scenario]
    return sim, sim.run(sc.t_end, output_step=0.01, schedule=list(sc.schedule), progress=progress)


def _modes(model, spec: CraneSpec) -> tuple[tuple[float, ...], float]:
    """Natural frequencies [Hz] with the load hanging ``MODAL_CLEARANCE`` above the deck, base at rest."""
    p = SCENARIOS[SECTION3].params
    common = dict(base_motion="none", hoist_drive="kinematic", load_mass=p["load_mass"],
                  initial_boom_angle=p["initial_boom_angle"], internal_step=0.0)
    head_z = Simulator(model, load_start="deck", **common).outputs()["boom_head_z"]
    length = head_z - spec.deck.height - MODAL_CLEARANCE
    modes = natural_modes(Simulator(model, load_start="hanging", hanging_rope_length=length, **common))
    sway = [m.frequency for m in modes if m.is_sway]
    return tuple(m.frequency for m in modes if not m.is_sway), (sway[0] if sway else math.nan)


def run_job(job: Job, spec: CraneSpec, progress=None) -> JobResult:
    """Run one job; ``progress(t_sim)`` is called about every simulated second."""
    model = compile_model(spec, job.discretization, pedestal_model=job.pedestal_model)
    metrics_of = section3_metrics if job.scenario == SECTION3 else section4_metrics
    start = time.perf_counter()
    error = None
    try:
        sim, history = _run(model, job.scenario, progress)
    except StepError as err:
        error, history = str(err), err.history
        sim = None
    wall = time.perf_counter() - start
    result = JobResult(
        job=job, nq=model.nq,
        internal_step=math.nan if sim is None else sim.internal_step,
        stable_step=math.nan if sim is None else sim.stable_step,
        wall=wall, metrics=metrics_of(history) if history is not None and len(history["time"]) > 1 else {},
        history=history if job.keep_history or error else None, error=error,
    )
    if job.modes:
        result.frequencies, result.sway_frequency = _modes(model, spec)
    return result


def time_cases(spec: CraneSpec, cases: Mapping[str, tuple[str, str]], scenario: str = SECTION4,
               rounds: int = TIMED_RUNS, progress=None) -> dict[str, list[float]]:
    """Wall time of one whole run (static state, stability check, RK4, outputs) per case, ``rounds``
    times each, after one untimed run per case.

    Run in this process only, one case at a time and the cases interleaved round by round, so
    that no other run competes for the machine and its drift spreads over every case alike.
    ``cases`` maps a name to ``(discretization, pedestal_model)``; ``progress(k, total)`` is
    called after each timed run.
    """
    models = {name: compile_model(spec, d, pedestal_model=pm) for name, (d, pm) in cases.items()}
    # the untimed run also finds each case's step, so a timed run solves the statics only once
    steps = {name: _run(model, scenario, None)[0].internal_step for name, model in models.items()}
    walls: dict[str, list[float]] = {name: [] for name in cases}
    total = rounds * len(cases)
    for k in range(rounds):
        for i, (name, model) in enumerate(models.items()):
            start = time.perf_counter()
            _run(model, scenario, None, steps[name])
            walls[name].append(time.perf_counter() - start)
            if progress is not None:
                progress(k * len(cases) + i + 1, total)
    return walls
