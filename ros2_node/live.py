"""The live view of ``crane-sim run --live``: the run served over Foxglove's WebSocket protocol as it goes,
so Foxglove (app or browser) shows the lift with no ROS installed (docs/adapters.md, "Live view").

The server is the Foxglove SDK's (``foxglove-sdk``, the ``live`` extra): its WebSocket server speaks the
protocol Foxglove itself maintains (subscriptions, channel advertisements, server time, back-pressure:
a slow client loses its oldest messages rather than stalling the run), and its well-known schemas
(``foxglove.FrameTransforms``, ``foxglove.SceneUpdate``, protobuf) are the ones Foxglove's 3D panel
reads natively; a server of our own would have to track the protocol's revisions and could only send
JSON a viewer does not draw.  It binds 127.0.0.1 only: a live view is for the machine that runs it.

Channels (the same topic names as the MCAP log, docs/interfaces.md, "Live view"):

- ``/tf`` (``foxglove.FrameTransforms``): every frame of the log's ``/tf`` (``frames.frame_tree``),
  every row;
- ``/crane_sim/scene`` (``foxglove.SceneUpdate``): each rigid element a line in its own frame
  (``frame_locked``), the ropes in ``world``, the load, the supply-vessel deck and the crane vessel's deck,
  every ``scene_every`` rows;
- ``/crane_sim/<output>`` (JSON ``{"data": value}``, the message path ``.data`` as in the log): every
  output of the signal table, every row.

Message times (``log_time``) and the server's time are simulation time in ns.  Rows are paced to wall
time at ``rate`` x real time (0: as fast as the run goes).  Imports no rclpy, no mcap.
"""

from __future__ import annotations

import logging
import math
import re
import sys
import time
from collections.abc import Callable
from typing import Any

import foxglove
from foxglove.channels import FrameTransformsChannel, SceneUpdateChannel
from foxglove.messages import (
    Color,
    CubePrimitive,
    FrameTransform,
    FrameTransforms,
    LinePrimitive,
    LinePrimitiveLineType,
    Point3,
    Pose,
    Quaternion,
    SceneEntity,
    SceneUpdate,
    Timestamp,
    Vector3,
)
from foxglove.websocket import Capability

from crane_model.errors import InputError
from crane_model.signals import OUTPUT_NAMES

from . import frames as fr

HOST = "127.0.0.1"  # never another interface: the view carries no authentication
DEFAULT_PORT = 8765  # Foxglove's default for a WebSocket connection
SCENE_EVERY = 5  # rows between two scene updates (20 Hz at the default output step): the frames move every row
SCENE_TOPIC = "/crane_sim/scene"
SCALAR_SCHEMA = {"type": "object", "properties": {"data": {"type": "number"}}, "required": ["data"]}
MAX_PORT = 65535
# the SDK's Rust loggers (pyo3-log names them after the module): a logger's filter sees only its own
# records, so the limit is put on each
SDK_LOGGERS = ("foxglove.websocket.connected_client.poller", "foxglove.websocket.connected_client",
               "foxglove.websocket.connected_client.send_lossy", "foxglove.websocket.server",
               "foxglove.websocket_server")
LOG_FIRST = 5  # lines of one kind per client logged as they come
LOG_EVERY = 10.0  # s of wall time between two summary lines of one kind per client after those
_CLIENT = re.compile(r"client (\S+?):? ")
_MAX_KEYS = 1024  # kinds x clients remembered: a flood of new connections cannot grow the table without bound


class ClientLogLimit(logging.Filter):
    """Rate-limits the SDK's per-client log lines: one misbehaving client (it stops reading, or resets
    its connection) made the server log an "Error sending message to client ..." for every message
    it could not send, some 13,000 lines (issue 23, defect 12).  Of each kind of line per client the
    first ``first`` pass; after that one line per ``every`` s of wall time passes, saying how many like
    it were left out; :meth:`flush` says the rest when the view stops."""

    def __init__(self, first: int = LOG_FIRST, every: float = LOG_EVERY, clock: Callable[[], float] = time.monotonic):
        super().__init__()
        self.first, self.every, self.clock = first, every, clock
        self.seen: dict[tuple[str, str, str], list[float]] = {}  # key -> [count, suppressed, last line's time]
        self._flushing = False

    @staticmethod
    def _key(record: logging.LogRecord) -> tuple[tuple[str, str, str], str]:
        text = record.getMessage()
        match = _CLIENT.search(text)
        client = match.group(1) if match else ""
        kind = text[:match.start()] if match else text.split(":", 1)[0][:60]
        return (record.name, kind, client), client

    def filter(self, record: logging.LogRecord) -> bool:
        if self._flushing:
            return True
        key, client = self._key(record)
        now = self.clock()
        entry = self.seen.get(key)
        if entry is None:
            if len(self.seen) >= _MAX_KEYS:
                self.seen.pop(next(iter(self.seen)))
            entry = self.seen[key] = [0, 0, now]
        entry[0] += 1
        if entry[0] <= self.first:
            entry[2] = now
            return True
        if now - entry[2] < self.every:
            entry[1] += 1
            return False
        left_out, since = entry[1], now - entry[2]
        entry[1], entry[2] = 0, now
        who = f" for client {client}" if client else ""
        record.msg = (f"{record.getMessage()} (and {left_out} more like it{who} in the last {since:.0f} s: the live "
                      f"view logs the first {self.first} of a kind per client, then one per {self.every:g} s)")
        record.args = ()
        return True

    def flush(self) -> None:
        """One line per kind and client with lines left out since its last one."""
        self._flushing = True
        try:
            for (name, kind, client), entry in self.seen.items():
                if entry[1]:
                    who = f"client {client}" if client else "the server"
                    logging.getLogger(name).warning("%s%s: %d more like it left out in the last %.0f s",
                                                    kind, who, entry[1], self.clock() - entry[2])
                    entry[1] = 0
        finally:
            self._flushing = False



def _stamp(t: float) -> Timestamp:
    ns = int(round(t * 1e9))
    return Timestamp(ns // 1_000_000_000, ns % 1_000_000_000)


def _vec(p) -> Vector3:
    return Vector3(x=float(p[0]), y=float(p[1]), z=float(p[2]))


def _pt(p) -> Point3:
    return Point3(x=float(p[0]), y=float(p[1]), z=float(p[2]))


def _color(r: float, g: float, b: float, a: float = 1.0) -> Color:
    return Color(r=r, g=g, b=b, a=a)


def _pose(z: float = 0.0) -> Pose:
    """A pose with the frame's axes, ``z`` above its origin."""
    return Pose(position=Vector3(x=0.0, y=0.0, z=z), orientation=Quaternion(x=0.0, y=0.0, z=0.0, w=1.0))


IDENTITY = _pose()


def frame_transforms(tree: list[tuple[str, str, Any, Any]], t: float) -> FrameTransforms:
    """``foxglove.FrameTransforms`` of a :func:`frames.frame_tree` at time t."""
    stamp = _stamp(t)
    return FrameTransforms(transforms=[
        FrameTransform(timestamp=stamp, parent_frame_id=parent, child_frame_id=child, translation=_vec(translation),
                       rotation=Quaternion(**fr.quaternion(rotation)))
        for parent, child, translation, rotation in tree])


def scene_update(geo: dict[str, Any], names: list[str], ends: dict[int, list[Any]], t: float) -> SceneUpdate:
    """``foxglove.SceneUpdate`` of the crane at one state: what the log's markers draw (``frame_markers``)."""
    stamp = _stamp(t)
    origin = _pt((0.0, 0.0, 0.0))
    entities = [
        SceneEntity(timestamp=stamp, frame_id=names[b], id=f"structure/{names[b]}", frame_locked=True,
                    lines=[LinePrimitive(type=LinePrimitiveLineType.LineList, pose=IDENTITY, thickness=0.4,
                                         points=[p for tip in tips for p in (origin, _pt(tip))],
                                         color=_color(0.9, 0.6, 0.1))])
        for b, tips in fr.element_lines(geo, ends)]
    entities.append(SceneEntity(timestamp=stamp, frame_id=fr.WORLD_FRAME, id="ropes", lines=[
        LinePrimitive(type=LinePrimitiveLineType.LineStrip, pose=IDENTITY, thickness=0.08,
                      points=[_pt(geo[k]) for k in fr.ROPE_POINTS], color=_color(0.2, 0.2, 0.2))]))
    entities.append(SceneEntity(timestamp=stamp, frame_id=fr.LOAD_FRAME, id="load", frame_locked=True, cubes=[
        CubePrimitive(pose=IDENTITY, size=_vec((2.0, 2.0, 2.0)), color=_color(0.8, 0.0, 0.0))]))
    for frame, name, size, color in ((fr.DECK_FRAME, "deck", fr.DECK_SIZE, _color(0.0, 0.4, 0.8, 0.6)),
                                     (fr.BASE_FRAME, "crane_vessel", fr.VESSEL_SIZE, _color(0.5, 0.5, 0.5, 0.6))):
        entities.append(SceneEntity(timestamp=stamp, frame_id=frame, id=name, frame_locked=True,  # top at z = 0
                                    cubes=[CubePrimitive(pose=_pose(-size[2] / 2.0), size=_vec(size), color=color)]))
    return SceneUpdate(entities=entities)


class LiveView:
    """A Foxglove WebSocket server on 127.0.0.1:``port`` (0: any free port, see :attr:`port`) that
    serves the rows of a run of ``sim`` as :meth:`write_rows` gets them, paced to ``rate`` x real
    time; :meth:`finish` stops it.  The interface of a run log (``crane_model.apps.cli.RunLogs``)."""

    def __init__(self, sim, port: int = DEFAULT_PORT, rate: float = 1.0, scene_every: int = SCENE_EVERY,
                 sleep: Callable[[float], None] = time.sleep):
        if not (isinstance(port, int) and 0 <= port <= MAX_PORT):
            raise InputError(f"`live_port`: not a port, got {port!r}; expected an integer 0..{MAX_PORT} (0: any free)")
        if not (math.isfinite(rate) and rate >= 0):
            raise InputError(f"`live_rate`: not a real-time factor, got {rate!r}; expected a number >= 0 "
                             f"(0: as fast as the run goes)")
        self.sim, self.model = sim, sim.model
        self.rate, self.scene_every, self._sleep = float(rate), int(scene_every), sleep
        self.frames = fr.element_frames(self.model)
        # a context of its own: nothing else logged in this process reaches the view's clients
        self.context = foxglove.Context()
        self.log_limit = ClientLogLimit()
        for name in SDK_LOGGERS:
            logging.getLogger(name).addFilter(self.log_limit)
        try:
            self.server = foxglove.start_server(name="crane-sim", host=HOST, port=port, context=self.context,
                                                capabilities=[Capability.Time])
        except Exception as err:  # the SDK's error for a port in use or not allowed
            self._remove_log_limit()
            raise InputError(f"`live_port`: cannot serve on {HOST}:{port}: {err}") from None
        self.tf = FrameTransformsChannel("/tf", context=self.context)
        self.scene = SceneUpdateChannel(SCENE_TOPIC, context=self.context)
        self.scalars = {name: foxglove.Channel(f"/crane_sim/{name}", schema=SCALAR_SCHEMA, context=self.context)
                        for name in OUTPUT_NAMES}
        self.rows = 0
        self._start: tuple[float, float] | None = None  # (wall, sim) time of the first row

    def follow(self, sim) -> None:
        """Serve ``sim`` from now on (the ROS node's reset to another model keeps its server)."""
        self.sim, self.model = sim, sim.model
        self.frames = fr.element_frames(self.model)

    @property
    def port(self) -> int:
        return self.server.port

    @property
    def url(self) -> str:
        return f"ws://{HOST}:{self.port}"

    def write_rows(self, history: dict[str, Any], first: int = 0) -> None:
        """Serve the rows ``first:`` of ``history`` (``time``, every output, optionally ``state``),
        each at its time: simulation time over ``rate`` after the first row, in wall time."""
        states = history.get("state")
        for row in range(first, len(history["time"])):
            t = float(history["time"][row])
            self._pace(t)
            self.publish(t, {name: history[name][row] for name in self.scalars},
                         None if states is None else states[row])

    def publish(self, t: float, outputs: dict[str, Any], y: Any = None) -> None:
        """Serve one row now: the ``outputs`` at time t and, given the state ``y``, the frames (and every
        ``scene_every`` rows the scene) of that state; no pacing (for a caller with a clock of its own,
        such as the ROS node's timer)."""
        ns = int(round(t * 1e9))
        self.server.broadcast_time(ns)
        for name, channel in self.scalars.items():
            channel.log({"data": float(outputs[name])}, log_time=ns)
        if y is not None:
            geo = self.sim.geometry(y, t)
            self.tf.log(frame_transforms(fr.frame_tree(geo, self.frames), t), log_time=ns)
            if self.rows % self.scene_every == 0:
                self.scene.log(scene_update(geo, self.frames, fr.element_ends(self.model, geo), t), log_time=ns)
        self.rows += 1

    def _pace(self, t: float) -> None:
        now = time.monotonic()
        if self._start is None:
            self._start = (now, t)
        if self.rate > 0:
            due = self._start[0] + (t - self._start[1]) / self.rate
            if due > now:
                self._sleep(due - now)

    def finish(self, complete: bool, stopped: str | None = None) -> None:
        """Stop serving (the run is over); writes no file."""
        self.server.stop()
        self.log_limit.flush()
        self._remove_log_limit()

    def _remove_log_limit(self) -> None:
        for name in SDK_LOGGERS:
            logging.getLogger(name).removeFilter(self.log_limit)


def open_live_view(sim, port: int = DEFAULT_PORT, rate: float = 1.0) -> LiveView:
    """The live view of ``crane-sim run --live`` (entry point ``crane_sim.live_views``: ``foxglove``),
    announced on stderr with its address."""
    view = LiveView(sim, port, rate)
    print(f"crane-sim: run: live view on {view.url} (Foxglove: Open connection, Foxglove WebSocket, {view.url}; "
          f"layout docs/foxglove/crane-live.json)", file=sys.stderr, flush=True)
    return view
