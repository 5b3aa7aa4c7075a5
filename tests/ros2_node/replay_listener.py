"""Listener of tests/ros2_node/test_node.py: counts every message of a log's topics.

Usage: replay_listener.py FILE.mcap; prints a JSON object {topic: count} once the
republisher has gone quiet for 2 s (or after 90 s).
"""

from __future__ import annotations

import importlib
import json
import sys
import time

import rclpy
from mcap.reader import make_reader
from rclpy.qos import QoSProfile, ReliabilityPolicy


def main(path: str) -> None:
    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
    rclpy.init()
    node = rclpy.create_node("replay_listener")
    counts: dict[str, int] = {}
    last = [None]

    def make_callback(topic):
        def callback(_msg):
            counts[topic] = counts.get(topic, 0) + 1
            last[0] = time.monotonic()
        return callback

    for channel in summary.channels.values():
        pkg, _, name = summary.schemas[channel.schema_id].name.partition("/msg/")
        try:
            msg_type = getattr(importlib.import_module(f"{pkg}.msg"), name)
        except ImportError:
            continue  # /tf: tf2_msgs is in the log, not installed for rclpy (replay skips it too)
        reliability = ReliabilityPolicy.BEST_EFFORT if channel.topic == "/clock" else ReliabilityPolicy.RELIABLE
        node.create_subscription(msg_type, channel.topic, make_callback(channel.topic),
                                 QoSProfile(depth=1000, reliability=reliability))
    print("listening", flush=True)
    start = time.monotonic()
    while time.monotonic() - start < 90 and (last[0] is None or time.monotonic() - last[0] < 2.0):
        rclpy.spin_once(node, timeout_sec=0.05)
    print(json.dumps(counts))
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    main(sys.argv[1])
