"""Helpers of the sweep tests, importable by the Dask worker processes (tests/crane_model/sea on their
PYTHONPATH): a cheap deterministic stand-in for crane_model.apps.sweep.case.run_case, and a Dask scheduler
and workers started as separate processes on loopback."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[4]
HERE = Path(__file__).resolve().parent
DASK = Path(sys.executable).with_name("dask")


def run_case(case) -> dict:
    """A fake lift: values from the seed and the sea state only (bit-identical wherever it runs); sleeps
    SWEEP_CASE_SLEEP seconds (default 0) so a test can kill things mid-sweep."""
    time.sleep(float(os.environ.get("SWEEP_CASE_SLEEP", "0")))
    rng = np.random.default_rng([case.seed, round(case.hs * 1000), round(case.tp * 1000),
                                 round(case.load_mass)])
    noise = rng.standard_normal(4)
    return {"hs": case.hs, "tp": case.tp, "heading_deg": case.heading_deg, "load_mass": case.load_mass,
            "hook_speed": case.hook_speed, "seed": case.seed,
            "peak_eta": 1.0 + 0.1 * case.hs / case.tp * 8 + 0.01 * noise[0], "lift_off_time": 5.0 + noise[1],
            "recontacts": int(case.hs > 2.5), "slack_events": 0, "max_offlead_deg": abs(noise[2]),
            "max_sidelead_deg": abs(noise[3]), "worker_pid": os.getpid(), "wall_time": 0.0}


def environment(**extra: str) -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), str(HERE), env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    env.update(extra)
    return env


def start_scheduler(directory: Path, timeout: float = 60.0) -> tuple[subprocess.Popen, str]:
    """``dask scheduler`` on 127.0.0.1, a free port; returns the process and its address."""
    file = directory / "scheduler.json"
    proc = subprocess.Popen([str(DASK), "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                             "--scheduler-file", str(file)], env=environment(), cwd=directory,
                            stdout=subprocess.DEVNULL, stderr=open(directory / "scheduler.log", "w"))
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if file.exists():
            try:
                return proc, json.loads(file.read_text())["address"]
            except (ValueError, KeyError):
                pass
        if proc.poll() is not None:
            break
        time.sleep(0.1)
    stop(proc)
    raise RuntimeError(f"the Dask scheduler did not start: {(directory / 'scheduler.log').read_text()[-2000:]}")


def start_worker(directory: Path, name: str, **env: str) -> subprocess.Popen:
    """``dask worker`` (no nanny: the process killed is the worker) with one thread, on 127.0.0.1."""
    work = directory / name
    work.mkdir(exist_ok=True)
    return subprocess.Popen([str(DASK), "worker", "--scheduler-file", str(directory / "scheduler.json"),
                             "--nworkers", "1", "--nthreads", "1", "--no-nanny", "--host", "127.0.0.1",
                             "--no-dashboard", "--name", name, "--local-directory", str(work)],
                            env=environment(**env), cwd=directory, stdout=subprocess.DEVNULL,
                            stderr=open(directory / f"{name}.log", "w"))


def stop(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=30)
