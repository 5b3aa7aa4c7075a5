"""Two cranes at once (issue 16 parts 3 and 7): two crane_sim nodes in the namespaces /crane_a and
/crane_b on one domain, each in its own process and driven by its own controller process
(crane_controller.py); /crane_b is the lifecycle node, taken through configure, activate,
deactivate and cleanup.  Loopback only, in a private network namespace, ROS_DOMAIN_ID 59."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest
from ros_sandbox import ros_env, run_sandboxed

HERE = Path(__file__).resolve().parent
CRANE_SIM = str(Path(sys.executable).with_name("crane-sim"))
ENV = ros_env("59")
COMMON = "-p load_start:=hanging -p base_motion:=none -p hoist_drive:=kinematic"


@pytest.fixture(scope="module")
def two_cranes(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("two")
    controller = f"timeout 120 {sys.executable} {HERE / 'crane_controller.py'}"
    script = (
        "ip link set lo up 2>/dev/null; "
        f"{CRANE_SIM} node --ros-args -r __ns:=/crane_a {COMMON} -p mcap_path:={tmp / 'a.mcap'} "
        f"> {tmp / 'a.log'} 2>&1 & A=$!; "
        # one /clock on the domain: crane_b leaves it to crane_a (its stamps are its own time)
        f"{CRANE_SIM} node --lifecycle --ros-args -r __ns:=/crane_b {COMMON} -p publish_clock:=false "
        f"> {tmp / 'b.log'} 2>&1 & B=$!; "
        f"{controller} /crane_a array 0.5 > {tmp / 'ca.json'} & CA=$!; "
        f"{controller} /crane_b float -0.5 --lifecycle > {tmp / 'cb.json'}; wait $CA; "
        "kill -TERM $A $B; wait $A; echo a_exit=$?; wait $B; echo b_exit=$?"
    )
    out = run_sandboxed(script, ENV, 200, "the two-crane test")
    logs = {k: (tmp / f"{k}.log").read_text() for k in ("a", "b")}

    def result(name):
        lines = [line for line in (tmp / name).read_text().splitlines() if line.startswith("{")]
        assert lines, f"{name}: {(tmp / name).read_text()}\n{out}\n{logs}"
        return json.loads(lines[-1])

    a, b = result("ca.json"), result("cb.json")
    assert "error" not in a and "error" not in b, (a, b, logs)
    assert "a_exit=0" in out and "b_exit=0" in out, (out, logs)
    return a, b, logs


def test_each_crane_follows_its_own_controller(two_cranes):
    a, b, _ = two_cranes
    # 2 s at +-0.5 m/s = 1 m up for crane_a (its controller's Float64MultiArray), 1 m down for crane_b
    # (its controller's hoist_speed_cmd); the bounds as in test_std_messages.py (DDS matching, bounce)
    assert 0.85 <= a["rise"] <= 1.08
    assert -1.08 <= b["rise"] <= -0.85


def test_the_lifecycle_node_steps_only_when_active(two_cranes):
    _, b, logs = two_cranes
    assert b["start_state"] == "unconfigured" and b["unconfigured_messages"] == 0
    assert b["configure"] and b["configured_state"] == "inactive"
    assert b["inactive_time"] in (None, 0.0)  # configured: the static state at t = 0 at most, no steps
    assert b["activate"] and b["deactivate"] and b["paused_advance"] == 0.0
    assert b["cleanup"] and b["end_state"] == "unconfigured"
    assert "static state at t = 0" in logs["b"]
