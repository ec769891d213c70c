"""MCAP writing alone: legocli's lean writer against foxglove-sdk's, on the messages of one trace.

Usage: python benchmarks/bench_mcap_writers.py [TRACE] [--repeats 5]

Without TRACE, assignment 3 seed 0 is run first (its trace.mcap, in a temporary folder). Every
message of the trace is written again, in log-time order, on the channels of
:func:`legocli.trace.channels.channel_specs`: by :class:`legocli.trace.mcapfile.LeanMcapWriter`
(what the trace uses) and by foxglove-sdk's ``open_mcap`` at zstd level 1 on one thread (the lean
writer's setting) and at the SDK's defaults. Prints each file's size and the median CPU and wall
time of writing it. Needs the live extra (``pip install -e ".[live]"``).
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time
from pathlib import Path

from mcap.reader import make_reader

from legocli.trace.channels import MESSAGE_ENCODING, SCHEMA_ENCODING, channel_specs
from legocli.trace.mcapfile import LeanMcapWriter


def _messages(path: Path) -> list[tuple[str, int, bytes]]:
    with open(path, "rb") as f:
        return [(c.topic, m.log_time, m.data) for _, c, m in make_reader(f).iter_messages(log_time_order=True)]


def _lean(path: Path, messages) -> None:
    specs = channel_specs()
    with open(path, "wb") as out:
        writer = LeanMcapWriter(out)
        writer.start(profile="", library="legocli")
        schemas: dict[str, int] = {}
        channels: dict[str, int] = {}
        for s in specs:
            if s.schema_name not in schemas:
                schemas[s.schema_name] = writer.register_schema(
                    name=s.schema_name, encoding=SCHEMA_ENCODING, data=s.schema_data
                )
            channels[s.topic] = writer.register_channel(
                topic=s.topic, message_encoding=MESSAGE_ENCODING, schema_id=schemas[s.schema_name]
            )
        for topic, t, data in messages:
            writer.add_message(channels[topic], t, data, t)
        writer.finish()


def _sdk(path: Path, messages, level: int, threads: int | None) -> None:
    import foxglove

    ctx = foxglove.Context()
    channels = {
        s.topic: foxglove.Channel(
            s.topic,
            schema=foxglove.Schema(name=s.schema_name, encoding=SCHEMA_ENCODING, data=s.schema_data),
            message_encoding=MESSAGE_ENCODING,
            context=ctx,
        )
        for s in channel_specs()
    }
    options = foxglove.mcap.MCAPWriteOptions(compression_level=level, compression_threads=threads, chunk_size=1 << 20)
    with foxglove.open_mcap(path, allow_overwrite=True, context=ctx, writer_options=options):
        for topic, t, data in messages:
            channels[topic].log(data, log_time=t)


def _measure(name: str, repeats: int, fn, path: Path, *args) -> None:
    cpu, wall = [], []
    for _ in range(repeats):
        c0, w0 = time.process_time(), time.perf_counter()
        fn(path, *args)
        cpu.append(time.process_time() - c0)
        wall.append(time.perf_counter() - w0)
    print(
        f"{name:34s} {os.path.getsize(path) / 1e6:6.2f} MB  cpu {statistics.median(cpu):.3f} s"
        f"  wall {statistics.median(wall):.3f} s"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("trace", nargs="?", type=Path)
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="legocli-bench-mcap-") as tmp:
        tmp = Path(tmp)
        trace = args.trace
        if trace is None:
            from legocli.mission.runner import load_inputs, make_config, run_episode

            cfg = make_config(3)
            run_episode(cfg, load_inputs(cfg, 0), tmp / "run", "bench_mcap_writers")
            trace = tmp / "run" / "trace.mcap"
        messages = _messages(trace)
        print(f"{len(messages)} messages of {trace}")
        _measure("legocli lean writer (zstd 1)", args.repeats, _lean, tmp / "lean.mcap", messages)
        _measure("foxglove-sdk (zstd 1, one thread)", args.repeats, _sdk, tmp / "sdk1.mcap", messages, 1, 0)
        _measure("foxglove-sdk (its defaults)", args.repeats, _sdk, tmp / "sdk.mcap", messages, 0, None)


if __name__ == "__main__":
    main()
