"""Client of tests/ros2_node/test_node_param_fuzz.py: a stream of generated parameter requests into the
node's parameter service, interleaved with ``~/reset`` (issue 23: the parameter service with extreme steps).

Usage: param_fuzz_client.py REQUESTS.json RESULTS.json.  REQUESTS lists
``{"op": "set", "atomic": bool, "params": [[name, type, value], ...]}`` (type a ParameterType number, value
as JSON; the strings "nan", "inf", "-inf" for non-finite doubles) and ``{"op": "reset"}``.  RESULTS gets
one JSON object: the names and descriptors the node lists, its values at start, and for every request the
answer, its wall time and every value after it (a reset: its answer and how far /clock went on after it).
The test asserts on it; this client only records (it stops at the first answer that does not come).
"""

from __future__ import annotations

import json
import math
import sys

import rclpy
from geometry_msgs.msg import PointStamped
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import (
    DescribeParameters,
    GetParameters,
    ListParameters,
    SetParameters,
    SetParametersAtomically,
)
from rclpy.qos import QoSProfile, ReliabilityPolicy
from ros_client import call_service, spin_until
from rosgraph_msgs.msg import Clock
from std_srvs.srv import Trigger

NS = "/crane_sim"
ANSWER_WALL = 30.0  # s: an answer later than this is a hang (the test's bound is tighter)
FIELDS = {ParameterType.PARAMETER_BOOL: "bool_value", ParameterType.PARAMETER_INTEGER: "integer_value",
          ParameterType.PARAMETER_DOUBLE: "double_value", ParameterType.PARAMETER_STRING: "string_value",
          ParameterType.PARAMETER_BYTE_ARRAY: "byte_array_value",
          ParameterType.PARAMETER_BOOL_ARRAY: "bool_array_value",
          ParameterType.PARAMETER_INTEGER_ARRAY: "integer_array_value",
          ParameterType.PARAMETER_DOUBLE_ARRAY: "double_array_value",
          ParameterType.PARAMETER_STRING_ARRAY: "string_array_value"}


def _double(x):
    return float(x) if not isinstance(x, str) else {"nan": math.nan, "inf": math.inf, "-inf": -math.inf}[x]


def value_msg(type_: int, value) -> ParameterValue:
    msg = ParameterValue(type=type_)
    field = FIELDS.get(type_)
    if field is None:  # NOT_SET, or a type number no ROS type has: the message carries only the number
        return msg
    if type_ == ParameterType.PARAMETER_DOUBLE:
        value = _double(value)
    elif type_ == ParameterType.PARAMETER_DOUBLE_ARRAY:
        value = [_double(x) for x in value]
    elif type_ == ParameterType.PARAMETER_BYTE_ARRAY:
        value = [bytes([b]) for b in value]
    setattr(msg, field, value)
    return msg


def _json_double(x: float):
    return x if math.isfinite(x) else ("nan" if math.isnan(x) else ("inf" if x > 0 else "-inf"))


def plain(value: ParameterValue) -> list:
    """[type, value] of a parameter value, JSON-safe (non-finite doubles as strings)."""
    field = FIELDS.get(value.type)
    if field is None:
        return [value.type, None]
    v = getattr(value, field)
    if value.type == ParameterType.PARAMETER_DOUBLE:
        v = _json_double(v)
    elif value.type == ParameterType.PARAMETER_DOUBLE_ARRAY:
        v = [_json_double(float(x)) for x in v]
    elif value.type == ParameterType.PARAMETER_BYTE_ARRAY:
        v = [b[0] if isinstance(b, bytes) else int(b) for b in v]
    elif value.type in (ParameterType.PARAMETER_BOOL_ARRAY, ParameterType.PARAMETER_INTEGER_ARRAY):
        v = [x.item() if hasattr(x, "item") else x for x in v]
    elif value.type == ParameterType.PARAMETER_STRING_ARRAY:
        v = list(v)
    return [value.type, v]


def main(requests_path: str, results_path: str) -> None:
    requests = json.loads(open(requests_path).read())
    rclpy.init()
    node = rclpy.create_node("crane_param_fuzz_client")
    seen: dict = {"clock": None, "clocks": 0}

    def on_clock(m):
        seen["clock"] = m.clock.sec + m.clock.nanosec * 1e-9
        seen["clocks"] += 1

    def on_load(m):
        seen["stamp"] = m.header.stamp.sec + m.header.stamp.nanosec * 1e-9
        seen["stamps"] += 1

    seen |= {"stamp": None, "stamps": 0}
    node.create_subscription(Clock, "/clock", on_clock, QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT))
    node.create_subscription(PointStamped, f"{NS}/load_position", on_load, 10)
    clients = {}

    def until(cond, wall=ANSWER_WALL):
        spin_until(node, cond, wall, period=0.01, what=f"no answer in {wall:g} s")

    def call(srv_type, name, request):
        if name not in clients:
            clients[name] = node.create_client(srv_type, f"{NS}/{name}")
        return call_service(node, clients[name], request, ANSWER_WALL, ready_wall=120.0, period=0.01,
                            what=f"no answer in {ANSWER_WALL:g} s")

    out: dict = {"requests": [], "error": None}
    try:
        until(lambda: seen["clocks"] > 0, wall=300.0)  # the node steps
        names = list(call(ListParameters, "list_parameters", ListParameters.Request())[0].result.names)
        descriptors = call(DescribeParameters, "describe_parameters", DescribeParameters.Request(names=names))[0]
        out["descriptors"] = {
            d.name: {"type": d.type, "read_only": d.read_only, "dynamic_typing": d.dynamic_typing,
                     "range": [[r.from_value, r.to_value] for r in d.floating_point_range],
                     "integer_range": [[r.from_value, r.to_value] for r in d.integer_range]}
            for d in descriptors.descriptors}

        def values():
            got, _ = call(GetParameters, "get_parameters", GetParameters.Request(names=names))
            return {n: plain(v) for n, v in zip(names, got.values, strict=True)}

        out["start"] = values()
        for req in requests:
            if req["op"] == "reset":
                answer, wall = call(Trigger, "reset", Trigger.Request())
                clock = values()["publish_clock"][1]

                def advances(count: str, latest: str) -> bool:
                    """Three more messages, then a later simulation time than the third's."""
                    n0 = seen[count]
                    try:
                        until(lambda: seen[count] >= n0 + 3, wall=ANSWER_WALL)
                        t0 = seen[latest]
                        until(lambda: seen[latest] > t0, wall=ANSWER_WALL)
                    except TimeoutError:
                        return False
                    return True

                # the node keeps stepping after the reset: ~/load_position's stamps and (when published) /clock
                out["requests"].append({"op": "reset", "success": answer.success, "message": answer.message,
                                        "wall": wall, "publishing": advances("stamps", "stamp"),
                                        "publish_clock": clock, "clock": clock and advances("clocks", "clock")})
                continue
            params = [Parameter(name=name, value=value_msg(type_, value)) for name, type_, value in req["params"]]
            if req["atomic"]:
                answer, wall = call(SetParametersAtomically, "set_parameters_atomically",
                                    SetParametersAtomically.Request(parameters=params))
                results = [[answer.result.successful, answer.result.reason]]
            else:
                answer, wall = call(SetParameters, "set_parameters", SetParameters.Request(parameters=params))
                results = [[r.successful, r.reason] for r in answer.results]
            out["requests"].append({"op": "set", "results": results, "wall": wall, "after": values()})
    except Exception as exc:  # noqa: BLE001 - recorded for the test, which fails with it
        out["error"] = repr(exc)
    with open(results_path, "w") as f:
        json.dump(out, f)
    print(json.dumps({"done": len(out["requests"]), "error": out["error"]}), flush=True)
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
