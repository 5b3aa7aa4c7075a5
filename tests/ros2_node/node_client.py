"""The test client of tests/ros2_node/test_node.py: a second process that drives the node.

Prints one JSON object with what it measured; the test asserts on it.
"""

from __future__ import annotations

import json
import sys
import time

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PointStamped
from rclpy.qos import QoSProfile, ReliabilityPolicy
from ros_client import call_service, reporting_errors, spin_until
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Float64
from std_srvs.srv import SetBool, Trigger

NS = "/crane_sim"


def main() -> None:
    rclpy.init()
    node = rclpy.create_node("crane_test_client")
    seen: dict = {"clock": None, "z": None, "drum_speed": None, "stamps": [], "diag": {}}

    def on_clock(msg):
        seen["clock"] = msg.clock.sec + msg.clock.nanosec * 1e-9

    def on_point(msg: PointStamped):
        seen["stamps"].append((msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9, seen["clock"]))

    def on_diag(msg: DiagnosticArray):
        for status in msg.status:
            seen["diag"] = {kv.key: kv.value for kv in status.values}

    node.create_subscription(Clock, "/clock", on_clock, QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT))
    track: list = []  # (clock, z) of every load_z message

    def on_z(msg):
        seen["z"] = msg.data
        track.append((seen["clock"], msg.data))

    node.create_subscription(Float64, f"{NS}/load_z", on_z, 10)
    node.create_subscription(Float64, f"{NS}/hoist_drum_speed", lambda m: seen.__setitem__("drum_speed", m.data), 10)
    node.create_subscription(PointStamped, f"{NS}/load_position", on_point, 10)
    node.create_subscription(DiagnosticArray, "/diagnostics", on_diag, 10)
    hoist = node.create_publisher(Float64, f"{NS}/hoist_speed_cmd", 10)
    slew = node.create_publisher(Float64, f"{NS}/slew_speed_cmd", 10)
    reset = node.create_client(Trigger, f"{NS}/reset")
    pause = node.create_client(SetBool, f"{NS}/pause")

    def spin(seconds=0.02):
        rclpy.spin_once(node, timeout_sec=seconds)

    def until(cond, wall=60.0, publish=None):
        spin_until(node, cond, wall, publish)

    def call(client, request):
        return call_service(node, client, request)[0]

    result: dict = {}
    until(lambda: seen["z"] is not None and seen["clock"] is not None)
    z0, c0 = seen["z"], seen["clock"]
    result["z0"] = z0
    if sys.argv[1:] == ["limit"]:  # full speed up into the upper hoist limit
        until(lambda: seen["clock"] >= c0 + 5.0, publish=lambda: hoist.publish(Float64(data=2.0)))
        result["rise"] = seen["z"] - z0
        print(json.dumps(result))
        node.destroy_node()
        rclpy.shutdown()
        return
    if sys.argv[1:] == ["short"]:  # a run without resets, for replay --resimulate
        until(lambda: seen["clock"] >= c0 + 1.0, publish=lambda: hoist.publish(Float64(data=0.5)))
        c1 = seen["clock"]
        until(lambda: seen["clock"] >= c1 + 0.5, publish=lambda: hoist.publish(Float64(data=0.0)))
        result["rise"] = seen["z"] - z0
        print(json.dumps(result))
        node.destroy_node()
        rclpy.shutdown()
        return
    # 1. hoist up at 0.5 m/s for 3 s of simulated time, then stop
    until(lambda: seen["clock"] >= c0 + 3.0, publish=lambda: hoist.publish(Float64(data=0.5)))
    c1 = seen["clock"]
    until(lambda: seen["clock"] >= c1 + 1.0, publish=lambda: hoist.publish(Float64(data=0.0)))
    # stopped, the load bounces on the elastic rope (+-7 cm); the middle of the bounce over the last
    # 0.5 s is where it hangs
    bounce = [z for c, z in track if c is not None and c >= c1 + 0.5]
    result["rise"] = 0.5 * (min(bounce) + max(bounce)) - z0
    result["clock_advanced"] = seen["clock"] - c0
    result["stamp_lag"] = max(abs(s - c) for s, c in seen["stamps"][-50:] if c is not None)
    # 2. watchdog: hoist for 1 s, then go silent; the drum must be at rest by timeout + period + ramp
    c2 = seen["clock"]
    until(lambda: seen["clock"] >= c2 + 1.0, publish=lambda: hoist.publish(Float64(data=0.5)))
    silent_from = seen["clock"]
    speeds = []
    until(lambda: seen["clock"] >= silent_from + 2.0,
          publish=lambda: speeds.append((seen["clock"], seen["drum_speed"])))
    result["speed_before"] = speeds[0][1]
    result["moving_until"] = max((t for t, v in speeds if abs(v) > 1e-9), default=silent_from) - silent_from
    # 3. NaN and out-of-range commands are dropped and counted
    for value in (float("nan"), 99.0, float("inf")):
        slew.publish(Float64(data=value))
        hoist.publish(Float64(data=value))
        spin(0.05)
    c3 = seen["clock"]
    until(lambda: seen["clock"] >= c3 + 1.5)
    result["dropped"] = int(seen["diag"].get("dropped_commands", "-1"))
    result["alive_after_bad"] = seen["clock"] > c3
    # 4. pause stops the clock, resume and reset bring it back to the initial state
    response = call(pause, SetBool.Request(data=True))
    result["pause_ok"] = response.success
    spin(0.3)
    p0 = seen["clock"]
    end = time.monotonic() + 1.0
    while time.monotonic() < end:
        spin()
    result["paused_advance"] = seen["clock"] - p0
    call(pause, SetBool.Request(data=False))
    z_before_reset = seen["z"]
    response = call(reset, Trigger.Request())
    result["reset_ok"] = response.success
    until(lambda: seen["clock"] is not None and seen["clock"] < 0.5)
    result["z_after_reset"] = seen["z"]
    result["z_before_reset"] = z_before_reset
    print(json.dumps(result))
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    reporting_errors(main)
