"""The node ``crane_sim`` in one process, a test client in another, over loopback only.

Every process runs with ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST and a fixed
ROS_DOMAIN_ID, inside a private network namespace with only loopback up
(``unshare -n``) where this machine allows it; both are bounded in time and
killed at the end.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from ros_sandbox import namespace_prefix, ros_env, run_sandboxed

from crane_model.signals import INPUT_NAMES
from ros2_node.replay import python_type

HERE = Path(__file__).resolve().parent
DOMAIN_ID = "57"




ENV = ros_env(DOMAIN_ID)
CRANE_SIM = str(Path(sys.executable).with_name("crane-sim"))


def run_node_with_client(tmp_path: Path, *node_args: str, timeout: float = 240.0, client: str = "",
                         client_script: str = "node_client.py") -> tuple[dict, str]:
    """Start the node and the client in one private network namespace; the client's JSON and the node's log."""
    mcap = tmp_path / "node.mcap"
    node = " ".join([CRANE_SIM, "node", "--ros-args", *node_args, "-p", f"mcap_path:={mcap}"])
    script = (
        "ip link set lo up 2>/dev/null; "
        f"{node} > {tmp_path / 'node.log'} 2>&1 & NODE=$!; "
        f"timeout {int(timeout) - 20} {sys.executable} {HERE / client_script} {client}; STATUS=$?; "
        "kill -TERM $NODE; wait $NODE; echo node_exit=$?; exit $STATUS"
    )
    out = run_sandboxed(script, ENV, timeout, "the node test")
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
    assert result["clock_advanced"] >= 4.0 - 1e-9  # c1 >= c0 + 3, clock >= c1 + 1: (clock - c0) may round below 4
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
                 "/crane_sim/base_wrench", "/crane_sim/hoist_speed_cmd", "/crane_sim/markers", "/tf"):
        assert topics.get(name, 0) > 10, name
    assert topics.get("/diagnostics", 0) >= 3
    n = 0
    with AnyReader([path]) as bag:
        for connection, _, raw in bag.messages():
            bag.deserialize(raw, connection.msgtype)
            n += 1
    assert n == count


@pytest.fixture(scope="module")
def run_log(tmp_path_factory) -> Path:
    from crane_model.apps.cli import main as crane_sim

    out = tmp_path_factory.mktemp("run")
    assert crane_sim(["run", "--discretization", "K0W0J0", "--t-end", "1", "--out", str(out), "--no-progress"]) == 0
    return out / "results.mcap"


def _recorded_counts(log: Path) -> dict[str, int]:
    with open(log, "rb") as f:
        recorded: dict[str, int] = {}
        for schema, channel, _ in make_reader(f).iter_messages():
            if python_type(schema.name) is not None:  # /tf (tf2_msgs, not installed) is not republished
                recorded[channel.topic] = recorded.get(channel.topic, 0) + 1
    return recorded


def test_republish_delivers_every_recorded_message(run_log, tmp_path):
    recorded = _recorded_counts(run_log)
    script = (
        "ip link set lo up 2>/dev/null; "
        f"{sys.executable} {HERE / 'replay_listener.py'} {run_log} > {tmp_path / 'counts.txt'} & L=$!; "
        f"timeout 120 {CRANE_SIM} replay {run_log} --republish --rate 1 --wait-for-subscribers 30; STATUS=$?; "
        "wait $L; exit $STATUS"
    )
    proc = subprocess.run([*namespace_prefix(), "sh", "-c", script], capture_output=True, text=True, env=ENV,
                          timeout=200, start_new_session=True)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    assert f"subscribers: 1 on all {len(recorded)} topics" in proc.stdout  # it waited for the listener
    lines = [line for line in (tmp_path / "counts.txt").read_text().splitlines() if line.startswith("{")]
    assert lines, (tmp_path / "counts.txt").read_text()
    assert json.loads(lines[-1]) == recorded


def test_republish_starts_at_once_and_reports_the_subscribers(run_log):
    """Without a listener and without --wait-for-subscribers the republisher no longer waits 10 s
    for subscribers it never gets: it says there are none and publishes the 1 s log at once."""
    import time

    topics = len(_recorded_counts(run_log))
    script = f"ip link set lo up 2>/dev/null; timeout 60 {CRANE_SIM} replay {run_log} --republish --rate 4"
    start = time.monotonic()
    proc = subprocess.run([*namespace_prefix(), "sh", "-c", script], capture_output=True, text=True, env=ENV,
                          timeout=90, start_new_session=True)
    elapsed = time.monotonic() - start
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    assert f"subscribers: 0 on all {topics} topics" in proc.stdout
    assert "--wait-for-subscribers" in proc.stdout  # the hint how to wait for them
    assert f"on {topics} topics" in proc.stdout.splitlines()[-1]
    assert elapsed < 9.0, f"republishing a 1 s log at rate 4 took {elapsed:.1f} s"


def test_resimulate_reproduces_a_node_log(tmp_path):
    from crane_model.apps.cli import main as crane_sim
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
    from crane_model.apps.cli import main as crane_sim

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
    proc = subprocess.run([*namespace_prefix(), "sh", "-c", script], capture_output=True, text=True, env=ENV,
                          timeout=120, start_new_session=True)
    errors = [float(line.rsplit("error ", 1)[1].split()[0]) for line in (proc.stdout + proc.stderr).splitlines()
              if "[heave_compensation]" in line and "error " in line]
    assert len(errors) >= 20, proc.stdout[-2000:] + proc.stderr[-2000:]
    settled = errors[10:]  # after the 2 m lift
    assert max(abs(e) for e in settled) < 0.3


# --- parameters: integers, descriptors, refusals with the reason, use_sim_time

TRIALS = [  # [name, value (an int goes out as an INTEGER, as `ros2 param set` sends 8000), accepted?]
    ("load_mass", 9000, True),
    ("load_mass", "heavy", False),
    ("load_mass", 0.5, False),
    ("load_mass", 0, False),
    ("discretization", "K9", False),
    ("discretization", "K10W10J10", False),  # parses, but RK4 at step 0.001 is unstable for it
    ("pedestal_model", "stiff", False),
    ("spec_file", "/nonexistent/crane.toml", False),
    ("spec_file", "{bad}", False),
    ("spec_file", "{good}", True),
    ("mcap_path", "elsewhere.mcap", False),
    ("update_period", 0, False),
    ("real_time_factor", 2, True),
    ("command_timeout", 2, True),
    ("use_sim_time", True, True),
    ("no_such", 1, False),  # rclpy refused it as "undeclared parameter(s): []", not naming it
]


@pytest.fixture(scope="module")
def param_session(tmp_path_factory):
    """The node started with integer values (-p and --params-file) and use_sim_time:=true, then
    driven by param_client.py as `ros2 param get/describe/set` and ~/reset would drive it."""
    tmp = tmp_path_factory.mktemp("params")
    (tmp / "bad.toml").write_text("[hoist\nspeed = 1\n")
    (tmp / "good.toml").write_text("# the reference crane as it is\n")
    (tmp / "params.yaml").write_text("crane_sim:\n  ros__parameters:\n    hanging_rope_length: 25\n"
                                     "    command_timeout: 1\n")
    trials = [[name, value.format(bad=tmp / "bad.toml", good=tmp / "good.toml") if isinstance(value, str) else value]
              for name, value, _ in TRIALS]
    (tmp / "trials.json").write_text(json.dumps(trials))
    result, log = run_node_with_client(
        tmp, "-p", "use_sim_time:=true", "-p", "load_mass:=8000", "--params-file", str(tmp / "params.yaml"),
        "-p", "load_start:=hanging", "-p", "base_motion:=none", "-p", "hoist_drive:=kinematic",
        client_script="param_client.py", client=str(tmp / "trials.json"), timeout=150.0)
    assert "error" not in result, f"{result}\nnode log:\n{log[-3000:]}"
    return result, log


def _static_hook_force(load_mass: float) -> float:
    import crane_model as cm

    sim = cm.Simulator(cm.compile_model(cm.load_spec(), "K1W1J1"), load_mass=load_mass, load_start="hanging",
                       hanging_rope_length=25.0, base_motion="none", hoist_drive="kinematic")
    return sim.outputs()["hoist_rope_force"]


DOUBLE, STRING, BOOL = 3, 4, 1  # rcl_interfaces/ParameterType


def test_integer_start_values_are_taken_as_floats(param_session):
    """-p load_mass:=8000 and an integer in a params file used to kill the node with
    InvalidParameterTypeException; now they are accepted and kept as floats."""
    result, _ = param_session
    assert result["start"]["load_mass"] == [DOUBLE, 8000.0]
    assert result["start"]["hanging_rope_length"] == [DOUBLE, 25.0]  # from the params file
    assert result["start"]["command_timeout"] == [DOUBLE, 1.0]
    assert result["force_start"] == pytest.approx(_static_hook_force(8000.0), rel=1e-6)


def test_integer_values_set_while_running_are_taken_as_floats(param_session):
    result, _ = param_session
    accepted = {name: ok for name, _, ok, _ in result["set"] if ok}
    assert {"load_mass", "real_time_factor", "command_timeout"} <= set(accepted)
    assert result["after"]["load_mass"] == [DOUBLE, 9000.0]
    assert result["after"]["real_time_factor"] == [DOUBLE, 2.0]
    assert result["after"]["command_timeout"] == [DOUBLE, 2.0]


def test_every_parameter_has_a_descriptor(param_session):
    from crane_model.signals import PARAMETERS
    from ros2_node.node import NODE_PARAMETERS

    result, _ = param_session
    d = result["descriptors"]
    for sig in (*PARAMETERS, *NODE_PARAMETERS):
        assert d[sig.name]["description"].startswith(sig.description), sig.name
        assert d[sig.name]["additional_constraints"], sig.name
        if sig.kind == "real":
            assert d[sig.name]["type"] == DOUBLE and d[sig.name]["range"] == [[sig.minimum, sig.maximum]], sig.name
    assert d["load_mass"]["range"] == [[1.0, 1.0e6]] and "in kg" in d["load_mass"]["description"]
    assert "applies at the next ~/reset" in d["load_mass"]["description"]
    assert "at once" in d["update_period"]["description"] and "in s" in d["update_period"]["description"]
    assert d["pedestal_model"]["type"] == STRING and d["pedestal_model"]["additional_constraints"] == \
        "one of: rfem, equivalent"
    assert "KxWyJz" in d["discretization"]["additional_constraints"]
    assert d["publish_clock"]["type"] == BOOL
    assert d["mcap_path"]["read_only"] and not d["load_mass"]["read_only"]


def test_late_updates_count_over_a_recent_window():
    """/diagnostics stayed at WARN "cannot keep up (1 late updates)" for a whole run after one slow update."""
    from ros2_node.node import LateUpdates

    late = LateUpdates(window=10.0, share=0.05)
    late.add(0.0, True)  # one slow update at start
    for i in range(1, 100):
        late.add(i * 0.01, False)
    assert late.recent(1.0) == 1 and not late.behind(1.0)  # 1 of the last 100: a hiccup, not a lag
    for i in range(100, 1200):
        late.add(i * 0.01, False)
    assert not late.behind(12.0) and late.recent(12.0) == 0 and late.total == 1
    for i in range(1200, 2200):  # now one update in ten comes late
        late.add(i * 0.01, i % 10 == 0)
    assert late.behind(22.0) and late.recent(22.0) == 100 and late.updates(22.0) == 1000


def test_bad_values_are_refused_when_set_with_the_reason(param_session):
    """discretization:=K9 used to be accepted while running and to fail only at ~/reset."""
    result, _ = param_session
    reason = {}  # (name, value as in TRIALS) -> the reason it was refused
    for (name, value, accepted), (_, sent, ok, why) in zip(TRIALS, result["set"], strict=True):
        assert ok is accepted, (name, sent, why)
        if not accepted:
            reason[(name, value)] = why
    # a wrong type is refused by rclpy before any callback, in its words: the type expected and given
    assert "expected 'Type.DOUBLE' got 'Type.STRING'" in reason[("load_mass", "heavy")]
    for (name, value), why in reason.items():
        assert value == "heavy" or name in why, (name, why)  # every other reason names the parameter
    # rclpy's range check names the parameter, the value and the range
    assert all(part in reason[("load_mass", 0.5)] for part in ("0.5", "1.0", "1000000.0"))
    assert "0.0" in reason[("load_mass", 0)]
    assert "'K9'" in reason[("discretization", "K9")]
    assert "too large for RK4 stability" in reason[("discretization", "K10W10J10")]
    assert "'stiff'" in reason[("pedestal_model", "stiff")] and "rfem" in reason[("pedestal_model", "stiff")]
    assert "No such file" in reason[("spec_file", "/nonexistent/crane.toml")]
    assert "TOML syntax error" in reason[("spec_file", "{bad}")]
    assert "read-only" in reason[("mcap_path", "elsewhere.mcap")]
    assert reason[("no_such", 1)].startswith("`no_such`: not a parameter of crane_sim")
    assert "0.001" in reason[("update_period", 0)]
    # a refused value leaves the parameter as it was
    assert result["after"]["discretization"] == [STRING, "K1W1J1"]
    assert result["after"]["update_period"] == [DOUBLE, 0.01]


def test_accepted_core_changes_apply_at_reset(param_session):
    result, log = param_session
    assert result["force_before_reset"] == pytest.approx(result["force_start"], rel=1e-6)
    assert result["reset"][0] and "load_mass = 9000.0" in result["reset"][1]
    assert result["force_after_reset"] == pytest.approx(_static_hook_force(9000.0), rel=1e-6)
    assert "applies at the next ~/reset" in log


def test_use_sim_time_is_warned_about_once_and_ignored_for_stepping(param_session):
    """With use_sim_time:=true the node's timer ran on the /clock it publishes itself, so /clock
    stayed at 0; now it steps on the steady clock and says so once."""
    result, log = param_session
    # the client waited for clock >= c0 + 1.0; clock - c0 can round to 1 - 1e-16 (sec + nanosec * 1e-9)
    assert result["clock_advanced"] >= 1.0 - 1e-9
    assert log.count("use_sim_time is true") == 1  # at start; setting it again later does not repeat it


def _run_node_briefly(*ros_args: str) -> subprocess.CompletedProcess:
    script = f"ip link set lo up 2>/dev/null; timeout -s INT 60 {CRANE_SIM} node --ros-args {' '.join(ros_args)}"
    return subprocess.run([*namespace_prefix(), "sh", "-c", script], capture_output=True, text=True, env=ENV,
                          timeout=90, start_new_session=True)


def test_bad_start_values_end_the_node_with_every_reason_and_status_2():
    proc = _run_node_briefly("-p", "discretization:=K9", "-p", "load_mass:=0.5", "-p", "rope_slack:=abc",
                             "-p", "update_period:=0", "-p", "spec_file:=/nonexistent/crane.toml",
                             "-p", "pedestal_model:=stiff", "-p", "publish_clock:=1")
    err = proc.stdout + proc.stderr
    assert proc.returncode == 2, err
    assert "Traceback" not in err
    assert "7 bad parameter values" in err
    for part in ("`discretization`: not of the form KxWyJz, got 'K9'", "`load_mass`: out of range, got 0.5",
                 "`rope_slack`: not a number, got 'abc'", "`update_period`: out of range, got 0",
                 "`spec_file`: not a usable crane spec, got '/nonexistent/crane.toml'",
                 "`pedestal_model`: not allowed, got 'stiff'", "`publish_clock`: not a boolean, got 1"):
        assert part in err, part


@pytest.mark.parametrize("ros_args, reason", [
    (("-p", "load_mass"), "Couldn't parse parameter override rule"),
    # refused before rclpy starts (a FIFO there blocked the node: issue 23's flags fuzz)
    (("--params-file", "/nonexistent/params.yaml"),
     "`--params-file`: not a regular file (missing, a directory, a FIFO or a device), got '/nonexistent/params.yaml'"),
    (("-p", "discretization:=K10W10J10"), "`internal_step`: too large for RK4 stability of K10W10J10"),
    # a value for a parameter the node does not have was silently ignored
    (("-p", "no_such:=1", "-p", "lod_mass:=8000"),
     "2 bad parameter values:\n  `lod_mass`: not a parameter of crane_sim"),
    (("-p", "mcap_path:=/proc/no/such/dir/x.mcap"), "`mcap_path`: cannot be written, got '/proc/no/such/dir/x.mcap'"),
    (("-p", "load_mass:=abc"), "`load_mass`: not a number, got 'abc'"),
])
def test_a_node_that_cannot_start_says_why_with_status_2(ros_args, reason):
    proc = _run_node_briefly(*ros_args)
    err = proc.stdout + proc.stderr
    assert proc.returncode == 2 and "Traceback" not in err, err
    assert reason in err


def test_a_drive_reaching_a_limit_is_logged_once(tmp_path):
    """Hoisting at 2 m/s from 5 m below the boom head: the hook stops at the two-block clearance and
    the node's log says so once."""
    result, log = run_node_with_client(tmp_path, "-p", "load_start:=hanging", "-p", "hanging_rope_length:=5.0",
                                       "-p", "base_motion:=none", "-p", "hoist_drive:=kinematic",
                                       timeout=120.0, client="limit")
    assert 2.5 < result["rise"] < 3.05  # 5 m below the sheave, stopped 2 m short of it
    assert log.count("the hook reached the upper hoist limit") == 1
