"""``crane-sim sweep`` on a real LocalCluster (127.0.0.1) ends within 2 s of SIGTERM, its worker
processes too, and the case files it finished stay whole (issue 23, "every process stoppable")."""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pyarrow.parquet as pq

ROOT = Path(__file__).resolve().parents[3]
CRANE_SIM = str(Path(sys.executable).with_name("crane-sim"))
ENV = {**os.environ, "PYTHONPATH": str(ROOT)}


def _alive(pgid: int) -> bool:
    """Whether a process of the group ``pgid`` still runs (a zombie has ended: a killed worker whose
    nanny was killed too waits, reparented, for init to reap it)."""
    import psutil

    for process in psutil.process_iter(["status"]):
        with contextlib.suppress(psutil.Error):
            if os.getpgid(process.pid) == pgid and process.info["status"] != psutil.STATUS_ZOMBIE:
                return True
    return False


def test_sigterm_stops_a_sweep_and_its_workers_within_2s_leaving_whole_case_files(tmp_path):
    text = (ROOT / "examples" / "sweeps" / "readme.toml").read_text(encoding="utf-8")
    sweep = tmp_path / "sweep.toml"
    sweep.write_text(text.replace("seeds = 30 ", "seeds = 12 "), encoding="utf-8")
    out = tmp_path / "out"
    proc = subprocess.Popen([CRANE_SIM, "sweep", str(sweep), "--out", str(out), "--workers", "2", "--no-progress"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True,
                            env=ENV)
    try:
        deadline = time.monotonic() + 600
        while time.monotonic() < deadline and proc.poll() is None and \
                len(list((out / "cases").glob("*.parquet"))) < 3:
            time.sleep(0.05)
        assert proc.poll() is None, proc.communicate()[1][-3000:]
        sent = time.monotonic()
        proc.send_signal(signal.SIGTERM)
        while proc.poll() is None and time.monotonic() - sent < 30:
            time.sleep(0.02)
        parent = time.monotonic() - sent
        while _alive(proc.pid) and time.monotonic() - sent < 30:
            time.sleep(0.02)
        stopped = time.monotonic() - sent
        _, stderr = proc.communicate(timeout=10)
    finally:
        if _alive(proc.pid):
            with contextlib.suppress(ProcessLookupError):
                os.killpg(proc.pid, signal.SIGKILL)
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    done = sorted((out / "cases").glob("*.parquet"))
    print(f"crane-sim sweep: ended {parent:.2f} s after SIGTERM (status {proc.returncode}), its workers "
          f"{stopped:.2f} s after; {len(done)} of 48 case files written", file=sys.__stderr__)
    assert stopped < 2.0, stderr[-3000:]
    assert proc.returncode == 2 and "Traceback" not in stderr, stderr[-3000:]
    assert f"crane-sim: error: sweep: interrupted by SIGTERM; the cases finished are in {out}/cases" in stderr
    assert 3 <= len(done) < 48
    for path in done:  # whole: each reads, one row
        assert pq.read_table(path).num_rows == 1
    again = subprocess.run([CRANE_SIM, "sweep", str(sweep), "--out", str(out), "--workers", "2", "--no-progress"],
                           capture_output=True, text=True, timeout=600, env=ENV)
    assert again.returncode == 0, again.stderr[-3000:]
    assert f"{len(done)} already in" in again.stderr  # resumed from the part done
    assert len(list((out / "cases").glob("*.parquet"))) == 48
