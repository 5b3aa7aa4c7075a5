"""Issue 23, defect 8 (replay): ``crane-sim replay`` of a FIFO blocked forever with no word.  Every path
that is not a regular MCAP log now gives one ``crane-sim: error:`` line and status 2, at once."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from crane_model.apps.cli import main

ROOT = Path(__file__).resolve().parents[2]
CRANE_SIM = str(Path(sys.executable).with_name("crane-sim"))


def _replay(path: Path | str, mode: str = "--resimulate") -> subprocess.CompletedProcess:
    """``crane-sim replay`` as a user runs it, bounded: a hang fails the test instead of blocking it."""
    return subprocess.run([CRANE_SIM, "replay", str(path), mode], env={**os.environ, "PYTHONPATH": str(ROOT)},
                          capture_output=True, text=True, timeout=60)


@pytest.mark.parametrize("mode", ["--resimulate", "--plot"])
def test_defect_8_replay_of_a_fifo_says_so_at_once(tmp_path, mode):
    fifo = tmp_path / "log.mcap"
    os.mkfifo(fifo)
    done = _replay(fifo, mode)
    assert done.returncode == 2
    assert done.stderr.startswith("crane-sim: error: replay: ") and done.stderr.count("\n") == 1, done.stderr
    assert "not a regular file" in done.stderr and str(fifo) in done.stderr


@pytest.mark.parametrize("make, reason", [
    (lambda d: "/dev/zero", "not a regular file"),
    (lambda d: d, "not a regular file"),
    (lambda d: d / "none.mcap", "no such file"),
    (lambda d: _write(d / "bin.mcap", bytes(range(256)) * 40), "not an MCAP file"),
    (lambda d: _write(d / "empty.mcap", b""), "empty"),
])
def test_replay_of_what_is_not_a_log_is_one_clear_error(tmp_path, capsys, make, reason):
    path = make(tmp_path)
    assert main(["replay", str(path), "--resimulate"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("crane-sim: error: replay: ") and err.count("\n") == 1 and reason in err, err
    assert "Traceback" not in err and "Errno" not in err


def test_replay_of_a_truncated_log_says_how_far_it_goes(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["run", "--discretization", "K0W0J0", "--t-end", "0.5",
                 "--out", str(out), "--no-progress", "--no-plots"]) == 0
    data = (out / "results.mcap").read_bytes()
    cut = _write(tmp_path / "cut.mcap", data[: len(data) * 2 // 3])
    code = main(["replay", str(cut), "--resimulate"])
    err = capsys.readouterr().err
    assert code in (1, 2) and "Traceback" not in err
    assert "incomplete" in err or "cut short" in err or "no outputs" in err, err


def test_a_log_over_the_size_limit_is_refused_before_reading(tmp_path):
    from ros2_node.log_reader import LogError, open_log

    path = _write(tmp_path / "big.mcap", b"\x89MCAP0\r\n" + bytes(100))
    with pytest.raises(LogError, match="too large, 108 bytes; expected a log of at most 64 bytes"):
        open_log(path, limit=64)


def _write(path: Path, data: bytes) -> Path:
    path.write_bytes(data)
    return path
