"""Replaying an MCAP log without ROS: re-simulate it from its commands, or plot it.

``resimulate`` reads the run's parameters and spec from the log's metadata
and its commands from the command topics, runs the core again and compares
every recorded output with the recomputed one.  ``plot`` draws the recorded
outputs over time.  ``republish`` publishes every recorded message again (needs rclpy).
"""

from __future__ import annotations

import math
import os
from collections import defaultdict
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from crane_model import compile_model
from crane_model.signals import INPUT_NAMES, OUTPUT_NAMES
from crane_model.simulate import Simulator
from crane_model.spec import spec_from_dict

from .mcap_log import NODE, read_metadata

PREFIX = f"/{NODE}/"


def read_topics(path: str | os.PathLike) -> dict[str, list[tuple[float, Any]]]:
    """Every message of the log by topic: ``[(simulation time in s, decoded message), ...]``."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    topics: dict[str, list[tuple[float, Any]]] = defaultdict(list)
    with open(path, "rb") as f:
        for _, channel, message, decoded in make_reader(f, decoder_factories=[DecoderFactory()]) \
                .iter_decoded_messages(log_time_order=True):
            topics[channel.topic].append((message.log_time * 1e-9, decoded))
    return dict(topics)


def recorded_outputs(topics: dict[str, list[tuple[float, Any]]]) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    times = np.array([t for t, _ in topics[PREFIX + OUTPUT_NAMES[0]]])
    values = {name: np.array([m.data for _, m in topics.get(PREFIX + name, [])]) for name in OUTPUT_NAMES}
    return times, values


def recorded_commands(topics: dict[str, list[tuple[float, Any]]]) -> list[tuple[float, dict[str, float]]]:
    """The commands as a schedule: at each time, the inputs that were received then."""
    changes: dict[float, dict[str, float]] = defaultdict(dict)
    for name in INPUT_NAMES:
        for t, message in topics.get(PREFIX + name, []):
            changes[round(t, 9)][name] = float(message.data)
    return sorted(changes.items())


def resimulate(path: str | os.PathLike, tolerance: float = 1e-6) -> tuple[dict[str, float], bool]:
    """Re-run the logged run; the largest deviation of each output (absolute, in its unit) and
    whether all stay within ``tolerance`` x max(1, the output's largest magnitude)."""
    meta = read_metadata(path)
    missing = [k for k in ("spec", "discretization", "pedestal_model", "parameters") if k not in meta]
    if missing:
        raise ValueError(f"{path}: the log's metadata lacks {', '.join(missing)}; it cannot be re-simulated")
    if meta.get("resets"):
        raise ValueError(f"{path}: the node was reset {meta['resets']} time(s) during this log; "
                         f"only a log without resets can be re-simulated")
    if not meta.get("output_step"):
        raise ValueError(f"{path}: no fixed output step (a node run at real_time_factor 0); it cannot be re-simulated")
    topics = read_topics(path)
    times, recorded = recorded_outputs(topics)
    schedule = [(t, v) for t, v in meta["applied_schedule"]] if "applied_schedule" in meta \
        else recorded_commands(topics)
    model = compile_model(spec_from_dict(meta["spec"]), meta["discretization"], pedestal_model=meta["pedestal_model"])
    sim = Simulator(model, **meta["parameters"])
    history = sim.run(float(times[-1]), output_step=float(meta["output_step"]), schedule=schedule)
    deviations, ok = {}, True
    complete = min(len(v) for v in recorded.values())  # a log stopped mid-row keeps only whole rows
    n = min(complete, len(history["time"]))
    for name in OUTPUT_NAMES:
        again = np.asarray(history[name][:n], dtype=float)
        logged = recorded[name][:n]
        deviation = float(np.max(np.abs(again - logged))) if n else math.inf
        deviations[name] = deviation
        scale = max(1.0, float(np.max(np.abs(logged)))) if n else 1.0
        ok &= deviation <= tolerance * scale
    ok &= n >= len(times) - 1
    return deviations, ok


def plot(path: str | os.PathLike, out_dir: str | os.PathLike) -> list[Path]:
    """PNG plots of the logged outputs (the plots of ``crane-sim run``)."""
    from crane_model.report import plot_history

    times, recorded = recorded_outputs(read_topics(path))
    history = {"time": times, **recorded}
    return plot_history({Path(path).stem: history}, Path(out_dir))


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


def republish(path: str | os.PathLike, rate: float = 1.0, wait_for_subscribers: float = 0.0,
              announce: Callable[[dict[str, int]], None] | None = None) -> dict[str, int]:
    """Publish every recorded message on its topic at the recorded (simulation) timing scaled by
    ``1 / rate``, ``/clock`` included; returns the count per topic.  Needs rclpy.

    Publishing starts at once; with ``wait_for_subscribers`` > 0 it first waits up to that many s of
    wall time for every topic to have a subscriber (DDS discovery takes a moment even for a listener
    started first).  ``announce`` is called with the subscriber count per topic before the first message.
    """
    import importlib
    import time

    import rclpy
    from mcap.reader import make_reader
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    if not (rate > 0 and math.isfinite(rate)):
        raise ValueError(f"`rate`: not positive, got {rate!r}; expected a number > 0")
    if not (wait_for_subscribers >= 0 and math.isfinite(wait_for_subscribers)):
        raise ValueError(f"`wait_for_subscribers`: not a duration, got {wait_for_subscribers!r}; "
                         f"expected a number of s >= 0")
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        records = [(channel.topic, message.log_time, message.data)
                   for _, channel, message in reader.iter_messages(log_time_order=True)]
    types = {}
    for channel in summary.channels.values():
        pkg, _, name = summary.schemas[channel.schema_id].name.partition("/msg/")
        types[channel.topic] = getattr(importlib.import_module(f"{pkg}.msg"), name)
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
        from rclpy.serialization import deserialize_message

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
