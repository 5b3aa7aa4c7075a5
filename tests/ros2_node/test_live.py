"""``crane-sim run --live``: the run served over Foxglove's WebSocket protocol (the Foxglove SDK's server),
checked with an independent client (``websockets``) that subscribes and decodes as Foxglove does: JSON
for the outputs, protobuf from the descriptors the server advertises for ``/tf``."""

from __future__ import annotations

import asyncio
import base64
import json
import re
import struct
import subprocess
import sys
import time
from pathlib import Path

import foxglove_layout
import live_client
import numpy as np
import pytest
from google.protobuf import descriptor_pb2, descriptor_pool, message_factory

from crane_model.apps.cli import main
from crane_model.kernels.layout import Point
from crane_model.signals import OUTPUT_NAMES
from ros2_node.live import LiveView

CRANE_SIM = str(Path(sys.executable).with_name("crane-sim"))
T_END, STEP = 3.0, 0.01
SUBPROTOCOL = "foxglove.sdk.v1"  # the SDK's (the older foxglove.websocket.v1 is refused)
MESSAGE_DATA, TIME = 0x01, 0x02  # binary opcodes of the server


def _decoder(channel: dict):
    """The protobuf message class of an advertised channel, from the FileDescriptorSet it carries."""
    files = descriptor_pb2.FileDescriptorSet.FromString(base64.b64decode(channel["schema"])).file
    pool, added = descriptor_pool.DescriptorPool(), set()
    while len(added) < len(files):  # dependencies first
        for f in files:
            if f.name not in added and all(d in added for d in f.dependency):
                pool.Add(f)
                added.add(f.name)
    return message_factory.GetMessageClass(pool.FindMessageTypeByName(channel["schemaName"]))


async def _watch(port: int, topics: list[str], wanted: int, timeout: float) -> tuple[dict, dict, int]:
    """Connect, wait for every output's channel, subscribe to ``topics``; returns the advertised channels
    by topic, ``{topic: [(time ns, payload)]}`` with ``wanted`` messages each, and the server times seen."""
    deadline = time.monotonic() + timeout
    ws = await live_client.connect(port, deadline)
    channels: dict[str, dict] = {}
    got: dict[str, list] = {topic: [] for topic in topics}
    times = 0
    async with ws:
        while len(channels) < len(OUTPUT_NAMES) + 2:
            msg = json.loads(await asyncio.wait_for(ws.recv(), deadline - time.monotonic()))
            if msg["op"] == "advertise":
                channels.update({c["topic"]: c for c in msg["channels"]})
        ids = {}
        for sub, topic in enumerate(topics, 1):
            ids[sub] = topic
        await ws.send(json.dumps({"op": "subscribe", "subscriptions": [
            {"id": sub, "channelId": channels[topic]["id"]} for sub, topic in ids.items()]}))
        while any(len(v) < wanted for v in got.values()):
            frame = await asyncio.wait_for(ws.recv(), deadline - time.monotonic())
            if isinstance(frame, bytes) and frame[0] == MESSAGE_DATA:
                sub, stamp = struct.unpack_from("<IQ", frame, 1)
                got[ids[sub]].append((stamp, frame[13:]))
            elif isinstance(frame, bytes) and frame[0] == TIME:
                times += 1
    return channels, got, times


@pytest.fixture(scope="module")
def live_run(tmp_path_factory):
    """A 3 s lift served live at real time on a free port, watched by a client while it runs."""
    out = tmp_path_factory.mktemp("live")
    proc = subprocess.Popen([CRANE_SIM, "run", "--discretization", "K1W1J1", "--t-end", str(T_END), "--out", str(out),
                             "--no-progress", "--live", "--live-port", "0"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        port = None
        for line in proc.stderr:  # the model's line, then the live view's address
            match = re.search(r"live view on ws://127\.0\.0\.1:(\d+)", line)
            if match:
                port = int(match.group(1))
                break
        assert port, "no live view announced"
        served = time.monotonic()
        watched = asyncio.run(_watch(port, ["/crane_sim/dynamic_coefficient", "/tf", "/crane_sim/scene"], 3, 30.0))
        stdout, stderr = proc.communicate(timeout=60)
        wall = time.monotonic() - served
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 0, stderr[-2000:]
    return out, watched, wall


def _row(stamp: int) -> int:
    return round(stamp * 1e-9 / STEP)


def test_live_view_serves_the_runs_outputs_at_their_times(live_run):
    out, (channels, got, times), wall = live_run
    csv = np.genfromtxt(out / "results.csv", delimiter=",", names=True)
    assert {f"/crane_sim/{name}" for name in OUTPUT_NAMES} | {"/tf", "/crane_sim/scene"} == set(channels)
    assert channels["/crane_sim/dynamic_coefficient"]["encoding"] == "json"
    for stamp, payload in got["/crane_sim/dynamic_coefficient"]:
        assert stamp == pytest.approx(csv["time"][_row(stamp)] * 1e9, abs=1.0)  # the message time is sim time
        # JSON carries the float exactly, the CSV 10 significant digits
        assert json.loads(payload)["data"] == pytest.approx(csv["dynamic_coefficient"][_row(stamp)], rel=1e-9)
    assert times >= 3  # the server's time (Foxglove's clock) follows the rows
    assert wall >= 0.8 * T_END, f"a {T_END:g} s run served at real time took {wall:.2f} s"  # paced, not a burst


def test_live_tf_decodes_as_foxglove_does_and_places_the_boom_head(live_run):
    """/tf (foxglove.FrameTransforms, protobuf) decoded with the descriptors the server advertises,
    composed from `world` to the boom's last element: the boom head of the outputs kernel (CSV)."""
    out, (channels, got, _), _ = live_run
    csv = np.genfromtxt(out / "results.csv", delimiter=",", names=True)
    assert channels["/tf"]["schemaName"] == "foxglove.FrameTransforms" and channels["/tf"]["encoding"] == "protobuf"
    assert channels["/crane_sim/scene"]["schemaName"] == "foxglove.SceneUpdate"
    frame_transforms = _decoder(channels["/tf"])
    from crane_model.api.build import model_for
    from crane_model.api.spec import load_spec
    from ros2_node.frames import element_frames

    model = model_for(load_spec(), "K1W1J1", "rfem")
    head_body = element_frames(model)[int(model.kernel.point_body[Point.HEAD])]
    for stamp, payload in got["/tf"]:
        tree = {t.child_frame_id: t for t in frame_transforms.FromString(payload).transforms}
        point, frame = np.array([*model.kernel.point_local[Point.HEAD], 1.0]), head_body
        while frame != "world":
            t = tree[frame]
            q, p = t.rotation, t.translation
            x, y, z, w = q.x, q.y, q.z, q.w
            pose = np.eye(4)
            pose[:3, :3] = [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]
            pose[:3, 3] = [p.x, p.y, p.z]
            point, frame = pose @ point, t.parent_frame_id
        # CSV values have 10 significant digits: 1e-8 of ~50 m
        np.testing.assert_allclose(point[:3], [csv[f"boom_head_{a}"][_row(stamp)] for a in "xyz"], atol=1e-6)
    assert got["/crane_sim/scene"]


def test_live_layout_names_only_what_the_live_view_serves(live_run):
    """docs/foxglove/crane-live.json: its topics are the live view's channels and its paths resolve in
    what the client decoded (JSON outputs; /tf through its protobuf class)."""
    _, (channels, got, _), _ = live_run
    layout = foxglove_layout.load("crane-live.json")
    topics, paths, frames = foxglove_layout.named(layout)
    assert topics <= set(channels) and frames == {"world"}
    tf = _decoder(channels["/tf"]).FromString(got["/tf"][-1][1])
    for panel, path in paths:
        topic, rest = foxglove_layout.split(path)
        assert topic in channels, f"{panel}: topic {topic} is not served"
        message = tf if topic == "/tf" else {"data": 0.0}  # every output channel: {"data": number}
        values = foxglove_layout.resolve(message, rest)
        assert len(values) == 1 and isinstance(values[0], float), f"{panel}: {path} gives {values}"


def _listening(port: int) -> set[str]:
    """The addresses a TCP port listens on here (/proc/net/tcp and tcp6, state 0A = LISTEN)."""
    found = set()
    for name in ("/proc/net/tcp", "/proc/net/tcp6"):
        for line in Path(name).read_text().splitlines()[1:]:
            local, state = line.split()[1], line.split()[3]
            address, _, hex_port = local.partition(":")
            if state == "0A" and int(hex_port, 16) == port:
                if len(address) == 8:  # IPv4, little-endian
                    found.add(".".join(str(b) for b in reversed(bytes.fromhex(address))))
                else:
                    found.add(address)
    return found


def test_live_view_binds_loopback_only_and_refuses_bad_options(tmp_path, capsys):
    from crane_model.api.build import build_simulator

    sim = build_simulator({"discretization": "K0W0J0", "base_motion": "none"})
    view = LiveView(sim, port=0, rate=0.0)
    try:
        assert view.url == f"ws://127.0.0.1:{view.port}" and view.port > 0
        assert _listening(view.port) == {"127.0.0.1"}  # not 0.0.0.0, not another interface
        with pytest.raises(Exception, match="`live_port`: cannot serve on 127.0.0.1"):
            LiveView(sim, port=view.port)  # taken
    finally:
        view.finish(True)
    with pytest.raises(Exception, match="`live_rate`"):
        LiveView(sim, port=0, rate=-1.0)
    for bad in (["--live-port", "70000"], ["--live-rate", "-1"], ["--live-rate", "nan"]):
        assert main(["run", "--live", *bad, "--out", str(tmp_path)]) == 2
    assert "not a port" in capsys.readouterr().err
