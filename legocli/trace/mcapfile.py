"""A lean MCAP writer for traces: chunked, zstd-compressed, fully indexed, and cheap per message.

A trace holds tens of thousands of small messages (three per 30 Hz sample), and the ``mcap``
package's writer spends about 5 us on each in Python (a record object, statistics, an index entry,
a buffered record builder), which measured as a fifth of the trace's cost to the episode. Here a
message is one ``struct.pack`` of its record header appended to the open chunk's buffer, and its
index entry one list append. Every other record (header, schemas, channels, chunks, message and
chunk indexes, attachments, metadata, statistics, summary offsets, footer) is built with the
``mcap`` package's own record classes, so the file layout is the package's, and the package's
reader reads it (see ``tests/test_trace_mcapfile.py``). The layout follows the MCAP specification
(https://mcap.dev/spec): magic, header, data section (attachments and metadata outside chunks;
schemas, channels and messages inside them, each chunk followed by its message indexes), data end,
summary section (schemas, channels, statistics, chunk, attachment and metadata indexes, then the
summary offsets), footer, magic. CRCs are computed for chunks and the summary.

Nothing in the file depends on the wall clock, so the same calls write the same bytes.
"""

from __future__ import annotations

import struct
import zlib
from bisect import bisect_left
from collections import Counter, defaultdict
from collections.abc import Sequence
from itertools import accumulate, chain
from typing import BinaryIO

import numpy as np

MAGIC = b"\x89MCAP0\r\n"
_MESSAGE_HEADER = struct.Struct("<BQHIQQ")  # opcode, record length, channel, sequence, log time, publish time
_MESSAGE_FIXED_BYTES = 2 + 4 + 8 + 8
_OPCODE_MESSAGE = 0x05
_OPCODE_MESSAGE_INDEX = 0x07


def _message_index(channel_id: int, entries: list[int]) -> bytes:
    """A MessageIndex record: channel id, then the (log time, offset in chunk) pairs as one array
    (``entries`` holds them flat: time, offset, time, offset, ...).

    Packed in one go (the ``mcap`` package's record packs each pair on its own: a few tens of ms
    per trace); the same bytes, see ``tests/test_trace_mcapfile.py``.
    """
    pairs = np.asarray(entries, dtype="<u8").tobytes()
    body = struct.pack("<HI", channel_id, len(pairs)) + pairs
    return struct.pack("<BQ", _OPCODE_MESSAGE_INDEX, len(body)) + body


class LeanMcapWriter:
    """Writes an MCAP file to a binary stream; the calls mirror ``mcap.writer.Writer``'s.

    Args:
        stream: an open binary file (not closed by :meth:`finish`).
        chunk_size_bytes: uncompressed size of a chunk before it is compressed and written.
        zstd_level: zstd compression level of the chunks (1: measured on a trace both faster and
            smaller than the default 3, JSON of micrometre integers compressing well either way).
    """

    def __init__(self, stream: BinaryIO, chunk_size_bytes: int = 1 << 20, zstd_level: int = 1) -> None:
        import zstandard

        self._stream = stream
        self._chunk_size = chunk_size_bytes
        self._compressor = zstandard.ZstdCompressor(level=zstd_level)
        self._schemas: dict[int, object] = {}
        self._channels: dict[int, object] = {}
        self._chunk: list[bytes] = []  # the open chunk's records, joined once when it is written
        self._chunk_bytes = 0  # their length
        self._chunk_index: dict[int, list[int]] = {}  # channel -> log time, offset, log time, offset, ...
        self._chunk_start_ns = 0
        self._chunk_end_ns = 0
        self._chunk_messages = 0
        self._chunk_indexes: list = []
        self._attachment_indexes: list = []
        self._metadata_indexes: list = []
        self._message_counts: dict[int, int] = defaultdict(int)
        self._message_count = 0
        self._start_ns = 0
        self._end_ns = 0
        self._chunk_count = 0
        self._offset = 0  # bytes written to the stream so far

    # --- records through the mcap package ------------------------------------------------------
    def _record_bytes(self, record) -> bytes:
        from mcap.data_stream import RecordBuilder

        builder = RecordBuilder()
        record.write(builder)
        return builder.end()

    def _write(self, data: bytes) -> int:
        """Append bytes to the stream; returns the offset they start at."""
        start = self._offset
        self._stream.write(data)
        self._offset += len(data)
        return start

    def start(self, profile: str = "", library: str = "legocli") -> None:
        """Write the magic and the header record."""
        from mcap.records import Header

        self._write(MAGIC)
        self._write(self._record_bytes(Header(profile=profile, library=library)))

    def register_schema(self, name: str, encoding: str, data: bytes) -> int:
        """Add a schema (written into the open chunk, ahead of its messages); returns its id (from 1)."""
        from mcap.records import Schema

        schema_id = len(self._schemas) + 1
        schema = Schema(id=schema_id, name=name, encoding=encoding, data=bytes(data))
        self._schemas[schema_id] = schema
        self._append(self._record_bytes(schema))
        return schema_id

    def register_channel(self, topic: str, message_encoding: str, schema_id: int) -> int:
        """Add a channel (written into the open chunk); returns its id (from 1)."""
        from mcap.records import Channel

        channel_id = len(self._channels) + 1
        channel = Channel(
            id=channel_id, schema_id=schema_id, topic=topic, message_encoding=message_encoding, metadata={}
        )
        self._channels[channel_id] = channel
        self._append(self._record_bytes(channel))
        return channel_id

    def add_attachment(self, create_time: int, log_time: int, name: str, media_type: str, data: bytes) -> None:
        """Write an attachment record (outside chunks) and index it."""
        from mcap.records import Attachment, AttachmentIndex

        self._finish_chunk()
        record = self._record_bytes(
            Attachment(create_time=create_time, log_time=log_time, name=name, media_type=media_type, data=data)
        )
        offset = self._write(record)
        self._attachment_indexes.append(
            AttachmentIndex(
                offset=offset,
                length=len(record),
                create_time=create_time,
                log_time=log_time,
                data_size=len(data),
                name=name,
                media_type=media_type,
            )
        )

    def add_metadata(self, name: str, data: dict[str, str]) -> None:
        """Write a metadata record (outside chunks) and index it."""
        from mcap.records import Metadata, MetadataIndex

        self._finish_chunk()
        record = self._record_bytes(Metadata(name=name, metadata=dict(data)))
        offset = self._write(record)
        self._metadata_indexes.append(MetadataIndex(offset=offset, length=len(record), name=name))

    # --- the hot path ----------------------------------------------------------------------------
    def _append(self, record: bytes) -> None:
        self._chunk.append(record)
        self._chunk_bytes += len(record)

    def add_message(self, channel_id: int, log_time: int, data: bytes, publish_time: int, sequence: int = 0) -> None:
        """Append a message to the open chunk (written when the chunk is full)."""
        entries = self._chunk_index.get(channel_id)
        if entries is None:
            if channel_id not in self._channels:
                raise ValueError(f"unknown channel id {channel_id}")
            entries = self._chunk_index[channel_id] = []
        entries += (log_time, self._chunk_bytes)
        self._chunk += (
            _MESSAGE_HEADER.pack(
                _OPCODE_MESSAGE, _MESSAGE_FIXED_BYTES + len(data), channel_id, sequence, log_time, publish_time
            ),
            data,
        )
        self._chunk_bytes += _MESSAGE_HEADER.size + len(data)
        if self._chunk_messages == 0:
            self._chunk_start_ns = self._chunk_end_ns = log_time
        elif log_time < self._chunk_start_ns:
            self._chunk_start_ns = log_time
        elif log_time > self._chunk_end_ns:
            self._chunk_end_ns = log_time
        self._chunk_messages += 1
        self._message_counts[channel_id] += 1
        if self._chunk_bytes >= self._chunk_size:
            self._finish_chunk()

    def add_messages(self, channel_ids: Sequence[int], log_times: Sequence[int], datas: Sequence[bytes]) -> None:
        """Append messages in order, as :meth:`add_message` would one by one (publish time = log time,
        sequence 0), to the same bytes and the same chunks, at a fraction of the Python work per message."""
        count = len(datas)
        if not (len(channel_ids) == len(log_times) == count):
            raise ValueError("one channel id and one log time per message")
        unknown = set(channel_ids) - self._channels.keys()
        if unknown:
            raise ValueError(f"unknown channel id {min(unknown)}")
        header, opcode, fixed = _MESSAGE_HEADER.pack, _OPCODE_MESSAGE, _MESSAGE_FIXED_BYTES
        # Where each message's record starts, counted from the first one's start.
        starts = list(accumulate([_MESSAGE_HEADER.size + len(d) for d in datas], initial=0))
        first = 0
        while first < count:
            base = self._chunk_bytes - starts[first]
            # The chunk is full after the first message that takes it to the chunk size, as one by one.
            last = min(count, bisect_left(starts, self._chunk_size - base, first + 1))
            ids, times = channel_ids[first:last], log_times[first:last]
            self._chunk += chain.from_iterable(
                (header(opcode, fixed + len(d), c, 0, t, t), d)
                for c, t, d in zip(ids, times, datas[first:last], strict=True)
            )
            self._chunk_bytes = base + starts[last]
            index = self._chunk_index
            for c, t, at in zip(ids, times, starts[first:last], strict=True):
                entries = index.get(c)
                if entries is None:
                    entries = index[c] = []
                entries += (t, base + at)
            low, high = min(times), max(times)
            if self._chunk_messages == 0:
                self._chunk_start_ns, self._chunk_end_ns = low, high
            else:
                self._chunk_start_ns = min(self._chunk_start_ns, low)
                self._chunk_end_ns = max(self._chunk_end_ns, high)
            self._chunk_messages += last - first
            for c, n in Counter(ids).items():
                self._message_counts[c] += n
            if self._chunk_bytes >= self._chunk_size:
                self._finish_chunk()
            first = last

    def _finish_chunk(self) -> None:
        """Compress and write the open chunk and its message indexes (nothing without messages:
        schemas and channels registered since stay in the buffer, ahead of the next messages)."""
        from mcap.records import Chunk, ChunkIndex

        if self._chunk_messages == 0:
            return
        raw = b"".join(self._chunk)
        compressed = self._compressor.compress(raw)
        start, end = self._chunk_start_ns, self._chunk_end_ns
        chunk = self._record_bytes(
            Chunk(
                compression="zstd",
                data=compressed,
                message_start_time=start,
                message_end_time=end,
                uncompressed_crc=zlib.crc32(raw),
                uncompressed_size=len(raw),
            )
        )
        chunk_offset = self._write(chunk)
        index_offsets = {}
        index_start = self._offset
        for channel_id in sorted(self._chunk_index):
            index_offsets[channel_id] = self._offset
            self._write(_message_index(channel_id, self._chunk_index[channel_id]))
        self._chunk_indexes.append(
            ChunkIndex(
                message_start_time=start,
                message_end_time=end,
                chunk_start_offset=chunk_offset,
                chunk_length=len(chunk),
                message_index_offsets=index_offsets,
                message_index_length=self._offset - index_start,
                compression="zstd",
                compressed_size=len(compressed),
                uncompressed_size=len(raw),
            )
        )
        if self._message_count == 0:
            self._start_ns, self._end_ns = start, end
        else:
            self._start_ns, self._end_ns = min(self._start_ns, start), max(self._end_ns, end)
        self._message_count += self._chunk_messages
        self._chunk_count += 1
        self._chunk, self._chunk_bytes = [], 0
        self._chunk_index = {}
        self._chunk_messages = 0

    # --- the end -----------------------------------------------------------------------------
    def finish(self) -> None:
        """Write the last chunk, the data end, the summary section, the footer and the magic."""
        from mcap.records import DataEnd, Footer, Statistics, SummaryOffset

        # Schemas and channels registered after the last message are not in a chunk then; they are
        # in the summary, as the mcap package's writer leaves them too.
        self._finish_chunk()
        self._write(self._record_bytes(DataEnd(data_section_crc=0)))
        summary_start = self._offset
        summary = bytearray()
        offsets = []

        def group(opcode: int, records) -> None:
            start = len(summary)
            for r in records:
                summary.extend(self._record_bytes(r))
            if len(summary) > start:
                offsets.append(
                    SummaryOffset(
                        group_opcode=opcode, group_start=summary_start + start, group_length=len(summary) - start
                    )
                )

        stats = Statistics(
            message_count=self._message_count,
            schema_count=len(self._schemas),
            channel_count=len(self._channels),
            attachment_count=len(self._attachment_indexes),
            metadata_count=len(self._metadata_indexes),
            chunk_count=self._chunk_count,
            message_start_time=self._start_ns,
            message_end_time=self._end_ns,
            channel_message_counts=dict(sorted(self._message_counts.items())),
        )
        group(0x03, self._schemas.values())
        group(0x04, self._channels.values())
        group(0x0B, [stats])
        group(0x08, self._chunk_indexes)
        group(0x0A, self._attachment_indexes)
        group(0x0D, self._metadata_indexes)
        summary_offset_start = summary_start + len(summary)
        for o in offsets:
            summary.extend(self._record_bytes(o))
        # The summary CRC covers the summary section and the footer's fields before the CRC.
        footer_head = struct.pack("<BQQQ", 0x02, 8 + 8 + 4, summary_start, summary_offset_start)
        crc = zlib.crc32(footer_head, zlib.crc32(bytes(summary)))
        self._write(bytes(summary))
        self._write(
            self._record_bytes(
                Footer(summary_start=summary_start, summary_offset_start=summary_offset_start, summary_crc=crc)
            )
        )
        self._write(MAGIC)
