"""The node's standard-message topics (issue 16), as dicts of the messages' fields, built without
rclpy so that the node and the run log (``mcap_log.RunLog``) write the same messages.

Frames (REP-103: SI units, right-handed, z up; REP-105's roles): ``world`` is the inertial frame {0}
(fixed, z up, origin at the crane base's rest position at the pedestal foot; what REP-105 calls the
fixed world frame), ``crane_base`` the base's own axes {A} at the pedestal foot (it moves with the
vessel: REP-105's base frame), ``load`` the load's point with axes parallel to ``world``.

Outputs go under ``~/out/``, inputs under ``~/in/`` (the fmi_adapter-style ``~/<signal>`` topics stay
as they are):

- ``~/out/joint_states`` (``sensor_msgs/JointState``, frame ``crane_base``): the joints only, in the
  order ``slew``, ``luffing`` (psi, the luffing pin), ``luffing_winch``, ``hoist_drum``, then every
  sde (its coordinate name).  Efforts: the slew drive's torque about the slewing axis, taken as the
  reaction of the crane's moment on its base about the base's own z (``-base_torque_local_z``: exact
  for a rigid pedestal, with a torsional pedestal sde it also carries the torsion of the pedestal's
  element inertia), 0 for the passive luffing pin, the luffing rope's tension on the winch (N), the
  hoist rope's torque on the drum reversed (``Simulator.drive_loads``) and every sde's elastic moment
  (``Simulator.joint_efforts``, -c q of eq. 14).
- ``~/out/hook_load`` (``geometry_msgs/WrenchStamped``, frame ``world``): the force of the hoist
  rope's falls on the hook, S_L of eq. (34) along the falls toward the boom head; no torque.
- ``~/out/base_wrench`` (``geometry_msgs/WrenchStamped``, frame ``crane_base``): as ``~/base_wrench``.
- ``~/out/load_odometry`` (``nav_msgs/Odometry``, frame ``world``, child ``load``): the load's position
  and velocity (the child frame's axes are ``world``'s, so the twist's components are {0}'s).
- ``~/out/load_on_deck`` (``std_msgs/Bool``).
"""

from __future__ import annotations

import math
from typing import Any

from .frames import BASE_FRAME, LOAD_FRAME, WORLD_FRAME

WRENCH = "geometry_msgs/msg/WrenchStamped"
WRENCH_OUTPUTS = tuple(f"base_{kind}_local_{a}" for kind in ("force", "torque") for a in "xyz")


def base_wrench(t: float, values: dict[str, Any]) -> dict[str, Any]:
    """``~/base_wrench``: the wrench the crane exerts on its base about the pedestal foot, in the base's
    own axes (frame ``crane_base``), from the outputs ``base_force_local_*`` and ``base_torque_local_*``:
    what a vessel model applies at the crane's foundation as it is."""
    return {"header": {"stamp": stamp(t), "frame_id": BASE_FRAME},
            "wrench": {kind: {a: float(values[f"base_{kind}_local_{a}"]) for a in "xyz"}
                       for kind in ("force", "torque")}}


def stamp(t: float) -> dict[str, int]:
    """builtin_interfaces/Time of a simulation time in s."""
    ns = int(round(t * 1e9))
    return {"sec": ns // 1_000_000_000, "nanosec": ns % 1_000_000_000}

JOINT_STATE = "sensor_msgs/msg/JointState"
ODOMETRY = "nav_msgs/msg/Odometry"
BOOL = "std_msgs/msg/Bool"
ACCEL = "geometry_msgs/msg/AccelStamped"
MULTI_ARRAY = "std_msgs/msg/Float64MultiArray"
# (topic under the node's namespace, message type) of every standard-message output
OUT_TOPICS: tuple[tuple[str, str], ...] = (
    ("out/joint_states", JOINT_STATE),
    ("out/hook_load", WRENCH),
    ("out/base_wrench", WRENCH),
    ("out/load_odometry", ODOMETRY),
    ("out/load_on_deck", BOOL),
)
IN_ODOMETRY = "in/base_odometry"
IN_ACCEL = "in/base_accel"
VELOCITY_COMMANDS = "velocity_controller/commands"
# the joint names of ~/velocity_controller/commands and the inputs they drive
VELOCITY_JOINTS = {"slew": "slew_speed_cmd", "luffing": "luff_speed_cmd", "hoist": "hoist_speed_cmd"}
NOT_JOINTS = ("psi", "load_x", "load_y", "load_z", "slew", "luffing_winch", "hoist_drum")


def joint_names(coordinate_names: tuple[str, ...] | list[str]) -> list[str]:
    """The joints of ``~/out/joint_states``: the drives, the luffing pin, then every sde."""
    return ["slew", "luffing", "luffing_winch", "hoist_drum",
            *(name for name in coordinate_names if name not in NOT_JOINTS)]


def joints_only(coordinate_names, y, sde_efforts, loads: dict[str, float], values: dict[str, Any],
                t: float) -> dict[str, Any]:
    """``sensor_msgs/JointState`` of the joints only (see the module's text) at state ``y``:
    ``sde_efforts`` from ``Simulator.joint_efforts``, ``loads`` from ``Simulator.drive_loads``,
    ``values`` the outputs (``base_torque_local_z``)."""
    names = list(coordinate_names)
    nq = len(names)
    index = {name: i for i, name in enumerate(names)}
    sdes = [name for name in names if name not in NOT_JOINTS]
    # the luffing pin psi is a coordinate only of a crane (a bare pedestal has none)
    order = ["slew", "psi", "luffing_winch", "hoist_drum", *sdes]
    position = [float(y[index[n]]) if n in index else 0.0 for n in order]
    velocity = [float(y[nq + index[n]]) if n in index else 0.0 for n in order]
    effort = [-float(values["base_torque_local_z"]), 0.0, loads["luffing_winch"], loads["hoist_drum"],
              *(float(sde_efforts[index[n]]) for n in sdes)]
    return {"header": {"stamp": stamp(t), "frame_id": BASE_FRAME}, "name": joint_names(names),
            "position": position, "velocity": velocity, "effort": effort}


def hook_load(t: float, values: dict[str, Any]) -> dict[str, Any]:
    """``~/out/hook_load``: S_L (``hoist_rope_force``) along the falls, hook to boom head, in ``world``."""
    d = [float(values[f"boom_head_{a}"]) - float(values[f"load_{a}"]) for a in "xyz"]
    n = math.sqrt(sum(c * c for c in d))
    force = float(values["hoist_rope_force"])
    unit = [c / n for c in d] if n > 0.0 else [0.0, 0.0, 1.0]
    return {"header": {"stamp": stamp(t), "frame_id": WORLD_FRAME},
            "wrench": {"force": dict(zip("xyz", (force * c for c in unit), strict=True)),
                       "torque": {"x": 0.0, "y": 0.0, "z": 0.0}}}


def load_odometry(t: float, values: dict[str, Any]) -> dict[str, Any]:
    """``~/out/load_odometry``: the load's position and velocity (``load_x`` ... ``load_vz``)."""
    return {"header": {"stamp": stamp(t), "frame_id": WORLD_FRAME}, "child_frame_id": LOAD_FRAME,
            "pose": {"pose": {"position": {a: float(values[f"load_{a}"]) for a in "xyz"},
                              "orientation": {"w": 1.0}}},
            "twist": {"twist": {"linear": {a: float(values[f"load_v{a}"]) for a in "xyz"}}}}


def out_messages(t: float, values: dict[str, Any]) -> list[tuple[str, str, dict[str, Any]]]:
    """Every ``~/out/`` message of the outputs ``values`` but the joint states (which need the state):
    (topic under the namespace, type, message)."""
    return [("out/hook_load", WRENCH, hook_load(t, values)),
            ("out/base_wrench", WRENCH, base_wrench(t, values)),
            ("out/load_odometry", ODOMETRY, load_odometry(t, values)),
            ("out/load_on_deck", BOOL, {"data": bool(values["load_on_deck"])})]


def parse_joint_order(text: str) -> tuple[str, ...]:
    """The inputs that ``~/velocity_controller/commands`` drives, in the order of the parameter
    ``velocity_controller_joints`` (comma-separated joint names); ValueError names a bad one."""
    names = tuple(part.strip() for part in text.split(","))
    allowed = ", ".join(VELOCITY_JOINTS)
    bad = [n for n in names if n not in VELOCITY_JOINTS]
    if bad or not names or len(set(names)) != len(names):
        why = f"unknown joint {bad[0]!r}" if bad else "a joint named twice"
        raise ValueError(f"{why}; expected one to three of {allowed}, comma-separated, each once")
    return tuple(VELOCITY_JOINTS[n] for n in names)
