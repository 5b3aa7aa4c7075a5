"""The sweep runner on a real Dask cluster: separate scheduler and worker processes on loopback, one
worker killed mid-sweep, results complete and bit-identical to a serial run; an interrupted sweep
resumes doing only the missing cases.  The lift is a cheap stand-in (sweep_cases.run_case)."""

from __future__ import annotations

import copy
import subprocess
import sys
import time
import tomllib

import pytest
import sweep_cases  # tests/crane_model/apps/sweep: pytest puts it on sys.path

from crane_model.apps.sweep.run import case_path, read_case, run_sweep
from crane_model.apps.sweep.sweep_file import case_key, expand_cases, parse_sweep

ROOT = sweep_cases.ROOT
DEMO = ROOT / "examples" / "sweeps" / "demo.toml"


def small_sweep(n_hs: int = 4, seeds: int = 5):
    data = copy.deepcopy(tomllib.loads(DEMO.read_text()))
    data["sweep"]["seeds"] = seeds
    data["sweep"]["grid"]["hs"] = [1.0 + i for i in range(n_hs)]
    data["sweep"]["grid"]["tp"] = [6.0]
    return parse_sweep(data, base=DEMO.parent)


def without_wall(rows):
    return [{k: v for k, v in r.items() if k not in ("wall_time", "worker_pid")} for r in rows]


@pytest.fixture
def cluster(tmp_path):
    """A scheduler and two workers (separate processes, 127.0.0.1); killed in teardown."""
    procs = []
    try:
        scheduler, address = sweep_cases.start_scheduler(tmp_path)
        procs.append(scheduler)
        workers = [sweep_cases.start_worker(tmp_path, f"w{i}", SWEEP_CASE_SLEEP="0.15") for i in range(2)]
        procs += workers
        from dask.distributed import Client

        with Client(address, timeout="30s") as client:
            client.wait_for_workers(2, timeout=60)
            info = client.scheduler_info()["workers"]
            pids = {w["name"]: w["pid"] if "pid" in w else None for w in info.values()}
        yield address, workers, pids
    finally:
        for proc in procs:
            sweep_cases.stop(proc)


def test_a_killed_worker_loses_nothing_and_results_equal_the_serial_run(cluster, tmp_path, monkeypatch):
    address, workers, _ = cluster
    sweep = small_sweep()
    cases = expand_cases(sweep)
    monkeypatch.setenv("SWEEP_CASE_SLEEP", "0")
    serial = run_sweep(cases, tmp_path / "serial", run_case=sweep_cases.run_case, serial=True, sweep=sweep)
    assert serial["ran"] == len(cases)

    killed = []

    def progress(done, total):
        if done >= 3 and not killed:
            workers[0].kill()  # SIGKILL, mid-sweep
            workers[0].wait(timeout=30)
            killed.append(done)

    start = time.monotonic()
    dist = run_sweep(cases, tmp_path / "dask", run_case=sweep_cases.run_case, scheduler=address,
                     progress=progress, sweep=sweep)
    assert killed and killed[0] < len(cases)
    assert time.monotonic() - start < 60
    assert dist["ran"] == len(cases) and len(dist["rows"]) == len(cases)
    assert without_wall(dist["rows"]) == without_wall(serial["rows"])  # bit for bit: == on floats
    pids = {r["worker_pid"] for r in dist["rows"]}
    assert len(pids) == 2  # both workers ran cases before one was killed
    for name in ("cases.parquet", "cases.csv", "operability.csv", "operability.png", "report.md"):
        assert (tmp_path / "dask" / name).stat().st_size > 0
    assert (tmp_path / "dask" / "operability.csv").read_text() == (tmp_path / "serial" / "operability.csv").read_text()


def test_csv_round_trips_the_floats(tmp_path, monkeypatch):
    import csv

    sweep = small_sweep(n_hs=2, seeds=2)
    result = run_sweep(expand_cases(sweep), tmp_path, run_case=sweep_cases.run_case, serial=True)
    with open(tmp_path / "cases.csv") as f:
        rows = list(csv.DictReader(f))
    assert [float(r["peak_eta"]) for r in rows] == [r["peak_eta"] for r in result["rows"]]


RUNNER = """
import sys
sys.path[:0] = {paths!r}
import copy, tomllib
import sweep_cases
from crane_model.apps.sweep.run import run_sweep
from crane_model.apps.sweep.sweep_file import expand_cases, parse_sweep
data = tomllib.loads(open({demo!r}).read())
data["sweep"]["seeds"] = 5
data["sweep"]["grid"]["hs"] = [1.0, 2.0, 3.0, 4.0]
data["sweep"]["grid"]["tp"] = [6.0]
sweep = parse_sweep(data, base={base!r})
run_sweep(expand_cases(sweep), {out!r}, run_case=sweep_cases.run_case, serial=True, sweep=sweep)
"""


def test_an_interrupted_sweep_resumes_with_only_the_missing_cases(tmp_path):
    out = tmp_path / "out"
    code = RUNNER.format(paths=[str(ROOT), str(sweep_cases.HERE)], demo=str(DEMO), base=str(DEMO.parent),
                         out=str(out))
    proc = subprocess.Popen([sys.executable, "-c", code], env=sweep_cases.environment(SWEEP_CASE_SLEEP="0.2"),
                            cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and len(list((out / "cases").glob("*.parquet"))) < 5:
            assert proc.poll() is None, proc.stderr.read().decode()
            time.sleep(0.05)
    finally:
        proc.kill()  # SIGKILL: mid-sweep, perhaps mid-write
        proc.wait(timeout=30)
    finished = {p.stem for p in (out / "cases").glob("*.parquet")}
    assert 5 <= len(finished) < 20
    for key in finished:  # every file left is whole
        assert read_case(out / "cases" / f"{key}.parquet")["key"] == key
    before = {key: (out / "cases" / f"{key}.parquet").stat().st_mtime_ns for key in finished}

    sweep = small_sweep()
    cases = expand_cases(sweep)
    ran = []

    def counting(case):
        ran.append(case_key(case))
        return sweep_cases.run_case(case)

    result = run_sweep(cases, out, run_case=counting, serial=True, sweep=sweep)
    assert result["ran"] == len(ran) == len(cases) - len(finished) and result["skipped"] == len(finished)
    assert set(ran).isdisjoint(finished) and set(ran) | finished == {case_key(c) for c in cases}
    assert all((out / "cases" / f"{k}.parquet").stat().st_mtime_ns == t for k, t in before.items())
    assert not list((out / "cases").glob(".*"))  # no temporary file left
    assert [r["key"] for r in result["rows"]] == [case_key(c) for c in cases]  # grid order
    again = run_sweep(cases, out, run_case=counting, serial=True)
    assert again["ran"] == 0 and len(ran) == len(cases) - len(finished)
    assert case_path(out, ran[0]).exists()


def test_the_cli_refuses_a_bad_sweep_file_with_status_2(tmp_path):
    text = DEMO.read_text().replace("hs = [1.0, 2.0, 3.0]", "hs = [1.0, 2.0, 30.0]")
    (tmp_path / "bad.toml").write_text(text)
    done = subprocess.run([sys.executable, "-m", "crane_model.apps.cli", "sweep", str(tmp_path / "bad.toml"),
                           "--out", str(tmp_path / "out")], capture_output=True, text=True, cwd=tmp_path,
                          env=sweep_cases.environment(), timeout=120)
    assert done.returncode == 2, done.stderr
    assert "`sweep.grid.hs[2]`" in done.stderr and "30.0" in done.stderr and "[0, 20] m" in done.stderr
    assert not (tmp_path / "out").exists()  # refused before any case ran


# --------------------------------------------------------------------------- adaptive seeds


def adaptive_sweep(seeds, **criteria):
    data = copy.deepcopy(tomllib.loads(DEMO.read_text()))
    data["sweep"]["seeds"] = seeds
    data["sweep"]["grid"]["hs"] = [1.0, 2.0, 3.0]
    data["sweep"]["grid"]["tp"] = [6.0]
    data["criteria"].update(criteria)
    return parse_sweep(data, base=DEMO.parent)


def seeds_of(rows):
    found = {}
    for r in rows:
        found.setdefault(r["hs"], []).append(r["seed"])
    return found


@pytest.mark.parametrize(("until", "expected"), [("criteria", {1.0: 30, 2.0: 30, 3.0: 40}),
                                                 ("verdict", {1.0: 30, 2.0: 10, 3.0: 40})])
def test_adaptive_seeds_stop_where_each_cell_is_decided(tmp_path, until, expected):
    """The cells of adaptive_cases decide at the seed counts its docstring derives in closed form:
    30 (every gate passes from 22 lifts on), 10 (a decided re-contact failure; with until = "criteria" the
    other gates still need 30), max (P = 0.1 is never decided)."""
    import adaptive_cases

    sweep = adaptive_sweep({"min": 10, "max": 40, "until": until})
    result = run_sweep(None, tmp_path, run_case=adaptive_cases.run_case, serial=True, sweep=sweep)
    assert {cell[0]: n for cell, n in result["seeds"].items()} == expected
    assert seeds_of(result["rows"]) == {hs: list(range(n)) for hs, n in expected.items()}  # 0, 1, 2, ...
    assert result["ran"] == sum(expected.values()) and result["skipped"] == 0
    with open(tmp_path / "operability.csv") as f:
        import csv

        cells = {float(c["hs"]): c for c in csv.DictReader(f)}
    assert {hs: int(c["seeds"]) for hs, c in cells.items()} == expected
    assert [cells[h]["limiting"] for h in (1.0, 2.0, 3.0)] == ["", "C", "U"]
    assert cells[3.0]["undecided"] == "C" and cells[2.0]["failed"] == "C"


def test_adaptive_seeds_are_the_same_on_a_local_cluster_and_resume_from_the_files(tmp_path, monkeypatch):
    import adaptive_cases

    monkeypatch.setenv("PYTHONPATH", sweep_cases.environment()["PYTHONPATH"])  # the workers import the fake
    sweep = adaptive_sweep({"min": 10, "max": 40, "batch": 10})
    serial = run_sweep(expand_cases(sweep), tmp_path / "serial", run_case=adaptive_cases.run_case, serial=True,
                       sweep=sweep)
    dist = run_sweep(None, tmp_path / "dask", run_case=adaptive_cases.run_case, workers=2, sweep=sweep)
    assert without_wall(dist["rows"]) == without_wall(serial["rows"]) and dist["seeds"] == serial["seeds"]
    assert len({r["worker_pid"] for r in dist["rows"]}) == 2  # really on the cluster's two processes
    assert ((tmp_path / "dask" / "operability.csv").read_text()
            == (tmp_path / "serial" / "operability.csv").read_text())

    # resume: lose some files of the later rounds; the rerun replays the rounds over the files left
    # and runs only the lost cases, leaving the others untouched
    files = sorted((tmp_path / "serial" / "cases").glob("*.parquet"))
    lost = {p.stem for p in files if read_case(p)["seed"] in (15, 33)}
    assert len(lost) == 3 + 1  # seed 15 in every cell, 33 in hs 3's only
    kept = {p.stem: p.stat().st_mtime_ns for p in files if p.stem not in lost}
    for key in lost:
        case_path(tmp_path / "serial", key).unlink()
    ran = []

    def counting(case):
        ran.append(case_key(case))
        return adaptive_cases.run_case(case)

    again = run_sweep(None, tmp_path / "serial", run_case=counting, serial=True, sweep=sweep)
    assert set(ran) == lost and again["ran"] == 4 and again["skipped"] == len(serial["rows"]) - 4
    assert without_wall(again["rows"]) == without_wall(serial["rows"])
    assert all(case_path(tmp_path / "serial", k).stat().st_mtime_ns == t for k, t in kept.items())


def test_adaptive_seeds_refuse_other_cases(tmp_path):
    sweep = adaptive_sweep({"min": 4, "max": 8})
    with pytest.raises(ValueError, match="first round"):
        run_sweep(expand_cases(sweep, seeds=[5]), tmp_path, run_case=sweep_cases.run_case, serial=True, sweep=sweep)
    with pytest.raises(ValueError, match="cases"):
        run_sweep(None, tmp_path, run_case=sweep_cases.run_case, serial=True, sweep=small_sweep())
