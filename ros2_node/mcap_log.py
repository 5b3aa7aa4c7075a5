"""MCAP logs in rosbag2's layout, written without rclpy (``crane-sim run`` and the node share it).

Layout (docs/interfaces.md): profile ``ros2``, message encoding ``cdr``,
schema encoding ``ros2msg``, schema name ``pkg/msg/Type``, schema text with
every dependency in rosbag2's form (a line of 80 ``=``, then ``MSG:
pkg/Type``), ``log_time`` = ``publish_time`` = simulation time in ns,
channel metadata ``offered_qos_profiles``, chunk and message indexes and
statistics, zstd chunks.  The message definitions are read from the
installed ROS 2 message packages (``share/<pkg>/msg/<Type>.msg``).

Metadata: the record ``crane_sim`` is the run record (``crane_model.api.run_record``: spec and digest,
flat parameters, version, time grid, ``commands``) and says ``complete: false``; the node adds
its commands in ``crane_sim_applied`` records (``commands``, one segment per flush), and the last
record of a writer that ended in order says ``complete: true``.  :func:`log_record` reads it back,
logs written before the run record included (``applied_schedule`` / ``schedule``, top-level
``discretization`` and ``pedestal_model``).
"""

from __future__ import annotations

import json
import os
import re
import sys
from collections.abc import Iterable
from functools import cache
from pathlib import Path
from typing import Any

from mcap.well_known import MessageEncoding, SchemaEncoding
from mcap.writer import CompressionType, IndexType
from mcap.writer import Writer as McapWriter

from crane_model.api.run_record import RunRecord, read_record, record_fields
from crane_model.errors import InputError
from crane_model.signals import OUTPUT_NAMES

from .cdr import encoder as cdr_encoder
from .frames import (
    BASE_FRAME,
    DECK_FRAME,
    DECK_SIZE,
    LOAD_FRAME,
    ROPE_POINTS,
    VESSEL_SIZE,
    WORLD_FRAME,
    element_ends,
    element_frames,
    element_lines,
    frame_tree,
    quaternion,
)
from .log_reader import LogError, read_log
from .std_messages import JOINT_STATE, WRENCH, WRENCH_OUTPUTS, base_wrench, joints_only, out_messages, stamp

NODE = "crane_sim"
LEVEL_OK, LEVEL_WARN, LEVEL_ERROR = 0, 1, 2  # diagnostic_msgs/DiagnosticStatus levels
PRIMITIVES = {
    "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16", "int32", "uint32",
    "int64", "uint64", "string", "wstring",
}
SEPARATOR = "=" * 80
METADATA_NAME = "crane_sim"
APPLIED_NAME = "crane_sim_applied"  # the node: the commands it applied, when, and its resets
END_NAME = "crane_sim_end"  # crane-sim run: written last, says whether the run reached its t_end
# Metadata records cannot be rewritten: the first one says `complete: false`, and only a log closed
# in order ends with a record saying `complete: true` (crane-sim run: at its planned end; the node:
# when it is stopped), so a killed process leaves a log that says it is incomplete.
# rosbag2's offered_qos_profiles for a reliable, volatile keep-last(10) publisher (and /clock's best effort)
QOS_RELIABLE = (
    "- history: 1\n  depth: 10\n  reliability: 1\n  durability: 2\n  deadline:\n    sec: 9223372036\n"
    "    nsec: 854775807\n  lifespan:\n    sec: 9223372036\n    nsec: 854775807\n  liveliness: 1\n"
    "  liveliness_lease_duration:\n    sec: 9223372036\n    nsec: 854775807\n"
    "  avoid_ros_namespace_conventions: false\n"
)
QOS_BEST_EFFORT = QOS_RELIABLE.replace("reliability: 1", "reliability: 2")


# Standard message definitions the ROS 2 wheels of PyPI lack (tf2_msgs), shipped with the package in
# the installed layout (share/<pkg>/msg/<Type>.msg): searched after the installed packages, so a ROS
# installation's own copy wins.
BUNDLED_SHARE = Path(__file__).with_name("share")


def _share_dirs() -> list[Path]:
    dirs = [Path(p) / "share" for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    return [*dirs, Path(sys.prefix) / "share", BUNDLED_SHARE]


@cache
def _msg_text(type_name: str) -> str:
    """The .msg text of ``pkg/Type`` (or ``pkg/msg/Type``) from the installed packages."""
    pkg, _, name = type_name.replace("/msg/", "/").partition("/")
    for share in _share_dirs():
        path = share / pkg / "msg" / f"{name}.msg"
        if path.is_file():
            return path.read_text(encoding="utf-8")
    raise FileNotFoundError(
        f"message definition {pkg}/msg/{name}.msg not found under {', '.join(str(d) for d in _share_dirs())}; "
        f"install ros-jazzy-{pkg.replace('_', '-')}"
    )


def _field_types(pkg: str, text: str) -> list[str]:
    """The complex (non-primitive) field types of a .msg text, as ``pkg/Type``."""
    found = []
    for raw in text.splitlines():
        line = raw.split("#", 1)[0].strip()
        match = re.match(r"(\S+)\s+(.*)$", line)
        if not match:
            continue
        field_type, rest = match.groups()
        if re.match(r"[A-Z][A-Z0-9_]*\s*=", rest):
            continue  # a constant
        base = re.sub(r"<=\d+$", "", re.sub(r"\[[^\]]*\]$", "", field_type))
        if base in PRIMITIVES:
            continue
        if "/" not in base:
            base = "std_msgs/Header" if base == "Header" else f"{pkg}/{base}"
        found.append(base.replace("/msg/", "/"))
    return found


@cache
def message_definition(type_name: str) -> str:
    """rosbag2's full definition of ``pkg/msg/Type``: its text, then every dependency once."""
    root = type_name.replace("/msg/", "/")
    parts = [_msg_text(root).rstrip("\n")]
    seen = {root}
    queue = _field_types(root.split("/")[0], _msg_text(root))
    while queue:
        dep = queue.pop(0)
        if dep in seen:
            continue
        seen.add(dep)
        text = _msg_text(dep)
        parts.append(f"{SEPARATOR}\nMSG: {dep}\n{text.rstrip(chr(10))}")
        queue.extend(_field_types(dep.split("/")[0], text))
    return "\n".join(parts) + "\n"


def topic(name: str) -> str:
    """The node's private topic ``~/<name>`` for the default node name and namespace."""
    return f"/{NODE}/{name}"


@cache
def _encoder(type_name: str):
    # a generated encoder per type (ros2_node.cdr): mcap_ros2's bytes, an order of magnitude faster
    return cdr_encoder(type_name, message_definition(type_name))


def encode(type_name: str, message: dict[str, Any]) -> bytes:
    """CDR bytes of ``message`` (a dict of the fields of ``pkg/msg/Type``; missing fields default):
    mcap_ros2's bytes (``ros2_node.cdr``)."""
    return _encoder(type_name)(message)


FLOAT64 = "std_msgs/msg/Float64"


CHUNK_SIZE = 1024 * 1024  # bytes of a chunk before compression


def mcap_writer(file, chunk_size: int = CHUNK_SIZE) -> McapWriter:
    """mcap's writer with the settings of every log the project writes (rosbag2's): zstd chunks, chunk
    and message indexes, statistics and summary offsets, so indexed readers read it."""
    return McapWriter(file, chunk_size=chunk_size, compression=CompressionType.ZSTD, use_chunking=True,
                      use_statistics=True, use_summary_offsets=True, index_types=IndexType.ALL)


class McapLog:
    """One MCAP file: register schemas and channels on first use, write messages as dicts.

    ``metadata`` is the first metadata record (``crane_sim``): a :class:`RunRecord`, written through
    ``record_fields`` with ``complete: false``, or (older writers) a dict of values.

    ``flush()`` ends the chunk in progress and hands it to the operating system, so a process
    killed later loses only what it wrote after its last flush (mcap's streaming reader, and
    ``crane-sim replay``, read such a file up to there)."""

    def __init__(self, path: str | os.PathLike, metadata: RunRecord | dict[str, Any] | None = None,
                 chunk_size: int = CHUNK_SIZE):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._file = open(self.path, "wb")  # noqa: SIM115 - closed in close()
        self._writer = mcap_writer(self._file, chunk_size)
        self._writer.start(profile="ros2", library="offshore-crane-sim")
        self._schemas: dict[str, int] = {}
        self._channels: dict[str, int] = {}
        self._float_channels: dict[str, int] = {}  # output name -> channel of ~/<name> (write_float64)
        self._float64 = _encoder(FLOAT64)
        self._closed = False
        self.count = 0
        if isinstance(metadata, RunRecord):  # the run record, the first record of every log
            self.add_fields(METADATA_NAME, {**record_fields(metadata), "complete": "false"})
        elif metadata:
            self.add_metadata(METADATA_NAME, metadata)

    def _channel(self, name: str, type_name: str, qos: str) -> int:
        channel = self._channels.get(name)
        if channel is not None:
            return channel
        if type_name not in self._schemas:
            text = message_definition(type_name)
            self._schemas[type_name] = self._writer.register_schema(type_name, SchemaEncoding.ROS2, text.encode())
        channel = self._writer.register_channel(name, MessageEncoding.CDR, self._schemas[type_name],
                                                metadata={"offered_qos_profiles": qos})
        self._channels[name] = channel
        return channel

    def write(self, name: str, type_name: str, message: dict[str, Any], t: float, *, best_effort: bool = False):
        """Write ``message`` (a dict of the message's fields) on topic ``name`` at simulation time t."""
        channel = self._channel(name, type_name, QOS_BEST_EFFORT if best_effort else QOS_RELIABLE)
        ns = int(round(t * 1e9))
        self._writer.add_message(channel, log_time=ns, publish_time=ns,
                                 data=encode(type_name, message), sequence=self.count)
        self.count += 1

    def write_serialized(self, name: str, type_name: str, data: bytes, t: float) -> None:
        """Write a message already serialized to CDR (e.g. by rclpy) on topic ``name`` at time t."""
        channel = self._channel(name, type_name, QOS_RELIABLE)
        ns = int(round(t * 1e9))
        self._writer.add_message(channel, log_time=ns, publish_time=ns, data=data, sequence=self.count)
        self.count += 1

    def write_float64(self, names: Iterable[tuple[str, float]], t: float) -> None:
        """Every ``(name, value)`` as ``std_msgs/Float64`` on ``~/<name>`` at time t: the bulk of a
        log (every output at every row), so the channel is looked up once per name and the message
        encoded by the generated encoder directly (the bytes :meth:`write` would write)."""
        ns = int(round(t * 1e9))
        channels, add, encode_float64 = self._float_channels, self._writer.add_message, self._float64
        count = self.count
        try:
            for name, value in names:
                channel = channels.get(name)
                if channel is None:
                    channel = channels[name] = self._channel(topic(name), FLOAT64, QOS_RELIABLE)
                add(channel, log_time=ns, publish_time=ns, data=encode_float64({"data": float(value)}),
                    sequence=count)
                count += 1
        finally:  # the messages written before a bad value stay counted
            self.count = count

    def write_clock(self, t: float) -> None:
        self.write("/clock", "rosgraph_msgs/msg/Clock", {"clock": stamp(t)}, t, best_effort=True)

    def write_load_position(self, t: float, x: float, y: float, z: float) -> None:
        self.write(topic("load_position"), "geometry_msgs/msg/PointStamped",
                   {"header": {"stamp": stamp(t), "frame_id": "world"}, "point": {"x": x, "y": y, "z": z}}, t)

    def add_metadata(self, name: str, data: dict[str, Any]) -> None:
        """A metadata record (values stored as JSON), e.g. what a run applied, written at its end."""
        self._writer.add_metadata(name, {k: json.dumps(v) for k, v in data.items()})

    def add_fields(self, name: str, fields: dict[str, str]) -> None:
        """A metadata record of values already JSON text (``record_fields``)."""
        self._writer.add_metadata(name, dict(fields))

    def flush(self) -> None:
        """Write the chunk in progress to the file now (one chunk per call)."""
        if not self._closed:
            self._writer.flush()

    def close(self) -> None:
        if not self._closed:
            self._closed = True
            self._writer.finish()
            self._file.close()

    def __enter__(self) -> McapLog:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def decode_metadata(records: Iterable[tuple[str, dict[str, str]]], where: str = "the log") -> dict[str, Any]:
    """The run's record and end from the log's metadata records, decoded, in the order written: a
    later record's key replaces an earlier one's, and the segments of ``commands`` (the node writes
    one per flush; older logs ``applied_schedule``) are joined.  A value that is not JSON raises
    LogError naming the key."""
    found: dict[str, Any] = {}
    joined: dict[str, list[Any]] = {}
    for name, data in records:
        if name not in (METADATA_NAME, APPLIED_NAME, END_NAME):
            continue
        for key, text in data.items():
            try:
                value = json.loads(text)
            except ValueError:
                raise LogError(f"{where}: metadata `{name}.{key}` is not JSON, got {text[:60]!r}") from None
            if key in ("commands", "applied_schedule"):
                if not isinstance(value, list):
                    raise LogError(f"{where}: metadata `{name}.{key}` is not a list, got {text[:60]!r}")
                joined.setdefault(key, []).extend(value)
            else:
                found[key] = value
    found.update(joined)
    return found


def log_record(meta: dict[str, Any], where: str = "the log") -> RunRecord:
    """The run record of a log's decoded metadata (:func:`decode_metadata`), checked key by key
    (``read_record``); LogError names every problem. A log without the record's ``version`` was written
    before the run record existed, with its commands under other names: it is refused, not replayed
    without them."""
    problems = []
    if "version" not in meta:
        problems.append(f"{where}: metadata lacks `version`: a log written before the run record (every "
                        f"log of offshore-crane-sim 0.1.0 has one); its commands cannot be read")
    try:  # read_record reads JSON text, as the log stores it (a decoded string is no JSON text)
        record = read_record({key: json.dumps(value) for key, value in meta.items()}, f"{where}: metadata")
    except InputError as err:
        problems.append(str(err))
    if problems:
        raise LogError("; ".join(problems))
    return record


def read_metadata(path: str | os.PathLike) -> dict[str, Any]:
    """The run's record and end as stored in the log's metadata (as far as the log is intact)."""
    return decode_metadata(read_log(path, keep=lambda _: False).metadata, str(path))


def read_run_record(path: str | os.PathLike) -> RunRecord:
    """The run record of a log (see :func:`log_record`)."""
    return log_record(read_metadata(path), str(path))


def _point(p) -> dict[str, float]:
    return {"x": float(p[0]), "y": float(p[1]), "z": float(p[2])}


def marker_array(geo: dict[str, Any], t: float) -> dict[str, Any]:
    """``visualization_msgs/MarkerArray`` (as a dict) of the crane's geometry (``Simulator.geometry``)."""
    header = {"stamp": stamp(t), "frame_id": "world"}
    elements, parents = geo["elements"], geo["element_parent"]
    lines = []
    for b, p in enumerate(parents):
        if p >= 0:
            lines += [_point(elements[p]), _point(elements[b])]
    lines += [_point(elements[-1]), _point(geo["head"])]
    structure = {"header": header, "ns": "structure", "id": 0, "type": 5, "action": 0, "points": lines,
                 "pose": {"orientation": {"w": 1.0}}, "scale": {"x": 0.4},
                 "color": {"r": 0.9, "g": 0.6, "b": 0.1, "a": 1.0}}
    ropes = {"header": header, "ns": "ropes", "id": 1, "type": 4, "action": 0,
             "points": [_point(geo[k]) for k in ("drum", "apex", "head", "hook")],
             "pose": {"orientation": {"w": 1.0}}, "scale": {"x": 0.08},
             "color": {"r": 0.2, "g": 0.2, "b": 0.2, "a": 1.0}}
    load = {"header": header, "ns": "load", "id": 2, "type": 1, "action": 0,
            "pose": {"position": _point(geo["hook"]), "orientation": {"w": 1.0}},
            "scale": {"x": 2.0, "y": 2.0, "z": 2.0}, "color": {"r": 0.8, "a": 1.0}}
    return {"markers": [structure, ropes, load]}


# --------------------------------------------------------------------------- frames (/tf): names and tree in frames.py
TF = "tf2_msgs/msg/TFMessage"


def tf_message(tree: list[tuple[str, str, Any, Any]], t: float) -> dict[str, Any]:
    """``tf2_msgs/TFMessage`` (as a dict) of a :func:`frame_tree` at time t."""
    return {"transforms": [
        {"header": {"stamp": stamp(t), "frame_id": parent}, "child_frame_id": child,
         "transform": {"translation": _vector(translation), "rotation": quaternion(rotation)}}
        for parent, child, translation, rotation in tree]}


def _vector(p) -> dict[str, float]:
    return {"x": float(p[0]), "y": float(p[1]), "z": float(p[2])}


def frame_markers(geo: dict[str, Any], names: list[str], ends: dict[int, list[Any]], t: float) -> dict[str, Any]:
    """``visualization_msgs/MarkerArray`` (as a dict) in the frames of ``/tf``: each rigid element a
    line from its origin to its children's origins and to the rope points it carries (``ends``,
    :func:`element_lines`), in its own frame and ``frame_locked``, so that a viewer moves it with
    the frame; the load in ``load``, the deck in ``deck``, the crane vessel's deck in ``crane_base``,
    the ropes (drum, apex, boom head, hook) in ``world``."""
    orange = {"r": 0.9, "g": 0.6, "b": 0.1, "a": 1.0}
    markers = []
    for b, tips in element_lines(geo, ends):
        lines = []
        for tip in tips:
            lines += [_point((0.0, 0.0, 0.0)), _point(tip)]
        markers.append({"header": {"stamp": stamp(t), "frame_id": names[b]}, "ns": "structure", "id": b,
                        "type": 5, "action": 0, "points": lines, "pose": {"orientation": {"w": 1.0}},
                        "scale": {"x": 0.4}, "color": orange, "frame_locked": True})
    header = {"stamp": stamp(t), "frame_id": WORLD_FRAME}
    markers.append({"header": header, "ns": "ropes", "id": 0, "type": 4, "action": 0,
                    "points": [_point(geo[k]) for k in ROPE_POINTS],
                    "pose": {"orientation": {"w": 1.0}}, "scale": {"x": 0.08},
                    "color": {"r": 0.2, "g": 0.2, "b": 0.2, "a": 1.0}})
    markers.append({"header": {"stamp": stamp(t), "frame_id": LOAD_FRAME}, "ns": "load", "id": 0, "type": 1,
                    "action": 0, "pose": {"orientation": {"w": 1.0}}, "scale": {"x": 2.0, "y": 2.0, "z": 2.0},
                    "color": {"r": 0.8, "a": 1.0}, "frame_locked": True})
    for frame, ns, size, color in ((DECK_FRAME, "deck", DECK_SIZE, {"g": 0.4, "b": 0.8, "a": 0.6}),
                                   (BASE_FRAME, "crane_vessel", VESSEL_SIZE, {"r": 0.5, "g": 0.5, "b": 0.5, "a": 0.6})):
        markers.append({"header": {"stamp": stamp(t), "frame_id": frame}, "ns": ns, "id": 0, "type": 1,
                        "action": 0, "pose": {"position": {"z": -size[2] / 2.0}, "orientation": {"w": 1.0}},
                        "scale": {"x": size[0], "y": size[1], "z": size[2]}, "color": color, "frame_locked": True})
    return {"markers": markers}


def joint_state(names: list[str], y, efforts, t: float) -> dict[str, Any]:
    """``sensor_msgs/JointState`` (as a dict): every coordinate's position, velocity and effort
    (``Simulator.joint_efforts``: the sde moment for a flexible coordinate, 0 for the others)."""
    nq = len(names)
    return {"header": {"stamp": stamp(t), "frame_id": ""}, "name": list(names),
            "position": [float(v) for v in y[:nq]], "velocity": [float(v) for v in y[nq:]],
            "effort": [float(v) for v in efforts]}


def diagnostics(t: float, model_name: str, level: int, message: str, values: dict[str, str]) -> dict[str, Any]:
    """``diagnostic_msgs/DiagnosticArray`` (as a dict) with one status of the simulation."""
    return {"header": {"stamp": stamp(t), "frame_id": ""},
            "status": [{"level": level, "name": f"{NODE}: simulation", "message": message, "hardware_id": model_name,
                        "values": [{"key": k, "value": v} for k, v in values.items()]}]}


class RunLog:
    """The log of a run (``crane-sim run``), written as the run goes, with the node's topics:
    ``/clock``, every output on ``~/<output>``, ``~/load_position`` and ``~/base_wrench`` at every recorded row, every
    command on ``~/<input>`` at the time it applied, and, given the run's simulator and rows with
    ``"state"``, ``~/joint_states`` and ``/tf`` (every frame, :func:`frame_tree`) at every row,
    ``~/markers`` (in those frames, :func:`frame_markers`) every ``marker_every`` rows and
    ``/diagnostics`` at the start and the end.

    ``RunLog(path, record, sim=sim)``: ``record`` is the run's :class:`RunRecord` (``make_record``),
    stored first with ``complete: false``; its ``commands`` are the commands logged; ``sim`` is the
    simulator that makes the run, whose ``joint_efforts`` and ``geometry`` give the joint states and
    markers of the recorded states, each at its own time (between two slices: it is left as it
    was).  :meth:`finish` adds
    the end record (``complete``, ``t_end``).

    Each :meth:`write_rows` ends with a flush, so the file on disk holds every slice written so far
    even if the process is killed before :meth:`finish`."""

    def __init__(self, path: str | os.PathLike, record: RunRecord, sim, marker_every: int = 10):
        self.log = McapLog(path, record)
        self.path = Path(path)
        self.pending = sorted(record.commands, key=lambda c: c[0])
        self.sim = sim
        self.model = sim.model
        self.marker_every = marker_every
        self.frames = element_frames(self.model)
        self.rows = 0
        self.states = 0  # rows written with their state (joint states, markers)
        self.t_first: float | None = None
        self.t_last: float | None = None

    def write_rows(self, history: dict[str, Any], first: int = 0) -> None:
        """Write the rows ``first:`` of ``history`` (``time``, every output, optionally ``state``)."""
        log = self.log
        states = history.get("state")
        for row in range(first, len(history["time"])):
            t = float(history["time"][row])
            if self.t_first is None:
                self.t_first = t
            while self.pending and self.pending[0][0] <= t + 1e-12:
                when, values = self.pending.pop(0)
                log.write_float64(values.items(), max(when, self.t_first))
            log.write_clock(t)
            log.write_float64(((name, history[name][row]) for name in OUTPUT_NAMES), t)
            log.write_load_position(t, float(history["load_x"][row]), float(history["load_y"][row]),
                                    float(history["load_z"][row]))
            log.write(topic("base_wrench"), WRENCH, base_wrench(t, {n: history[n][row] for n in WRENCH_OUTPUTS}), t)
            values = {n: history[n][row] for n in OUTPUT_NAMES}
            for name, type_name, message in out_messages(t, values):  # the node's ~/out/ topics
                log.write(topic(name), type_name, message, t)
            if states is not None:
                self._write_state(states[row], t, values)
            self.rows += 1
            self.t_last = t
        log.flush()

    def _write_state(self, y, t: float, values: dict[str, Any]) -> None:
        model, log, sim = self.model, self.log, self.sim
        efforts = sim.joint_efforts(y, t)
        log.write(topic("joint_states"), JOINT_STATE, joint_state(list(model.coordinate_names), y, efforts, t), t)
        log.write(topic("out/joint_states"), JOINT_STATE,
                  joints_only(model.coordinate_names, y, efforts, sim.drive_loads(y, t), values, t), t)
        geo = sim.geometry(y, t)
        log.write("/tf", TF, tf_message(frame_tree(geo, self.frames), t), t)
        if self.rows % self.marker_every == 0:
            log.write(topic("markers"), "visualization_msgs/msg/MarkerArray",
                      frame_markers(geo, self.frames, element_ends(model, geo), t), t)
        if self.states == 0:
            self._diagnostics(t, LEVEL_OK, "running")
        self.states += 1

    def _diagnostics(self, t: float, level: int, message: str) -> None:
        self.log.write("/diagnostics", "diagnostic_msgs/msg/DiagnosticArray",
                       diagnostics(t, self.model.name, level, message, {
                           "sim_time": f"{t:.6f}", "late_updates": "0", "dropped_commands": "0"}), t)

    def finish(self, complete: bool, stopped: str | None = None) -> Path:
        """Close the log with its end record: ``complete`` (the run reached its planned end),
        ``t_end`` (the last row's time), ``rows`` and, for a run that stopped early, ``stopped``
        (why)."""
        if self.states and self.t_last is not None:
            self._diagnostics(self.t_last, LEVEL_OK if complete else LEVEL_ERROR,
                              "finished" if complete else f"stopped: {stopped}")
        end: dict[str, Any] = {"complete": bool(complete), "t_end": self.t_last, "rows": self.rows}
        if stopped:
            end["stopped"] = stopped
        self.log.add_metadata(END_NAME, end)
        self.log.close()
        return self.path
