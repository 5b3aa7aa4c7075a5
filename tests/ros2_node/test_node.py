"""The node ``crane_sim`` in one process, a test client in another, over loopback only.

Every process runs with ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST and a fixed
ROS_DOMAIN_ID, inside a private network namespace with only loopback up
(``unshare -n``) where this machine allows it; both are bounded in time and
killed at the end.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from crane_model.signals import INPUT_NAMES

HERE = Path(__file__).resolve().parent
DOMAIN_ID = "57"


def _namespace_prefix() -> list[str]:
    if shutil.which("unshare") and shutil.which("ip"):
        probe = subprocess.run(["unshare", "-n", "true"], capture_output=True, timeout=10)
        if probe.returncode == 0:
            return ["unshare", "-n"]
    return []


def run_node_with_client(tmp_path: Path, *node_args: str, timeout: float = 240.0, client: str = "") -> tuple[dict, str]:
    """Start the node and the client in one private network namespace; the client's JSON and the node's log."""
    crane_sim = str(Path(sys.executable).with_name("crane-sim"))
    mcap = tmp_path / "node.mcap"
    node = " ".join([crane_sim, "node", "--ros-args", *node_args, "-p", f"mcap_path:={mcap}"])
    script = (
        "ip link set lo up 2>/dev/null; "
        f"{node} > {tmp_path / 'node.log'} 2>&1 & NODE=$!; "
        f"timeout {int(timeout) - 20} {sys.executable} {HERE / 'node_client.py'} {client}; STATUS=$?; "
        "kill -TERM $NODE; wait $NODE; echo node_exit=$?; exit $STATUS"
    )
    env = {**os.environ, "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", "ROS_DOMAIN_ID": DOMAIN_ID}
    proc = subprocess.Popen([*_namespace_prefix(), "sh", "-c", script], stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, env=env, start_new_session=True)
    try:
        out, _ = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, 9)
        out, _ = proc.communicate()
        pytest.fail(f"the node test did not finish in {timeout} s: {out[-2000:]}")
    log = (tmp_path / "node.log").read_text() if (tmp_path / "node.log").exists() else ""
    lines = [line for line in out.splitlines() if line.startswith("{")]
    assert lines, f"no result from the client:\n{out[-3000:]}\nnode log:\n{log[-3000:]}"
    assert "node_exit=0" in out, f"the node did not exit cleanly on SIGTERM:\n{log[-3000:]}"
    return json.loads(lines[-1]), log


@pytest.fixture(scope="module")
def session(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("node")
    result, log = run_node_with_client(tmp, "-p", "load_start:=hanging", "-p", "base_motion:=none",
                                       "-p", "hoist_drive:=kinematic", "-p", "command_timeout:=0.5")
    assert "error" not in result, result
    return result, log, tmp / "node.mcap"


def test_hoisting_for_three_seconds_raises_the_load_one_and_a_half_metres(session):
    result, _, _ = session
    assert result["rise"] == pytest.approx(1.5, rel=0.03)
    assert result["clock_advanced"] >= 4.0
    assert result["stamp_lag"] <= 0.011  # header stamps are simulation time (within one update)


def test_command_watchdog_stops_the_hoist(session):
    result, _, _ = session
    assert result["speed_before"] > 1.0  # the drum was turning (0.5 m/s x reeving / radius)
    # the demand drops to 0 within command_timeout (0.5 s) + one update period (0.01 s); then the
    # drive decelerates from 0.5 m/s at the spec's 1.4 m/s^2; the client sees the node's outputs
    # through DDS and its own 20 ms spins, hence 0.05 s of observation slack
    ramp = 0.5 / 1.4
    assert 0.5 <= result["moving_until"] <= 0.5 + 0.01 + ramp + 0.05


def test_bad_commands_are_dropped_counted_and_survived(session):
    result, log, _ = session
    assert result["dropped"] == 6 and result["alive_after_bad"]
    assert "dropped a command" in log


def test_pause_and_reset_services(session):
    result, _, _ = session
    assert result["pause_ok"] and result["paused_advance"] == 0.0
    assert result["reset_ok"]
    assert result["z_after_reset"] == pytest.approx(result["z0"], abs=1e-9)
    assert abs(result["z_before_reset"] - result["z0"]) > 1.0


def test_node_log_decodes_completely_with_both_readers(session):
    from rosbags.highlevel import AnyReader

    _, _, path = session
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        topics = {}
        for _, channel, _, _ in reader.iter_decoded_messages():
            topics[channel.topic] = topics.get(channel.topic, 0) + 1
        count = reader.get_summary().statistics.message_count
    assert sum(topics.values()) == count
    for name in ("/clock", "/crane_sim/load_z", "/crane_sim/joint_states", "/crane_sim/load_position",
                 "/crane_sim/hoist_speed_cmd", "/crane_sim/markers"):
        assert topics.get(name, 0) > 10, name
    assert topics.get("/diagnostics", 0) >= 3
    n = 0
    with AnyReader([path]) as bag:
        for connection, _, raw in bag.messages():
            bag.deserialize(raw, connection.msgtype)
            n += 1
    assert n == count


def test_republish_delivers_every_recorded_message(tmp_path):
    from crane_model.cli import main as crane_sim

    assert crane_sim(["run", "--discretization", "K0W0J0", "--t-end", "1", "--out", str(tmp_path),
                      "--no-progress"]) == 0
    log = tmp_path / "results.mcap"
    with open(log, "rb") as f:
        recorded = {}
        for _, channel, _ in make_reader(f).iter_messages():
            recorded[channel.topic] = recorded.get(channel.topic, 0) + 1
    crane = str(Path(sys.executable).with_name("crane-sim"))
    script = (
        "ip link set lo up 2>/dev/null; "
        f"{sys.executable} {HERE / 'replay_listener.py'} {log} > {tmp_path / 'counts.txt'} & L=$!; "
        f"timeout 120 {crane} replay {log} --republish --rate 1; STATUS=$?; wait $L; exit $STATUS"
    )
    env = {**os.environ, "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", "ROS_DOMAIN_ID": DOMAIN_ID}
    proc = subprocess.run([*_namespace_prefix(), "sh", "-c", script], capture_output=True, text=True, env=env,
                          timeout=200, start_new_session=True)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    lines = [line for line in (tmp_path / "counts.txt").read_text().splitlines() if line.startswith("{")]
    assert lines, (tmp_path / "counts.txt").read_text()
    assert json.loads(lines[-1]) == recorded


def test_resimulate_reproduces_a_node_log(tmp_path):
    from crane_model.cli import main as crane_sim
    from ros2_node.replay import resimulate

    result, _ = run_node_with_client(tmp_path, "-p", "load_start:=hanging", "-p", "base_motion:=paper_eq38",
                                     "-p", "hoist_drive:=kinematic", client="short")
    assert "error" not in result, result
    deviations, ok = resimulate(tmp_path / "node.mcap")
    assert ok, deviations
    # the node's time is a running sum of update steps, the re-run's a grid: round-off apart only
    assert deviations["load_z"] < 1e-6 and deviations["hoist_drum_angle"] < 1e-6
    assert crane_sim(["replay", str(tmp_path / "node.mcap"), "--resimulate"]) == 0


def test_resimulate_refuses_a_log_with_resets(session):
    from ros2_node.replay import resimulate

    _, _, path = session
    with pytest.raises(ValueError, match="reset 1 time"):
        resimulate(path)


def test_a_run_log_has_the_node_logs_topics_and_schemas(session, tmp_path):
    from crane_model.cli import main as crane_sim

    _, _, node_log = session
    assert crane_sim(["run", "--discretization", "K1W1J1", "--t-end", "0.5", "--out", str(tmp_path),
                      "--no-progress"]) == 0

    def schemas(path):
        with open(path, "rb") as f:
            summary = make_reader(f).get_summary()
        return {c.topic: (summary.schemas[c.schema_id].name, summary.schemas[c.schema_id].data)
                for c in summary.channels.values()}

    node, run = schemas(node_log), schemas(tmp_path / "results.mcap")
    commands = {f"/crane_sim/{name}" for name in INPUT_NAMES}
    assert set(node) - commands == set(run) - commands  # the same published topics
    for name, schema in node.items():
        assert run[name] == schema, name  # the same schema name and text


def test_example_heave_compensation_holds_the_load(tmp_path):
    """examples/ros2/heave_compensation.py against the heave of eq. (38): after the lift, the
    load stays within 0.3 m of its target (the uncompensated load heaves by 1.5 m)."""
    crane = str(Path(sys.executable).with_name("crane-sim"))
    example = HERE.parents[1] / "examples" / "ros2" / "heave_compensation.py"
    script = (
        "ip link set lo up 2>/dev/null; "
        f"{crane} node --ros-args -p load_start:=hanging -p hoist_drive:=kinematic -p base_motion:=paper_eq38 "
        f"> {tmp_path / 'node.log'} 2>&1 & NODE=$!; "
        f"timeout -s INT 28 {sys.executable} {example} --lift 2; "
        "kill -TERM $NODE; wait $NODE; exit 0"
    )
    env = {**os.environ, "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", "ROS_DOMAIN_ID": DOMAIN_ID}
    proc = subprocess.run([*_namespace_prefix(), "sh", "-c", script], capture_output=True, text=True, env=env,
                          timeout=120, start_new_session=True)
    errors = [float(line.rsplit("error ", 1)[1].split()[0]) for line in (proc.stdout + proc.stderr).splitlines()
              if "[heave_compensation]" in line and "error " in line]
    assert len(errors) >= 20, proc.stdout[-2000:] + proc.stderr[-2000:]
    settled = errors[10:]  # after the 2 m lift
    assert max(abs(e) for e in settled) < 0.3
