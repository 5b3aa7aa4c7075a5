"""A controller of tests/ros2_node/test_two_cranes.py: drives one crane_sim node by its namespace.

Usage: crane_controller.py NAMESPACE (array|float) SPEED [--lifecycle].  With --lifecycle it first
takes the node through configure and activate (checking that an inactive node does not step), at the
end through deactivate and cleanup.  It hoists at SPEED m/s for 2 s of the node's simulated time,
through ~/velocity_controller/commands (array) or ~/hoist_speed_cmd (float), and prints one JSON
object: the rise of the load and what it saw of the lifecycle.
"""

from __future__ import annotations

import json
import sys
import time

import rclpy
from lifecycle_msgs.msg import Transition
from lifecycle_msgs.srv import ChangeState, GetState
from nav_msgs.msg import Odometry
from std_msgs.msg import Float64, Float64MultiArray


def main(ns: str, mode: str, speed: float, lifecycle: bool) -> None:
    rclpy.init()
    node = rclpy.create_node("controller", namespace=ns)
    base = f"{ns}/crane_sim"
    seen: dict = {"t": None, "z": None, "n": 0}

    def on_odom(msg: Odometry):
        seen["t"] = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
        seen["z"] = msg.pose.pose.position.z
        seen["n"] += 1

    node.create_subscription(Odometry, f"{base}/out/load_odometry", on_odom, 10)
    array = node.create_publisher(Float64MultiArray, f"{base}/velocity_controller/commands", 10)
    hoist = node.create_publisher(Float64, f"{base}/hoist_speed_cmd", 10)

    def spin_for(seconds: float):
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            rclpy.spin_once(node, timeout_sec=0.02)

    def until(cond, wall=60.0, publish=None):
        start = time.monotonic()
        while not cond():
            if time.monotonic() - start > wall:
                raise TimeoutError(f"{base} did not answer in time")
            if publish is not None:
                publish()
            rclpy.spin_once(node, timeout_sec=0.02)

    def call(client, request):
        until(client.service_is_ready, wall=30.0)
        future = client.call_async(request)
        until(future.done, wall=60.0)
        return future.result()

    result: dict = {}
    if lifecycle:
        get_state = node.create_client(GetState, f"{base}/get_state")
        change = node.create_client(ChangeState, f"{base}/change_state")

        def transition(tid: int) -> bool:
            return call(change, ChangeState.Request(transition=Transition(id=tid))).success

        def state() -> str:
            return call(get_state, GetState.Request()).current_state.label

        result["start_state"] = state()
        spin_for(1.0)
        result["unconfigured_messages"] = seen["n"]
        result["configure"] = transition(Transition.TRANSITION_CONFIGURE)
        result["configured_state"] = state()
        spin_for(1.0)
        result["inactive_time"] = seen["t"]  # the static state published at configure, or None
        result["activate"] = transition(Transition.TRANSITION_ACTIVATE)
    until(lambda: seen["t"] is not None and seen["t"] > 0.1)
    t0, z0 = seen["t"], seen["z"]

    def command(value: float):
        if mode == "array":
            array.publish(Float64MultiArray(data=[0.0, 0.0, value]))
        else:
            hoist.publish(Float64(data=value))

    until(lambda: seen["t"] >= t0 + 2.0, publish=lambda: command(speed))
    t1 = seen["t"]
    until(lambda: seen["t"] >= t1 + 1.0, publish=lambda: command(0.0))
    result["rise"] = seen["z"] - z0
    if lifecycle:
        result["deactivate"] = transition(Transition.TRANSITION_DEACTIVATE)
        spin_for(0.3)
        t_paused = seen["t"]
        spin_for(1.0)
        result["paused_advance"] = seen["t"] - t_paused
        result["cleanup"] = transition(Transition.TRANSITION_CLEANUP)
        result["end_state"] = state()
    print(json.dumps(result), flush=True)
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    try:
        main(sys.argv[1], sys.argv[2], float(sys.argv[3]), "--lifecycle" in sys.argv[4:])
    except Exception as exc:  # noqa: BLE001 - report to the test, which fails with it
        print(json.dumps({"error": repr(exc)}), flush=True)
        sys.exit(1)
