"""Parameter client of tests/ros2_node/test_node.py: what `ros2 param get/set/describe` would do.

Usage: param_client.py TRIALS.json, where the file lists [name, value] pairs to set one at a time,
as `ros2 param set` does (a Python int goes out as an INTEGER, as `ros2 param set ... 8000` sends
it).  Prints one JSON object with what it saw; the test asserts on it.
"""

from __future__ import annotations

import json
import sys

import rclpy
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import DescribeParameters, GetParameters, ListParameters, SetParameters
from rclpy.qos import QoSProfile, ReliabilityPolicy
from ros_client import call_service, reporting_errors, spin_until
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Float64
from std_srvs.srv import Trigger

NS = "/crane_sim"


def value_msg(value) -> ParameterValue:
    if isinstance(value, bool):
        return ParameterValue(type=ParameterType.PARAMETER_BOOL, bool_value=value)
    if isinstance(value, int):
        return ParameterValue(type=ParameterType.PARAMETER_INTEGER, integer_value=value)
    if isinstance(value, float):
        return ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=value)
    return ParameterValue(type=ParameterType.PARAMETER_STRING, string_value=value)


def plain(value: ParameterValue) -> list:
    """[type, value] of a parameter value."""
    field = {ParameterType.PARAMETER_BOOL: "bool_value", ParameterType.PARAMETER_INTEGER: "integer_value",
             ParameterType.PARAMETER_DOUBLE: "double_value", ParameterType.PARAMETER_STRING: "string_value"}
    return [value.type, getattr(value, field[value.type]) if value.type in field else None]


def main(trials_path: str) -> None:
    trials = json.loads(open(trials_path).read())
    rclpy.init()
    node = rclpy.create_node("crane_param_client")
    seen: dict = {"clock": None, "force": None}
    node.create_subscription(Clock, "/clock", lambda m: seen.__setitem__("clock", m.clock.sec + m.clock.nanosec * 1e-9),
                             QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT))
    node.create_subscription(Float64, f"{NS}/hoist_rope_force", lambda m: seen.__setitem__("force", m.data), 10)

    def until(cond, wall=30.0):
        spin_until(node, cond, wall)

    def call(srv_type, name, request):
        return call_service(node, node.create_client(srv_type, f"{NS}/{name}"), request)[0]

    result: dict = {}
    # 1. the clock advances (the node runs with use_sim_time:=true)
    until(lambda: seen["clock"] is not None and seen["force"] is not None)
    c0 = seen["clock"]
    until(lambda: seen["clock"] >= c0 + 1.0)
    result["clock_advanced"] = seen["clock"] - c0
    result["force_start"] = seen["force"]
    # 2. the start values, as `ros2 param get` sees them, and every descriptor (`ros2 param describe`)
    names = call(ListParameters, "list_parameters", ListParameters.Request()).result.names
    got = call(GetParameters, "get_parameters", GetParameters.Request(names=list(names))).values
    result["start"] = {name: plain(v) for name, v in zip(names, got, strict=True)}
    descriptors = call(DescribeParameters, "describe_parameters", DescribeParameters.Request(names=list(names)))
    result["descriptors"] = {
        d.name: {"type": d.type, "description": d.description, "additional_constraints": d.additional_constraints,
                 "read_only": d.read_only,
                 "range": [[r.from_value, r.to_value] for r in d.floating_point_range]}
        for d in descriptors.descriptors
    }
    # 3. `ros2 param set`, one parameter per call
    result["set"] = []
    for name, value in trials:
        response = call(SetParameters, "set_parameters",
                        SetParameters.Request(parameters=[Parameter(name=name, value=value_msg(value))]))
        r = response.results[0]
        result["set"].append([name, value, r.successful, r.reason])
    got = call(GetParameters, "get_parameters", GetParameters.Request(names=list(names))).values
    result["after"] = {name: plain(v) for name, v in zip(names, got, strict=True)}
    # 4. the accepted model changes wait for ~/reset
    c1 = seen["clock"]
    until(lambda: seen["clock"] >= c1 + 0.2)
    result["force_before_reset"] = seen["force"]
    response = call(Trigger, "reset", Trigger.Request())
    result["reset"] = [response.success, response.message]
    if response.success:
        until(lambda: seen["clock"] < 0.5)
        until(lambda: seen["clock"] >= 0.1)
    result["force_after_reset"] = seen["force"]
    print(json.dumps(result))
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    reporting_errors(main, sys.argv[1])
