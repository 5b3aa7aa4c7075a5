"""Replaying an MCAP log without ROS: re-simulate it from its commands, or plot it.

Every mode reads the log with :func:`ros2_node.log_reader.read_log`, so a log cut short (a killed
run or node) is used as far as it is intact and the loss is stated (:attr:`Recording.status`);
a file that is not a log of ``crane-sim run`` or of the node is refused with :class:`LogError`.
``resimulate`` reads the run record from the log's metadata (``mcap_log.log_record``: the spec,
the parameters and the commands; a log without commands in its metadata gives them on its command
topics), builds the simulator with ``build_simulator``, runs the core again (in the slices
``crane-sim run`` used, so a run log is repeated bit for bit) and compares every recorded output
with the recomputed one; an incomplete log is never called within tolerance.  ``plot`` draws the
recorded outputs over time.  ``republish`` publishes every recorded message again (needs rclpy).
"""

from __future__ import annotations

import importlib
import math
import os
import sys
import time
from collections import defaultdict
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from crane_model import InputError
from crane_model.api.build import build_simulator, spec_digest
from crane_model.api.run_record import RunRecord
from crane_model.api.slices import plan_rows, run_in_slices
from crane_model.api.spec import spec_from_dict
from crane_model.apps.report import plot_history
from crane_model.signals import INPUT_NAMES, OUTPUT_NAMES

from .log_reader import FLOAT64, LogError, LogRead, read_log
from .mcap_log import NODE, decode_metadata, log_record
from .std_messages import WRENCH

PREFIX = f"/{NODE}/"
MAX_GAP = 60.0  # s of simulated time between two messages that republish waits through
# the message types the node publishes (and a log of it or of crane-sim run holds): republish makes
# only these, never a type named by a file
KNOWN_TYPES = frozenset({FLOAT64, "rosgraph_msgs/msg/Clock", "geometry_msgs/msg/PointStamped", WRENCH,
                         "sensor_msgs/msg/JointState", "visualization_msgs/msg/MarkerArray",
                         "diagnostic_msgs/msg/DiagnosticArray", "tf2_msgs/msg/TFMessage",
                         "nav_msgs/msg/Odometry", "std_msgs/msg/Bool"})


@dataclass
class Recording:
    """A log as far as it could be read: its metadata (decoded, as stored: the run record's fields
    and the end's), its outputs (whole rows only) and commands."""

    path: Path
    raw: LogRead
    metadata: dict[str, Any]
    times: np.ndarray  # s, the rows at which every output was recorded
    outputs: dict[str, np.ndarray]
    commands: list[tuple[float, dict[str, float]]]  # from the command topics
    missing: list[str]  # outputs the log does not have (a log of an older version): NaN in ``outputs``

    def record(self) -> RunRecord:
        """The run record of the log's metadata (LogError naming every bad key)."""
        return log_record(self.metadata, str(self.path))

    @property
    def complete(self) -> bool:
        """The log was closed in order and, for a run, reached its planned end."""
        planned = self.metadata.get("planned_t_end")
        reached = not _is_number(planned) or (len(self.times) and self.times[-1] >= planned - 1e-9)
        return self.raw.intact and self.metadata.get("complete", True) is True and bool(reached)

    @property
    def status(self) -> str:
        """One sentence: how far the log goes and, for an incomplete one, what is missing and why."""
        end = f"t = {self.times[-1]:.6g} s" if len(self.times) else "no whole row of outputs"
        if self.complete:
            return f"{self.path}: complete, {len(self.times)} rows up to {end}"
        why = []
        if not self.raw.intact:
            why.append(f"{self.raw.damage}; read up to byte {self.raw.good_bytes} of {self.raw.size}")
        stopped = self.metadata.get("stopped")
        if isinstance(stopped, str):
            why.append(f"the run stopped: {stopped}")
        elif self.raw.intact:
            why.append("the log was not closed by its writer")
        planned = self.metadata.get("planned_t_end")
        if _is_number(planned) and len(self.times):
            lost = f" of a planned {planned:g} s ({max(0.0, planned - self.times[-1]):.6g} s lost)"
        elif _is_number(planned):
            lost = f"; {planned:g} s were planned"
        else:
            lost = ""
        return f"{self.path}: incomplete, ends at {end}{lost}: {'; '.join(why)}"


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def read_recording(path: str | os.PathLike, keep: Callable | None = None) -> Recording:
    """Read a log of ``crane-sim run`` or of the node (see the module's docstring)."""
    raw = read_log(path, keep)
    meta = decode_metadata(raw.metadata, str(path))
    for channel in raw.channels.values():
        name = channel.topic.removeprefix(PREFIX)
        if channel.topic.startswith(PREFIX) and name in (*OUTPUT_NAMES, *INPUT_NAMES) and \
                (channel.message_encoding != "cdr" or raw.schema_name(channel) != FLOAT64):
            raise LogError(f"{path}: topic {channel.topic} holds {channel.message_encoding or 'unencoded'} "
                           f"messages of {raw.schema_name(channel)}; a log of crane-sim has CDR {FLOAT64} there")
    series = {name: raw.floats.get(PREFIX + name) for name in OUTPUT_NAMES}
    missing = [name for name, s in series.items() if s is None]
    if len(missing) == len(OUTPUT_NAMES):
        why = f" ({raw.damage})" if raw.damage else ""
        raise LogError(f"{path}: no outputs of crane-sim in this log{why}; expected std_msgs/Float64 "
                       f"messages on {PREFIX}<output>, e.g. {PREFIX}{OUTPUT_NAMES[0]}")
    present = {name: s for name, s in series.items() if s is not None}  # an older log lacks newer outputs
    rows = min(len(s[0]) for s in present.values())  # a log cut mid-row keeps only whole rows
    times = np.frombuffer(next(iter(present.values()))[0], dtype=np.uint64)[:rows] * 1e-9
    outputs = {name: np.frombuffer(s[1], dtype=np.float64)[:rows].copy() if s is not None else np.full(rows, np.nan)
               for name, s in series.items()}
    changes: dict[float, dict[str, float]] = {}
    for name in INPUT_NAMES:
        if PREFIX + name in raw.floats:
            stamps, values = raw.floats[PREFIX + name]
            for ns, value in zip(stamps, values, strict=True):
                changes.setdefault(round(ns * 1e-9, 9), {})[name] = value
    return Recording(Path(path), raw, meta, times, outputs, sorted(changes.items()), missing)


def _check_record(record: RunRecord) -> list[str]:
    """What in the run record keeps the log from being re-simulated (every problem, with its key);
    ``read_record`` has checked each key's type."""
    missing = [k for k in ("discretization", "pedestal_model") if k not in record.parameters]
    if missing:
        return [f"the log's metadata lacks {', '.join(missing)}; it cannot be re-simulated"]
    return [f"metadata `parameters.{key}`: not a string, got {str(record.parameters[key])[:60]!r}"
            for key in ("discretization", "pedestal_model") if not isinstance(record.parameters[key], str)]


@dataclass
class Resimulation:
    deviations: dict[str, float]  # the largest deviation of each output (absolute, in its unit)
    within: bool  # every deviation within the tolerance over the rows compared
    rows: int  # rows compared
    recording: Recording

    @property
    def ok(self) -> bool:
        """Within the tolerance, and the log complete: an incomplete log is never "within tolerance"."""
        return self.within and self.recording.complete


def resimulate_log(path: str | os.PathLike, tolerance: float = 1e-6,
                   announce: Callable[[int, float], None] | None = None) -> Resimulation:
    """Re-run the logged run (see the module's docstring); the work is bounded by the log's own
    rows: a log whose times do not fit its output step is refused, not run.  ``announce(rows, span)``
    is called once the log is checked, before the core runs (the CLI says what it re-simulates)."""
    rec = read_recording(path)
    record = rec.record()
    problems = _check_record(record)
    if problems:
        raise LogError(f"{path}: " + "; ".join(problems))
    resets = record.extra.get("resets")
    if resets:
        raise LogError(f"{path}: the node was reset {resets} time(s) during this log; "
                       f"only a log without resets can be re-simulated")
    step = record.output_step
    if not step:
        raise LogError(f"{path}: no fixed output step (a node run at real_time_factor 0); it cannot be re-simulated")
    if step <= 0:
        raise LogError(f"{path}: metadata `output_step`: not a positive number, got {step!r}")
    if len(rec.times) == 0:
        raise LogError(f"{path}: not one whole row of outputs in the log; nothing to re-simulate")
    schedule = list(record.commands) or rec.commands
    spec = spec_from_dict(record.spec)
    if record.spec_digest and spec_digest(spec) != record.spec_digest:
        raise LogError(f"{path}: metadata `spec_digest`: not the digest of the log's spec, got "
                       f"{record.spec_digest[:60]!r}; the spec or its digest was changed")
    sim = build_simulator(record.parameters, spec=spec, start_time=record.t_start)
    t_first, t_last = float(rec.times[0]), float(rec.times[-1])
    rows = len(rec.times)
    if abs(t_first - sim.t) > 0.5 * step:
        raise LogError(f"{path}: the log's first row is at t = {t_first:.6g} s; a re-simulation starts at "
                       f"t = {sim.t:.6g} s")
    span = plan_rows(sim.t, t_last, step)  # refuses a span beyond what any run holds
    if span > 2 * rows + 10:  # the node's rows come every output step, give or take a late update
        raise LogError(f"{path}: {rows} rows span {t_last - t_first:.6g} s, which at the output step of "
                       f"{step:g} s is {span} rows: the log's times do not fit its output step")
    if announce is not None:
        announce(rows, t_last - t_first)
    history, _ = run_in_slices(sim, t_last, float(step), _on_grid(schedule, sim.t, float(step)))
    n = min(rows, len(history["time"]))
    deviations, within = {}, True
    for name in OUTPUT_NAMES:
        if name in rec.missing:
            continue
        again = np.asarray(history[name][:n], dtype=float)
        logged = rec.outputs[name][:n]
        with np.errstate(invalid="ignore", over="ignore"):
            deviation = float(np.max(np.abs(again - logged))) if n else math.inf
            scale = max(1.0, float(np.max(np.abs(logged)))) if n else 1.0
        deviation = deviation if not math.isnan(deviation) else math.inf  # a NaN in the log never matches
        deviations[name] = deviation
        within &= deviation <= tolerance * scale
    within &= n >= rows - 1
    return Resimulation(deviations, bool(within), n, rec)


def _on_grid(schedule: list[tuple[float, Any]], t0: float, step: float) -> list[tuple[float, Any]]:
    """The node applies a change at its time, a running sum of update steps (after an hour about
    1e-11 s off the grid of rows); the core rounds a change to the next row beyond 1e-12 s, so a
    change is put on its row here, or it would apply one row late."""
    snapped = []
    for t, values in schedule:
        row = round((t - t0) / step)
        snapped.append((t0 + row * step if abs(t - t0 - row * step) < 1e-6 else t, values))
    return snapped


def resimulate(path: str | os.PathLike, tolerance: float = 1e-6) -> tuple[dict[str, float], bool]:
    """Re-run the logged run; the largest deviation of each output (absolute, in its unit) and
    whether all stay within ``tolerance`` x max(1, the output's largest magnitude) and the log is
    complete."""
    result = resimulate_log(path, tolerance)
    return result.deviations, result.ok


def plot(path: str | os.PathLike, out_dir: str | os.PathLike) -> list[Path]:
    """PNG plots of the logged outputs (the plots of ``crane-sim run``), as far as the log goes."""
    return plot_recording(read_recording(path), out_dir)


def plot_recording(rec: Recording, out_dir: str | os.PathLike) -> list[Path]:
    history = {"time": rec.times, **rec.outputs}
    return plot_history({rec.path.stem: history}, Path(out_dir))


def subscriber_summary(subscribers: dict[str, int]) -> str:
    """One line: how many subscribers the topics have, e.g. ``subscribers: 1 on /clock, /crane_sim/load_z;
    0 on 33 topics``; a group of more than five topics is given by its size, not its names."""
    groups: dict[int, list[str]] = defaultdict(list)
    for topic, count in subscribers.items():
        groups[count].append(topic)
    parts = []
    for count in sorted(groups, reverse=True):
        topics = groups[count]
        where = (f"all {len(topics)} topics" if len(topics) == len(subscribers) and len(topics) > 1
                 else ", ".join(topics) if len(topics) <= 5 else f"{len(topics)} topics")
        parts.append(f"{count} on {where}")
    line = "subscribers: " + "; ".join(parts)
    if groups.get(0):
        line += " (a topic without a subscriber publishes anyway; --wait-for-subscribers S waits for them)"
    return line


def python_type(name: str):
    """The rclpy message class of ``pkg/msg/Type``, or None when its package is not installed."""
    pkg, _, type_name = name.partition("/msg/")
    try:
        return getattr(importlib.import_module(f"{pkg}.msg"), type_name)
    except ImportError:
        return None


def republish(path: str | os.PathLike, rate: float = 1.0, wait_for_subscribers: float = 0.0,
              announce: Callable[[dict[str, int]], None] | None = None) -> dict[str, int]:
    """Publish every recorded message on its topic at the recorded (simulation) timing scaled by
    ``1 / rate``, ``/clock`` included; returns the count per topic.  Needs rclpy.

    Publishing starts at once; with ``wait_for_subscribers`` > 0 it first waits up to that many s of
    wall time for every topic to have a subscriber (DDS discovery takes a moment even for a listener
    started first).  ``announce`` is called with the subscriber count per topic before the first message.
    """
    # the `ros` extra: --resimulate and --plot run without it
    import rclpy
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rclpy.serialization import deserialize_message

    if not (rate > 0 and math.isfinite(rate)):
        raise InputError(f"`rate`: not positive, got {rate!r}; expected a number > 0")
    if not (wait_for_subscribers >= 0 and math.isfinite(wait_for_subscribers)):
        raise InputError(f"`wait_for_subscribers`: not a duration, got {wait_for_subscribers!r}; "
                         f"expected a number of s >= 0")
    rec = read_recording(path, keep=lambda _: True)  # read (and refused) before ROS starts
    if not rec.complete:
        print(f"crane-sim: replay: {rec.status}", file=sys.stderr)
    types = {}
    for channel in rec.raw.channels.values():
        name = rec.raw.schema_name(channel)
        if name not in KNOWN_TYPES or channel.message_encoding != "cdr":
            raise LogError(f"{path}: topic {channel.topic} holds {channel.message_encoding} messages of {name}; "
                           f"republish knows the node's types: {', '.join(sorted(KNOWN_TYPES))}")
        msg_type = python_type(name)
        if msg_type is None:  # /tf: the logs write tf2_msgs without it, rclpy cannot publish it
            print(f"crane-sim: replay: {channel.topic} ({name}) not republished: its Python package is not "
                  f"installed (a ROS installation's {name.partition('/')[0]} provides it)", file=sys.stderr)
            continue
        types[channel.topic] = msg_type
    topic_of = {cid: channel.topic for cid, channel in rec.raw.channels.items()}
    records = sorted(((topic_of[cid], log_time, data) for cid, log_time, data in rec.raw.messages
                      if topic_of[cid] in types), key=lambda r: r[1])
    step = rec.metadata.get("output_step")
    longest = max(MAX_GAP, 2 * step) if _is_number(step) else MAX_GAP
    gaps = np.diff([r[1] for r in records]) * 1e-9 if len(records) > 1 else np.zeros(0)
    if len(gaps) and gaps.max() > longest:  # both writers log every row: a long silence is a crafted time
        i = int(np.argmax(gaps))
        raise LogError(f"{path}: {gaps[i]:.6g} s pass between two messages (at t = {records[i][1] * 1e-9:.6g} s); "
                       f"a log of crane-sim has a message at least every {longest:g} s")
    rclpy.init()
    node = rclpy.create_node("crane_sim_replay")
    counts = {topic: 0 for topic in types}
    try:
        publishers = {}
        for topic, msg_type in types.items():
            reliability = ReliabilityPolicy.BEST_EFFORT if topic == "/clock" else ReliabilityPolicy.RELIABLE
            publishers[topic] = node.create_publisher(msg_type, topic, QoSProfile(depth=1000,
                                                                                  reliability=reliability))
        deadline = time.monotonic() + wait_for_subscribers
        while time.monotonic() < deadline and any(p.get_subscription_count() == 0 for p in publishers.values()):
            rclpy.spin_once(node, timeout_sec=0.05)
        if announce is not None:
            announce({topic: p.get_subscription_count() for topic, p in publishers.items()})
        start_wall = time.monotonic()
        start_log = records[0][1] if records else 0
        for topic, log_time, data in records:
            due = start_wall + (log_time - start_log) * 1e-9 / rate
            delay = due - time.monotonic()
            if delay > 0:
                time.sleep(delay)
            publishers[topic].publish(deserialize_message(data, types[topic]))
            counts[topic] += 1
        time.sleep(0.5)  # let the last messages leave
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return counts
