"""The ROS 2 node ``crane_sim``: the core served over topics, logged to MCAP.

A timer on the steady (wall) clock advances the core every ``update_period``
by ``real_time_factor x update_period`` of simulated time (0 = as fast as the
core goes within the period); the node is the clock source, so
``use_sim_time`` is warned about and ignored for stepping.  Every parameter is
declared with a descriptor (meaning, unit, range or choices); real ones take
integers; a bad value is refused with the reason at start (exit status 2) and
when set.  Commands are the per-input ``std_msgs/Float64`` topics
``~/<input>``; the latest valid value is held, a topic silent for
``command_timeout`` counts as 0, and a non-finite or out-of-range value is
dropped with a throttled warning and counted on ``/diagnostics``.  Every
output goes out on ``~/<output>``, with ``~/joint_states``,
``~/load_position``, ``~/base_wrench`` (in the base's own axes), ``~/markers``,
``/clock`` and ``/diagnostics``; header stamps are simulation time.  Nothing here computes physics.

Beside them the standard messages (``std_messages``): ``~/velocity_controller/commands``
(``std_msgs/Float64MultiArray``, ros2_control's form, validated as the per-drive topics),
``~/in/base_odometry`` and ``~/in/base_accel`` (the base motion; a silent source is extrapolated
for ``command_timeout``, then its last pose is held at rest, never 0) and the ``~/out/`` topics.
``crane-sim node --lifecycle`` (or ``-p lifecycle:=true``) makes it a lifecycle node
(:class:`CraneSimLifecycleNode`); the plain node (:class:`CraneSimNode`) stays the default.
"""

from __future__ import annotations

import dataclasses
import math
import signal
import sys
import time
from collections import deque
from typing import Any

import numpy as np
import rclpy
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import AccelStamped, Point, PointStamped, WrenchStamped
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor, ParameterType, SetParametersResult
from rcl_interfaces.srv import SetParameters, SetParametersAtomically
from rclpy.clock import Clock as RosClock
from rclpy.clock import ClockType
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.lifecycle import LifecycleNode, State, TransitionCallbackReturn
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.publisher import Publisher
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.service import Service
from rclpy.signals import SignalHandlerOptions
from rclpy.subscription import Subscription
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool, Float64, Float64MultiArray
from std_srvs.srv import SetBool, Trigger
from visualization_msgs.msg import MarkerArray

import crane_model as cm
from crane_model.api.base_pose import base_inputs, rotation, rpy_from_quaternion
from crane_model.api.build import build_simulator, spec_for
from crane_model.api.discretization import MAX_SDES
from crane_model.api.run_record import RunRecord, make_record
from crane_model.api.simulate import check_value
from crane_model.signals import (
    BASE_DOFS,
    BY_NAME,
    INPUTS,
    LIMIT_MESSAGES,
    OUTPUT_NAMES,
    PARAMETER_NAMES,
    PARAMETERS,
    Signal,
)

from .frames import element_frames, frame_tree
from .mcap_log import (
    APPLIED_NAME,
    BASE_FRAME,
    TF,
    McapLog,
    diagnostics,
    encode,
    joint_state,
    marker_array,
    tf_message,
    topic,
)
from .node_parameters import ALIASES, NODE_PARAMETERS, READ_ONLY_PARAMETERS, RUNTIME_PARAMETERS
from .std_messages import (
    BOOL,
    IN_ACCEL,
    IN_ODOMETRY,
    JOINT_STATE,
    ODOMETRY,
    OUT_TOPICS,
    VELOCITY_COMMANDS,
    VELOCITY_JOINTS,
    WORLD_FRAME,
    WRENCH,
    base_wrench,
    joints_only,
    out_messages,
    parse_joint_order,
    stamp,
)

NODE_NAME = "crane_sim"
# the RK4 steps one timer tick may take (one compiled call, ~8 us a step: 0.15 s of wall time, under a
# second on a machine loaded 3x): real time at the paper's 1 ms and 10 ms updates is 10 of them, and
# real_time_factor = 1000 at 1 ms and 10 ms updates 10,000 (issue 23, defect 2)
MAX_TICK_STEPS = 20_000
# the slowest real time a positive real_time_factor may ask for: 1 s of simulation in 17 min of wall time. A
# smaller one advanced by less than a nanosecond per update (the stamps' resolution) or by nothing at all
# (5e-324 x 0.01 s added to t is t): the node looked frozen (issue 23's long fuzz of its parameters)
MIN_REAL_TIME_FACTOR = 1.0e-3
# the wall time one update may take, whatever an RK4 step costs: MAX_TICK_STEPS counts steps, but a step of
# K10W10J10 costs ~0.4 ms and one of K40W40J40 ~15 ms (20,000 of them: 8 s and 300 s in one compiled call,
# SIGTERM unseen), so an update runs in slices of about SLICE_WALL s and stops after TICK_WALL s, short of
# its target: the simulation then runs slower than real_time_factor and /diagnostics says so (late updates)
TICK_WALL = 0.5
SLICE_WALL = 0.05
FIRST_SLICE_STEPS = 16  # steps of the first slice of a simulator, before its cost per step is known


# the node's parameters beyond the signal table's (ros2_node.node_parameters: stated without rclpy, so
# `crane-sim node --help` prints them without joining DDS)
ALL_PARAMETERS = (*PARAMETERS, *NODE_PARAMETERS)
NODE_BY_NAME = {sig.name: sig for sig in NODE_PARAMETERS}
REAL_PARAMETERS = frozenset(sig.name for sig in ALL_PARAMETERS if sig.kind == "real")
# what `ros2 param describe` shows for strings that have no list of choices
STRING_CONSTRAINTS = {
    "discretization": f"KxWyJz with x, y, z whole numbers from 0 to {MAX_SDES} (e.g. K3W3J3); 0 = rigid",
    "spec_file": "empty, or the path of a readable crane spec TOML (loaded when set)",
    "mcap_path": "empty, or the path of the MCAP file to write",
    "velocity_controller_joints": f"one to three of {', '.join(VELOCITY_JOINTS)}, comma-separated, each once",
}
LEVEL_OK, LEVEL_WARN, LEVEL_ERROR = 0, 1, 2  # diagnostic_msgs/DiagnosticStatus levels
WARN_EVERY = 2.0  # s of wall time between repeated warnings of one kind
FLUSH_EVERY = 2.0  # s of wall time between two flushes of the log (what a kill can lose; each flush
# is a chunk whose index the MCAP writer keeps for the summary, ~4 kB: 2 s is ~7 MiB an hour)
LATE_WINDOW = 10.0  # s of wall time over which late updates count for /diagnostics
LATE_SHARE = 0.05  # the share of late updates in that window beyond which the node cannot keep up


class LateUpdates:
    """Updates that took longer than the update period: the total, and those of the last
    ``window`` s of wall time, which alone decide whether the node keeps up now (one slow
    update at start does not leave /diagnostics at WARN for the rest of the run)."""

    def __init__(self, window: float = LATE_WINDOW, share: float = LATE_SHARE):
        self.window, self.share = window, share
        self.total = 0
        self._recent: deque[tuple[float, bool]] = deque()  # (wall time, late) of the window's updates

    def add(self, now: float, late: bool) -> None:
        self.total += late
        self._recent.append((now, late))
        self._forget(now)

    def _forget(self, now: float) -> None:
        while self._recent and self._recent[0][0] < now - self.window:
            self._recent.popleft()

    def recent(self, now: float) -> int:
        self._forget(now)
        return sum(late for _, late in self._recent)

    def updates(self, now: float) -> int:
        self._forget(now)
        return len(self._recent)

    def behind(self, now: float) -> bool:
        late = self.recent(now)
        return late > 0 and late > self.share * len(self._recent)


VALUE_TYPES = frozenset(t.value for t in Parameter.Type)  # the type numbers of rcl_interfaces/ParameterValue
STD_INPUTS = (VELOCITY_COMMANDS, IN_ODOMETRY, IN_ACCEL)
STD_TYPES = {JOINT_STATE: JointState, WRENCH: WrenchStamped, ODOMETRY: Odometry, BOOL: Bool}
BASE_POSES = frozenset(f"base_{dof}" for dof in BASE_DOFS)


def _vector(v) -> np.ndarray:
    return np.array([v.x, v.y, v.z], dtype=float)


def odometry_state(msg: Odometry) -> tuple[np.ndarray, tuple[float, ...], np.ndarray, np.ndarray]:
    """The base's pose, velocity and angular velocity in {0} from ``~/in/base_odometry``: frame
    ``world`` (or empty), child ``crane_base`` (or empty), the twist in the child's axes as
    nav_msgs/Odometry has it.  ValueError says what is wrong."""
    if msg.header.frame_id not in (WORLD_FRAME, ""):
        raise ValueError(f"header.frame_id {msg.header.frame_id!r}: expected {WORLD_FRAME!r}")
    if msg.child_frame_id not in (BASE_FRAME, ""):
        raise ValueError(f"child_frame_id {msg.child_frame_id!r}: expected {BASE_FRAME!r}")
    o = msg.pose.pose.orientation
    quat = (o.x, o.y, o.z, o.w)
    R = rotation(*rpy_from_quaternion(*quat))
    return (_vector(msg.pose.pose.position), quat, R @ _vector(msg.twist.twist.linear),
            R @ _vector(msg.twist.twist.angular))


def accel_world(msg: AccelStamped, state) -> tuple[np.ndarray, np.ndarray]:
    """The base's acceleration and angular acceleration in {0} from ``~/in/base_accel``: frame
    ``world``, or ``crane_base`` (or empty) for the base's own axes, turned by its last pose."""
    lin, ang = _vector(msg.accel.linear), _vector(msg.accel.angular)
    if msg.header.frame_id == WORLD_FRAME:
        return lin, ang
    if msg.header.frame_id not in (BASE_FRAME, ""):
        raise ValueError(f"header.frame_id {msg.header.frame_id!r}: expected {WORLD_FRAME!r} or {BASE_FRAME!r}")
    R = rotation(*rpy_from_quaternion(*state[1]))
    return R @ lin, R @ ang


@dataclasses.dataclass(frozen=True)
class BaseSource:
    """The last base motion of ~/in/base_odometry (and ~/in/base_accel): the state (position,
    quaternion, velocity, angular velocity in {0}), the acceleration, the simulation time of the pose
    and the wall times they came."""

    state: tuple
    accel: tuple | None
    t: float
    wall: float
    accel_wall: float | None = None

    def inputs(self, with_accel: bool = True) -> dict[str, float]:
        accel = self.accel if with_accel and self.accel is not None else ((0.0,) * 3, (0.0,) * 3)
        return base_inputs(*self.state, *accel)

    def check(self) -> None:
        """Every base input in its range (the signal table's check, InputError naming it)."""
        for name, value in self.inputs().items():
            check_value(name, value)

    def extrapolated(self, t: float, with_accel: bool) -> dict[str, float]:
        """The base inputs at simulation time t, from the pose with its rates and accelerations held
        (constant acceleration), each kept within its range."""
        b = self.inputs(with_accel)
        dt = max(0.0, t - self.t)
        out = {}
        for dof in BASE_DOFS:
            x, v, a = b[f"base_{dof}"], b[f"base_{dof}_dot"], b[f"base_{dof}_ddot"]
            for name, value in ((f"base_{dof}", x + v * dt + 0.5 * a * dt * dt), (f"base_{dof}_dot", v + a * dt),
                                (f"base_{dof}_ddot", a)):
                sig = BY_NAME[name]
                out[name] = min(max(value, sig.minimum), sig.maximum)
        return out

    def held(self, applied: dict[str, float]) -> dict[str, float]:
        """At rest in the last pose applied."""
        b = self.inputs(False)
        out = {}
        for dof in BASE_DOFS:
            out[f"base_{dof}"] = applied.get(f"base_{dof}", b[f"base_{dof}"])
            out[f"base_{dof}_dot"] = out[f"base_{dof}_ddot"] = 0.0
        return out


def _time_msg(t: float) -> Time:
    s = stamp(t)
    return Time(sec=s["sec"], nanosec=s["nanosec"])


def parameter_descriptor(sig: Signal) -> ParameterDescriptor:
    """What ``ros2 param describe`` shows: meaning and unit, when a change applies, the allowed values."""
    unit = f", in {sig.unit}" if sig.unit not in ("", "1") else ""
    if sig.name in READ_ONLY_PARAMETERS:
        when = "read-only: set it at start (-p or --params-file)"
    elif sig.name in RUNTIME_PARAMETERS:
        when = "a change takes effect at once"
    else:
        when = "a change is checked at once and applies at the next ~/reset"
    d = ParameterDescriptor(name=sig.name, description=f"{sig.description}{unit}; {when}",
                            read_only=sig.name in READ_ONLY_PARAMETERS)
    if sig.kind == "real":
        d.type = ParameterType.PARAMETER_DOUBLE
        d.floating_point_range = [FloatingPointRange(from_value=float(sig.minimum), to_value=float(sig.maximum))]
        d.additional_constraints = (f"a number from {sig.minimum:g} to {sig.maximum:g}"
                                    f"{' ' + sig.unit if unit else ''}; an integer is taken as a float")
    elif sig.kind == "bool":
        d.type = ParameterType.PARAMETER_BOOL
        d.additional_constraints = "true or false"
    else:
        d.type = ParameterType.PARAMETER_STRING
        d.additional_constraints = STRING_CONSTRAINTS.get(sig.name) or sig.expected()
    return d


def check_node_parameter(name: str, value: Any) -> Any:
    """Validate one parameter of the node on its own; returns the clean value (a float for a real one).

    The model's parameters are checked by what uses them: the discretization is parsed, the spec
    file loaded.  Whether they work together is checked by building the simulator (the node does).
    """
    if name == "discretization":
        cm.parse_discretization(value)  # raises with the reason for e.g. "K9"
        return value
    if name == "spec_file":
        if not isinstance(value, str):
            raise cm.InputError(f"`spec_file`: not a string, got {value!r}; expected {STRING_CONSTRAINTS[name]}")
        if value:
            spec_for(value)  # the builder's own loading: raises naming spec_file, the file's problems
        return value
    if name == "velocity_controller_joints":
        try:
            parse_joint_order(value) if isinstance(value, str) else parse_joint_order("")
        except ValueError as err:
            raise cm.InputError(f"`{name}`: {err}, got {value!r}") from None
        return value
    sig = NODE_BY_NAME.get(name)
    if sig is None:
        return check_value(name, value)  # the signal table's own check (range, choices)
    if name in ALIASES:  # the table's check of the parameter it names (the steps per second), in its name
        try:
            check_value(ALIASES[name], value)
        except cm.InputError as err:
            raise cm.InputError(str(err).replace(f"`{ALIASES[name]}`", f"`{name}`", 1)) from None
    if sig.kind == "bool":
        if not isinstance(value, bool):
            raise cm.InputError(f"`{name}`: not a boolean, got {value!r}; expected true or false")
        return value
    if sig.kind == "string":
        if not isinstance(value, str):
            raise cm.InputError(f"`{name}`: not a string, got {value!r}; expected {STRING_CONSTRAINTS[name]}")
        return value
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) \
            or not sig.minimum <= value <= sig.maximum:
        raise cm.InputError(f"`{name}`: out of range, got {value!r}; expected a number from {sig.minimum:g} to "
                            f"{sig.maximum:g}{' ' + sig.unit if sig.unit not in ('', '1') else ''}")
    if name == "real_time_factor" and 0.0 < value < MIN_REAL_TIME_FACTOR:  # 5e-324 froze the simulated time
        raise cm.InputError(f"`real_time_factor`: too slow to advance, got {value!r}; expected 0 (as fast as the "
                            f"core goes) or from {MIN_REAL_TIME_FACTOR:g} to {sig.maximum:g}")
    return float(value)


def check_tick_steps(real_time_factor: float, update_period: float, internal_step: float) -> None:
    """Refuse a real-time factor and update period whose one advance needs more than MAX_TICK_STEPS RK4
    steps of ``internal_step``: a tick runs in one compiled call, and SIGTERM is seen between ticks."""
    steps = real_time_factor * update_period / internal_step
    if steps > MAX_TICK_STEPS * (1 + 1e-9):  # 0.02 x 1 s / 1e-6 s is 20000.000000000004
        raise cm.InputError(
            f"`real_time_factor`: too fast for update_period = {update_period:g} s and internal_step = "
            f"{internal_step:g} s, got {real_time_factor:g}; expected at most "
            f"{MAX_TICK_STEPS * internal_step / update_period:g} ({MAX_TICK_STEPS:d} RK4 steps per update, so "
            f"that an update takes well under a second and the node stops within 2 s of SIGTERM)")


def core_parameters(values: dict[str, Any]) -> dict[str, Any]:
    """The signal-table parameters that the node's values give: an alias (``step_size``) other than
    its default replaces its parameter (``internal_step``), as its description says."""
    params = {name: values[name] for name in PARAMETER_NAMES}
    for alias, name in ALIASES.items():
        if alias in values and values[alias] != NODE_BY_NAME[alias].default:
            params[name] = values[alias]
    return params


_BUILDING = [0]  # builds going on: main's signal handler ends one at once


def make_simulator(values: dict[str, Any]) -> cm.Simulator:
    """The simulator that the node's parameter values describe (raises CraneError with the reason).

    A build (compile, statics, stability check) takes 1 s at K1W1J1 and 20-30 s at K40W40J40, in a
    parameter callback or at start; SIGINT or SIGTERM during it raises KeyboardInterrupt there, so the
    node still ends within 2 s (issue 23), its log closed (a build at start comes before the log)."""
    _BUILDING[0] += 1
    try:
        return build_simulator(core_parameters(values))
    finally:
        _BUILDING[0] -= 1


class _CraneSim:
    """The node's behaviour, for the plain node (:class:`CraneSimNode`: configured and stepping at
    start) and the lifecycle node (:class:`CraneSimLifecycleNode`: configure compiles the model and
    finds the static state, activate starts stepping, deactivate pauses, cleanup frees the model,
    its publishers and the log)."""

    sim: cm.Simulator | None
    timer: Any

    def _setup(self) -> None:
        """What both kinds of node do when made: the parameters and their callbacks."""
        self.values = self._declare_parameters()
        self.velocity_order = parse_joint_order(self.values["velocity_controller_joints"])
        self.pending: dict[str, Any] = {}  # accepted changes of core parameters, applied on ~/reset
        self.next_sim: cm.Simulator | None = None  # built from them when they were checked
        self._checked: tuple[dict[str, Any], cm.Simulator | None] = ({}, None)
        self.sim = None
        self.timer = None
        self.log: McapLog | None = None
        self.live = None  # the Foxglove live view (live_port), opened with the publishers
        self._entities: list[Any] = []  # publishers, subscriptions and services, made by configure
        self.add_pre_set_parameters_callback(self._reals_as_floats)
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self.add_post_set_parameters_callback(self._after_set_parameters)
        self._guard_parameter_services()
        # the node is the clock source: it steps on the steady clock, never on the /clock it publishes
        # (with use_sim_time a ROS-time timer would wait for itself and /clock would stay at 0)
        self.steady_clock = RosClock(clock_type=ClockType.STEADY_TIME)
        self._sim_time_warned = False
        if self.get_parameter("use_sim_time").value:
            self._warn_use_sim_time()
        self.dropped: dict[str, int] = {s.name: 0 for s in INPUTS} | {name: 0 for name in STD_INPUTS}
        self._warned: dict[str, float] = {}
        self.failure: str | None = None
        self.late = LateUpdates()
        self._step_wall: dict[int, float] = {}  # the wall time of one RK4 step of the simulator (by id)
        self.updates = 0
        self.resets = 0

    def _configure(self) -> None:
        """Build the simulator (compile and statics) and open the log; make the topics and services."""
        if self.next_sim is not None:  # parameters set before: built and checked when they were set
            self.sim, self.next_sim = self.next_sim, None
            self.values.update(self.pending)
            self.pending.clear()
        else:
            self.sim = make_simulator(self.values)
        self._check_ticks(self.values)
        self.last_command: dict[str, tuple[float, float]] = {}  # name -> (value, wall time received)
        self.base_source: BaseSource | None = None  # ~/in/base_odometry and ~/in/base_accel
        self.paused = False
        self.failure = None
        self.applied: dict[str, float] = {}
        # what the core was given and when, for replay --resimulate: only the part since the last
        # flush is in memory, the rest is in the log (an hour of commands changing at 100 Hz is
        # 360 000 entries); without a log nothing is kept
        self.schedule: list[tuple[float, dict[str, float]]] = []
        self._last_flush = time.monotonic()
        if self.values["mcap_path"]:
            try:
                # one chunk per flush (FLUSH_EVERY s of every topic is well under 16 MiB): a chunk closed
                # early by size would add its index entry to the writer's memory for the rest of the run
                self.log = McapLog(self.values["mcap_path"], self._metadata(), chunk_size=16 * 1024 * 1024)
            except OSError as err:
                raise cm.InputError(f"`mcap_path`: cannot be written, got {self.values['mcap_path']!r}; "
                                    f"{err.strerror or err}") from None

        self.live = self._open_live_view()
        pub = self.create_publisher
        self.pub = {name: pub(Float64, f"~/{name}", 10) for name in OUTPUT_NAMES}
        self._float64 = Float64()
        self.joint_pub = pub(JointState, "~/joint_states", 10)
        self.load_pub = pub(PointStamped, "~/load_position", 10)
        self.wrench_pub = pub(WrenchStamped, "~/base_wrench", 10)
        self.marker_pub = pub(MarkerArray, "~/markers", 10)
        self.std_pub = {name: pub(STD_TYPES[type_name], f"~/{name}", 10) for name, type_name in OUT_TOPICS}
        self.clock_pub = pub(Clock, "/clock", QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT))
        self.diag_pub = pub(DiagnosticArray, "/diagnostics", 10)
        subs = [self.create_subscription(Float64, f"~/{sig.name}", lambda msg, s=sig: self._on_command(s, msg), 10)
                for sig in INPUTS]
        subs += [self.create_subscription(Float64MultiArray, f"~/{VELOCITY_COMMANDS}", self._on_velocity, 10),
                 self.create_subscription(Odometry, f"~/{IN_ODOMETRY}", self._on_base_odometry, 10),
                 self.create_subscription(AccelStamped, f"~/{IN_ACCEL}", self._on_base_accel, 10)]
        services = [self.create_service(Trigger, "~/reset", self._on_reset),
                    self.create_service(SetBool, "~/pause", self._on_pause)]
        self._entities = [*self.pub.values(), self.joint_pub, self.load_pub, self.wrench_pub, self.marker_pub,
                          *self.std_pub.values(), self.clock_pub, self.diag_pub, *subs, *services]
        self._publish(self.sim.outputs())
        self.get_logger().info(f"{self.sim.model.name}: static state at t = 0")

    def _activate(self) -> None:
        self.timer = self.create_timer(self.values["update_period"], self._on_timer, clock=self.steady_clock)
        self.get_logger().info(f"stepping every {self.values['update_period']:g} s at real-time factor "
                               f"{self.values['real_time_factor']:g}")

    def _deactivate(self) -> None:
        if self.timer is not None:
            self.destroy_timer(self.timer)
            self.timer = None

    def _cleanup(self) -> None:
        """Free what configure made: the log (closed in order), the topics, services and the model."""
        self._deactivate()
        self.close_log()
        for entity in self._entities:
            destroy = {Publisher: self.destroy_publisher, Subscription: self.destroy_subscription,
                       Service: self.destroy_service}[type(entity)]
            destroy(entity)
        self._entities = []
        self.sim = None

    # --- parameters
    def _declare_parameters(self) -> dict[str, Any]:
        """Declare every parameter with its descriptor; the clean start values, or every problem at once."""
        values, problems = {}, []
        for sig in ALL_PARAMETERS:
            try:
                values[sig.name] = self._declare(sig)
            except cm.CraneError as err:
                problems.append(str(err))
        # rclpy ignores a -p or params-file value for a parameter nobody declares: a typo would go
        # unnoticed, so every value given for this node must name one of its parameters
        ours = {sig.name for sig in ALL_PARAMETERS}  # a bad value of one of them is reported above
        unknown = sorted(name for name in self._parameter_overrides
                         if name not in ours and not self.has_parameter(name))
        for name in unknown:
            problems.append(f"`{name}`: not a parameter of {NODE_NAME}, got {name}:="
                            f"{self._parameter_overrides[name].value!r}; expected one of "
                            f"{', '.join(sig.name for sig in ALL_PARAMETERS)}")
        if problems:
            raise cm.InputError(f"{len(problems)} bad parameter value{'s' if len(problems) > 1 else ''}:\n  "
                                + "\n  ".join(problems))
        return values

    def _declare(self, sig: Signal) -> Any:
        """Declare one parameter; its clean start value (from -p, --params-file or the default)."""
        default = float(sig.default) if sig.kind == "real" else sig.default
        try:
            return check_node_parameter(sig.name, self.declare_parameter(sig.name, default,
                                                                         parameter_descriptor(sig)).value)
        except (InvalidParameterTypeException, InvalidParameterValueException):
            pass
        # rclpy refused the start value in its own words (load_mass:=8000 is an integer, or the value
        # is out of range): read it as given, check it in ours, and declare it again with a float
        raw = self.declare_parameter(sig.name, None, ParameterDescriptor(dynamic_typing=True)).value
        self.undeclare_parameter(sig.name)
        value = check_node_parameter(sig.name, raw)
        self.declare_parameter(sig.name, value, parameter_descriptor(sig), ignore_override=True)
        return value

    def _guard_parameter_services(self) -> None:
        """rclpy's set_parameters services turn each message into a Parameter first, and a type number no
        ROS type has (``ParameterValue(type=255)``) raised ValueError there, out of the executor: one
        message ended the node with a traceback (issue 23, the parameter fuzz).  Such a parameter is
        refused by name here; the rest of the request goes to rclpy's callback as before."""
        for service in self.services:
            if service.srv_type in (SetParameters, SetParametersAtomically):
                service.callback = self._guarded(service.callback, service.srv_type is SetParametersAtomically)

    @staticmethod
    def _guarded(callback, atomic: bool):
        def refusal(p) -> SetParametersResult:
            return SetParametersResult(successful=False, reason=(
                f"`{p.name}`: not a parameter value, got type number {p.value.type}; expected one of "
                f"{', '.join(f'{t.value} ({t.name})' for t in Parameter.Type)}"))

        def guarded(request, response):
            bad = [p for p in request.parameters if p.value.type not in VALUE_TYPES]
            if not bad:
                return callback(request, response)
            if atomic:
                response.result = refusal(bad[0])
                return response
            for p in request.parameters:
                if p.value.type in VALUE_TYPES:
                    response.results.extend(callback(SetParameters.Request(parameters=[p]),
                                                     SetParameters.Response()).results)
                else:
                    response.results.append(refusal(p))
            return response

        return guarded

    def set_parameters_atomically(self, parameter_list: list[Parameter]) -> SetParametersResult:
        """rclpy's, with a refusal that names the parameter: rclpy's own reasons for a wrong type ("Wrong
        parameter type, expected 'Type.DOUBLE' got 'Type.STRING'") and for NOT_SET ("Static parameter
        cannot be undeclared") name none (issue 23, the parameter fuzz: a refusal says which and why)."""
        result = super().set_parameters_atomically(parameter_list)
        if not result.successful and not any(f"`{p.name}`" in result.reason or (p.name and p.name in result.reason)
                                             for p in parameter_list):
            culprit = self._culprit(parameter_list)
            expected = ""
            if self.has_parameter(culprit.name):
                d = self.describe_parameter(culprit.name)
                expected = f"; expected {d.additional_constraints or Parameter.Type(d.type).name}"
            result.reason = f"`{culprit.name}`: {result.reason}, got {culprit.type_.name} {culprit.value!r}{expected}"
        return result

    def _culprit(self, parameter_list: list[Parameter]) -> Parameter:
        """The first parameter whose type its descriptor refuses (else the first)."""
        for p in parameter_list:
            if self.has_parameter(p.name):
                d = self.describe_parameter(p.name)
                if not d.dynamic_typing and (p.type_ == Parameter.Type.NOT_SET or p.type_.value != d.type):
                    return p
        return parameter_list[0]

    def _reals_as_floats(self, params: list[Parameter]) -> list[Parameter]:
        # `ros2 param set /crane_sim load_mass 8000` sends an integer: a real parameter stores it as a float
        return [Parameter(p.name, Parameter.Type.DOUBLE, float(p.value))
                if p.name in REAL_PARAMETERS and p.type_ == Parameter.Type.INTEGER else p for p in params]

    def _on_set_parameters(self, params: list[Parameter]) -> SetParametersResult:
        """Refuse a bad value with the reason: each value on its own, then the core's together by
        building the simulator they give (what ~/reset will start from).  rclpy has already checked
        each type, read-only flag and range."""
        changes = {}
        for p in params:
            if p.name not in self.values:
                if not self.has_parameter(p.name):  # use_sim_time and rclpy's own are declared
                    return SetParametersResult(successful=False, reason=(
                        f"`{p.name}`: not a parameter of {NODE_NAME}; expected one of "
                        f"{', '.join(sig.name for sig in ALL_PARAMETERS)}"))
                continue
            try:
                changes[p.name] = check_node_parameter(p.name, p.value)
            except cm.CraneError as err:
                return SetParametersResult(successful=False, reason=str(err))
        core = {name: value for name, value in changes.items() if name not in RUNTIME_PARAMETERS}
        sim = None
        if core:
            try:
                sim = make_simulator(self.values | self.pending | core)
            except cm.CraneError as err:
                given = ", ".join(f"{name} = {value!r}" for name, value in core.items())
                return SetParametersResult(successful=False, reason=f"{given} refused: {err}")
        try:
            self._check_ticks(self.values | changes, sim)
        except cm.CraneError as err:
            return SetParametersResult(successful=False, reason=str(err))
        self._checked = (changes, sim)
        return SetParametersResult(successful=True)

    def _check_ticks(self, values: dict[str, Any], sim: cm.Simulator | None = None) -> None:
        """Every simulator the timer may step (now, after ~/reset) within MAX_TICK_STEPS a tick."""
        for each in (sim, getattr(self, "next_sim", None), getattr(self, "sim", None)):
            if each is not None:
                check_tick_steps(values["real_time_factor"], values["update_period"], each.internal_step)

    def _after_set_parameters(self, params: list[Parameter]) -> None:
        if any(p.name == "use_sim_time" and p.value is True for p in params):
            self._warn_use_sim_time()
        changes, sim = self._checked
        self._checked = ({}, None)
        for name, value in changes.items():
            if name in RUNTIME_PARAMETERS:
                self.values[name] = value
                if name == "update_period" and self.timer is not None:
                    self.destroy_timer(self.timer)
                    self.timer = self.create_timer(value, self._on_timer, clock=self.steady_clock)
            else:
                self.pending[name] = value
        if sim is not None:
            self.next_sim = sim
            self.get_logger().info(", ".join(f"{name} = {value!r}" for name, value in changes.items()
                                             if name not in RUNTIME_PARAMETERS)
                                   + ": accepted; applies at the next ~/reset")

    def _warn_use_sim_time(self) -> None:
        if not self._sim_time_warned:
            self._sim_time_warned = True
            self.get_logger().warning("use_sim_time is true, but this node is the clock source: it steps on "
                                      "the steady clock and publishes /clock itself; use_sim_time is ignored "
                                      "for stepping")

    def _metadata(self) -> RunRecord:
        """The run record of the log (its first metadata record, which says ``complete: false``
        until the record written when the log is closed says otherwise); the commands follow in
        the flushes' records."""
        params = {name: self.values[name] for name in PARAMETER_NAMES}  # internal_step: the simulator's
        return make_record("crane_sim node", self.sim, params, t_start=self.sim.t,
                           output_step=self.values["real_time_factor"] * self.values["update_period"] or None)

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

    def _drop(self, source: str, why: str) -> None:
        self.dropped[source] += 1
        self._warn(source, f"dropped a message on ~/{source}: {why} ({self.dropped[source]} dropped so far)")

    def _on_velocity(self, msg: Float64MultiArray) -> None:
        """``~/velocity_controller/commands``: one speed per joint of ``velocity_controller_joints``,
        checked as the per-drive topics are; a message with any bad value is dropped whole."""
        data = list(msg.data)
        if len(data) != len(self.velocity_order):
            self._drop(VELOCITY_COMMANDS, f"{len(data)} values, expected {len(self.velocity_order)} "
                                          f"({self.values['velocity_controller_joints']})")
            return
        try:
            values = {name: check_value(name, value) for name, value in zip(self.velocity_order, data, strict=True)}
        except cm.InputError as err:
            self._drop(VELOCITY_COMMANDS, str(err))
            return
        now = time.monotonic()
        for name, value in values.items():
            self.last_command[name] = (value, now)
        if self.log is not None:
            self.log.write_float64(values.items(), self.sim.t)

    def _on_base_odometry(self, msg: Odometry) -> None:
        try:
            state = odometry_state(msg)
            accel = self.base_source.accel if self.base_source is not None else None
            source = BaseSource(state, accel, self.sim.t, time.monotonic())
            source.check()
        except (ValueError, cm.InputError) as err:
            self._drop(IN_ODOMETRY, str(err))
            return
        self.base_source = source

    def _on_base_accel(self, msg: AccelStamped) -> None:
        if self.base_source is None:
            self._drop(IN_ACCEL, f"no pose on ~/{IN_ODOMETRY} yet to take it with")
            return
        try:
            accel = accel_world(msg, self.base_source.state)
            source = dataclasses.replace(self.base_source, accel=accel, accel_wall=time.monotonic())
            source.check()
        except (ValueError, cm.InputError) as err:
            self._drop(IN_ACCEL, str(err))
            return
        self.base_source = source

    def _commands(self, now: float) -> dict[str, float]:
        """The inputs for the next advance: a command topic silent for ``command_timeout`` counts as 0,
        but the base's pose never does: ~/in/base_odometry (when it has spoken) is extrapolated for
        ``command_timeout``, then its last pose held at rest (with a warning); a silent ~/base_<dof>
        holds its value, its rate and acceleration count as 0."""
        timeout = self.values["command_timeout"]
        out = {}
        for sig in INPUTS:
            value, when = self.last_command.get(sig.name, (0.0, -math.inf))
            fresh = now - when <= timeout
            out[sig.name] = value if fresh or sig.name in BASE_POSES else 0.0
        source = self.base_source
        if source is not None:
            if now - source.wall <= timeout:
                fresh_accel = source.accel_wall is not None and now - source.accel_wall <= timeout
                out |= source.extrapolated(self.sim.t, fresh_accel)
                self._held_warned = False
            else:
                if not getattr(self, "_held_warned", False):
                    self._held_warned = True
                    self.get_logger().warning(
                        f"~/{IN_ODOMETRY} silent for more than command_timeout = {timeout:g} s: holding the "
                        f"base's last pose at rest")
                held = source.held(self.applied)
                out |= held
        return out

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
            if self.log is not None:
                self.schedule.append((self.sim.t, changed))
            self.applied.update(changed)
        try:
            if rtf > 0.0:
                out = self._advance_within(self.sim.t + rtf * period, commands, start)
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
        now = time.monotonic()
        self.late.add(now, rtf > 0.0 and now - start > period)
        self._publish(out)
        if self.updates % max(1, round(1.0 / period)) == 0:
            self._diagnostics()
        if self.log is not None and now - self._last_flush >= FLUSH_EVERY:
            self._flush_log(now)

    def _advance_within(self, target: float, commands: dict[str, float], start: float) -> dict[str, Any]:
        """Advance towards ``target`` in the steps one call would take, in slices of about SLICE_WALL s of
        wall time, and no further once TICK_WALL s have passed since ``start`` (short of the target, a
        late update): one update takes at most about TICK_WALL + SLICE_WALL s at any cost per step."""
        sim = self.sim
        a = sim.t
        n, h = sim.steps_to(target)
        cost = self._step_wall.get(id(sim))
        k = FIRST_SLICE_STEPS if cost is None else max(1, int(SLICE_WALL / max(cost, 1e-9)))
        if k >= n:  # the usual update: one call, as before
            return sim.advance(target, **commands)
        done, inputs = 0, commands
        while True:
            k = min(k, n - done)
            t0 = time.monotonic()
            out = sim.advance(target if done + k == n else a + (done + k) * h, **inputs)
            now = time.monotonic()
            done, inputs = done + k, {}
            cost = (now - t0) / k
            self._step_wall = {id(sim): cost}
            if done == n or now - start >= TICK_WALL:
                return out
            k = max(1, int(SLICE_WALL / max(cost, 1e-9)))

    def _flush_log(self, now: float) -> None:
        """The commands applied since the last flush go to the log as one metadata record, and the
        chunk in progress to the file: a node killed now loses at most FLUSH_EVERY s of its log."""
        self._last_flush = now
        self.log.add_metadata(APPLIED_NAME, {"commands": self.schedule, "resets": self.resets})
        self.schedule = []
        self.log.flush()

    def _publish(self, out: dict[str, Any]) -> None:
        previous = getattr(self, "last_outputs", None)
        for (name, value), message in LIMIT_MESSAGES.items():  # a drive that has just reached a limit
            if out[name] == value and (previous is None or previous[name] != value):
                self.get_logger().warning(f"t = {self.sim.t:.3f} s: {message}")
        self.last_outputs = out
        t = self.sim.t
        log = self.log
        value = self._float64  # one message, refilled: constructing 40 a step costs more than publishing them
        for name in OUTPUT_NAMES:
            value.data = float(out[name])
            self.pub[name].publish(value)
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
        self._publish_built(self.wrench_pub, f"/{NODE_NAME}/base_wrench", WRENCH, base_wrench(t, out))
        for name, type_name, message in out_messages(t, out):
            self._publish_built(self.std_pub[name], topic(name), type_name, message)
        self._publish_joints(t, out)
        if self.updates % 10 == 0:
            self._publish_markers()
        if self.live is not None:
            self.live.publish(t, out, self.sim.y)

    def _publish_built(self, publisher, topic_name: str, type_name: str, message: dict[str, Any]) -> None:
        """Publish and log a message built as a dict by ``mcap_log`` (one builder for the node and the run log).
        A topic nobody subscribes to, with no log open, is skipped: encoding the dict to CDR in Python is most of
        the node's cost at real time (BENCHMARKS.md), and a volatile topic without subscribers delivers nothing."""
        if self.log is None and publisher.get_subscription_count() == 0:
            return
        data = encode(type_name, message)
        publisher.publish(data)  # the CDR bytes as they are (rclpy's publish_raw): no message object in between
        if self.log is not None:
            self.log.write_serialized(topic_name, type_name, data, self.sim.t)

    def _publish_joints(self, t: float, out: dict[str, Any]) -> None:
        sim = self.sim
        names = sim.model.coordinate_names
        efforts = sim.joint_efforts()
        self._publish_built(self.joint_pub, f"/{NODE_NAME}/joint_states", JOINT_STATE,
                            joint_state(list(names), sim.y, efforts, t))
        self._publish_built(self.std_pub["out/joint_states"], topic("out/joint_states"), JOINT_STATE,
                            joints_only(names, sim.y, efforts, sim.drive_loads(), out, t))

    def _publish_markers(self) -> None:
        geo, t = self.sim.geometry(), self.sim.t
        self._publish_built(self.marker_pub, f"/{NODE_NAME}/markers", "visualization_msgs/msg/MarkerArray",
                            marker_array(geo, t))
        if self.log is not None:  # /tf in the log only: rclpy has no tf2_msgs here (docs/interfaces.md, "Frames")
            self.log.write("/tf", TF, tf_message(frame_tree(geo, element_frames(self.sim.model)), t), t)

    def _diagnostics(self) -> None:
        if self.failure is not None:
            level, message = LEVEL_ERROR, f"stepping stopped: {self.failure}"
        elif self.late.behind(now := time.monotonic()):
            level = LEVEL_WARN
            message = (f"the core cannot keep up with the real-time factor ({self.late.recent(now)} of the last "
                       f"{self.late.updates(now)} updates late)")
        else:
            level, message = LEVEL_OK, "paused" if self.paused else "running"
        values = {"sim_time": f"{self.sim.t:.6f}", "late_updates": str(self.late.total),
                  "late_updates_recent": str(self.late.recent(time.monotonic())),
                  "paused": str(self.paused).lower()}
        values |= {f"dropped_{name}": str(n) for name, n in self.dropped.items() if n}
        if self.pending:
            values["pending_reset"] = ", ".join(self.pending)  # accepted, applied by the next ~/reset
        values["dropped_commands"] = str(sum(self.dropped.values()))
        self._publish_built(self.diag_pub, "/diagnostics", "diagnostic_msgs/msg/DiagnosticArray",
                            diagnostics(self.sim.t, self.sim.model.name, level, message, values))

    # --- services
    def _on_reset(self, _request, response):
        applied = ", ".join(f"{name} = {value!r}" for name, value in self.pending.items())
        try:
            if self.next_sim is not None:  # built and checked when the parameters were set
                self.sim, self.next_sim = self.next_sim, None
                if self.live is not None:
                    self.live.follow(self.sim)
                self.values.update(self.pending)
                self.pending.clear()
            else:
                self.sim.reset()
        except cm.CraneError as err:
            response.success, response.message = False, f"reset failed, state kept: {err}"
            return response
        self.failure = None
        self.last_command.clear()
        self.base_source = None
        self.resets += 1
        self._publish(self.sim.outputs())
        response.success = True
        response.message = "back to the initial static state" + (f" with {applied}" if applied else "")
        return response

    def _on_pause(self, request, response):
        self.paused = bool(request.data)
        response.success, response.message = True, "paused" if self.paused else "running"
        return response

    def _open_live_view(self):
        """The live view of ``live_port`` (ros2_node.live, the `live` extra), or None when it is off."""
        port = self.values["live_port"]
        if port < 0:
            return None
        if port != int(port):
            raise cm.InputError(f"`live_port`: not a port, got {port!r}; expected -1 (off), 0 (any free) or 1..65535")
        try:
            from .live import LiveView  # foxglove (the `live` extra): the node runs without it
        except ImportError:
            raise cm.InputError("`live_port`: the live view needs the `live` extra: pip install "
                                "'offshore-crane-sim[live]'") from None
        view = LiveView(self.sim, int(port), rate=0.0)  # the node's timer paces it
        self.get_logger().info(f"live view on {view.url} (Foxglove: Open connection, Foxglove WebSocket; layout "
                               f"docs/foxglove/crane-live.json)")
        return view

    def close_log(self) -> None:
        if self.live is not None:
            self.live.finish(True)
            self.live = None
        if self.log is not None:
            self.log.add_metadata(APPLIED_NAME, {"commands": self.schedule, "resets": self.resets,
                                                 "t_end": self.sim.t, "complete": True})
            self.schedule = []
            self.log.close()
            self.log = None


class CraneSimNode(_CraneSim, Node):
    """The plain node: configured (model compiled, static state found) and stepping once made."""

    def __init__(self, **kwargs: Any):
        # undeclared parameters reach _on_set_parameters, which refuses them by name (rclpy's own
        # refusal reads "Invalid access to undeclared parameter(s): []")
        super().__init__(NODE_NAME, allow_undeclared_parameters=True, **kwargs)
        self._setup()
        if self.values["lifecycle"]:
            raise cm.InputError("`lifecycle`: true given in a params file; choose the lifecycle node with "
                                "-p lifecycle:=true or crane-sim node --lifecycle")
        self._configure()
        self._activate()


class CraneSimLifecycleNode(_CraneSim, LifecycleNode):
    """The lifecycle node (``-p lifecycle:=true`` or ``crane-sim node --lifecycle``): unconfigured at
    start, its parameters declared; ``configure`` compiles the model, finds the static state, opens the
    log and makes the topics and services (publishing the static state once); ``activate`` starts
    stepping; ``deactivate`` stops it (the state stays); ``cleanup`` closes the log and frees the model;
    ``shutdown`` from any state ends cleanly.  A configure that fails (a model that cannot be built)
    returns FAILURE with the reason in the log, and the node stays unconfigured."""

    def __init__(self, **kwargs: Any):
        super().__init__(NODE_NAME, allow_undeclared_parameters=True, **kwargs)
        self._setup()

    def on_configure(self, state: State) -> TransitionCallbackReturn:
        try:
            self._configure()
        except cm.CraneError as err:
            self.get_logger().error(f"configure failed: {err}")
            self._cleanup()
            return TransitionCallbackReturn.FAILURE
        return TransitionCallbackReturn.SUCCESS

    def on_activate(self, state: State) -> TransitionCallbackReturn:
        self._activate()
        return TransitionCallbackReturn.SUCCESS

    def on_deactivate(self, state: State) -> TransitionCallbackReturn:
        self._deactivate()
        return TransitionCallbackReturn.SUCCESS

    def on_cleanup(self, state: State) -> TransitionCallbackReturn:
        self._cleanup()
        return TransitionCallbackReturn.SUCCESS

    def on_shutdown(self, state: State) -> TransitionCallbackReturn:
        self._cleanup()
        return TransitionCallbackReturn.SUCCESS


def lifecycle_requested(args: list[str]) -> tuple[bool, list[str]]:
    """Whether the lifecycle node is asked for (``--lifecycle`` before ``--ros-args``, or
    ``-p lifecycle:=true`` among them), and the arguments for rclpy (``--lifecycle`` taken out)."""
    ros = args.index("--ros-args") if "--ros-args" in args else len(args)
    flag = "--lifecycle" in args[:ros]
    rest = [a for i, a in enumerate(args) if not (a == "--lifecycle" and i < ros)]
    given = any(a.replace(" ", "") in ("lifecycle:=true", "lifecycle:=True") for a in rest[ros:])
    return flag or given, rest


def _executor():
    """rclpy's C++ events executor, the node added once: ``rclpy.spin_once(node)`` adds and removes the
    node on every call and the Python executor rebuilds its wait set each time (some 100 QoS event
    handlers), which was half the node's CPU at real time (BENCHMARKS.md, the node's real-time cost:
    0.38 -> 0.22 of a core at K1W1J1).  It is rclpy.experimental in Jazzy; without it, a
    single-threaded executor, also added once."""
    try:
        from rclpy.experimental import EventsExecutor  # experimental: an rclpy may lack it
    except ImportError:  # an rclpy without it
        return SingleThreadedExecutor()
    return EventsExecutor()


def main(args: list[str] | None = None) -> int:
    """``crane-sim node [--lifecycle] [--ros-args ...]``: run the node until Ctrl-C or SIGTERM."""
    managed, args = lifecycle_requested(list(args or []))
    # Ctrl-C and SIGTERM only raise a flag: the callback running then finishes (a message being
    # logged is never cut in half), the loop ends, and the log is closed in order
    try:
        rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    except RuntimeError as err:  # rcl's RCLError: a malformed -p, a missing --params-file, ...
        print(f"crane-sim: node: bad --ros-args: {str(err).split(', at /')[0]}", file=sys.stderr)
        return 2
    stop = []

    def on_signal(*_: Any) -> None:
        stop.append(True)
        if _BUILDING[0]:  # a build is long Python work between compiled calls: end it now
            raise KeyboardInterrupt

    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, on_signal)
    node = None
    try:
        node = CraneSimLifecycleNode() if managed else CraneSimNode()
        executor = _executor()
        executor.add_node(node)
        while not stop and rclpy.ok():
            executor.spin_once(timeout_sec=0.05)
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
