"""The node is stoppable by construction (issue 23, defect 2): its parameter service refuses steps
that would hang it (``internal_step = 1e-9`` was accepted, and after ``~/reset`` the node answered
nothing and ignored SIGTERM), ``~/reset`` answers, and the node ends within 2 s of SIGTERM even at
the heaviest update it accepts. The node runs as its own process in the project's ROS sandbox."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest
from mcap.reader import make_reader
from ros_sandbox import ros_env, run_sandboxed

from ros2_node.node import MAX_TICK_STEPS

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
DOMAIN_ID = "61"
ENV = ros_env(DOMAIN_ID, PYTHONPATH=str(ROOT))
CRANE_SIM = str(Path(sys.executable).with_name("crane-sim"))


def _node_then_sigterm(tmp_path: Path, node_args: list[str], client: str, timeout: float = 300.0) -> dict:
    """The node, then ``client`` (a shell command), then SIGTERM: the client's JSON (if any), the
    node's exit status and the wall time from SIGTERM to its end."""
    mcap = tmp_path / "node.mcap"
    node = " ".join([CRANE_SIM, "node", "--ros-args", *node_args, "-p", f"mcap_path:={mcap}"])
    stamp = f"{sys.executable} -c 'import time; print(time.monotonic())'"
    script = (
        "ip link set lo up 2>/dev/null; "
        f"{node} > {tmp_path / 'node.log'} 2>&1 & NODE=$!; "
        f"{client}; "
        f"T0=$({stamp}); kill -TERM $NODE; wait $NODE; STATUS=$?; T1=$({stamp}); "
        "echo node_exit=$STATUS; echo stop=$T0,$T1"
    )
    out = run_sandboxed(script, ENV, timeout, "the node test")
    log = (tmp_path / "node.log").read_text() if (tmp_path / "node.log").exists() else ""
    lines = [line for line in out.splitlines() if line.startswith("{")]
    t0, t1 = (float(x) for x in out.split("stop=")[1].split()[0].split(","))
    return {"client": json.loads(lines[-1]) if lines else None, "exit": out.split("node_exit=")[1].split()[0],
            "stop": t1 - t0 - 0.05, "log": log, "out": out, "mcap": mcap}  # 0.05 s: one python start, about


def _assert_log_closed(mcap: Path) -> None:
    with open(mcap, "rb") as f:  # closed in order: the indexed reader opens it
        assert make_reader(f).get_summary() is not None


def test_defect2_the_node_refuses_extreme_steps_answers_reset_and_ends_on_sigterm(tmp_path):
    run = _node_then_sigterm(tmp_path, ["-p", "load_start:=hanging", "-p", "base_motion:=none"],
                             f"timeout 200 {sys.executable} {HERE / 'stop_client.py'}")
    result = run["client"]
    assert result is not None, run["out"][-3000:] + run["log"][-3000:]
    answers = {(name, value): (ok, reason) for name, value, ok, reason in result["set"]}
    for name in ("internal_step", "step_size"):
        ok, reason = answers[(name, 1e-9)]
        assert not ok and f"`{name}`: too small, got 1e-09" in reason and "1000000 RK4 steps" in reason
    assert answers[("internal_step", 1e-6)] == (True, "")  # the finest step allowed: 10,000 steps a tick
    ok, reason = answers[("real_time_factor", 1000.0)]  # 1e7 steps a tick at 1e-6 s
    assert not ok and "`real_time_factor`: too fast" in reason and f"{MAX_TICK_STEPS} RK4 steps per update" in reason
    ok, reason = answers[("update_period", 1.0)]  # 1e6 steps a tick
    assert not ok and "too fast for update_period = 1 s" in reason
    success, message, wall = result["reset"]
    assert success and "internal_step = 1e-06" in message and wall < 2.0
    assert result["published_after_reset"] >= 5
    print(f"node: ~/reset answered in {wall:.3f} s; ended {run['stop']:.2f} s after SIGTERM", file=sys.__stderr__)
    assert run["exit"] == "0" and run["stop"] < 2.0, run["log"][-3000:]
    _assert_log_closed(run["mcap"])


@pytest.mark.parametrize("args", [
    # the heaviest update accepted: MAX_TICK_STEPS RK4 steps of 1 us in one tick
    ["-p", "internal_step:=1e-6", "-p", "real_time_factor:=0.02", "-p", "update_period:=1.0"],
    ["-p", "internal_step:=1e-6", "-p", "real_time_factor:=0.0"],  # as fast as it goes
], ids=["heaviest_tick", "as_fast_as_it_goes"])
def test_defect2_the_node_ends_within_2s_of_sigterm_at_its_heaviest_update(tmp_path, args):
    wait_running = (f"for i in $(seq 600); do grep -q 'stepping every' {tmp_path / 'node.log'} 2>/dev/null && break; "
                    "sleep 0.2; done; sleep 3")
    run = _node_then_sigterm(tmp_path, ["-p", "load_start:=hanging", *args], wait_running)
    assert "stepping every" in run["log"], run["log"][-3000:]
    print(f"node {' '.join(args)}: ended {run['stop']:.2f} s after SIGTERM", file=sys.__stderr__)
    assert run["exit"] == "0" and run["stop"] < 2.0, run["log"][-3000:]
    _assert_log_closed(run["mcap"])


def test_defect2_the_node_refuses_a_tick_too_heavy_at_start(tmp_path):
    run = _node_then_sigterm(tmp_path, ["-p", "internal_step:=1e-6", "-p", "real_time_factor:=1000.0"],
                             "wait $NODE; echo early_exit=$?")
    assert "early_exit=2" in run["out"], run["out"][-3000:]
    assert "`real_time_factor`: too fast for update_period = 0.01 s and internal_step = 1e-06 s" in run["log"]


def test_defect2_the_node_ends_within_2s_of_sigterm_while_it_builds_a_fine_discretization(tmp_path):
    """Setting discretization = K40W40J40 builds the simulator in the parameter callback (20-30 s of
    statics); SIGTERM during it was seen only after it, 20-30 s later. Now it ends the build."""
    client = (f"timeout 400 {sys.executable} {HERE / 'stop_client.py'} --send discretization K40W40J40; "
              "sleep 2")
    run = _node_then_sigterm(tmp_path, ["-p", "load_start:=hanging", "-p", "internal_step:=0.0"], client)
    assert run["client"] == {"sent": ["discretization", "K40W40J40"]}, run["out"][-3000:]
    print(f"node, SIGTERM while building K40W40J40: ended {run['stop']:.2f} s after it", file=sys.__stderr__)
    assert "accepted; applies at the next ~/reset" not in run["log"]  # the build was cut, not finished
    assert run["exit"] == "0" and run["stop"] < 2.0, run["log"][-3000:]
    _assert_log_closed(run["mcap"])

