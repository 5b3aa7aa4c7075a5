"""Client of tests/ros2_node/test_node_stop.py: extreme steps through the node's parameter service,
then ~/reset (issue 23, defect 2). Prints one JSON object with the answers and their wall times."""

from __future__ import annotations

import json
import sys
import time

import rclpy
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
from ros_client import call_service, spin_until
from std_msgs.msg import Float64
from std_srvs.srv import Trigger

NS = "/crane_sim"
TRIALS = [("internal_step", 1e-9), ("step_size", 1e-9), ("internal_step", 1e-12), ("internal_step", 1e-6),
          ("real_time_factor", 1000.0), ("update_period", 1.0)]


def send_and_leave(name: str, value: str) -> None:
    """``stop_client.py --send NAME VALUE``: once the node publishes, send one string parameter and
    exit without waiting for the answer (the node is then busy with it: a long build)."""
    rclpy.init()
    node = rclpy.create_node("crane_send_client")
    seen = {"force": 0}
    node.create_subscription(Float64, f"{NS}/hoist_rope_force", lambda m: seen.__setitem__("force", 1), 10)
    start = time.monotonic()
    while not seen["force"] and time.monotonic() - start < 300:
        rclpy.spin_once(node, timeout_sec=0.05)
    client = node.create_client(SetParameters, f"{NS}/set_parameters")
    client.wait_for_service(timeout_sec=60)
    client.call_async(SetParameters.Request(parameters=[Parameter(name=name, value=ParameterValue(
        type=ParameterType.PARAMETER_STRING, string_value=value))]))
    end = time.monotonic() + 1.0  # the request on its way
    while time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.05)
    print(json.dumps({"sent": [name, value]}), flush=True)
    node.destroy_node()
    rclpy.shutdown()


def main() -> None:
    if sys.argv[1:2] == ["--send"]:
        return send_and_leave(sys.argv[2], sys.argv[3])
    rclpy.init()
    node = rclpy.create_node("crane_stop_client")
    seen: dict = {"force": 0}
    node.create_subscription(Float64, f"{NS}/hoist_rope_force", lambda m: seen.__setitem__("force", seen["force"] + 1),
                             10)

    def until(cond, wall=30.0):
        spin_until(node, cond, wall)

    def call(srv_type, name, request):
        return call_service(node, node.create_client(srv_type, f"{NS}/{name}"), request)

    result: dict = {"set": []}
    until(lambda: seen["force"] > 0, wall=120.0)
    for name, value in TRIALS:
        request = SetParameters.Request(parameters=[Parameter(name=name, value=ParameterValue(
            type=ParameterType.PARAMETER_DOUBLE, double_value=value))])
        answer, _ = call(SetParameters, "set_parameters", request)
        result["set"].append([name, value, answer.results[0].successful, answer.results[0].reason])
    answer, wall = call(Trigger, "reset", Trigger.Request())
    result["reset"] = [answer.success, answer.message, wall]
    before = seen["force"]
    until(lambda: seen["force"] >= before + 5)  # still publishing after the reset
    result["published_after_reset"] = seen["force"] - before
    print(json.dumps(result), flush=True)
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    main()
