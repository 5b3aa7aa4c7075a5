"""Client of tests/ros2_node/test_node_log.py: commands that change at 100 Hz, and the node's memory.

Usage: command_client.py NODE_PID SECONDS [SIGNAL].  Publishes a hoist speed demand that changes every 10 ms
for SECONDS of wall time, reads the node's resident memory (/proc/NODE_PID/status, VmRSS) every
5 s, sends the node SIGNAL (e.g. KILL) at once if given, and prints one JSON object: ``rss`` as
[[wall s, MiB], ...] and ``last_clock``, the last simulation time it saw on /clock before the signal.
"""

from __future__ import annotations

import json
import math
import os
import signal
import sys
import time

import rclpy
from rclpy.qos import QoSProfile, ReliabilityPolicy
from ros_client import reporting_errors
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Float64


def rss_mib(pid: int) -> float:
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    return math.nan


def main(pid: int, seconds: float, stop: str | None = None) -> None:
    rclpy.init()
    node = rclpy.create_node("crane_command_client")
    seen = {"clock": None}
    node.create_subscription(Clock, "/clock", lambda m: seen.__setitem__("clock", m.clock.sec + m.clock.nanosec * 1e-9),
                             QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT))
    hoist = node.create_publisher(Float64, "/crane_sim/hoist_speed_cmd", 10)
    start = time.monotonic()
    while seen["clock"] is None:
        if time.monotonic() - start > 300:  # a node start on a loaded machine (compile, statics) can take minutes
            raise TimeoutError("no /clock from the node")
        rclpy.spin_once(node, timeout_sec=0.05)
    start = time.monotonic()
    samples, next_sample, k = [], start, 0
    while (now := time.monotonic()) - start < seconds:
        k += 1
        hoist.publish(Float64(data=0.2 * math.sin(0.05 * k)))  # a new value every message
        if now >= next_sample:
            samples.append([round(now - start, 2), rss_mib(pid)])
            next_sample += 5.0
        rclpy.spin_once(node, timeout_sec=0.0)
        time.sleep(max(0.0, start + k * 0.01 - time.monotonic()))
    samples.append([round(time.monotonic() - start, 2), rss_mib(pid)])
    rclpy.spin_once(node, timeout_sec=0.05)
    if stop:  # at once: the node's time at the signal is the clock just seen (within one update)
        os.kill(pid, getattr(signal, f"SIG{stop}"))
    print(json.dumps({"rss": samples, "last_clock": seen["clock"]}), flush=True)
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    reporting_errors(main, int(sys.argv[1]), float(sys.argv[2]), *sys.argv[3:4])
