"""The node's log outlives a kill, and its memory stays flat while commands change at 100 Hz.

Each node runs with ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST and a fixed ROS_DOMAIN_ID, in a private
network namespace where the machine allows it (``unshare -n``), bounded in time.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from fuzz_budget import LONG
from ros_sandbox import namespace_prefix
from test_node import CRANE_SIM, ENV, HERE

from crane_model.apps.cli import main
from ros2_node.mcap_log import read_metadata
from ros2_node.node import FLUSH_EVERY
from ros2_node.replay import read_recording, resimulate_log

SOAK = 1800.0 if LONG else 75.0  # s of wall time; CRANE_FUZZ=long soaks for half an hour


def _node_with_commands(tmp: Path, seconds: float, stop: signal.Signals) -> tuple[dict, str, int]:
    """The node (at the default 100 Hz) under commands changing at 100 Hz for ``seconds``, then sent ``stop``;
    the client's JSON, the node's output and its exit status."""
    mcap = tmp / "node.mcap"
    script = (
        "ip link set lo up 2>/dev/null; "
        f"{CRANE_SIM} node --ros-args -p load_start:=hanging -p base_motion:=none -p hoist_drive:=kinematic "
        f"-p mcap_path:={mcap} > {tmp / 'node.log'} 2>&1 & NODE=$!; "
        f"timeout {int(seconds) + 330} {sys.executable} {HERE / 'command_client.py'} $NODE {seconds} "
        # the client sends the signal; only a client that failed leaves the node to be stopped here
        f"{stop.name.removeprefix('SIG')} || kill -KILL $NODE; wait $NODE; echo node_exit=$?"
    )
    proc = subprocess.Popen([*namespace_prefix(), "sh", "-c", script], stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, env=ENV, start_new_session=True)
    try:
        out, _ = proc.communicate(timeout=seconds + 400)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        out, _ = proc.communicate()
        pytest.fail(f"the node did not finish in time: {out[-2000:]}")
    log = (tmp / "node.log").read_text()
    lines = [line for line in out.splitlines() if line.startswith("{")]
    assert lines, f"no result from the client:\n{out[-3000:]}\nnode log:\n{log[-3000:]}"
    status = int(out.rsplit("node_exit=", 1)[1].split()[0])
    result = json.loads(lines[-1])
    assert "error" not in result, f"{result}\n{log[-3000:]}"
    return result, log, status


def test_a_killed_node_leaves_a_log_readable_up_to_its_last_flush(tmp_path, capsys):
    """After SIGKILL the node's log was unreadable by crane-sim replay (no footer)."""
    result, _, status = _node_with_commands(tmp_path, 8.0, signal.SIGKILL)
    assert status == 128 + signal.SIGKILL
    rec = read_recording(tmp_path / "node.mcap")
    lost = result["last_clock"] - rec.times[-1]
    print(f"node SIGKILL: the log holds {rec.times[-1]:.2f} s of {result['last_clock']:.2f} s seen on /clock "
          f"({lost:.2f} s lost)", file=sys.__stderr__)  # past capsys: the figure for the notes
    assert rec.times[-1] > 3.0 and lost < FLUSH_EVERY + 1.0  # a flush every FLUSH_EVERY s of wall time
    assert not rec.complete and "did not close it" in rec.status
    meta = read_metadata(tmp_path / "node.mcap")
    assert meta["complete"] is False and len(meta["commands"]) > 100  # the commands, flushed with the log
    assert main(["replay", str(tmp_path / "node.mcap"), "--resimulate"]) == 1
    err = capsys.readouterr().err
    assert "incomplete" in err and "matches the re-simulation" in err  # the part there is good


def _theil_sen(x: np.ndarray, y: np.ndarray) -> float:
    """The median of the slopes between every two samples: one transient jump of the resident memory (a
    backlog of messages on a loaded machine, an arena grown once) moves it little, a steady leak fully."""
    i, j = np.triu_indices(len(x), 1)
    return float(np.median((y[j] - y[i]) / (x[j] - x[i])))


def test_node_memory_stays_flat_under_commands_changing_at_100_hz(tmp_path):
    """The node kept every command change in memory for the log's end: ~1.7 MiB a minute (~300 bytes per
    change at 100 Hz).  Nothing here counts on the machine's speed: the node may start slowly and tick
    below 100 Hz under load (it failed once at load 4-5 on 2 cores): the slope is robust to one jump, the
    commands are counted against the node's own updates, the re-run against the log's own length."""
    result, log, status = _node_with_commands(tmp_path, SOAK, signal.SIGTERM)
    assert status == 0, log[-3000:]
    rss = np.array(result["rss"])
    # the second half: the start-up allocations (the client starts at the node's first /clock) settle
    # in 20 s on a quiet machine, in 40 s at load 8 (213 -> 223 -> 224.8 -> 225.1 MiB at 0, 20, 40, 75 s,
    # a decaying curve, where a leak grows as the commands do)
    settled = rss[rss[:, 0] >= max(20.0, SOAK / 2)]
    slope = _theil_sen(settled[:, 0] / 60.0, settled[:, 1])  # MiB a minute
    meta = read_metadata(tmp_path / "node.mcap")
    changes = len(meta["commands"])
    updates = meta["t_end"] / 0.01  # real_time_factor 1 at update_period 0.01 s: 0.01 s of simulation each
    rate = changes / SOAK * 60.0  # changes a minute of wall time
    print(f"node RSS over {SOAK:g} s at 100 Hz: {rss[0, 1]:.1f} -> {rss[-1, 1]:.1f} MiB, {slope:.3f} MiB/min over "
          f"the second half; {changes} command changes in {updates:.0f} updates ({rate / 60.0:.0f} Hz), so a leak of "
          f"{0.6 * 2**20 / max(rate, 1.0):.0f} bytes a change would show; samples {result['rss']}", file=sys.stderr)
    # was 1.7 MiB a minute; what remains is mcap's chunk index, a few kB per 2 s flush (0.14 MiB/min over
    # the 30-minute soak), but over 55 s the allocator's steps of a few hundred kB make 0.19-0.29 (two runs
    # at load 3): 0.6 bounds that with a margin and still catches a third of the old leak, 105 bytes a
    # change at 100 Hz (the old one was ~300), 1 kB a change at the 10 Hz floor below
    assert slope < 0.6, result["rss"]
    assert meta["complete"] is True
    assert rate >= 600.0, f"{changes} changes in {SOAK:g} s: too few to measure a leak a change"
    assert changes > 0.5 * updates  # a change at (nearly) every update: the client sends one every 10 ms
    result = resimulate_log(tmp_path / "node.mcap")
    assert result.recording.complete and result.rows > 0.99 * updates  # the whole log re-run
    # the hoist drum follows the commands alone: it is repeated only if every change is in the log
    drum = result.recording.outputs["hoist_drum_angle"]
    assert result.deviations["hoist_drum_angle"] < 1e-5 * max(1.0, float(np.max(np.abs(drum))))  # a lost change: ~1e-2
    if not LONG:  # over half an hour the node's steps (a running sum of times) and the re-run's grid part
        assert result.ok, result.deviations  # by round-off that the swinging load amplifies to metres
