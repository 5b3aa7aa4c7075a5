"""The paper's numerical experiments redone: ``crane-sim paper`` and :func:`reproduce_paper`.

Section 3 (Figs. 7-9 and the case table), section 4 (Table 1, Fig. 13 and the
computation times) and the convergence study the paper recommends, written
into one directory as PNG figures, CSV tables, the histories behind the
figures (``data/``) and ``report.md``.
"""

from __future__ import annotations

import os
import platform
import time
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ...api.spec import CraneSpec, load_spec
from ...errors import InputError
from ..report import write_csv
from . import figures, markdown, tables
from .cases import (
    ALL_FLEXIBLE,
    DEFAULT_MAX_SDES,
    ONE_FLEXIBLE,
    PARTS,
    SECTION3,
    SECTION4,
    SECTION4_CASES,
    TIMED_RUNS,
    Job,
    JobResult,
    plan,
    time_cases,
)
from .parallel import ProgressCallback, available_cores, run_jobs

__all__ = ["PARTS", "Job", "JobResult", "PaperResult", "reproduce_paper"]


@dataclass
class PaperResult:
    """What :func:`reproduce_paper` wrote and computed.  ``tables`` holds the rows of every
    table of the report (keys ``section3``, ``table1``, ``section4``, ``timing``, ``convergence``,
    for the parts run)."""

    out_dir: Path
    paths: list[Path]
    results: list[JobResult]
    tables: dict[str, Any] = field(default_factory=dict)
    wall: float = 0.0
    workers: int = 1


def _check(parts: Iterable[str], max_sdes: int, workers: int | None) -> tuple[str, ...]:
    parts = tuple(dict.fromkeys(parts))
    unknown = [p for p in parts if p not in PARTS]
    if unknown or not parts:
        raise InputError(f"`parts`: unknown or empty, got {list(parts)!r}; expected some of: {', '.join(PARTS)}")
    if isinstance(max_sdes, bool) or not isinstance(max_sdes, int) or not 1 <= max_sdes <= 20:
        raise InputError(f"`max_sdes`: out of range, got {max_sdes!r}; expected a whole number from 1 to 20")
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise InputError(f"`workers`: not a whole number >= 1, got {workers!r}; expected 1 or more processes")
    return parts


def reproduce_paper(out_dir: str | os.PathLike, *, parts: Iterable[str] = PARTS,
                    max_sdes: int = DEFAULT_MAX_SDES, workers: int | None = None,
                    spec: CraneSpec | None = None, progress: ProgressCallback | None = None) -> PaperResult:
    """Run the paper's cases and write figures, CSV tables and ``report.md`` into ``out_dir``.

    ``parts``: some of ``"section3"``, ``"section4"``, ``"convergence"`` (default all);
    ``max_sdes``: the convergence study's largest number of sdes (default 10);
    ``workers``: processes (default: every available core);
    ``progress(fraction, jobs_done, jobs)`` is called as the work proceeds.
    """
    parts = _check(parts, max_sdes, workers)
    spec = load_spec() if spec is None else spec
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    jobs = plan(parts, max_sdes)
    workers = min(available_cores() if workers is None else workers, len(jobs))
    timed = len(SECTION4_CASES) * TIMED_RUNS if "section4" in parts else 0
    job_cost = sum(job.cost() for job in jobs)
    # the timing phase's share of the progress bar: its runs cost like the section-4 jobs
    timing_cost = sum(j.cost() for j in jobs if j.scenario == SECTION4) * TIMED_RUNS if timed else 0.0
    share = job_cost / (job_cost + timing_cost)

    def job_progress(fraction: float, done: int, total: int) -> None:
        if progress is not None:
            progress(share * fraction, done, total + timed)

    def timing_progress(k: int, total: int) -> None:
        if progress is not None:
            progress(share + (1 - share) * k / total, len(jobs) + k, len(jobs) + timed)

    start = time.perf_counter()
    results = run_jobs(jobs, spec, workers=workers, progress=job_progress)
    walls = time_cases(spec, SECTION4_CASES, progress=timing_progress) if timed else {}
    wall = time.perf_counter() - start

    s3 = {r.job.discretization: r for r in results if r.job.scenario == SECTION3}
    by_key = {r.job.key: r for r in results}
    s4 = {name: by_key[(SECTION4, d, pm)] for name, (d, pm) in SECTION4_CASES.items() if (SECTION4, d, pm) in by_key}
    paths: list[Path] = []
    found: dict[str, Any] = {}
    failures = [r for r in results if r.error]

    if "section3" in parts:
        cases = list(dict.fromkeys([*ALL_FLEXIBLE, *(c for g in ONE_FLEXIBLE.values() for c in g)]))
        found["section3"] = tables.section3_rows(s3, cases)
        paths.append(tables.write_rows(found["section3"], out / "section3_cases.csv"))
        for case in cases:
            paths.append(write_csv(s3[case].history, out / "data" / f"section3_{case}.csv"))
        paths += figures.section3_figures({case: s3[case].history for case in cases}, out)
    if "section4" in parts:
        found["table1"] = tables.table1_rows(spec)
        paths.append(tables.write_rows(found["table1"], out / "table1.csv"))
        found["section4"] = [dict(case=name, **s4[name].metrics) for name in SECTION4_CASES]
        paths.append(tables.write_rows(found["section4"], out / "section4_cases.csv"))
        found["timing"] = tables.timing_rows(s4, walls)
        paths.append(tables.write_rows(found["timing"], out / "timing.csv"))
        for name in SECTION4_CASES:
            paths.append(write_csv(s4[name].history, out / "data" / f"section4_{name}.csv"))
        order = ("cyl_0", "cyl_1", "cyl_3", "zast")  # the rigid reference first, the equivalent model on top
        paths.append(figures.section4_figure({name: s4[name].history for name in order}, out))
    if "convergence" in parts:
        found["convergence"] = tables.convergence_rows(s3, max_sdes)
        paths.append(tables.write_rows([r for rows in found["convergence"].values() for r in rows],
                                       out / "convergence.csv"))
        paths.append(figures.convergence_figure(found["convergence"], out))

    result = PaperResult(out, paths, results, found, wall, workers)
    machine = dict(processor=_processor(), cores=available_cores(), python=platform.python_version())
    paths.append(markdown.write_report(result, spec, parts, max_sdes, machine, failures, out / "report.md"))
    return result


def _processor() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"

