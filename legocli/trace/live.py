"""``legocli run --live``: the trace's messages served over the Foxglove WebSocket protocol as they are written.

The server (the ``foxglove-sdk`` package, an optional extra: ``pip install 'legocli[live]'``) listens
on 127.0.0.1 and advertises the channels of :func:`legocli.trace.channels.channel_specs`, the very
definitions the MCAP file is written with. :class:`LiveServer` is a tap on the trace writer: every
message the file receives is published too, with its simulated time as log time, and the server's
clock (the ``time`` capability) follows simulated time, so Foxglove's "Open connection" shows the
run as it happens.

A client that connects late missed the messages sent once: the map, the bricks' poses (sent when
they move), the last camera images and the event log. The server keeps those and sends them again
when a client subscribes to their topic; entities and transforms replace what a client already has,
so the other clients lose nothing by receiving them twice.

Recent releases of the SDK accept the protocol under its current name, ``foxglove.sdk.v1``; the
messages are those of ``foxglove.websocket.v1``.
"""

from __future__ import annotations

import json
import threading

from legocli.errors import LegoError
from legocli.trace import messages as msg
from legocli.trace.channels import CAMERAS, MESSAGE_ENCODING, SCHEMA_ENCODING, camera_topic, channel_specs

DEFAULT_PORT = 8765
"""Foxglove's usual WebSocket port."""
HOST = "127.0.0.1"
"""Only this machine may connect: the server has no authentication."""
INSTALL_HINT = "pip install 'legocli[live]' (the foxglove-sdk package)"
"""How to get the optional package the live server needs."""
_LATCHED_IMAGE_TOPICS = tuple(camera_topic(c, k) for c in CAMERAS for k in ("image", "calibration"))


def _foxglove():
    try:
        import foxglove
        import foxglove.websocket
    except ImportError:
        raise LegoError(f"--live needs the foxglove-sdk package, which is not installed: {INSTALL_HINT}") from None
    return foxglove


def _listener_class(foxglove):
    """A ``ServerListener`` that notes which topics clients subscribed to (it runs on the server's thread)."""

    class _Subscriptions(foxglove.websocket.ServerListener):
        def __init__(self) -> None:
            self.lock = threading.Lock()
            self.topics: set[str] = set()
            self.clients = 0

        def on_subscribe(self, client, channel) -> None:
            with self.lock:
                self.topics.add(channel.topic)
                self.clients += 1

        def take(self) -> set[str]:
            with self.lock:
                topics, self.topics = self.topics, set()
            return topics

    return _Subscriptions


class LiveServer:
    """A Foxglove WebSocket server on ``127.0.0.1:port`` that publishes what the trace writes.

    Args:
        port: TCP port (0: any free one; see :attr:`port`).
        name: the server's name, shown by Foxglove.

    Raises:
        LegoError: when foxglove-sdk is not installed, or the port cannot be bound (one line each).
    """

    def __init__(self, port: int = DEFAULT_PORT, name: str = "legocli") -> None:
        foxglove = _foxglove()
        self._context = foxglove.Context()
        self._channels = {
            spec.topic: foxglove.Channel(
                spec.topic,
                schema=foxglove.Schema(name=spec.schema_name, encoding=SCHEMA_ENCODING, data=spec.schema_data),
                message_encoding=MESSAGE_ENCODING,
                context=self._context,
            )
            for spec in channel_specs()
        }
        self._subscriptions = _listener_class(foxglove)()
        try:
            self._server = foxglove.start_server(
                name=name,
                host=HOST,
                port=port,
                capabilities=[foxglove.websocket.Capability.Time],
                server_listener=self._subscriptions,
                context=self._context,
            )
        except RuntimeError as err:
            detail = str(err).removeprefix("FoxgloveError: ")
            raise LegoError(f"--port {port}: cannot serve on {HOST}:{port} ({detail})") from None
        self._time_ns = -1
        self._scene: list[bytes] = []
        self._events: list[bytes] = []
        self._latest: dict[str, bytes] = {}
        self._bricks: dict[str, dict] = {}
        self._closed = False

    @property
    def port(self) -> int:
        """The TCP port the server listens on."""
        return self._server.port

    @property
    def url(self) -> str:
        """The address to open in Foxglove (Open connection -> Foxglove WebSocket)."""
        return f"ws://{HOST}:{self.port}"

    @property
    def clients_subscribed(self) -> int:
        """How many subscriptions clients have made so far."""
        return self._subscriptions.clients

    def publish(self, topic: str, time_ns: int, data: bytes) -> None:
        """Send one message (already JSON-encoded) of one of the trace's topics, at simulated time ``time_ns``."""
        if self._closed:
            return
        topics = self._subscriptions.take()
        if topics:
            self._send_again(topics)
        self._keep(topic, time_ns, data)
        self._channels[topic].log(data, log_time=time_ns)
        if time_ns > self._time_ns:
            self._time_ns = time_ns
            self._server.broadcast_time(time_ns)

    def _keep(self, topic: str, time_ns: int, data: bytes) -> None:
        """Keep what a client connecting later would otherwise never receive."""
        if topic == "/scene":
            self._scene.append(data)
        elif topic == "/events":
            self._events.append(data)
        elif topic in _LATCHED_IMAGE_TOPICS:
            self._latest[topic] = data
        elif topic == "/tf" and b'"brick_' in data:
            for tr in json.loads(data)["transforms"]:
                if tr["child_frame_id"].startswith("brick_"):
                    self._bricks[tr["child_frame_id"]] = tr

    def _send_again(self, topics: set[str]) -> None:
        """What was kept of these topics, stamped now (a live client takes a message's time as its arrival)."""
        now = max(self._time_ns, 0)
        resend: list[tuple[str, int, bytes]] = []
        if "/scene" in topics:
            resend += [("/scene", now, data) for data in self._scene]
        if "/events" in topics:
            resend += [("/events", now, data) for data in self._events]
        if "/tf" in topics and self._bricks:
            resend.append(("/tf", now, msg.dumps({"transforms": list(self._bricks.values())})))
        resend += [(t, now, self._latest[t]) for t in sorted(topics) if t in self._latest]
        for topic, time_ns, data in resend:
            self._channels[topic].log(data, log_time=time_ns)

    def close(self) -> None:
        """Stop the server (idempotent); connected clients see the connection close."""
        if not self._closed:
            self._closed = True
            self._server.stop()

    def __enter__(self) -> LiveServer:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
