"""The node's parameters without rclpy: what ``crane-sim node --help`` prints.

``crane-sim node --help`` must answer without importing rclpy or joining DDS (issue 23, defect 9), and
ros2_node/node.py imports rclpy at its top, so the parameters the node adds to the signal table's are
stated here in the table's form (unit, range, default, description).  tests/ros2_node/test_node_help.py
checks that they equal node.py's ``NODE_PARAMETERS`` and when-it-applies lists, so the two cannot drift
(node.py can import them from here instead).
"""

from __future__ import annotations

import dataclasses
import math

from crane_model.signals import BY_NAME, PARAMETERS, Signal

# the node's other names of signal-table parameters (docs/interfaces.md): `step_size`, the ROS convention,
# is the table's internal_step; the node resolves it before it builds (node.core_parameters)
ALIASES: dict[str, str] = {"step_size": "internal_step"}

__all__ = ["ALIASES", "NODE_PARAMETERS", "READ_ONLY_PARAMETERS", "RUNTIME_PARAMETERS", "node_help"]


def _alias(name: str) -> Signal:
    """The node's parameter ``name``, another name of a signal-table parameter (``ALIASES``)."""
    sig = BY_NAME[ALIASES[name]]
    return dataclasses.replace(sig, name=name, description=f"{sig.description} (the signal table's {sig.name}; "
                                                           f"when not {sig.default:g} it replaces it)")


NODE_PARAMETERS: tuple[Signal, ...] = (
    _alias("step_size"),
    Signal("update_period", "s", "wall time between two advances of the core", default=0.01,
           minimum=0.001, maximum=1.0),
    Signal("real_time_factor", "1", "simulated time per wall time; 0 = as fast as the core goes, else at least "
           "0.001",
           default=1.0, minimum=0.0, maximum=1000.0),
    Signal("publish_clock", "", "publish /clock (simulation time)", kind="bool", default=True),
    Signal("command_timeout", "s", "a drive's command topic silent for longer counts as 0 (a base pose is "
           "held, ~/in/base_odometry extrapolated for this long, then held)", default=0.5,
           minimum=0.0, maximum=3600.0),
    Signal("mcap_path", "", "MCAP log of every topic; empty = no log", kind="string", default=""),
    Signal("velocity_controller_joints", "", "the joints of ~/velocity_controller/commands, in its order",
           kind="string", default="slew,luffing,hoist"),
    Signal("lifecycle", "", "a lifecycle (managed) node: configure, activate, deactivate, cleanup",
           kind="bool", default=False),
    Signal("live_port", "", "serve the scene and the outputs over Foxglove's WebSocket protocol on 127.0.0.1 at "
           "this port (the `live` extra); -1 = off, 0 = any free port (logged)", default=-1.0,
           minimum=-1.0, maximum=65535.0),
)
RUNTIME_PARAMETERS = ("update_period", "real_time_factor", "publish_clock", "command_timeout")
READ_ONLY_PARAMETERS = ("mcap_path", "velocity_controller_joints", "lifecycle", "live_port")


def _default(sig: Signal) -> str:
    if sig.kind == "bool":
        return "true" if sig.default else "false"
    if sig.kind == "string":
        return repr(sig.default) if sig.default == "" else str(sig.default)
    return f"{sig.default:g}"


def _values(sig: Signal) -> str:
    if sig.kind == "real":
        low = "-inf" if sig.minimum == -math.inf else f"{sig.minimum:g}"
        high = "inf" if sig.maximum == math.inf else f"{sig.maximum:g}"
        return f"{low} .. {high}"
    return sig.expected()


def _when(name: str) -> str:
    if name in READ_ONLY_PARAMETERS:
        return "read-only, set at start"
    if name in RUNTIME_PARAMETERS:
        return "applies at once"
    return "applies at the next ~/reset"


def node_help(prog: str = "crane-sim") -> str:
    """The help of ``crane-sim node``: usage, how to pass parameters, and every parameter with its unit,
    default, allowed values and when a change applies."""
    rows = [(sig.name, sig.unit if sig.unit not in ("", "1") else "-", _default(sig), _values(sig), _when(sig.name),
             sig.description) for sig in (*PARAMETERS, *NODE_PARAMETERS)]
    width = max(len(r[0]) for r in rows)
    lines = [
        f"usage: {prog} node [-h] [--lifecycle] [--ros-args ...]",
        "",
        "Start the ROS 2 node crane_sim: it advances the crane model at real time (real_time_factor) and",
        "publishes its outputs on ~/<output>, reading commands from ~/<input>. Everything from --ros-args on",
        "passes to rclpy (remapping, namespace, -p parameters, --params-file).",
        "",
        "options:",
        "  -h, --help     print this help and exit (starts no node, joins no DDS domain)",
        "  --lifecycle    a lifecycle (managed) node, unconfigured until configured and activated",
        "",
        "parameters (set at start with --ros-args -p name:=value, several -p allowed, or --params-file FILE;",
        "at run time with `ros2 param set /crane_sim name value`):",
        f"  e.g. {prog} node --ros-args -p discretization:=K1W1J1 -p load_mass:=20000.0 -p real_time_factor:=2.0",
        "",
    ]
    for name, unit, default, values, when, description in rows:
        lines.append(f"  {name:<{width}}  [{unit}] default {default}; {values}; {when}")
        lines.append(f"  {'':<{width}}  {description}")
    return "\n".join(lines) + "\n"
