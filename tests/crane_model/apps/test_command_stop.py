"""Every long-running command ends within 2 s of SIGTERM (issue 23, "stoppable by construction"), its
child processes with it, and what it had written readable.

Before: ``crane-sim paper`` ended at once but left its two pool workers computing on as orphans,
``build-fmu`` and ``bench`` left the FMU's warm-up process running, and a file being written when the
signal came was cut. Now ``cli._EndCommand`` kills the children, ends the command with one
``crane-sim: error: <command>: interrupted by SIGTERM`` line and status 2, and every report, CSV,
picture and FMU is written to a temporary name and renamed when whole (``files.written_whole``).
(``run``, ``sweep`` and the node have their own tests: test_stoppable, test_sweep_stop, test_node_stop.)"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
import zipfile
from pathlib import Path

import numpy as np
import psutil
import pytest

from crane_model.api.files import written_whole

ROOT = Path(__file__).resolve().parents[3]
CRANE_SIM = str(Path(sys.executable).with_name("crane-sim"))
ENV = {**os.environ, "PYTHONPATH": str(ROOT)}
STOP_S = 2.0


def _readable(folder: Path) -> int:
    """Check every file under ``folder`` can be read as what its suffix says; the number checked."""
    checked = 0
    for path in folder.rglob("*"):
        if not path.is_file():
            continue
        assert ".partial" not in path.name, f"a temporary file was left: {path}"
        if path.suffix == ".png":
            assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and path.read_bytes()[-8:-4] == b"IEND", path
        elif path.suffix in (".fmu", ".ssp"):
            with zipfile.ZipFile(path) as z:
                assert z.testzip() is None, path
        elif path.suffix == ".csv":
            assert path.read_text(encoding="utf-8").splitlines()[0], path
        elif path.suffix in (".md", ".json", ".toml"):
            path.read_text(encoding="utf-8")
        checked += 1
    return checked


def _stop(argv: list[str], ready, out: Path, settle: float, timeout: float = 900.0) -> dict:
    """Start ``crane-sim argv``; when ``ready(stderr_so_far, process)`` holds, wait ``settle`` s, send
    SIGTERM and measure until the process has ended."""
    proc = subprocess.Popen([CRANE_SIM, *argv], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=ENV, start_new_session=True)
    err: list[str] = []
    reader = threading.Thread(target=lambda: err.extend(iter(proc.stderr.readline, "")), daemon=True)
    reader.start()
    parent = psutil.Process(proc.pid)
    try:
        deadline = time.monotonic() + timeout
        while not ready("".join(err), parent):
            assert proc.poll() is None, f"crane-sim {' '.join(argv)} ended before the signal: {''.join(err)[-2000:]}"
            assert time.monotonic() < deadline, f"not ready after {timeout:g} s: {''.join(err)[-2000:]}"
            time.sleep(0.05)
        time.sleep(settle)
        assert proc.poll() is None, f"ended before the signal: {''.join(err)[-2000:]}"
        children = parent.children(recursive=True)
        sent = time.monotonic()
        proc.send_signal(signal.SIGTERM)
        proc.wait(timeout=60)
        stopped = time.monotonic() - sent
        reader.join(timeout=5)
        time.sleep(0.5)
        alive = [c for c in children if c.is_running() and c.status() != psutil.STATUS_ZOMBIE]
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    for child in alive:
        child.kill()
    stderr = "".join(err)
    print(f"crane-sim {argv[0]}: ended {stopped:.2f} s after SIGTERM, {len(children)} child process(es) "
          f"before it", file=sys.__stderr__)
    return {"stopped": stopped, "code": proc.returncode, "stderr": stderr, "children": children, "alive": alive,
            "files": _readable(out) if out.exists() else 0}


def _has_children(_err: str, parent: psutil.Process) -> bool:
    return bool(parent.children(recursive=True))


def _assert_stopped(run: dict, command: str) -> None:
    assert run["stopped"] < STOP_S, run["stderr"][-2000:]
    assert run["code"] == 2, (run["code"], run["stderr"][-2000:])
    assert f"crane-sim: error: {command}: interrupted by SIGTERM" in run["stderr"]
    assert "Traceback" not in run["stderr"], run["stderr"][-3000:]
    assert run["alive"] == [], f"child processes outlived the command: {run['alive']}"


def test_paper_ends_within_2s_of_sigterm_with_its_pool_workers(tmp_path):
    out = tmp_path / "paper"
    run = _stop(["paper", "--part", "section3", "--out", str(out), "--workers", "2"],
                lambda err, parent: "/13 runs" in err and _has_children(err, parent), out, settle=1.5)
    assert len(run["children"]) >= 2  # the pool's workers, which used to compute on as orphans
    _assert_stopped(run, "paper")


def test_build_fmu_ends_within_2s_of_sigterm_with_its_warm_up_process(tmp_path):
    out = tmp_path / "fmu"
    run = _stop(["build-fmu", "--no-cache", "--out", str(out)], _has_children, out, settle=0.5)
    _assert_stopped(run, "build-fmu")
    assert not (out / "OffshoreCrane.fmu").exists()  # no FMU rather than a part of one


def test_verify_ends_within_2s_of_sigterm(tmp_path):
    out = tmp_path / "verification"
    run = _stop(["verify", "--out", str(out)], lambda err, _p: "[2/" in err, out, settle=0.2)
    _assert_stopped(run, "verify")


def test_bench_ends_within_2s_of_sigterm(tmp_path):
    run = _stop(["bench", "--repeat", "5", "--t-end", "40", "--cases", "K3W3J3", "--no-fmu"],
                lambda err, _p: "crane-sim: bench:" in err, tmp_path / "nothing", settle=1.0)
    _assert_stopped(run, "bench")


def test_bench_sweep_ends_within_2s_of_sigterm_with_its_dask_processes(tmp_path):
    """The Dask nannies are stopped before any worker is killed: a nanny restarted its killed worker,
    and the bench took 4.8 s to end."""
    run = _stop(["bench", "--sweep"], lambda err, parent: "bench: --sweep: local" in err and
                len(parent.children(recursive=True)) >= 2, tmp_path / "nothing", settle=1.0)
    assert len(run["children"]) >= 2
    _assert_stopped(run, "bench")


@pytest.fixture(scope="module")
def long_log(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("long_run")
    subprocess.run([CRANE_SIM, "run", "--t-end", "60", "--no-animation", "--no-progress", "--out", str(out)],
                   check=True, env=ENV, capture_output=True, timeout=900)
    return out / "results.mcap"


def test_replay_resimulate_ends_within_2s_of_sigterm(long_log, tmp_path):
    # the signal while it re-simulates (its first line says so), not while Python imports the core: a
    # cold clone's start under load took more than the 4 s this test once waited blind
    run = _stop(["replay", str(long_log), "--resimulate"], lambda err, _p: "re-simulating" in err,
                tmp_path / "nothing", settle=0.2)  # its 60 s re-simulate in about 1.5 s
    _assert_stopped(run, "replay")


def test_written_whole_leaves_the_old_file_or_the_new_one_never_a_part(tmp_path):
    target = tmp_path / "report.csv"
    target.write_text("old\n")
    with pytest.raises(KeyboardInterrupt), written_whole(target) as partial:
        assert partial.parent == tmp_path and partial.suffix == ".csv" and partial != target
        partial.write_text("new, half")
        raise KeyboardInterrupt  # what SIGTERM raises through _EndCommand
    assert target.read_text() == "old\n" and [p.name for p in tmp_path.iterdir()] == ["report.csv"]
    with written_whole(target) as partial:
        np.savetxt(partial, np.eye(2), delimiter=",")
    assert np.loadtxt(target, delimiter=",").tolist() == [[1.0, 0.0], [0.0, 1.0]]
    assert [p.name for p in tmp_path.iterdir()] == ["report.csv"]
