"""The topics of the node ``crane_sim`` and of its MCAP logs, as one table (README, "Topics").

The Float64 rows are generated from the signal table (:mod:`crane_model.signals`): one command
topic ``~/<input>`` per input and one ``~/<output>`` per output, the names fmi_adapter would give the
FMU's variables.  The other rows are the node's messages of other types.  The README's topic table
is :func:`topic_table_markdown`'s output; ``tests/ros2_node/test_topics.py`` keeps the two equal, and
keeps the table equal to the topics a ``crane-sim run`` log holds, so a topic added to the node and
its log without a row here fails that test.

Imports no rclpy: the table is data (the names, the message types as ``pkg/msg/Type``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from crane_model.signals import INPUTS, OUTPUTS, Signal

from .frames import BASE_FRAME
from .mcap_log import NODE
from .std_messages import ACCEL, IN_ACCEL, IN_ODOMETRY, MULTI_ARRAY, OUT_TOPICS, VELOCITY_COMMANDS, WRENCH

__all__ = ["TOPICS", "Topic", "resolved", "topic_table_markdown"]

FLOAT64 = "std_msgs/msg/Float64"


@dataclass(frozen=True)
class Topic:
    """One topic: ``name`` (``~/x`` is the node's private ``/<node>/x``; ``/x`` is absolute), its
    message type, ``direction`` (``in``: the node subscribes; ``out``: it publishes) and meaning."""

    name: str
    type: str
    direction: str
    meaning: str


def _range(sig: Signal) -> str:
    bounded = math.isfinite(sig.minimum) and math.isfinite(sig.maximum)
    return f"; {sig.minimum:g} to {sig.maximum:g}" if bounded else ""


def _unit(sig: Signal) -> str:
    return "1 = true" if sig.kind == "bool" else (sig.unit or "-")


def _topics() -> tuple[Topic, ...]:
    rows = [Topic("/clock", "rosgraph_msgs/msg/Clock", "out", "simulation time: the node is the clock source")]
    rows += [Topic(f"~/{sig.name}", FLOAT64, "in", f"{sig.description} [{_unit(sig)}{_range(sig)}]")
             for sig in INPUTS]
    rows += [Topic(f"~/{sig.name}", FLOAT64, "out", f"{sig.description} [{_unit(sig)}]") for sig in OUTPUTS]
    rows += [
        Topic("~/joint_states", "sensor_msgs/msg/JointState", "out",
              "every coordinate: position, velocity, effort (the sde moments)"),
        Topic("~/load_position", "geometry_msgs/msg/PointStamped", "out", "the load's position, frame `world`"),
        Topic("~/base_wrench", WRENCH, "out",
              f"force and moment of the crane on its base at the pedestal foot, frame `{BASE_FRAME}` "
              "(the base's own axes)"),
        Topic("~/markers", "visualization_msgs/msg/MarkerArray", "out",
              "structure, ropes and load (in a log: in the `/tf` frames, every 10th row; live: frame `world`)"),
        Topic("/tf", "tf2_msgs/msg/TFMessage", "out",
              "every rigid element's pose, the load and the deck (docs/interfaces.md, Frames); in the MCAP logs "
              "only: rclpy has no tf2_msgs here"),
        Topic("/diagnostics", "diagnostic_msgs/msg/DiagnosticArray", "out",
              "simulation time, late updates, dropped commands, pending parameters"),
        Topic(f"~/{VELOCITY_COMMANDS}", MULTI_ARRAY, "in",
              "ros2_control style: slew, luffing, hoist speed demands in the order of `velocity_controller_joints`"),
        Topic(f"~/{IN_ODOMETRY}", "nav_msgs/msg/Odometry", "in",
              "base motion: pose of `crane_base` in `world`, twist in `crane_base`'s axes (REP-103/105)"),
        Topic(f"~/{IN_ACCEL}", ACCEL, "in", "base acceleration, frame `world` or `crane_base`"),
    ]
    meaning = {"out/joint_states": "the joints only (slew, luffing, luffing winch, hoist drum, every sde): "
                                   "position, velocity, effort; frame `crane_base`",
               "out/hook_load": "force of the hoist rope system on the hook, along the falls, frame `world`",
               "out/base_wrench": f"the crane's wrench on its base at the pedestal foot, frame `{BASE_FRAME}`",
               "out/load_odometry": "the load's position and velocity, frame `world`, child `load`",
               "out/load_on_deck": "the load touches the supply-vessel deck"}
    rows += [Topic(f"~/{name}", kind, "out", meaning[name]) for name, kind in OUT_TOPICS]
    return tuple(rows)


#: every topic of the node, in the README's order
TOPICS: tuple[Topic, ...] = _topics()


def resolved(name: str, node: str = NODE, namespace: str = "") -> str:
    """``~/x`` -> ``<namespace>/<node>/x`` (what ROS makes of a private name); absolute names stay."""
    return f"{namespace.rstrip('/')}/{node}/{name[2:]}" if name.startswith("~/") else name


def _cell(text: str) -> str:
    return text.replace("|", r"\|")


def topic_table_markdown(topics: tuple[Topic, ...] = TOPICS) -> str:
    """The topic table in Markdown (topic, type, direction, meaning); the README holds its output."""
    lines = ["| topic | type | in/out | meaning |", "|---|---|---|---|"]
    lines += [f"| `{t.name}` | `{t.type}` | {t.direction} | {_cell(t.meaning)} |" for t in topics]
    return "\n".join(lines) + "\n"
