"""The live view against clients that misbehave (issue 23): its log stays short (defect 12: about 13,000
lines of "Error sending message" for one client), and fuzzed WebSocket frames and protocol messages never
stop it serving a well-behaved client.  Every connection is bounded by socket timeouts."""

from __future__ import annotations

import base64
import json
import logging
import os
import re
import socket
import struct
import threading
import time

import pytest
from fuzz_budget import examples
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from crane_model.signals import OUTPUT_NAMES
from ros2_node.live import LOG_FIRST, SDK_LOGGERS, LiveView

SUBPROTOCOL = "foxglove.sdk.v1"
TIMEOUT = 5.0  # s any one socket operation may take


class Lines(logging.Handler):
    """The log lines the SDK's loggers let through (after their filters), as a user's stderr shows them."""

    def __init__(self):
        super().__init__(logging.DEBUG)
        self.lines: list[str] = []

    def emit(self, record):
        self.lines.append(record.getMessage())


@pytest.fixture(scope="module")
def view():
    """A live view of a small model on a free port, a thread serving rows (every 5 ms) while clients come and go."""
    from crane_model.api.build import build_simulator

    sim = build_simulator({"discretization": "K0W0J0", "base_motion": "none"})
    live = LiveView(sim, port=0, rate=0.0)
    lines = Lines()
    logging.getLogger("foxglove").addHandler(lines)
    stop = threading.Event()
    outputs = dict.fromkeys(OUTPUT_NAMES, 0.0)

    def serve():
        row = 0
        while not stop.is_set():
            live.publish(row * 0.01, outputs)
            row += 1
            time.sleep(0.005)

    thread = threading.Thread(target=serve, daemon=True)
    thread.start()
    try:
        yield live, lines
    finally:
        stop.set()
        thread.join(10)
        live.finish(True)
        logging.getLogger("foxglove").removeHandler(lines)


def _handshake(port: int) -> socket.socket:
    """A raw WebSocket connection (the upgrade done, the server's 101 read), every operation bounded."""
    sock = socket.create_connection(("127.0.0.1", port), timeout=TIMEOUT)
    key = base64.b64encode(os.urandom(16)).decode()
    sock.sendall((f"GET / HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
                  f"Sec-WebSocket-Key: {key}\r\nSec-WebSocket-Version: 13\r\n"
                  f"Sec-WebSocket-Protocol: {SUBPROTOCOL}\r\n\r\n").encode())
    head = b""
    while b"\r\n\r\n" not in head:
        part = sock.recv(4096)
        if not part:
            raise ConnectionError("closed during the upgrade")
        head += part
    assert head.startswith(b"HTTP/1.1 101"), head[:80]
    return sock


def _frame(payload: bytes, opcode: int = 1, fin: bool = True, mask: bool = True, rsv: int = 0,
           length: int | None = None) -> bytes:
    """A client WebSocket frame; ``length`` other than the payload's makes a lying header."""
    n = len(payload) if length is None else length
    head = bytes([(0x80 if fin else 0) | (rsv & 7) << 4 | (opcode & 0xF)])
    bit = 0x80 if mask else 0
    if n < 126:
        head += bytes([bit | n])
    elif n < 2**16:
        head += bytes([bit | 126]) + struct.pack(">H", n)
    else:
        head += bytes([bit | 127]) + struct.pack(">Q", n)
    if not mask:
        return head + payload
    key = os.urandom(4)
    return head + key + bytes(b ^ key[i % 4] for i, b in enumerate(payload))


def _subscribe_all(sock: socket.socket) -> None:
    """Read the advertisement, subscribe to every channel (the server then sends every row)."""
    ids: list[int] = []
    buffer = b""
    deadline = time.monotonic() + TIMEOUT
    while len(ids) < len(OUTPUT_NAMES) and time.monotonic() < deadline:
        buffer += sock.recv(65536)
        for match in buffer.split(b'"channels":')[1:]:
            ids += [int(x) for x in re.findall(rb'"id":(\d+)', match)]
    subs = [{"id": i, "channelId": c} for i, c in enumerate(sorted(set(ids)), 1)]
    sock.sendall(_frame(json.dumps({"op": "subscribe", "subscriptions": subs}).encode()))


def _well_behaved_client_is_served(port: int) -> None:
    """A client that connects, subscribes to an output and gets a message of it within TIMEOUT."""
    from websockets.sync.client import connect

    with connect(f"ws://127.0.0.1:{port}", subprotocols=[SUBPROTOCOL], open_timeout=TIMEOUT,
                 close_timeout=1) as ws:
        channels = {}
        deadline = time.monotonic() + TIMEOUT
        while "/crane_sim/load_z" not in channels:
            frame = ws.recv(timeout=max(0.1, deadline - time.monotonic()))
            msg = json.loads(frame) if isinstance(frame, str) else {}  # binary: the server's time
            if msg.get("op") == "advertise":
                channels.update({c["topic"]: c["id"] for c in msg["channels"]})
        subscription = {"id": 7, "channelId": channels["/crane_sim/load_z"]}
        ws.send(json.dumps({"op": "subscribe", "subscriptions": [subscription]}))
        while True:
            frame = ws.recv(timeout=max(0.1, deadline - time.monotonic()))
            if isinstance(frame, bytes) and frame[0] == 0x01:
                assert struct.unpack_from("<I", frame, 1)[0] == 7
                return


def test_defect_12_one_misbehaving_client_logs_a_few_lines_not_thousands(view):
    """The SDK's line for every message it cannot send a client, 13,000 times (as the issue counted):
    the first few pass, the rest are counted in one summary line per interval."""
    live, lines = view
    before = len(lines.lines)
    poller = logging.getLogger(SDK_LOGGERS[0])
    for _ in range(13_000):
        poller.error("Error sending message to client 127.0.0.1:40238: IO error: Broken pipe (os error 32)")
    live.log_limit.flush()
    got = lines.lines[before:]
    assert LOG_FIRST <= len(got) <= LOG_FIRST + 3, got[:3]
    assert any("12995 more like it" in line or "more like it left out" in line for line in got), got[-2:]


@pytest.mark.parametrize("how", ["reset", "half-close", "stop-reading"])
def test_misbehaving_clients_leave_a_short_log_and_a_working_server(view, how):
    """Clients that subscribe to everything, then reset the connection, close it abruptly or stop reading:
    at most a few lines per client and kind, and a well-behaved client is served after them."""
    live, lines = view
    before = len(lines.lines)
    held = []
    for _ in range(5):
        sock = _handshake(live.port)
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
        _subscribe_all(sock)
        time.sleep(0.2)
        if how == "reset":
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, struct.pack("ii", 1, 0))
            sock.close()
        elif how == "half-close":
            sock.shutdown(socket.SHUT_WR)
            held.append(sock)
        else:
            held.append(sock)
    time.sleep(1.0)  # rows keep coming for the clients that no longer read
    _well_behaved_client_is_served(live.port)
    for sock in held:
        sock.close()
    time.sleep(0.3)
    got = lines.lines[before:]
    assert len(got) <= 5 * 3 * LOG_FIRST, got[:10]  # 5 clients, a few kinds each


# a client's bad frames and messages: lying lengths, reserved bits, unknown opcodes, unmasked frames,
# text that is not UTF-8 or not JSON, JSON of the protocol with wrong types and unknown operations,
# binary client messages of any opcode
OPS = ["subscribe", "unsubscribe", "advertise", "unadvertise", "getParameters", "setParameters",
       "subscribeParameterUpdates", "subscribeConnectionGraph", "fetchAsset", "playbackControl", "bogus"]
JSON_VALUES = st.recursive(st.none() | st.booleans() | st.integers(-2**70, 2**70) | st.floats() |
                           st.text(max_size=20), lambda kids: st.lists(kids, max_size=4) |
                           st.dictionaries(st.text(max_size=12), kids, max_size=4), max_leaves=12)
PROTOCOL = st.builds(lambda op, extra: json.dumps({"op": op, **extra}).encode(), st.sampled_from(OPS),
                     st.dictionaries(st.sampled_from(["subscriptions", "channels", "subscriptionIds", "channelIds",
                                                      "parameterNames", "parameters", "id", "uri", "requestId"]),
                                     JSON_VALUES, max_size=3))
FRAMES = st.one_of(
    st.builds(_frame, PROTOCOL),
    st.builds(_frame, st.binary(max_size=64), st.integers(0, 15), st.booleans(), st.booleans(), st.integers(0, 7)),
    st.builds(lambda p, n: _frame(p, 2, length=n), st.binary(max_size=32), st.integers(0, 2**63 - 1)),
    st.builds(lambda p: _frame(p, 2), st.binary(min_size=1, max_size=40)),
    st.binary(max_size=64),  # not a frame at all
)


@settings(max_examples=examples(40, long=10_000), deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(frames=st.lists(FRAMES, min_size=1, max_size=4), abort=st.booleans())
def test_fuzzed_frames_never_stop_the_live_view(view, frames, abort):
    live, _ = view
    try:
        sock = _handshake(live.port)
    except OSError:
        pytest.fail("the live view refused a connection after the fuzzed ones")
    try:
        for frame in frames:
            sock.sendall(frame)
        sock.settimeout(0.05)
        try:  # the server answers, closes, or says nothing: each is fine, a hang is not
            sock.recv(65536)
        except (TimeoutError, OSError):
            pass
    except OSError:
        pass  # the server closed the connection on a bad frame
    finally:
        if abort:
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, struct.pack("ii", 1, 0))
        sock.close()
    assert live.server.port == live.port
    _well_behaved_client_is_served(live.port)
