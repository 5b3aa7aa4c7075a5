"""Run a sweep's cases on Dask (dask.distributed), one Parquet file per finished case.

- Every finished case is written at once by the process that runs the sweep, as
  ``DIR/cases/<key>.parquet``: first to a temporary name in the same directory, then ``os.replace``d,
  so a kill leaves either the whole file or none.
- At start, the cases whose file exists are skipped (resume): a finished case is never lost nor run
  again; the leftovers of a killed run (temporary files) are removed.
- A worker killed mid-sweep: the scheduler reruns its tasks on the other workers (``retries`` on top);
  a case's result depends only on its values (the seed fixes the sea), so it equals a serial run.
- The same path for a local cluster (``LocalCluster`` on 127.0.0.1, one thread per worker process,
  no dashboard) and an existing one (``scheduler='tcp://HOST:PORT'``): ``client.submit`` per case,
  ``as_completed``.  ``serial=True`` (or ``workers=0``) runs in this process without Dask.
- Adaptive seeds (``[sweep] seeds = { min, max }``): rounds; every cell starts with the seeds 0 ..
  min-1, and after each round each cell that its rows do not yet decide
  (:func:`crane_model.apps.sweep.operability.cell_verdict`) gets its next ``batch`` seeds.  The choice depends
  only on the rows, so it is the same on any scheduler and on a resumed run.

dask, distributed and pyarrow (the ``sweep`` extra) are imported inside the functions.
"""

from __future__ import annotations

import contextlib
import csv
import fcntl
import math
import os
import re
import socket
import time
import uuid
from collections.abc import Callable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

from ...api import files
from ...errors import InputError
from ..progress import WorkProgress
from . import operability as op
from . import report
from .case import run_case
from .columns import CASE_COLUMNS, CELL_COLUMNS, field_metadata
from .operability import cell_verdict
from .sweep_file import Case, Sweep, case_key, cell_cases, expand_cases, grid_cells

CASES_DIR = "cases"
RETRIES = 3
LOCK_FILE = ".lock"  # DIR/.lock: held (flock, exclusive) by the one sweep writing into DIR
# a scheduler that does not accept a TCP connection in 5 s is down or unreachable: say so before any case
# (distributed's own Client would wait 30 s and end in an OSError traceback)
SCHEDULER_TIMEOUT = 5.0
_SCHEDULER = re.compile(r"tcp://(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9](?:[A-Za-z0-9.-]{0,252}))"
                        r":([0-9]{1,5})/?", re.ASCII)
# pseudo file systems: a directory there is no place for a sweep's results


def check_scheduler(address: str, timeout: float = SCHEDULER_TIMEOUT) -> tuple[str, int]:
    """``address`` of the form ``tcp://HOST:PORT`` (an IPv6 host in brackets) that accepts a TCP connection
    within ``timeout`` s; returns (host, port), else :class:`InputError` saying which."""
    expected = "tcp://HOST:PORT, e.g. tcp://10.0.0.5:8786"
    match = _SCHEDULER.fullmatch(address)
    if match is None:
        raise InputError(f"`--scheduler`: not a scheduler address, got {address!r}; expected {expected}")
    host, port = match.group(1).strip("[]"), int(match.group(2))
    if not 1 <= port <= 65535:
        raise InputError(f"`--scheduler`: port out of range, got {address!r}; expected {expected} with a port "
                         f"1..65535")
    try:
        with socket.create_connection((host, port), timeout=timeout):
            pass
    except (OSError, UnicodeError) as err:  # UnicodeError: a host name the IDNA codec refuses
        reason = "timed out" if isinstance(err, TimeoutError) else (getattr(err, "strerror", None) or str(err))
        raise InputError(f"`--scheduler`: no Dask scheduler answers at {address!r} ({reason} within "
                         f"{timeout:g} s); expected a running scheduler at {expected}") from None
    return host, port


def check_out_dir(out_dir: str | os.PathLike, *, create: bool = True) -> Path:
    """``out_dir`` ready for a sweep's results (:func:`crane_model.api.files.check_out_dir`), with its
    ``cases/`` folder made when ``create``."""
    return files.check_out_dir(out_dir, create=create, inside=CASES_DIR)


@contextlib.contextmanager
def out_dir_lock(out_dir: Path) -> Iterator[None]:
    """An exclusive, non-blocking ``flock`` on ``out_dir/.lock`` for the sweep's whole run: a second sweep
    on the same directory is refused at once (:class:`InputError`) instead of running every case again
    beside the first. The kernel drops the lock when the process ends, however it ends."""

    fd = os.open(Path(out_dir) / LOCK_FILE, os.O_RDWR | os.O_CREAT | getattr(os, "O_CLOEXEC", 0), 0o644)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise InputError(f"`--out`: another sweep is writing into {str(out_dir)!r} (it holds "
                             f"{LOCK_FILE}); expected a directory no running sweep uses: wait for it, or "
                             f"choose another --out") from None
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()}\n".encode())  # who holds it, for a person who looks
        yield
    finally:
        os.close(fd)  # closing releases the lock


def case_path(out_dir: Path, key: str) -> Path:
    return Path(out_dir) / CASES_DIR / f"{key}.parquet"


def write_case(row: Mapping[str, Any], path: Path) -> Path:
    """Write one row as a Parquet file, atomically (temporary file in the same directory, then rename)."""
    # the `sweep` extra
    import pyarrow as pa
    import pyarrow.parquet as pq

    tmp = path.with_name(f".{path.stem}.{os.getpid()}.{uuid.uuid4().hex[:8]}.tmp")
    try:
        pq.write_table(pa.Table.from_pylist([{n: null_if_absent(v) for n, v in row.items()}]), tmp)
        with open(tmp, "rb") as f:
            os.fsync(f.fileno())
        os.replace(tmp, path)
    finally:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()
    return path


def read_case(path: Path) -> dict[str, Any]:
    import pyarrow.parquet as pq  # the `sweep` extra

    return pq.read_table(path).to_pylist()[0]


def pending_cases(cases: Sequence[Case], out_dir: Path) -> list[tuple[str, Case]]:
    """The cases without a finished file, with their keys (in the cases' order)."""
    return [(key, case) for key, case in ((case_key(c), c) for c in cases)
            if not case_path(out_dir, key).exists()]


def _default_run_case(case: Case) -> dict[str, Any]:

    return run_case(case)


@contextlib.contextmanager
def dask_client(scheduler: str | None = None, workers: int | None = None) -> Iterator[Any]:
    """A Client of the cluster at ``scheduler``, or of a new LocalCluster of ``workers`` processes
    (default: every core) with one thread each, bound to 127.0.0.1, no dashboard."""
    from dask.distributed import Client, LocalCluster  # the `sweep` extra

    if scheduler is not None:
        with Client(scheduler, timeout="30s") as client:
            yield client
        return
    n = workers or os.cpu_count() or 1
    # the scheduler's HTTP server (dashboard, health) on a free loopback port: None still meant :8787,
    # so two sweeps at once (two users, two test workers) warned of a port in use
    with LocalCluster(n_workers=n, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address="127.0.0.1:0") as cluster, Client(cluster) as client:
        yield client


class _Bar:
    """crane_model.apps.progress's WorkProgress (runs done / total, wall time, time left) on stderr."""

    def __init__(self) -> None:
        self.bar = WorkProgress()

    def __call__(self, done: int, total: int) -> None:
        self.bar(done / total if total else 1.0, done, total)

    def finish(self) -> None:
        self.bar.finish()


def _progress(progress: Any) -> Callable[[int, int], None] | None:
    if progress is None or progress is False:
        return None
    return progress if callable(progress) else _Bar()


def run_sweep(cases: Sequence[Case] | None, out_dir: str | os.PathLike, *,
              run_case: Callable[[Case], Mapping[str, Any]] | None = None, scheduler: str | None = None,
              workers: int | None = None, progress: Any = None, serial: bool = False,
              sweep: Sweep | None = None) -> dict[str, Any]:
    """Run the cases not yet finished in ``out_dir``, then write the sweep's tables.

    ``run_case`` (default :func:`crane_model.apps.sweep.case.run_case`) must be importable by the workers;
    ``progress``: None (no bar), True (a bar on stderr) or ``callable(done, total)``; ``sweep``: when
    given, its criteria and settings give ``operability.csv``, ``operability.png`` and ``report.md``.

    Adaptive seeds (``sweep.adaptive``, ``[sweep] seeds = { min, max }``): ``cases`` is None or
    ``expand_cases(sweep)`` (the first round, seeds 0 .. min-1 of every cell); then each cell not yet
    decided (:func:`crane_model.apps.sweep.operability.cell_verdict` on its rows; every criterion, or with
    ``until = "verdict"`` the verdict) gets its next ``batch`` seeds (the next integers), round after
    round, until it is decided or has ``max``.  What a cell runs depends only on its rows, and a row
    only on its case, so the seeds and rows are the same serially, on any cluster and on a resumed run
    (the rounds replay over the finished files, running only the missing cases).

    Returns ``{"rows", "ran", "skipped", "wall", "seeds"}``: every case's row in grid order (cell by
    cell, seeds ascending), the number of cases run now and skipped as already finished, the wall time
    (s) and the number of seeds of each cell (a dict keyed by (hs, tp, heading_deg, load_mass,
    hook_speed))."""
    out = Path(out_dir)
    (out / CASES_DIR).mkdir(parents=True, exist_ok=True)
    with out_dir_lock(out):
        return _run_locked(cases, out, run_case, scheduler, workers, progress, serial, sweep)


def _run_locked(cases: Sequence[Case] | None, out: Path, run_case: Callable[[Case], Mapping[str, Any]] | None,
                scheduler: str | None, workers: int | None, progress: Any, serial: bool,
                sweep: Sweep | None) -> dict[str, Any]:
    for stale in (out / CASES_DIR).glob(".*.tmp"):  # a killed run's half-written files (under the lock:
        with contextlib.suppress(FileNotFoundError):  # never another running sweep's)
            stale.unlink()
    start = time.perf_counter()
    runner = _Runner(out, run_case or _default_run_case, scheduler, workers, serial or workers == 0,
                     _progress(progress))
    with runner:
        if sweep is not None and sweep.adaptive is not None:
            rows, seeds = _run_adaptive(sweep, cases, runner)
        else:
            if cases is None:
                raise ValueError("`cases`: None for a sweep without adaptive seeds; expected the cases to run")
            runner.run(cases)
            rows = [runner.row(c) for c in cases]
            seeds = {}
            for row in rows:
                cell = tuple(row.get(c) for c in _CELL)
                seeds[cell] = seeds.get(cell, 0) + 1
    write_tables(rows, out, sweep)
    return {"rows": rows, "ran": runner.ran, "skipped": runner.skipped, "wall": time.perf_counter() - start,
            "seeds": seeds}


_CELL = ("hs", "tp", "heading_deg", "load_mass", "hook_speed")


class _Runner:
    """Runs the pending cases of each call (serially, or on one Dask client opened at the first case to
    run and kept for the later rounds), writes each finished case's file, counts and reports."""

    def __init__(self, out: Path, run_case: Callable[[Case], Mapping[str, Any]], scheduler: str | None,
                 workers: int | None, serial: bool, report: Callable[[int, int], None] | None) -> None:
        self.out, self.run_case, self.scheduler, self.workers = out, run_case, scheduler, workers
        self.serial, self.report = serial, report
        self.ran = self.skipped = self.done = self.total = 0
        self.client: Any = None
        self.stack = contextlib.ExitStack()
        self.cache: dict[str, dict[str, Any]] = {}

    def __enter__(self) -> _Runner:
        return self

    def __exit__(self, *exc: object) -> None:
        self.stack.close()
        if isinstance(self.report, _Bar):
            self.report.finish()

    def _tick(self) -> None:
        if self.report:
            self.report(self.done, self.total)

    def run(self, cases: Sequence[Case]) -> None:
        todo = pending_cases(cases, self.out)
        self.total += len(cases)
        self.done += len(cases) - len(todo)
        self.skipped += len(cases) - len(todo)
        self._tick()
        if not todo:
            return
        if self.serial:
            for key, case in todo:
                write_case(_keyed(self.run_case(case), key), case_path(self.out, key))
                self.ran += 1
                self.done += 1
                self._tick()
            return
        from dask.distributed import as_completed  # the `sweep` extra: a serial sweep runs without it

        if self.client is None:
            self.client = self.stack.enter_context(dask_client(self.scheduler, self.workers))
        futures = {self.client.submit(self.run_case, case, key=f"crane-case-{key}", pure=True, retries=RETRIES): key
                   for key, case in todo}
        for future in as_completed(futures):
            key = futures[future]
            write_case(_keyed(future.result(), key), case_path(self.out, key))
            future.release()
            self.ran += 1
            self.done += 1
            self._tick()

    def row(self, case: Case) -> dict[str, Any]:
        key = case_key(case)
        if key not in self.cache:
            self.cache[key] = read_case(case_path(self.out, key))
        return self.cache[key]


def _run_adaptive(sweep: Sweep, cases: Sequence[Case] | None,
                  runner: _Runner) -> tuple[list[dict[str, Any]], dict[tuple, int]]:
    """The rounds of adaptive seeds (:func:`run_sweep`); the rows in grid order and the seeds per cell."""

    policy = sweep.adaptive
    assert policy is not None
    first = expand_cases(sweep)
    if cases is not None and list(cases) != first:
        raise ValueError("`cases`: not the first round of this adaptive sweep; expected None or "
                         "expand_cases(sweep)")
    digest = first[0].spec_digest if first else ""
    cells = grid_cells(sweep)
    used = {cell: list(range(policy.min)) for cell in cells}
    active = list(cells)
    batch = first
    while batch:
        runner.run(batch)
        batch, still = [], []
        for cell in active:
            verdict = cell_verdict(cell, [runner.row(c) for c in cell_cases(sweep, cell, used[cell], digest)],
                                   sweep.criteria)
            decided = verdict["decided"] if policy.until == "verdict" else not verdict["undecided"]
            n = len(used[cell])
            if decided or n >= policy.max:
                continue
            more = range(n, min(n + policy.batch, policy.max))  # the next integers: deterministic
            used[cell] += more
            batch += cell_cases(sweep, cell, more, digest)
            still.append(cell)
        active = still
    rows = [runner.row(c) for cell in cells for c in cell_cases(sweep, cell, used[cell], digest)]
    return rows, {cell: len(used[cell]) for cell in cells}


def _keyed(row: Mapping[str, Any], key: str) -> dict[str, Any]:
    row = dict(row)
    if row.setdefault("key", key) != key:
        raise ValueError(f"`key`: the row of case {key} names another case, got {row['key']!r}; expected {key!r}")
    return row


def null_if_absent(value: Any) -> Any:
    """A value that does not apply as None (a Parquet null): NaN (a metric of something that did not
    happen) and the empty string (no error) become None; everything else is kept."""
    if isinstance(value, float) and math.isnan(value):
        return None
    if isinstance(value, str) and not value:
        return None
    return value


def cases_table(rows: Sequence[Mapping[str, Any]], columns: Mapping[str, Any] | None = None, *,
                empty_is_null: bool = True) -> Any:
    """``rows`` as a pyarrow Table: the columns in first-seen order, each with its type and its field
    metadata (``unit``, ``description``) from ``columns`` (default
    :data:`crane_model.apps.sweep.columns.CASE_COLUMNS`), nulls where a value does not apply (so DuckDB, pandas
    and polars see missing values, not NaN or ''; ``empty_is_null=False`` keeps '' as text)."""
    import pyarrow as pa  # the `sweep` extra

    columns = CASE_COLUMNS if columns is None else columns
    names: list[str] = []
    for row in rows:
        names += [n for n in row if n not in names]
    table = pa.Table.from_pylist([{n: _absent(row.get(n), empty_is_null) for n in names} for row in rows])
    fields, arrays = [], []
    for name, array in zip(table.column_names, table.columns, strict=True):
        column = columns.get(name)
        # the declared type, so a column null in every row (no case failed: `error`) is still a string
        type_ = pa.type_for_alias(column.type) if column is not None else array.type
        arrays.append(array.cast(type_))
        fields.append(pa.field(name, type_, nullable=True, metadata=field_metadata(name, columns)))
    return pa.Table.from_arrays(arrays, schema=pa.schema(fields))


def _absent(value: Any, empty_is_null: bool) -> Any:
    return value if not empty_is_null and value == "" else null_if_absent(value)


def _write_parquet(table: Any, path: Path) -> Path:
    import pyarrow.parquet as pq  # the `sweep` extra

    tmp = path.with_name(f".{path.name}.tmp")
    pq.write_table(table, tmp)
    os.replace(tmp, path)
    return path


def write_tables(rows: Sequence[Mapping[str, Any]], out: Path, sweep: Sweep | None = None) -> list[Path]:
    """``cases.parquet`` (:func:`cases_table`) and ``cases.csv`` (floats in round-trip form, an empty
    cell for null), and with ``sweep`` the operability table (``operability.csv``, and
    ``operability.parquet`` with the cell columns' metadata), its heat map (when matplotlib is
    installed) and ``report.md`` (:mod:`crane_model.apps.sweep.report`)."""
    paths = []
    table = cases_table(rows)
    paths.append(_write_parquet(table, out / "cases.parquet"))
    with open(out / "cases.csv", "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(table.column_names)
        for row in table.to_pylist():
            writer.writerow([_csv_value(v) for v in row.values()])
    paths.append(out / "cases.csv")
    if sweep is not None:

        cells = op.operability(rows, sweep.criteria)
        paths.append(op.write_operability_csv(cells, out / "operability.csv"))
        # `limiting` is '' for an operable cell (docs/sweep.md): kept as text, not made null
        paths.append(_write_parquet(cases_table(cells, CELL_COLUMNS, empty_is_null=False),
                                    out / "operability.parquet"))
        heat_map: str | None = "operability.png"
        try:
            paths.append(report.plot_heat_map(cells, out / "operability.png", sweep.criteria))
        except ImportError:  # no matplotlib (the `plot` extra): the tables without the picture
            heat_map = None
        paths.append(report.write_report(cells, sweep.criteria, settings(sweep), out / "report.md", heat_map))
    return paths


def _csv_value(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return repr(value) if math.isfinite(value) else str(value)
    return str(value)


def settings(sweep: Sweep) -> dict[str, Any]:
    return {"sweep file": sweep.path, "discretization": sweep.discretization, "duration": f"{sweep.duration:g} s",
            "hoist start": f"{sweep.hoist_start:g} s", "hook speed": f"{list(sweep.hook_speed)} m/s",
            "seeds": _seeds_text(sweep),
            "wave components": sweep.n_components, "output step": f"{sweep.output_step:g} s",
            "spectrum": sweep.spectrum, "gamma": "DNV-RP-C205 rule" if sweep.gamma is None else sweep.gamma,
            "spreading s": "long-crested" if sweep.spreading_s is None else sweep.spreading_s,
            "crane vessel": _vessel_text(sweep.crane_vessel), "supply vessel": _vessel_text(sweep.supply_vessel),
            "crane spec": sweep.spec or "the reference crane"}


def _seeds_text(sweep: Sweep) -> str:
    a = sweep.adaptive
    if a is not None:
        return (f"adaptive: {a.min} to {a.max} per cell in batches of {a.batch} (0, 1, 2, ...), until "
                f"{'the verdict is' if a.until == 'verdict' else 'every criterion is'} decided")
    return f"{len(sweep.seeds)} ({sweep.seeds[0]}..{sweep.seeds[-1]})"


def _vessel_text(v: Any) -> str:
    name = Path(v.raos).name if v.raos_digest else v.raos
    return f"{name}, point {list(v.point)} m, location {list(v.location)} m, heading {v.heading_deg:g} deg"
