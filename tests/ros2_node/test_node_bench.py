"""``crane-sim bench --node``: the figures from a record (no ROS), and one short real run.

The real run starts the node and the listener in a private network namespace (loopback only, where
this machine allows it), ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST and the benchmark's own
ROS_DOMAIN_ID (88, which no test uses); it checks that the rows come back, not the timing (this
machine is shared).
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from crane_model.errors import InputError
from ros2_node.bench import format_rows, run_node_bench, summarize

ROOT = Path(__file__).resolve().parents[2]
PERIOD = 0.01


def record(n: int = 101, *, lost: int | None = None, overrun: int | None = None) -> list[list[float]]:
    """``n`` updates 10 ms apart, each as the listener records it (stamp, source, received, receive):
    a source time 0.2 ms late on every fifth, the message of update ``lost`` never received, the timer
    skipping one period before update ``overrun`` (the sim then advances one step, the wall two)."""
    rows, wall = [], 100.0
    for i in range(n):
        wall += PERIOD * (2 if i == overrun else 1 if i else 0)
        source = wall + (2e-4 if i % 5 == 0 else 0.0)
        if i != lost:
            rows.append([i * PERIOD, source, source + 1e-4, source + 3e-4])
    return rows


def raw(series: list[list[float]], case: str = "K1W1J1", cpu: float = 2.0) -> dict:
    return {"case": case, "wall": 10.0, "node_cpu": cpu, "node_main_cpu": 0.9 * cpu, "listener_cpu": 0.5,
            "node_threads": 16, "startup_s": 3.0, "late_updates": {"late_updates": "1"}, "load": [1.0, 1.5],
            "series": {"clock": series, "joint_states": series}}


def test_jitter_lost_and_missed_updates_from_a_record():
    row = summarize(raw(record(lost=40, overrun=72)))
    clock = row["clock"]
    assert clock["messages"] == 100 and clock["lost"] == 1  # the stamp gap of 20 ms at update 40
    assert clock["missed"] == 1  # the wall advanced 101 periods, the simulation 100 steps
    # source intervals: 10 ms +- 0.2 ms around every fifth update, 20 ms at the overrun and at the lost one
    assert clock["source"]["max"] == pytest.approx(PERIOD, abs=1e-9)
    assert clock["source"]["p50"] == pytest.approx(0.0, abs=1e-9)  # 3 in 5 intervals exactly 10 ms
    assert clock["stamp"]["p50"] == pytest.approx(0.0, abs=1e-12)
    assert clock["stamp"]["max"] == pytest.approx(PERIOD, abs=1e-12)  # the lost message
    assert clock["rtf"] == pytest.approx(1.0 / 1.01, rel=1e-3)  # 100 steps of simulation in 101 periods
    assert row["cpu"] == pytest.approx(0.2) and row["status"] == "PASS"  # 2 CPU s in 10 wall s < 0.25
    assert row["cpu_per_update"] == pytest.approx(2.0 / 100)  # 100 simulated steps in the record
    assert summarize(raw(record(), cpu=3.0))["status"] == "FAIL"
    assert summarize(raw(record(), case="K3W3J3", cpu=9.0))["status"] == "-"  # no target there
    text = format_rows([row])
    assert "K1W1J1" in text and "PASS" in text and "/crane_sim/joint_states" in text


def test_bad_duration_and_case_are_refused_before_anything_runs():
    with pytest.raises(InputError, match="`duration`"):
        run_node_bench(["K1W1J1"], 0.5)
    with pytest.raises(InputError):
        run_node_bench(["K9"], 2.0)


def test_bench_node_runs_the_node_and_returns_the_rows():
    crane_sim = [sys.executable, "-m", "crane_model.apps.cli"]
    proc = subprocess.run([*crane_sim, "bench", "--node", "--cases", "K1W1J1", "--duration", "2"], cwd=ROOT,
                          capture_output=True, text=True, timeout=400)
    # exit 1 when the CPU target is missed on this shared machine: the figures, not the status, are tested
    assert proc.returncode in (0, 1), proc.stderr[-3000:]
    lines = proc.stdout.splitlines()
    summary = [line.split() for line in lines if line.startswith("K1W1J1") and line.split()[-1] in ("PASS", "FAIL")]
    assert len(summary) == 1, proc.stdout
    window, cpu = float(summary[0][1]), float(summary[0][2])
    assert window == pytest.approx(2.0, abs=0.2) and 0.0 < cpu < 2.0  # the node's process was measured
    jitter = [line for line in lines if line.startswith("K1W1J1 ") and ("/clock" in line or "joint_states" in line)]
    assert len(jitter) == 6  # two topics, three intervals each
    messages = [int(line.split()[3]) for line in jitter]
    assert min(messages) > 100  # some 200 updates at 100 Hz in 2 s
