"""Running the paper's jobs on every core, with one progress report for them all.

Worker processes are forked from a parent that has already compiled (or loaded
from numba's cache) the model kernels, so no worker compiles them again.  Each
worker reports the simulated time of its current run through a queue; the
parent folds the reports into one fraction of the whole work, weighted by each
job's estimated cost.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import queue
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait

from ...api.compile import compile_model
from ...api.scenarios import SCENARIOS
from ...api.simulate import warm_up as warm_kernels
from ...api.spec import CraneSpec
from .cases import Job, JobResult, run_job

__all__ = ["available_cores", "run_jobs", "warm_up"]

# progress(fraction of the whole work done, jobs finished, jobs in all)
ProgressCallback = Callable[[float, int, int], None]

_reports: mp.Queue | None = None  # the worker's end of the progress queue


def available_cores() -> int:
    """The cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


def warm_up(spec: CraneSpec) -> None:
    """Compile the kernels in this process (or load them from numba's on-disk cache)."""
    warm_kernels(compile_model(spec, "K1W0J0"))


def _init_worker(reports: mp.Queue) -> None:
    global _reports
    _reports = reports


def _work(job: Job, spec: CraneSpec) -> JobResult:
    t_end = SCENARIOS[job.scenario].t_end
    reports = _reports

    def progress(t_sim: float) -> None:
        if reports is not None:
            reports.put((job.key, min(1.0, t_sim / t_end)))

    return run_job(job, spec, progress)


def run_jobs(jobs: Sequence[Job], spec: CraneSpec, *, workers: int | None = None,
             progress: ProgressCallback | None = None) -> list[JobResult]:
    """Run ``jobs`` on ``workers`` processes (default: every available core); results in job order."""
    workers = available_cores() if workers is None else max(1, int(workers))
    total = sum(job.cost() for job in jobs) or 1.0
    share = {job.key: job.cost() for job in jobs}
    running: dict[tuple, float] = {}
    done_cost = 0.0
    finished = 0

    def report() -> None:
        if progress is not None:
            partial = sum(share[key] * frac for key, frac in running.items())
            progress(min(1.0, (done_cost + partial) / total), finished, len(jobs))

    warm_up(spec)
    if workers == 1:
        results = []
        for job in jobs:
            t_end = SCENARIOS[job.scenario].t_end

            def one(t_sim: float, key=job.key, t_end=t_end) -> None:
                running[key] = min(1.0, t_sim / t_end)
                report()

            results.append(run_job(job, spec, one))
            running.pop(job.key, None)
            done_cost += job.cost()
            finished += 1
            report()
        return results

    method = "fork" if "fork" in mp.get_all_start_methods() else "spawn"
    context = mp.get_context(method)
    reports: mp.Queue = context.Queue()
    results_by_key: dict[tuple, JobResult] = {}
    with ProcessPoolExecutor(max_workers=workers, mp_context=context, initializer=_init_worker,
                             initargs=(reports,)) as pool:
        pending: dict[Future, Job] = {pool.submit(_work, job, spec): job for job in jobs}
        while pending:
            complete, _ = wait(pending, timeout=0.25, return_when=FIRST_COMPLETED)
            while True:
                try:
                    key, frac = reports.get_nowait()
                except queue.Empty:
                    break
                if key not in results_by_key:  # a finished job's late report must not count twice
                    running[key] = frac
            for future in complete:
                job = pending.pop(future)
                results_by_key[job.key] = future.result()
                running.pop(job.key, None)
                done_cost += job.cost()
                finished += 1
            report()
    return [results_by_key[job.key] for job in jobs]
