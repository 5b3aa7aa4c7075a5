"""``crane-sim run`` writes its log as it goes: a run killed, interrupted or stopped leaves a log that
mcap's streaming reader and ``crane-sim replay`` read up to the last slice written, and that says
it is incomplete."""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from mcap.exceptions import EndOfFile
from mcap.reader import make_reader
from mcap.records import Channel, Message
from mcap.stream_reader import StreamReader

from crane_model.apps.cli import main
from ros2_node.mcap_log import read_metadata
from ros2_node.replay import read_recording

CRANE_SIM = str(Path(sys.executable).with_name("crane-sim"))
T_END = 40.0


def _run_and_signal(out: Path, sig: signal.Signals, after: float) -> subprocess.CompletedProcess:
    """``crane-sim run`` of the 40 s lift, sent ``sig`` ``after`` s of wall time into the integration
    (counted from the log's creation: the model code's loading and the statics take 1 s on a quiet
    machine and many on a loaded one, and a signal before the run leaves nothing to test)."""
    proc = subprocess.Popen([CRANE_SIM, "run", "--t-end", str(T_END), "--out", str(out), "--no-progress"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        deadline = time.monotonic() + 600
        while not (out / "results.mcap").exists() and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.05)
        time.sleep(after)
        proc.send_signal(sig)
        stdout, stderr = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    return subprocess.CompletedProcess(proc.args, proc.returncode, stdout, stderr)


@pytest.fixture(scope="module")
def killed(tmp_path_factory) -> dict[str, tuple[subprocess.CompletedProcess, Path]]:
    runs = {}
    for sig in (signal.SIGKILL, signal.SIGTERM, signal.SIGINT):
        out = tmp_path_factory.mktemp(sig.name)
        runs[sig.name] = (_run_and_signal(out, sig, 1.5), out)
    return runs


def test_a_killed_run_leaves_a_log_readable_up_to_its_last_slice(killed, capsys):
    """SIGKILL used to leave no log at all (it was written at the end)."""
    proc, out = killed["SIGKILL"]
    assert proc.returncode == -signal.SIGKILL
    rec = read_recording(out / "results.mcap")
    assert 1.0 <= rec.times[-1] < T_END, "the kill came after the run: make the run longer"
    assert not rec.complete and "did not close it" in rec.status and f"planned {T_END:g} s" in rec.status
    np.testing.assert_allclose(np.diff(rec.times), 0.01, atol=1e-9)  # every row up to there
    clocks, clock_id = 0, None
    with open(out / "results.mcap", "rb") as f:  # mcap's own streaming reader reads as far
        try:
            for record in StreamReader(f).records:
                if isinstance(record, Channel) and record.topic == "/clock":
                    clock_id = record.id
                clocks += isinstance(record, Message) and record.channel_id == clock_id
        except EndOfFile:
            pass
    assert clocks == len(rec.times)  # one /clock per row
    assert read_metadata(out / "results.mcap")["complete"] is False
    assert main(["replay", str(out / "results.mcap"), "--resimulate"]) == 1
    err = capsys.readouterr().err
    assert "incomplete" in err and "Traceback" not in err
    assert main(["replay", str(out / "results.mcap"), "--plot", "--out", str(out / "plots")]) == 0
    print(f"SIGKILL 1.5 s into a {T_END:g} s run: the log holds {rec.times[-1]:.2f} s", file=sys.__stderr__)


@pytest.mark.parametrize("name", ["SIGTERM", "SIGINT"])
def test_an_interrupted_run_closes_its_log_and_writes_the_part_done(killed, name, capsys):
    """SIGTERM used to leave no log, SIGINT a KeyboardInterrupt traceback and a log whose metadata
    said t_end = 40 and that replay --resimulate called within tolerance."""
    proc, out = killed[name]
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr
    assert f"crane-sim: error: interrupted by {name} at t = " in proc.stderr
    with open(out / "results.mcap", "rb") as f:  # closed in order: the indexed reader opens it
        summary = make_reader(f).get_summary()
    assert summary is not None and summary.statistics.message_count > 0
    meta = read_metadata(out / "results.mcap")
    assert meta["complete"] is False and meta["planned_t_end"] == T_END and name in meta["stopped"]
    csv = np.loadtxt(out / "results.csv", delimiter=",", skiprows=1, ndmin=2)
    assert csv[-1, 0] == pytest.approx(meta["t_end"]) and meta["t_end"] < T_END
    # a signal asks for an end within 2 s (issue 23): no plots, replay --plot draws them from the log
    assert not (out / "load_z.png").exists()
    assert "no PNG plots and no animation" in proc.stderr
    assert main(["replay", str(out / "results.mcap"), "--plot", "--out", str(out / "plots")]) == 0
    assert (out / "plots" / "load_z.png").is_file()
    assert main(["replay", str(out / "results.mcap"), "--resimulate"]) == 1
    captured = capsys.readouterr()
    assert "within tolerance" not in captured.out
    assert "incomplete" in captured.err and "matches the re-simulation" in captured.err


def test_a_complete_run_log_says_so():
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        assert main(["run", "--discretization", "K0W0J0", "--t-end", "2.5",
                     "--out", tmp, "--no-progress", "--no-plots"]) == 0
        meta = read_metadata(Path(tmp) / "results.mcap")
        assert meta["complete"] is True and meta["t_end"] == pytest.approx(2.5) and meta["rows"] == 251
        with open(Path(tmp) / "results.mcap", "rb") as f:
            chunks = make_reader(f).get_summary().chunk_indexes
        assert len(chunks) >= 3  # one chunk per simulated second at least: a kill loses one at most


@pytest.mark.parametrize("argv, reason", [
    (["--t-end", "1e12"], "`t_end`: not a usable time, got 1000000000000.0"),  # the core's check
    (["--output-step", "1e-300"], "`t_end` / `output_step`: 40 s every 1e-300 s is 4e+301 rows; expected at most"),
])
def test_runs_too_long_to_hold_are_refused_before_they_start(argv, reason, tmp_path, capsys):
    """--t-end 1e12 and --output-step 1e-300 used to end in tracebacks."""
    assert main(["run", "--discretization", "K0W0J0", "--out", str(tmp_path), "--no-progress", *argv]) == 2
    err = capsys.readouterr().err
    assert err.startswith("crane-sim: error: ") and reason in err and "Traceback" not in err
    assert not (tmp_path / "results.mcap").exists()


def test_a_run_stopped_by_the_core_says_so_in_its_log(tmp_path, monkeypatch, capsys):
    import crane_model as cm

    real_rollout = cm.Simulator._rollout
    calls = []

    def diverge_in_the_third_slice(self, grid, *args):  # one compiled rollout per slice of the run
        calls.append(len(grid) > 10)  # a slice of 1 s, not the warm-up's few steps
        if sum(calls) == 3:
            raise cm.StepError(self.t, "state not finite", None, history=None)
        return real_rollout(self, grid, *args)

    monkeypatch.setattr(cm.Simulator, "_rollout", diverge_in_the_third_slice)
    assert main(["run", "--discretization", "K0W0J0", "--t-end", "5",
                 "--out", str(tmp_path), "--no-progress", "--no-plots"]) == 2
    assert "integration stopped" in capsys.readouterr().err
    meta = read_metadata(tmp_path / "results.mcap")
    assert meta["complete"] is False and "state not finite" in meta["stopped"] and meta["t_end"] == pytest.approx(2.0)
    assert np.loadtxt(tmp_path / "results.csv", delimiter=",", skiprows=1)[-1, 0] == pytest.approx(2.0)
