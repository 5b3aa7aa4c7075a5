"""The node's live view (``-p live_port:=N``): the node, run as its own process, serves its outputs over
Foxglove's WebSocket protocol on 127.0.0.1, and a client beside it in its network namespace decodes them."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from ros_sandbox import namespace_prefix, ros_env

HERE = Path(__file__).resolve().parent
CRANE_SIM = str(Path(sys.executable).with_name("crane-sim"))
ENV = ros_env("62")  # not test_node_stop.py's 61: the two may run at once
PORT = 18765


def test_the_node_serves_its_outputs_live_at_simulation_time(tmp_path):
    script = (
        "ip link set lo up 2>/dev/null; "
        f"{CRANE_SIM} node --ros-args -p load_start:=hanging -p base_motion:=none -p live_port:={PORT} "
        f"> {tmp_path / 'node.log'} 2>&1 & N=$!; "
        f"timeout 90 {sys.executable} {HERE / 'live_client.py'} {PORT} /crane_sim/dynamic_coefficient 20 "
        f"> {tmp_path / 'client.json'}; echo client_exit=$?; kill -TERM $N; wait $N; echo node_exit=$?"
    )
    proc = subprocess.run([*namespace_prefix(), "sh", "-c", script], capture_output=True, text=True, env=ENV,
                          timeout=150)
    log = (tmp_path / "node.log").read_text()
    assert "client_exit=0" in proc.stdout and "node_exit=0" in proc.stdout, (proc.stdout, proc.stderr, log)
    assert f"live view on ws://127.0.0.1:{PORT}" in log
    got = json.loads((tmp_path / "client.json").read_text())
    stamps = [stamp for stamp, _ in got["messages"]]
    values = [payload["data"] for _, payload in got["messages"]]
    # simulation time, one message per 10 ms update; the hanging load at rest: eta = 1 (statics, to 1e-6)
    assert all(b - a == 10_000_000 for a, b in zip(stamps, stamps[1:], strict=False))
    assert all(abs(v - 1.0) < 1e-6 for v in values)
    assert got["channels"] >= 40  # every output, /tf and the scene


def test_a_bad_live_port_stops_the_node_at_start_naming_it():
    run = subprocess.run([*namespace_prefix(), CRANE_SIM, "node", "--ros-args", "-p", "live_port:=1.5"],
                         capture_output=True, text=True, env=ENV, timeout=60)
    assert run.returncode == 2 and "live_port" in run.stderr, (run.returncode, run.stderr[-2000:])
