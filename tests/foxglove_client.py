"""A minimal Foxglove WebSocket client (the ``foxglove.websocket.v1`` messages) for the live-server tests.

It offers the protocol under both of its names: ``foxglove.websocket.v1`` and ``foxglove.sdk.v1``
(what recent foxglove-sdk servers accept; the messages are the same). Server messages: JSON text
``serverInfo`` and ``advertise``; binary opcode 1 (message data: u32 subscription id, u64 log time,
payload) and opcode 2 (time: u64).
"""

from __future__ import annotations

import asyncio
import json
import struct
import time
from dataclasses import dataclass, field

SUBPROTOCOLS = ["foxglove.websocket.v1", "foxglove.sdk.v1"]


@dataclass
class Received:
    """What a client got: the server's info, its channels by topic, messages and time broadcasts."""

    subprotocol: str | None = None
    server_info: dict | None = None
    channels: dict[str, dict] = field(default_factory=dict)
    messages: list[tuple[str, int, bytes]] = field(default_factory=list)
    times_ns: list[int] = field(default_factory=list)

    def on(self, topic: str) -> list[bytes]:
        """Payloads received on ``topic``."""
        return [data for t, _, data in self.messages if t == topic]


async def _session(url: str, topics: list[str], enough, timeout_s: float, connected) -> Received:
    import websockets

    got = Received()
    deadline = time.monotonic() + timeout_s
    while True:  # the server may not be listening yet
        try:
            ws = await websockets.connect(url, subprotocols=SUBPROTOCOLS, max_size=None, open_timeout=5)
            break
        except OSError:
            if time.monotonic() > deadline:
                raise
            await asyncio.sleep(0.1)
    async with ws:
        got.subprotocol = ws.subprotocol
        subscriptions: dict[int, str] = {}
        try:
            while time.monotonic() < deadline:
                try:
                    frame = await asyncio.wait_for(ws.recv(), timeout=max(0.05, deadline - time.monotonic()))
                except TimeoutError:
                    break
                if isinstance(frame, str):
                    body = json.loads(frame)
                    if body["op"] == "serverInfo":
                        got.server_info = body
                    elif body["op"] == "advertise":
                        new = []
                        for ch in body["channels"]:
                            got.channels[ch["topic"]] = ch
                            if ch["topic"] in topics:
                                sub = len(subscriptions) + 1
                                subscriptions[sub] = ch["topic"]
                                new.append({"id": sub, "channelId": ch["id"]})
                        if new:
                            await ws.send(json.dumps({"op": "subscribe", "subscriptions": new}))
                            if connected is not None:
                                connected()
                    continue
                if frame[0] == 1:
                    sub, log_time = struct.unpack_from("<IQ", frame, 1)
                    got.messages.append((subscriptions[sub], log_time, bytes(frame[13:])))
                elif frame[0] == 2:
                    got.times_ns.append(struct.unpack_from("<Q", frame, 1)[0])
                if enough(got):
                    break
        except Exception as exc:  # the server stopped: keep what arrived
            if not type(exc).__name__.startswith("ConnectionClosed"):
                raise
    return got


def collect(url: str, topics: list[str], enough=lambda got: False, timeout_s: float = 60.0, connected=None) -> Received:
    """Connect to ``url``, subscribe to ``topics`` once advertised, and collect until ``enough(got)``,
    the server closes the connection, or ``timeout_s`` passes. ``connected()`` is called once subscribed."""
    return asyncio.run(_session(url, topics, enough, timeout_s, connected))
