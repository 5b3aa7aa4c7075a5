"""MCAP logs of ``crane-sim run``: rosbag2's layout, decoded by two independent readers."""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from crane_model.cli import main
from crane_model.signals import INPUT_NAMES, OUTPUT_NAMES
from ros2_node.mcap_log import SEPARATOR, message_definition, read_metadata

T_END, STEP = 2.0, 0.01
TYPES = {"std_msgs/msg/Float64", "rosgraph_msgs/msg/Clock", "geometry_msgs/msg/PointStamped",
         "geometry_msgs/msg/WrenchStamped", "sensor_msgs/msg/JointState", "visualization_msgs/msg/MarkerArray",
         "diagnostic_msgs/msg/DiagnosticArray", "nav_msgs/msg/Odometry", "std_msgs/msg/Bool"}


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("run")
    assert main(["run", "--discretization", "K1W1J1", "--t-end", str(T_END), "--out", str(out), "--no-progress",
                 "--set", "rope_slack=0.1"]) == 0
    return out


def _read(path: Path):
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        header = reader.get_header()
        summary = reader.get_summary()
        messages = [(channel.topic, message.log_time, message.publish_time, decoded)
                    for _, channel, message, decoded in reader.iter_decoded_messages()]
    return header, summary, messages


def test_run_log_has_the_rosbag2_layout(run_dir):
    header, summary, messages = _read(run_dir / "results.mcap")
    assert header.profile == "ros2"
    assert {s.encoding for s in summary.schemas.values()} == {"ros2msg"}
    assert {c.message_encoding for c in summary.channels.values()} == {"cdr"}
    assert {s.name for s in summary.schemas.values()} == TYPES
    assert all("offered_qos_profiles" in c.metadata for c in summary.channels.values())
    assert summary.statistics.message_count == len(messages)
    assert summary.chunk_indexes and {c.compression for c in summary.chunk_indexes} == {"zstd"}
    assert all(c.message_index_offsets for c in summary.chunk_indexes)
    rows = round(T_END / STEP) + 1
    per_topic = Counter(topic for topic, *_ in messages)
    assert per_topic["/clock"] == rows and per_topic["/crane_sim/load_position"] == rows
    assert per_topic["/crane_sim/base_wrench"] == rows
    assert per_topic["/crane_sim/joint_states"] == rows and per_topic["/crane_sim/markers"] == (rows + 9) // 10
    assert per_topic["/diagnostics"] == 2
    for name in OUTPUT_NAMES:
        assert per_topic[f"/crane_sim/{name}"] == rows
    for name in INPUT_NAMES:
        assert per_topic[f"/crane_sim/{name}"] >= 1  # every command, as it applied
    assert all(log == pub for _, log, pub, _ in messages)  # log_time = publish_time = simulation time


def test_run_log_values_equal_the_csv(run_dir):
    csv = np.genfromtxt(run_dir / "results.csv", delimiter=",", names=True)
    _, _, messages = _read(run_dir / "results.mcap")
    eta = [(log, m.data) for topic, log, _, m in messages if topic == "/crane_sim/dynamic_coefficient"]
    times = np.array([log for log, _ in eta]) * 1e-9
    np.testing.assert_allclose(times, csv["time"], atol=1e-9)
    np.testing.assert_allclose([v for _, v in eta], csv["dynamic_coefficient"], rtol=1e-9, atol=1e-12)
    clock = [m.clock for topic, _, _, m in messages if topic == "/clock"]
    assert [c.sec + c.nanosec * 1e-9 for c in clock] == pytest.approx(list(csv["time"]), abs=1e-9)
    hoist = [(log, m.data) for topic, log, _, m in messages if topic == "/crane_sim/hoist_speed_cmd"]
    assert hoist[-1] == (0, 0.7)  # the scenario's command, at t = 0
    point = [m for topic, _, _, m in messages if topic == "/crane_sim/load_position"][-1]
    assert point.header.frame_id == "world"
    assert point.point.z == pytest.approx(csv["load_z"][-1], rel=1e-9)
    wrench = [m for topic, _, _, m in messages if topic == "/crane_sim/base_wrench"][-1]
    assert wrench.header.frame_id == "crane_base"  # the base's own axes {A}: the *_local outputs
    for a in "xyz":
        assert getattr(wrench.wrench.force, a) == pytest.approx(csv[f"base_force_local_{a}"][-1], rel=1e-9)
        assert getattr(wrench.wrench.torque, a) == pytest.approx(csv[f"base_torque_local_{a}"][-1], rel=1e-9)


def test_run_log_decodes_with_rosbags(run_dir):
    from rosbags.highlevel import AnyReader

    _, _, messages = _read(run_dir / "results.mcap")
    count = 0
    with AnyReader([run_dir / "results.mcap"]) as reader:
        for connection, _timestamp, raw in reader.messages():
            reader.deserialize(raw, connection.msgtype)
            count += 1
        assert {c.msgtype for c in reader.connections} == TYPES
    assert count == len(messages)


def test_run_log_metadata_lets_the_run_be_repeated(run_dir):
    meta = read_metadata(run_dir / "results.mcap")
    assert meta["scenario"] == "paper_section3" and meta["parameters"]["discretization"] == "K1W1J1"
    assert meta["parameters"]["rope_slack"] == 0.1 and meta["parameters"]["hoist_drive"] == "torque"
    assert meta["t_end"] == pytest.approx(T_END) and meta["spec"]["hoist"] and len(meta["spec_digest"]) == 64
    assert meta["commands"][0][0] == 0.0 and meta["commands"][1] == [0.0, {"hoist_speed_cmd": 0.7}]


def test_message_definitions_carry_every_dependency_once():
    text = message_definition("geometry_msgs/msg/PointStamped")
    assert text.startswith("# This represents a Point")
    assert f"{SEPARATOR}\nMSG: std_msgs/Header\n" in text
    assert f"{SEPARATOR}\nMSG: geometry_msgs/Point\n" in text
    assert text.count("MSG: builtin_interfaces/Time") == 1
    joint = message_definition("sensor_msgs/msg/JointState")
    assert joint.count("MSG: std_msgs/Header") == 1 and "float64[] effort" in joint
    with pytest.raises(FileNotFoundError, match="ros-jazzy-no-such-msgs"):
        message_definition("no_such_msgs/msg/Thing")
