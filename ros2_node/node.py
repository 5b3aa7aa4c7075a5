"""The ROS 2 node ``crane_sim``: the core served over topics, logged to MCAP.

A wall timer advances the core every ``update_period`` by ``real_time_factor
x update_period`` of simulated time (0 = as fast as the core goes within the
period).  Commands are the per-input ``std_msgs/Float64`` topics ``~/<input>``;
the latest valid value is held, a topic silent for ``command_timeout`` counts
as 0, and a non-finite or out-of-range value is dropped with a throttled
warning and counted on ``/diagnostics``.  Every output goes out on
``~/<output>``, with ``~/joint_states``, ``~/load_position``, ``~/markers``,
``/clock`` and ``/diagnostics``; header stamps are simulation time.  Nothing
here computes physics.
"""

from __future__ import annotations

import math
import signal
import sys
import time
from typing import Any

import rclpy
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Point, PointStamped
from rcl_interfaces.msg import SetParametersResult
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message
from rclpy.signals import SignalHandlerOptions
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64
from std_srvs.srv import SetBool, Trigger
from visualization_msgs.msg import MarkerArray

import crane_model as cm
from crane_model.signals import INPUTS, OUTPUT_NAMES, PARAMETERS
from crane_model.simulate import MODEL_PARAMETERS, SIM_PARAMETERS, check_value
from crane_model.spec import spec_to_dict

from .mcap_log import APPLIED_NAME, McapLog, diagnostics, encode, joint_state, marker_array, stamp

NODE_NAME = "crane_sim"
# node parameters beyond the signal table's: (default, minimum, maximum); None = not a number
NODE_PARAMETERS: dict[str, tuple[Any, float | None, float | None]] = {
    "step_size": (0.001, 0.0, 0.1),
    "update_period": (0.01, 0.001, 1.0),
    "real_time_factor": (1.0, 0.0, 1000.0),
    "publish_clock": (True, None, None),
    "command_timeout": (0.5, 0.0, 3600.0),
    "mcap_path": ("", None, None),
}
RUNTIME_PARAMETERS = ("update_period", "real_time_factor", "publish_clock", "command_timeout")
LEVEL_OK, LEVEL_WARN, LEVEL_ERROR = 0, 1, 2  # diagnostic_msgs/DiagnosticStatus levels
WARN_EVERY = 2.0  # s of wall time between repeated warnings of one kind


def _time_msg(t: float) -> Time:
    s = stamp(t)
    return Time(sec=s["sec"], nanosec=s["nanosec"])


def check_node_parameter(name: str, value: Any) -> Any:
    """Validate one parameter of the node (signal-table ones through the core); returns the clean value."""
    if name in NODE_PARAMETERS:
        default, lo, hi = NODE_PARAMETERS[name]
        if isinstance(default, bool):
            if not isinstance(value, bool):
                raise cm.InputError(f"`{name}`: not a boolean, got {value!r}; expected true or false")
            return value
        if isinstance(default, str):
            if not isinstance(value, str):
                raise cm.InputError(f"`{name}`: not a string, got {value!r}; expected a file path or empty")
            return value
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) \
                or not lo <= value <= hi:
            raise cm.InputError(f"`{name}`: out of range, got {value!r}; expected a number from {lo:g} to {hi:g}")
        return float(value)
    if name in MODEL_PARAMETERS:
        if not isinstance(value, str):
            raise cm.InputError(f"`{name}`: not a string, got {value!r}")
        return value
    return check_value(name, value)


class CraneSimNode(Node):
    def __init__(self, **kwargs: Any):
        super().__init__(NODE_NAME, **kwargs)
        for sig in PARAMETERS:
            default = sig.default if sig.kind == "string" else float(sig.default)
            self.declare_parameter(sig.name, default)
        for name, (default, _, _) in NODE_PARAMETERS.items():
            self.declare_parameter(name, default)
        self.values = {}
        for name in [*(s.name for s in PARAMETERS), *NODE_PARAMETERS]:
            self.values[name] = check_node_parameter(name, self.get_parameter(name).value)
        self.pending: dict[str, Any] = {}  # accepted changes of core parameters, applied on ~/reset
        self.sim = self._make_simulator()
        self.add_on_set_parameters_callback(self._on_set_parameters)

        self.last_command: dict[str, tuple[float, float]] = {}  # name -> (value, wall time received)
        self.dropped: dict[str, int] = {s.name: 0 for s in INPUTS}
        self._warned: dict[str, float] = {}
        self.paused = False
        self.failure: str | None = None
        self.behind = 0
        self.updates = 0
        self.applied: dict[str, float] = {}
        self.schedule: list[tuple[float, dict[str, float]]] = []
        self.resets = 0
        self.log: McapLog | None = None
        if self.values["mcap_path"]:
            self.log = McapLog(self.values["mcap_path"], self._metadata())

        self.pub = {name: self.create_publisher(Float64, f"~/{name}", 10) for name in OUTPUT_NAMES}
        self.joint_pub = self.create_publisher(JointState, "~/joint_states", 10)
        self.load_pub = self.create_publisher(PointStamped, "~/load_position", 10)
        self.marker_pub = self.create_publisher(MarkerArray, "~/markers", 10)
        self.clock_pub = self.create_publisher(Clock, "/clock", QoSProfile(depth=10,
                                                                          reliability=ReliabilityPolicy.BEST_EFFORT))
        self.diag_pub = self.create_publisher(DiagnosticArray, "/diagnostics", 10)
        for sig in INPUTS:
            self.create_subscription(Float64, f"~/{sig.name}", lambda msg, s=sig: self._on_command(s, msg), 10)
        self.create_service(Trigger, "~/reset", self._on_reset)
        self.create_service(SetBool, "~/pause", self._on_pause)
        self.timer = self.create_timer(self.values["update_period"], self._on_timer)
        self._publish(self.sim.outputs())
        self.get_logger().info(f"{self.sim.model.name}: static state at t = 0; stepping every "
                               f"{self.values['update_period']:g} s at real-time factor "
                               f"{self.values['real_time_factor']:g}")

    # --- set-up
    def _make_simulator(self) -> cm.Simulator:
        v = self.values
        spec = cm.load_spec(v["spec_file"] or None)
        model = cm.compile_model(spec, v["discretization"], pedestal_model=v["pedestal_model"])
        params = {name: v[name] for name in SIM_PARAMETERS}
        if v["step_size"] != NODE_PARAMETERS["step_size"][0]:
            params["internal_step"] = v["step_size"]  # step_size is the node's name for internal_step
        return cm.Simulator(model, **params)

    def _metadata(self) -> dict[str, Any]:
        return {
            "source": "crane_sim node",
            "discretization": self.sim.model.discretization.name,
            "pedestal_model": self.sim.model.pedestal_model,
            "parameters": {name: self.values[name] for name in SIM_PARAMETERS}
            | {"internal_step": self.sim.internal_step},
            "output_step": self.values["real_time_factor"] * self.values["update_period"] or None,
            "spec": spec_to_dict(self.sim.model.spec),
        }

    def _on_set_parameters(self, params) -> SetParametersResult:
        accepted = {}
        for p in params:
            if p.name not in self.values:
                continue
            try:
                accepted[p.name] = check_node_parameter(p.name, p.value)
            except cm.CraneError as err:
                return SetParametersResult(successful=False, reason=str(err))
        for name, value in accepted.items():
            if name in RUNTIME_PARAMETERS:
                self.values[name] = value
                if name == "update_period":
                    self.timer.cancel()
                    self.timer = self.create_timer(value, self._on_timer)
            else:
                self.pending[name] = value  # takes effect on ~/reset
        return SetParametersResult(successful=True)

    # --- commands
    def _warn(self, kind: str, text: str) -> None:
        now = time.monotonic()
        if now - self._warned.get(kind, -math.inf) >= WARN_EVERY:
            self._warned[kind] = now
            self.get_logger().warning(text)

    def _on_command(self, sig, msg: Float64) -> None:
        value = msg.data
        try:
            value = check_value(sig.name, value)
        except cm.InputError as err:
            self.dropped[sig.name] += 1
            self._warn(sig.name, f"dropped a command: {err} ({self.dropped[sig.name]} dropped so far)")
            return
        self.last_command[sig.name] = (value, time.monotonic())
        if self.log is not None:
            self.log.write_float64([(sig.name, value)], self.sim.t)

    def _commands(self, now: float) -> dict[str, float]:
        timeout = self.values["command_timeout"]
        return {sig.name: (self.last_command[sig.name][0]
                           if sig.name in self.last_command and now - self.last_command[sig.name][1] <= timeout
                           else 0.0)
                for sig in INPUTS}

    # --- stepping
    def _on_timer(self) -> None:
        self.updates += 1
        if self.paused or self.failure is not None:
            if self.failure is not None:  # the last good state stays on the topics
                self._publish(self.last_outputs)
            if self.updates % 100 == 0:
                self._diagnostics()
            return
        start = time.monotonic()
        period = self.values["update_period"]
        rtf = self.values["real_time_factor"]
        commands = self._commands(start)
        changed = {k: v for k, v in commands.items() if self.applied.get(k) != v}
        if changed:  # what the core is given, when: replay --resimulate runs it again from this
            self.schedule.append((self.sim.t, changed))
            self.applied.update(changed)
        try:
            if rtf > 0.0:
                out = self.sim.advance(self.sim.t + rtf * period, **commands)
            else:  # as fast as the core goes, within the update period
                chunk = 10.0 * self.sim.internal_step
                out = self.sim.advance(self.sim.t + chunk, **commands)
                while time.monotonic() - start < 0.8 * period:
                    out = self.sim.advance(self.sim.t + chunk)
        except cm.StepError as err:
            self.failure = str(err)
            self.get_logger().error(f"stepping stopped: {err}; the last good state stays published")
            self._diagnostics()
            self.close_log()
            return
        if rtf > 0.0 and time.monotonic() - start > period:
            self.behind += 1
        self._publish(out)
        if self.updates % max(1, round(1.0 / period)) == 0:
            self._diagnostics()

    def _publish(self, out: dict[str, Any]) -> None:
        self.last_outputs = out
        t = self.sim.t
        log = self.log
        for name in OUTPUT_NAMES:
            self.pub[name].publish(Float64(data=float(out[name])))
        if log is not None:
            log.write_float64(((name, out[name]) for name in OUTPUT_NAMES), t)
        stamp_msg = _time_msg(t)
        if self.values["publish_clock"]:
            self.clock_pub.publish(Clock(clock=stamp_msg))
            if log is not None:
                log.write_clock(t)
        point = PointStamped()
        point.header.stamp = stamp_msg
        point.header.frame_id = "world"
        point.point = Point(x=float(out["load_x"]), y=float(out["load_y"]), z=float(out["load_z"]))
        self.load_pub.publish(point)
        if log is not None:
            log.write_load_position(t, point.point.x, point.point.y, point.point.z)
        self._publish_joints(t)
        if self.updates % 10 == 0:
            self._publish_markers()

    def _publish_built(self, publisher, topic_name: str, type_name: str, message: dict[str, Any]) -> None:
        """Publish and log a message built as a dict by ``mcap_log`` (one builder for the node and the run log)."""
        data = encode(type_name, message)
        publisher.publish(deserialize_message(data, publisher.msg_type))
        if self.log is not None:
            self.log.write_serialized(topic_name, type_name, data, self.sim.t)

    def _publish_joints(self, t: float) -> None:
        model = self.sim.model
        self._publish_built(self.joint_pub, f"/{NODE_NAME}/joint_states", "sensor_msgs/msg/JointState",
                            joint_state(list(model.coordinate_names), self.sim.y, model.n_struct,
                                        self.sim.workspace.stiffness, t))

    def _publish_markers(self) -> None:
        self._publish_built(self.marker_pub, f"/{NODE_NAME}/markers", "visualization_msgs/msg/MarkerArray",
                            marker_array(self.sim.geometry(), self.sim.t))

    def _diagnostics(self) -> None:
        if self.failure is not None:
            level, message = LEVEL_ERROR, f"stepping stopped: {self.failure}"
        elif self.behind:
            level = LEVEL_WARN
            message = f"the core cannot keep up with the real-time factor ({self.behind} late updates)"
        else:
            level, message = LEVEL_OK, "paused" if self.paused else "running"
        values = {"sim_time": f"{self.sim.t:.6f}", "late_updates": str(self.behind),
                  "paused": str(self.paused).lower()}
        values |= {f"dropped_{name}": str(n) for name, n in self.dropped.items() if n}
        values["dropped_commands"] = str(sum(self.dropped.values()))
        self._publish_built(self.diag_pub, "/diagnostics", "diagnostic_msgs/msg/DiagnosticArray",
                            diagnostics(self.sim.t, self.sim.model.name, level, message, values))

    # --- services
    def _on_reset(self, _request, response):
        try:
            if self.pending:
                self.values.update(self.pending)
                self.pending.clear()
                self.sim = self._make_simulator()
            else:
                self.sim.reset()
        except cm.CraneError as err:
            response.success, response.message = False, f"reset failed, state kept: {err}"
            return response
        self.failure = None
        self.last_command.clear()
        self.resets += 1
        self._publish(self.sim.outputs())
        response.success, response.message = True, "back to the initial static state"
        return response

    def _on_pause(self, request, response):
        self.paused = bool(request.data)
        response.success, response.message = True, "paused" if self.paused else "running"
        return response

    def close_log(self) -> None:
        if self.log is not None:
            self.log.add_metadata(APPLIED_NAME, {"applied_schedule": self.schedule, "resets": self.resets,
                                                 "t_end": self.sim.t})
            self.log.close()
            self.log = None


def main(args: list[str] | None = None) -> int:
    """``crane-sim node [--ros-args ...]``: run the node until Ctrl-C or SIGTERM."""
    # Ctrl-C and SIGTERM only raise a flag: the callback running then finishes (a message being
    # logged is never cut in half), the loop ends, and the log is closed in order
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    stop = []
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.append(True))
    node = None
    try:
        node = CraneSimNode()
        while not stop and rclpy.ok():
            rclpy.spin_once(node, timeout_sec=0.05)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except cm.CraneError as err:
        print(f"crane-sim: node: {err}", file=sys.stderr)
        return 2
    finally:
        if node is not None:
            node.close_log()
            node.destroy_node()
        rclpy.try_shutdown()
    return 0
