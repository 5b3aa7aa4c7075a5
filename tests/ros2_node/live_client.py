"""A Foxglove WebSocket client run beside the node in its network namespace (tests/ros2_node/test_node_live.py):
``python live_client.py PORT TOPIC N`` subscribes to TOPIC and prints, as JSON, the first N messages'
(log time ns, decoded JSON payload) and how many channels the server advertised."""

from __future__ import annotations

import asyncio
import json
import struct
import sys
import time

import websockets

SUBPROTOCOL = "foxglove.sdk.v1"
MESSAGE_DATA = 0x01


async def connect(port: int, deadline: float):
    """A client connection to the server on 127.0.0.1:``port``, retried until it listens or ``deadline``."""
    while True:
        try:
            return await websockets.connect(f"ws://127.0.0.1:{port}", subprotocols=[SUBPROTOCOL])
        except OSError:
            if time.monotonic() > deadline:
                raise
            await asyncio.sleep(0.2)


async def watch(port: int, topic: str, wanted: int, timeout: float = 60.0) -> dict:
    deadline = time.monotonic() + timeout
    ws = await connect(port, deadline)
    channels: dict[str, dict] = {}
    got = []
    async with ws:
        while topic not in channels:
            msg = json.loads(await asyncio.wait_for(ws.recv(), deadline - time.monotonic()))
            if msg["op"] == "advertise":
                channels.update({c["topic"]: c for c in msg["channels"]})
        await ws.send(json.dumps({"op": "subscribe", "subscriptions": [{"id": 1, "channelId": channels[topic]["id"]}]}))
        while len(got) < wanted:
            frame = await asyncio.wait_for(ws.recv(), deadline - time.monotonic())
            if isinstance(frame, bytes) and frame[0] == MESSAGE_DATA:
                _, stamp = struct.unpack_from("<IQ", frame, 1)
                got.append((stamp, json.loads(frame[13:])))
    return {"messages": got, "channels": len(channels)}


if __name__ == "__main__":
    port, topic, n = int(sys.argv[1]), sys.argv[2], int(sys.argv[3])
    print(json.dumps(asyncio.run(watch(port, topic, n))))
