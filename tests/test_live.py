"""``legocli run --live``: the trace's channels over the Foxglove WebSocket protocol, and pacing."""

from __future__ import annotations

import functools
import json
import socket
import subprocess
import sys
import threading
import time

import jsonschema
import pytest
from click.testing import CliRunner
from foxglove_client import SUBPROTOCOLS, collect
from mcap.reader import make_reader
from trace_synth import FakeEvent, state_at, world_and_map, write_synthetic_trace

from legocli.cli import cli
from legocli.config import Config
from legocli.errors import LegoError
from legocli.mission.outputs import WALL_CLOCK_FIELDS
from legocli.mission.watch import Pacer, WatchOptions, open_watch
from legocli.trace.channels import channel_specs
from legocli.trace.recorder import Recorder

needs_sdk = pytest.mark.skipif(
    any(__import__("importlib").util.find_spec(m) is None for m in ("foxglove", "websockets")),
    reason="the live extra (foxglove-sdk) or websockets is not installed",
)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _validators(got) -> dict:
    return {topic: jsonschema.Draft202012Validator(json.loads(ch["schema"])) for topic, ch in got.channels.items()}


def _file_messages(path) -> dict[str, list[bytes]]:
    out: dict[str, list[bytes]] = {}
    with open(path, "rb") as f:
        for _, channel, message in make_reader(f).iter_messages(log_time_order=False):
            out.setdefault(channel.topic, []).append(message.data)
    return out


def _wait(predicate, timeout_s: float = 20.0) -> None:
    deadline = time.monotonic() + timeout_s
    while not predicate():
        assert time.monotonic() < deadline, "timed out"
        time.sleep(0.02)


def _client_thread(url, topics, enough):
    result: dict = {}
    subscribed = threading.Event()

    def run():
        result["got"] = collect(url, topics, enough, timeout_s=60, connected=subscribed.set)

    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    return thread, subscribed, result


def _ended(got) -> bool:
    return any(b'"name":"end"' in data for data in got.on("/events"))


@needs_sdk
def test_server_advertises_the_trace_channels_and_sends_what_the_file_gets(tmp_path):
    from legocli.trace.live import LiveServer

    with LiveServer(port=0) as server:
        thread, subscribed, result = _client_thread(server.url, ["/tf", "/events"], _ended)
        assert subscribed.wait(30)
        _wait(lambda: server.clients_subscribed >= 2)
        path = tmp_path / "trace.mcap"
        write_synthetic_trace(path, duration_s=2.0, recorder=functools.partial(Recorder, tap=server.publish, batch=1))
        thread.join(60)
    got = result["got"]
    assert got.subprotocol in SUBPROTOCOLS and got.server_info["name"] == "legocli"
    # One set of channel definitions: the server advertises every topic with the file's schema.
    specs = {s.topic: s for s in channel_specs()}
    assert set(got.channels) == set(specs)
    for topic, ch in got.channels.items():
        assert ch["encoding"] == "json" and ch["schemaEncoding"] == "jsonschema"
        assert ch["schemaName"] == specs[topic].schema_name
        assert ch["schema"].encode() == specs[topic].schema_data
    validators = _validators(got)
    tf, events = got.on("/tf"), got.on("/events")
    assert len(tf) >= 30 and len(events) == 4
    for topic in ("/tf", "/events"):
        for data in got.on(topic):
            validators[topic].validate(json.loads(data))
    # The very bytes the file holds, in the same order.
    written = _file_messages(path)
    assert tf == written["/tf"] and events == written["/events"]
    assert [json.loads(e)["name"] for e in events] == ["start", "arrived", "failed", "end"]
    # The server's clock follows simulated time (its broadcasts travel apart from the messages, so
    # the last few may still be on their way when the client has seen the end event).
    assert len(got.times_ns) >= 30 and got.times_ns == sorted(got.times_ns) and got.times_ns[-1] <= 2_000_000_000


@needs_sdk
def test_a_client_that_connects_late_gets_the_map_bricks_and_events_again(tmp_path):
    from legocli.trace.live import LiveServer

    spec, text, world = world_and_map()
    cfg = Config()
    with LiveServer(port=0) as server:
        rec = Recorder(
            tmp_path / "t.mcap",
            cfg,
            seed=0,
            command="test",
            map_spec=spec,
            map_path="maps/assignment1.txt",
            map_text=text,
            world=world,
            tap=server.publish,
            batch=1,
        )
        rec.on_event(FakeEvent(0.0, "start", "assignment 1, seed 0"))  # all sent before anyone listens

        def enough(got):
            scene = b"".join(got.on("/scene"))
            return b"map/areas" in scene and any(b"brick_3" in d for d in got.on("/tf")) and got.on("/events")

        thread, subscribed, result = _client_thread(server.url, ["/scene", "/tf", "/events"], enough)
        assert subscribed.wait(30)
        t = 0.0
        while thread.is_alive() and t < 30:
            t += 1 / 30
            state, est = state_at(t, world)
            rec.on_state(t, state, est)
            time.sleep(0.01)
        thread.join(10)
        rec.close()
    got = result["got"]
    assert enough(got)
    assert json.loads(got.on("/events")[0])["name"] == "start"


def test_pacer_holds_simulated_time_to_speed_times_the_wall_clock():
    now = [100.0]
    waits = []

    def sleep(s):
        waits.append(s)
        now[0] += s

    pacer = Pacer(2.0, clock=lambda: now[0], sleep=sleep)
    loop = type("Loop", (), {"mission_time_s": 0.0})()
    for k in range(61):
        loop.mission_time_s = k / 60
        pacer.on_control_step(loop)
    assert now[0] == pytest.approx(100.0 + 0.5)  # one simulated second at 2x
    # A pause of 5 s is not caught up afterwards.
    now[0] += 5.0
    pacer.shift(5.0)
    waits.clear()
    loop.mission_time_s = 1.0 + 1 / 60
    pacer.on_control_step(loop)
    assert waits == [pytest.approx(1 / 120)]
    # Falling far behind (a slow step) restarts the pace instead of rushing.
    now[0] += 3.0
    loop.mission_time_s += 1 / 60
    pacer.on_control_step(loop)
    waits.clear()
    loop.mission_time_s += 1 / 60
    pacer.on_control_step(loop)
    assert waits == [pytest.approx(1 / 120)]


def test_watch_flags_are_checked():
    assert open_watch(False, None, False, None) is None
    with pytest.raises(LegoError, match="--port"):
        open_watch(False, 9000, False, None)
    with pytest.raises(LegoError, match="--speed"):
        open_watch(False, None, False, 2.0)
    with pytest.raises(ValueError):
        WatchOptions(gui=True, speed=-1.0)


def _one_line(result) -> str:
    lines = [line for line in result.output.splitlines() if line.strip()]
    assert len(lines) == 1 and "Traceback" not in result.output, result.output
    return lines[0]


@needs_sdk
def test_busy_port_is_one_line_and_exit_2(tmp_path):
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        result = CliRunner().invoke(
            cli, ["run", "-a", "1", "--live", "--port", str(port), "--out", str(tmp_path / "o")]
        )
    assert result.exit_code == 2
    assert f"--port {port}" in _one_line(result)
    assert not (tmp_path / "o").exists()


def test_missing_sdk_is_one_line_and_exit_2(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "foxglove", None)  # import foxglove raises ImportError
    result = CliRunner().invoke(cli, ["run", "-a", "1", "--live", "--out", str(tmp_path / "o")])
    assert result.exit_code == 2
    line = _one_line(result)
    assert "foxglove-sdk" in line and "legocli[live]" in line


def _deterministic(summary: dict) -> dict:
    return {k: v for k, v in summary.items() if k not in (*WALL_CLOCK_FIELDS, "command")}


@pytest.mark.slow
@needs_sdk
def test_live_run_streams_to_a_client_and_gives_the_plain_run_outputs(tmp_path):
    port = _free_port()
    live_out, plain_out = tmp_path / "live", tmp_path / "plain"
    args = [sys.executable, "-m", "legocli", "run", "-a", "1", "-s", "0", "--quiet"]
    proc = subprocess.Popen([*args, "--out", str(live_out), "--live", "--port", str(port), "--speed", "0"])
    try:
        got = collect(f"ws://127.0.0.1:{port}", ["/tf", "/events"], _ended, timeout_s=240)
        assert proc.wait(240) == 0
    finally:
        proc.kill()
        proc.wait()
    validators = _validators(got)
    assert len(got.on("/tf")) > 100 and _ended(got)
    for topic in ("/tf", "/events"):
        for data in got.on(topic):
            validators[topic].validate(json.loads(data))
    assert subprocess.run([*args, "--out", str(plain_out)]).returncode == 0
    for name in ("OUTPUT.txt", "world.json"):
        assert (live_out / name).read_bytes() == (plain_out / name).read_bytes(), name
    live, plain = (json.loads((d / "summary.json").read_text()) for d in (live_out, plain_out))
    assert _deterministic(live) == _deterministic(plain)
    assert _file_messages(live_out / "trace.mcap")["/tf"] == _file_messages(plain_out / "trace.mcap")["/tf"]
