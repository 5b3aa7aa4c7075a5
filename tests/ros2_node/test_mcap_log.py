"""MCAP logs of ``crane-sim run``: rosbag2's layout, decoded by two independent readers."""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import foxglove_layout
import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from crane_model.api.build import model_for
from crane_model.api.spec import load_spec
from crane_model.apps.cli import main
from crane_model.kernels.layout import Point
from crane_model.signals import INPUT_NAMES, OUTPUT_NAMES
from ros2_node.mcap_log import SEPARATOR, element_frames, message_definition, read_metadata

T_END, STEP = 2.0, 0.01
TYPES = {"std_msgs/msg/Float64", "rosgraph_msgs/msg/Clock", "geometry_msgs/msg/PointStamped",
         "geometry_msgs/msg/WrenchStamped", "sensor_msgs/msg/JointState", "visualization_msgs/msg/MarkerArray",
         "diagnostic_msgs/msg/DiagnosticArray", "tf2_msgs/msg/TFMessage",
         "nav_msgs/msg/Odometry", "std_msgs/msg/Bool"}


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("run")
    assert main(["run", "--discretization", "K1W1J1", "--t-end", str(T_END),
                 "--out", str(out), "--no-progress", "--no-plots",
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
    assert per_topic["/diagnostics"] == 2 and per_topic["/tf"] == rows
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


def _transform(tf) -> np.ndarray:
    """The 4x4 homogeneous transform of a geometry_msgs/Transform (parent <- child)."""
    q, p = tf.rotation, tf.translation
    x, y, z, w = q.x, q.y, q.z, q.w
    rot = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                    [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                    [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
    out = np.eye(4)
    out[:3, :3], out[:3, 3] = rot, [p.x, p.y, p.z]
    return out


def _in(frames: dict, frame: str, root: str) -> np.ndarray:
    """The pose of ``frame`` in ``root``, composed along the tree of one /tf message."""
    pose = np.eye(4)
    while frame != root:
        parent, tf = frames[frame]
        pose, frame = tf @ pose, parent
    return pose


def test_tf_frames_give_the_cores_geometry(run_dir):
    """/tf, decoded by mcap-ros2, composed from `world` down the element chain, puts the boom head where
    the outputs kernel does (boom_head_*, another code path) and the load at load_*; the boom's root
    frame in `crane_base` is Rot(z, slew) Rot(-y, psi) of the joint coordinates, up to the pedestal's
    deflection."""
    csv = np.genfromtxt(run_dir / "results.csv", delimiter=",", names=True)
    _, _, messages = _read(run_dir / "results.mcap")
    tfs = [m for topic, _, _, m in messages if topic == "/tf"]
    joints = [m for topic, _, _, m in messages if topic == "/crane_sim/joint_states"]
    model = model_for(load_spec(), "K1W1J1", "rfem")
    names = element_frames(model)
    assert names == ["pedestal_0", "pedestal_1", "king_frame", "frame_0", "frame_1", "boom_0", "boom_1"]
    head_body, head_local = int(model.kernel.point_body[Point.HEAD]), model.kernel.point_local[Point.HEAD]
    for row in (0, len(tfs) // 2, len(tfs) - 1):
        frames = {t.child_frame_id: (t.header.frame_id, _transform(t.transform)) for t in tfs[row].transforms}
        assert set(frames) == {"crane_base", *names, "load", "deck"}
        head = _in(frames, names[head_body], "world") @ [*head_local, 1.0]
        # CSV values have 10 significant digits: 1e-8 of ~50 m
        np.testing.assert_allclose(head[:3], [csv[f"boom_head_{a}"][row] for a in "xyz"], rtol=0, atol=1e-6)
        load = _in(frames, "load", "world")[:3, 3]
        np.testing.assert_allclose(load, [csv[f"load_{a}"][row] for a in "xyz"], rtol=0, atol=1e-6)
        q = dict(zip(joints[row].name, joints[row].position, strict=True))
        slew, psi = q["slew"], q["psi"]
        expected = [np.cos(slew) * np.cos(psi), np.sin(slew) * np.cos(psi), np.sin(psi)]
        axis = _in(frames, "boom_0", "crane_base")[:3, 0]
        # the pedestal's sdes turn its top by at most the sum of their angles (small rotations compose)
        bound = sum(abs(v) for k, v in q.items() if k.startswith("pedestal_")) + 1e-12
        assert np.arccos(min(1.0, float(np.dot(axis, expected)))) <= bound
        assert frames["boom_0"][0] == "king_frame" and frames["crane_base"][0] == "world"


def test_foxglove_layout_names_only_what_the_run_log_has(run_dir):
    """docs/foxglove/crane.json: every panel is placed, every topic it names is in a `crane-sim run` log,
    and every message path resolves there to one number (a typo shows as an empty plot in Foxglove)."""
    layout = foxglove_layout.load("crane.json")
    assert {panel.split("!")[0] for panel in layout["configById"]} >= {"3D", "Plot", "StateTransitions"}
    _, _, messages = _read(run_dir / "results.mcap")
    last = {topic: m for topic, _, _, m in messages}
    topics, paths, frames = foxglove_layout.named(layout)
    assert topics <= set(last) and frames <= {t.child_frame_id for t in last["/tf"].transforms} | {"world"}
    for panel, path in paths:
        topic, rest = foxglove_layout.split(path)
        assert topic in last, f"{panel}: topic {topic} is not in the log"
        values = foxglove_layout.resolve(last[topic], rest)
        assert len(values) == 1 and isinstance(values[0], float), f"{panel}: {path} gives {values}"
    assert len(topics) + len(paths) >= 7


def test_quaternions_give_back_their_rotations_in_every_branch():
    """Shepperd's four branches (w, x, y or z largest): random rotations and the half turns about each
    axis, where a trace-only formula divides by zero; the matrix rebuilt from the quaternion (the same
    formula as the /tf test's) matches to rounding."""
    from types import SimpleNamespace

    from ros2_node.frames import quaternion

    rng = np.random.default_rng(16)
    rotations = [np.diag(d) for d in ((1.0, -1.0, -1.0), (-1.0, 1.0, -1.0), (-1.0, -1.0, 1.0), (1.0, 1.0, 1.0))]
    for _ in range(200):
        q, r = np.linalg.qr(rng.normal(size=(3, 3)))
        rotations.append(q * np.sign(np.linalg.det(q)))
    for rot in rotations:
        quat = quaternion(rot)
        assert quat["w"] >= 0.0
        tf = SimpleNamespace(rotation=SimpleNamespace(**quat), translation=SimpleNamespace(x=0.0, y=0.0, z=0.0))
        np.testing.assert_allclose(_transform(tf)[:3, :3], rot, atol=1e-12)
