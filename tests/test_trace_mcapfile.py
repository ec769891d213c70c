"""The lean MCAP writer: the mcap package reads back everything it writes, indexes and CRCs included."""

import io

import pytest
from mcap.reader import NonSeekingReader, SeekingReader

from legocli.trace.mcapfile import LeanMcapWriter


def _write(chunk_size=512, messages=300, late_channel=True, batch=0):
    out = io.BytesIO()
    w = LeanMcapWriter(out, chunk_size_bytes=chunk_size)
    w.start(library="test")
    w.add_attachment(create_time=0, log_time=0, name="map.txt", media_type="text/plain", data=b"0 0\n")
    w.add_metadata("run", {"seed": "7", "assignment": "3"})
    s = w.register_schema("foxglove.Log", "jsonschema", b'{"type":"object"}')
    a = w.register_channel("/a", "json", s)
    b = w.register_channel("/b", "json", s)
    sent = []
    pending = []
    for k in range(messages):
        channel = a if k % 3 else b
        data = b'{"k":%d}' % k
        if batch:  # add_messages, a batch at a time
            pending.append((channel, 1000 * k, data))
            if len(pending) == batch or k == messages - 1:
                w.add_messages(*zip(*pending, strict=True))
                pending = []
        else:
            w.add_message(channel, log_time=1000 * k, data=data, publish_time=1000 * k)
        sent.append((channel, 1000 * k, data))
        if late_channel and k == messages // 2:
            c = w.register_channel("/late", "json", s)
            w.add_message(c, log_time=1000 * k, data=b"{}", publish_time=1000 * k)
            sent.append((c, 1000 * k, b"{}"))
    w.finish()
    return out.getvalue(), sent


@pytest.mark.parametrize("reader_class", [SeekingReader, NonSeekingReader])
def test_every_message_reads_back_in_order_with_valid_crcs(reader_class):
    data, sent = _write()
    reader = reader_class(io.BytesIO(data), validate_crcs=True)
    got = [(c.id, m.log_time, m.data) for _, c, m in reader.iter_messages(log_time_order=False)]
    assert got == sent


def test_summary_indexes_attachments_and_metadata():
    data, sent = _write()
    reader = SeekingReader(io.BytesIO(data), validate_crcs=True)
    summary = reader.get_summary()
    stats = summary.statistics
    assert stats.message_count == len(sent) and stats.chunk_count == len(summary.chunk_indexes) > 3
    assert stats.channel_message_counts == {1: 200, 2: 100, 3: 1}
    assert (stats.message_start_time, stats.message_end_time) == (0, 299_000)
    assert {c.topic for c in summary.channels.values()} == {"/a", "/b", "/late"}
    assert [a.name for a in reader.iter_attachments()] == ["map.txt"]
    assert [m.metadata for m in reader.iter_metadata()] == [{"seed": "7", "assignment": "3"}]
    # A time window is served from the chunk and message indexes.
    window = [m.log_time for _, _, m in reader.iter_messages(starting_at=100_000, ending_before=110_000)]
    assert window == sorted(window) and window[0] == 100_000 and window[-1] < 110_000


@pytest.mark.parametrize("batch", [1, 7, 50, 1000])
@pytest.mark.parametrize("chunk_size", [1, 100, 512, 1 << 20])
def test_messages_added_in_batches_give_the_bytes_of_one_by_one(batch, chunk_size):
    one_by_one = _write(chunk_size=chunk_size, late_channel=False)[0]
    assert _write(chunk_size=chunk_size, late_channel=False, batch=batch)[0] == one_by_one


def test_a_batch_on_an_unknown_channel_or_of_mismatched_lengths_is_refused():
    w = LeanMcapWriter(io.BytesIO())
    w.start()
    c = w.register_channel("/x", "json", w.register_schema("s", "jsonschema", b"{}"))
    with pytest.raises(ValueError, match="unknown channel"):
        w.add_messages([c, c + 1], [0, 0], [b"{}", b"{}"])
    with pytest.raises(ValueError, match="one channel id"):
        w.add_messages([c], [0, 1], [b"{}", b"{}"])


def test_same_calls_same_bytes_and_an_empty_file_is_valid():
    assert _write()[0] == _write()[0]
    out = io.BytesIO()
    w = LeanMcapWriter(out)
    w.start()
    w.register_channel("/x", "json", w.register_schema("s", "jsonschema", b"{}"))
    w.finish()
    reader = SeekingReader(io.BytesIO(out.getvalue()), validate_crcs=True)
    assert list(reader.iter_messages()) == [] and reader.get_summary().statistics.message_count == 0


def test_message_indexes_are_the_bytes_the_mcap_package_writes():
    from mcap.data_stream import RecordBuilder
    from mcap.records import MessageIndex

    from legocli.trace.mcapfile import _message_index

    entries = [(0, 0), (1_000_000_123, 4096), (2**40, 2**33)]
    builder = RecordBuilder()
    MessageIndex(channel_id=7, records=entries).write(builder)
    expected = builder.end()
    assert _message_index(7, entries) == expected
    assert _message_index(7, [v for pair in entries for v in pair]) == expected  # as the writer keeps them


def test_a_message_on_an_unknown_channel_is_refused():
    w = LeanMcapWriter(io.BytesIO())
    w.start()
    with pytest.raises(ValueError, match="unknown channel"):
        w.add_message(5, 0, b"{}", 0)


def test_trace_writer_write_many_gives_the_bytes_and_the_taps_of_write_encoded(tmp_path):
    from legocli.trace.writer import TraceWriter

    messages = [("/tf" if k % 3 else "/base/pose", 1000 * k, b'{"k":%d}' % k) for k in range(50)]
    files, taps = [], []
    for batched in (False, True):
        seen = []
        path = tmp_path / f"{batched}.mcap"
        with TraceWriter(path, {"seed": "1"}, {}, chunk_size_bytes=300, tap=lambda *m, seen=seen: seen.append(m)) as w:
            if batched:
                w.write_many(
                    [w.channel_id(t) for t, _, _ in messages], [t for _, t, _ in messages], [d for *_, d in messages]
                )
            else:
                for topic, t, data in messages:
                    w.write_encoded(topic, t, data)
            assert w.last_time_ns == 49_000
        files.append(path.read_bytes())
        taps.append(seen)
    assert files[0] == files[1] and taps[0] == taps[1] == messages
