"""Read an MCAP file record by record, keeping every good chunk: the package's one MCAP reader.

:func:`stream_records` yields every readable record of a file in file order.  What it
cannot read it skips and names, and reads on:

* a chunk with a bad checksum, corrupt compressed data, an impossible length or sizes
  beyond the caps of :mod:`fuzzy_avoid.bag.mcap_chunks` is skipped whole, and the
  message indexes that follow it say how many messages it held (:class:`Damage`);
* after a record whose length cannot be right, reading resumes at the next record that
  looks like a chunk or a message index (two lengths that must agree), so one bad length
  costs one chunk, not the rest of the file;
* a file that ends inside a record (a recording that was killed) stops there, saying so in
  :attr:`StreamState.problem`.

A file is *closed* when it ends with a footer and a summary whose checksum holds; its
schemas and channels are then known before the data is read, so the messages of a chunk
survive the loss of the chunk that defined their channel.  A summary that does not check
out is not trusted: the file is read as if it had none.  Nothing here allocates more than
one chunk (or one record, at most :data:`MAX_RECORD_BYTES`) at a time.
"""

from __future__ import annotations

import functools
import os
import re
import struct
import time
import zlib
from collections.abc import Generator, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, BinaryIO

from mcap.opcode import Opcode
from mcap.records import Channel, Header, Metadata, Schema, Statistics

from fuzzy_avoid.bag import mcap_chunks as chunks
from fuzzy_avoid.bag.mcap_chunks import DamagedChunkError
from fuzzy_avoid.errors import BagError

#: The 8 bytes every MCAP file starts (and a closed one ends) with.
MCAP_MAGIC = b"\x89MCAP0\r\n"
#: Largest record other than a chunk that is read into memory (schemas, channels,
#: metadata, unchunked messages); larger ones are skipped as damage.
MAX_RECORD_BYTES = 16 * 1024 * 1024
#: Largest summary section trusted (bytes).
MAX_SUMMARY_BYTES = 64 * 1024 * 1024
#: A file not modified for this many seconds has its survey kept (see :func:`survey`).
SETTLED_S = 2.0
_FOOTER_BYTES = 9 + 20  # opcode, length, summary_start, summary_offset_start, summary_crc
_HEAD = struct.Struct("<BQ")
_CANDIDATE = re.compile(rb"[\x06\x07]")  # Chunk, MessageIndex: where reading may resume
_BLOCK = 1 << 20


@dataclass
class Damage:
    """A stretch of a file that was skipped: where, why, and how many messages it held."""

    offset: int
    end: int  # where reading resumed
    reason: str
    lost: int | None = None  # messages, as the message indexes after it count them
    chunk: bool = True
    skipped: bool = True  # False: read in spite of the damage (a wrong length field)

    def text(self) -> str:
        what = "chunk" if self.chunk else "record"
        lost = ("an unknown number of messages lost" if self.lost is None
                else f"{self.lost} message{'s' if self.lost != 1 else ''} lost")
        skipped = f" ({self.end - self.offset} bytes skipped)" if self.skipped else ""
        return f"{what} at byte {self.offset}{skipped}: {self.reason}; {lost}"


@dataclass
class StreamState:
    """What a :func:`stream_records` pass found, filled in as it reads."""

    path: Path
    size: int = 0
    header: Header | None = None
    closed: bool = False  # footer and a summary whose checksum holds
    problem: str | None = None  # why reading stopped before the end of the file
    compressions: set[str] = field(default_factory=set)
    good_end: int = 0  # file offset after the last record read whole
    damage: list[Damage] = field(default_factory=list)
    summary_problem: str | None = None  # a footer is there, but its summary is not usable
    expected: int | None = None  # messages the (trusted) summary counts
    footer_summary_start: int | None = None  # where a footer says the summary starts
    schemas: dict[int, Schema] = field(default_factory=dict)
    channels: dict[int, Channel] = field(default_factory=dict)
    counts: dict[int, int] = field(default_factory=dict)  # readable messages per channel
    orphans: int = 0  # messages on a channel no readable record defines
    start_ns: int | None = None
    end_ns: int | None = None
    metadata: list[Metadata] = field(default_factory=list)

    @property
    def profile(self) -> str:
        return self.header.profile if self.header is not None else ""

    @property
    def library(self) -> str:
        return self.header.library if self.header is not None else ""

    @property
    def message_count(self) -> int:
        """Messages read (or readable, after a pass with ``messages=False``)."""
        return sum(self.counts.values())

    def ending(self) -> str:
        """How the file ends, in words (for warnings and ``bag info``)."""
        if self.closed:
            return f"{self.path.name} is closed"
        if self.problem:
            return f"{self.path.name}: {self.problem}"
        if self.summary_problem:
            return f"{self.path.name}: {self.summary_problem}"
        return (f"{self.path.name} ends after its last record (byte {self.good_end}) without "
                "the MCAP summary: the recorder was not closed")

    def losses(self) -> list[str]:
        """What was skipped inside the file (not its cut-off tail), one line each."""
        out = [f"{self.path.name}: {d.text()}" for d in self.damage]
        if self.orphans:
            out.append(f"{self.path.name}: {self.orphans} messages on channels whose "
                       "definition was in a damaged chunk; lost")
        if (self.expected is not None and not self.damage
                and self.message_count + self.orphans != self.expected):
            out.append(f"{self.path.name}: the summary counts {self.expected} messages, "
                       f"{self.message_count} are readable")
        return out

    @property
    def lost(self) -> int | None:
        """Messages lost inside the file; None when some loss has no known count."""
        if self.expected is not None and self.closed:
            return max(0, self.expected - self.message_count)
        if any(d.lost is None for d in self.damage):
            return None
        return sum(d.lost or 0 for d in self.damage) + self.orphans


def stream_records(path: Path, state: StreamState | None = None, *, messages: bool = True,
                   raw: bool = False, topics: frozenset[str] | None = None
                   ) -> Iterator[tuple[str, Any]]:
    """Yield ``(kind, record)`` for every readable record of the MCAP file ``path``.

    Kinds: ``"header"`` (Header), ``"schema"`` (Schema), ``"channel"`` (Channel), each id
    once and the summary's first; ``"metadata"`` (Metadata); ``"chunk"`` (an int: no
    message yielded after it has an earlier log time, as far as the file's chunks say --
    for merging by log time); and ``"message"`` with ``(schema or None, channel,
    Message)``, only for messages whose channel is known.  With ``messages=False`` messages
    are counted in ``state`` but not yielded (a cheap pass for counts and damage).  With
    ``raw``, messages are yielded as ``"raw"`` with ``(topic, type, log_time, data)`` (no
    record object: the readers' fast path), and only those of ``topics`` if given.
    ``state`` (created if not given) says afterwards what was found.  A file that is not
    MCAP at all raises :class:`BagError`.
    """
    state = state if state is not None else StreamState(path)
    with path.open("rb") as fh:
        state.size = os.fstat(fh.fileno()).st_size
        if fh.read(len(MCAP_MAGIC)) != MCAP_MAGIC:
            raise BagError(f"{path}: not an MCAP file (bad magic bytes)")
        data_end = _read_summary(fh, state)
        yield from _Pass(fh, state, data_end, messages and not raw,
                         (topics, raw) if raw else None).run()


class _Pass:
    """One pass over the data section of a file (see :func:`stream_records`)."""

    def __init__(self, fh: BinaryIO, state: StreamState, data_end: int, messages: bool,
                 raw: tuple[frozenset[str] | None, bool] | None = None) -> None:
        self.fh, self.state, self.data_end, self.messages = fh, state, data_end, messages
        self.raw = raw  # (topics or None for all, True) in the raw mode
        self.known: set[tuple[str, int]] = set()  # ("schema" | "channel", id) yielded
        self.seeded = False
        self.pending: Damage | None = None  # the last damaged chunk: its indexes count it

    def run(self) -> Iterator[tuple[str, Any]]:
        yield from self._run()
        self._settle()

    def _settle(self) -> None:
        """In a closed file the summary counts every message: what the damage cost is then
        known in total, and a damaged part whose count its indexes did not give gets the
        rest (all of them 0 when nothing is missing)."""
        st = self.state
        if not st.closed or st.expected is None:
            return
        unknown = [d for d in st.damage if d.lost is None]
        rest = st.expected - st.message_count - st.orphans - sum(
            d.lost or 0 for d in st.damage)
        if rest <= 0:
            for d in unknown:
                d.lost = 0
        elif len(unknown) == 1:
            unknown[0].lost = rest

    def _run(self) -> Iterator[tuple[str, Any]]:
        st, fh = self.state, self.fh
        pos = len(MCAP_MAGIC)
        while pos < self.data_end:
            st.good_end = pos
            fh.seek(pos)
            head = fh.read(_HEAD.size)
            if len(head) < _HEAD.size:
                st.problem = (f"cut off inside a record at byte {pos} of {st.size}: "
                              "truncated")
                return
            opcode, length = _HEAD.unpack(head)
            end = pos + _HEAD.size + length
            if opcode == Opcode.CHUNK:
                nxt = yield from self._chunk_record(pos, length)
                if nxt is None:
                    return
                pos = nxt
                continue
            if end > self.data_end:
                nxt = self._resync(pos + 1)
                if nxt is None:
                    st.problem = (
                        f"cut off inside a record at byte {pos} of {st.size}: the last "
                        f"{st.size - pos} bytes are an incomplete record (opcode "
                        f"0x{opcode:02x} of {length} bytes), dropped")
                    return
                self._damage(pos, nxt, f"a record claims {length} bytes, beyond the end of "
                             "the file (impossible length)", opcode == Opcode.CHUNK)
                pos = nxt
                continue
            if opcode == Opcode.FOOTER and end + len(MCAP_MAGIC) == st.size:
                st.good_end = st.size
                return  # an untrusted tail: nothing after the footer
            if opcode == Opcode.DATA_END and end == st.footer_summary_start:
                st.good_end = end
                return  # the (untrusted) summary follows: no data in it
            try:
                yield from self._record(opcode, pos, length)
            except DamagedChunkError as exc:
                self._damage(pos, end, str(exc), False)
            pos = end
        st.good_end = max(st.good_end, min(pos, st.size))
        if st.closed:
            st.good_end = st.size

    def _chunk_record(self, pos: int, length: int
                      ) -> Generator[tuple[str, Any], None, int | None]:
        """Read the Chunk record at ``pos``; return where the next record starts (None: the
        file ends inside this one).

        The chunk's own records length decides how much it holds (its CRC then vouches
        for them), so a wrong record length costs nothing: reading goes on where the
        records end, and the wrong length is noted (0 messages lost).
        """
        st = self.state
        end = pos + _HEAD.size + length
        self.pending = None
        try:
            records_end = self._chunk_extent(pos)
            yield from self._chunk(pos, records_end - pos - _HEAD.size)
        except DamagedChunkError as exc:
            resume = self._resync(pos + 1)
            if resume is None:
                if end > self.data_end:
                    st.problem = (
                        f"cut off inside a record at byte {pos} of {st.size}: the last "
                        f"{st.size - pos} bytes are an incomplete record (opcode 0x06 of "
                        f"{length} bytes), dropped")
                    return None
                resume = end
            self._damage(pos, resume, str(exc), True)
            return resume
        if records_end == end:
            return end
        if records_end > end or self._record_at(records_end) or not self._record_at(end):
            st.damage.append(Damage(pos, records_end, (
                f"its record length says {length} bytes, its records end after "
                f"{records_end - pos - _HEAD.size}: read by its records' length"), lost=0,
                skipped=False))
            return records_end
        return end  # padding after the records: the record length is right

    def _chunk_extent(self, pos: int) -> int:
        """Where the records of the Chunk record at ``pos`` end, by its own header."""
        self.fh.seek(pos + _HEAD.size)
        head = chunks.chunk_head(self.fh.read(64), 1 << 62)
        records_end = pos + _HEAD.size + head.records_offset + head.records_length
        if records_end > self.data_end:
            raise DamagedChunkError(
                f"chunk claims {head.records_length} bytes of records, beyond the end of the "
                "file (impossible length)")
        return records_end

    def _record_at(self, offset: int) -> bool:
        """Whether a record (or the end of the data) plausibly starts at ``offset``."""
        if offset == self.data_end:
            return True
        self.fh.seek(offset)
        buf = self.fh.read(64)
        if len(buf) < _HEAD.size:
            return False
        opcode, length = _HEAD.unpack_from(buf, 0)
        if opcode in (Opcode.CHUNK, Opcode.MESSAGE_INDEX):
            return chunks.plausible_record(buf, 0, self.data_end - offset)
        return 1 <= opcode <= 0x0F and offset + _HEAD.size + length <= self.data_end

    def _damage(self, pos: int, end: int, reason: str, chunk: bool) -> None:
        damage = Damage(pos, end, reason, chunk=chunk)
        self.state.damage.append(damage)
        self.pending = damage if chunk else None

    def _body(self, length: int) -> bytes:
        data = self.fh.read(length)
        if len(data) != length:  # the file shrank under us
            raise DamagedChunkError("record cut off while reading")
        return data

    def _record(self, opcode: int, pos: int, length: int) -> Iterator[tuple[str, Any]]:
        st = self.state
        if opcode == Opcode.MESSAGE_INDEX:
            if self.pending is not None and length >= 6:
                (records_length,) = struct.unpack("<I", self._body(6)[2:])
                if length == 6 + records_length:
                    self.pending.lost = (self.pending.lost or 0) + records_length // 16
            return
        if opcode not in (Opcode.HEADER, Opcode.SCHEMA, Opcode.CHANNEL, Opcode.METADATA,
                          Opcode.MESSAGE):
            return  # indexes, attachments, statistics, data end: not needed to read data
        if length > MAX_RECORD_BYTES:
            raise DamagedChunkError(f"a record of {length} bytes, over the limit of "
                              f"{MAX_RECORD_BYTES} (MAX_RECORD_BYTES)")
        body = self._body(length)
        if opcode == Opcode.HEADER:
            if st.header is None:
                st.header = chunks.record(Header, body)
                yield "header", st.header
            yield from self._seed()
            return
        yield from self._seed()
        if opcode == Opcode.METADATA:
            meta = chunks.record(Metadata, body)
            st.metadata.append(meta)
            yield "metadata", meta
        elif opcode == Opcode.SCHEMA:
            yield from self._schemas([chunks.record(Schema, body)])
        elif opcode == Opcode.CHANNEL:
            yield from self._channels([chunks.record(Channel, body)])
        else:  # an unchunked message
            if length < chunks.MESSAGE_BODY:
                raise DamagedChunkError("a message record shorter than its header")
            yield from self._messages(body, [(0, length)], None)

    def _chunk(self, pos: int, length: int) -> Iterator[tuple[str, Any]]:
        if length > chunks.MAX_CHUNK_BYTES + chunks.MAX_CHUNK_BYTES // 32:
            raise DamagedChunkError(f"a chunk record of {length} bytes, over the limit of "
                              f"{chunks.MAX_CHUNK_BYTES} (MAX_CHUNK_BYTES)")
        self.fh.seek(pos + _HEAD.size)
        body = self._body(length)
        head = chunks.chunk_head(body)
        data = chunks.inflate(head, memoryview(body)[head.records_offset:
                                                     head.records_offset + head.records_length])
        del body
        records, schemas, channels = chunks.inner_records(data)
        self.state.compressions.add(head.compression or "none")
        if self.messages or self.raw is not None:
            yield "chunk", head.start_ns
        yield from self._seed()
        yield from self._schemas(schemas)
        yield from self._channels(channels)
        yield from self._messages(data, records, head)

    def _seed(self) -> Iterator[tuple[str, Any]]:
        """The summary's schemas and channels, once, right after the header."""
        if self.seeded:
            return
        self.seeded = True
        st = self.state
        seeded_schemas, seeded_channels = dict(st.schemas), dict(st.channels)
        st.schemas.clear()
        st.channels.clear()
        yield from self._schemas(seeded_schemas.values())
        yield from self._channels(seeded_channels.values())

    def _schemas(self, items: Any) -> Iterator[tuple[str, Any]]:
        for schema in items:
            if ("schema", schema.id) not in self.known:
                self.known.add(("schema", schema.id))
                self.state.schemas[schema.id] = schema
                yield "schema", schema

    def _channels(self, items: Any) -> Iterator[tuple[str, Any]]:
        for channel in items:
            if ("channel", channel.id) not in self.known:
                self.known.add(("channel", channel.id))
                self.state.channels[channel.id] = channel
                yield "channel", channel

    def _messages(self, data: bytes, records: list[tuple[int, int]],
                  head: chunks.ChunkHead | None) -> Iterator[tuple[str, Any]]:
        st = self.state
        channels, counts, schemas = st.channels, st.counts, st.schemas
        key = chunks.MESSAGE_KEY.unpack_from
        skip = chunks.MESSAGE_BODY
        raw = self.raw is not None
        topics = self.raw[0] if self.raw is not None else None
        ordered = self.messages or raw
        low, high = st.start_ns, st.end_ns
        for start, end in records:
            channel_id, _, log_time = key(data, start)
            channel = channels.get(channel_id)
            if channel is None:
                st.orphans += 1
                continue
            counts[channel_id] = counts.get(channel_id, 0) + 1
            if low is None or log_time < low:
                low = log_time
            if high is None or log_time > high:
                high = log_time
            if not ordered:
                continue
            if head is None:
                yield "chunk", log_time  # an unchunked message
            if self.messages:
                yield "message", (schemas.get(channel.schema_id), channel,
                                  chunks.message(data, start, end))
            elif topics is None or channel.topic in topics:
                schema = schemas.get(channel.schema_id)
                yield "raw", (channel.topic, schema.name if schema is not None else "",
                              log_time, data[start + skip:end])
        st.start_ns, st.end_ns = low, high

    def _resync(self, start: int) -> int | None:
        """The offset of the next plausible Chunk or MessageIndex record after ``start``."""
        limit, fh = self.data_end, self.fh
        pos = start
        while pos < limit:
            fh.seek(pos)
            buf = fh.read(min(_BLOCK + 64, limit - pos))
            if not buf:
                return None
            for m in _CANDIDATE.finditer(buf, 0, min(len(buf), _BLOCK)):
                i = m.start()
                if chunks.plausible_record(buf, i, limit - (pos + i)):
                    return pos + i
            pos += _BLOCK
        return None


def _read_summary(fh: BinaryIO, state: StreamState) -> int:
    """Check the footer and summary; fill ``state`` from a good one.  Returns where the data
    section ends (the summary's start, or the end of the file when there is none)."""
    size = state.size
    if size < len(MCAP_MAGIC) + _FOOTER_BYTES + len(MCAP_MAGIC):
        return size
    footer_at = size - _FOOTER_BYTES - len(MCAP_MAGIC)
    fh.seek(footer_at)
    tail = fh.read(_FOOTER_BYTES + len(MCAP_MAGIC))
    opcode, length = _HEAD.unpack_from(tail, 0)
    if tail[_FOOTER_BYTES:] != MCAP_MAGIC or opcode != Opcode.FOOTER or length != 20:
        return size
    summary_start, _, crc = struct.unpack_from("<QQI", tail, _HEAD.size)
    state.footer_summary_start = summary_start
    if summary_start == 0:
        state.summary_problem = "a footer without a summary"
        return size
    if not len(MCAP_MAGIC) <= summary_start <= footer_at:
        state.summary_problem = "the footer points outside the file: summary not used"
        return size
    if footer_at - summary_start > MAX_SUMMARY_BYTES:
        state.summary_problem = (f"a summary of {footer_at - summary_start} bytes, over the "
                                 f"limit of {MAX_SUMMARY_BYTES}: not used")
        return size
    fh.seek(summary_start)
    blob = fh.read(footer_at + _HEAD.size + 16 - summary_start)
    if crc and zlib.crc32(blob) != crc:
        state.summary_problem = "summary checksum mismatch: summary not used"
        return size
    try:
        schemas, channels, stats = _summary_records(blob[: footer_at - summary_start])
    except DamagedChunkError as exc:
        state.summary_problem = f"unreadable summary ({exc}): not used"
        return size
    if stats is None:
        state.summary_problem = "a summary without statistics: not used"
        return size
    state.closed = True
    state.expected = stats.message_count
    state.schemas.update((s.id, s) for s in schemas)
    state.channels.update((c.id, c) for c in channels)
    return summary_start


def _summary_records(blob: bytes) -> tuple[list[Schema], list[Channel], Statistics | None]:
    schemas: list[Schema] = []
    channels: list[Channel] = []
    stats = None
    for opcode, start, end in chunks.walk(blob)[1]:
        body = memoryview(blob)[start:end]
        if opcode == Opcode.SCHEMA:
            schemas.append(chunks.record(Schema, body))
        elif opcode == Opcode.CHANNEL:
            channels.append(chunks.record(Channel, body))
        elif opcode == Opcode.STATISTICS:
            stats = chunks.record(Statistics, body)
    return schemas, channels, stats


def survey(path: Path) -> StreamState:
    """One pass over ``path`` counting what is readable (no message is kept).

    The result is kept for the same version of the file (path, inode, size, modification
    time): ``bag info`` and a reader opening the same bag survey it once.  A file modified
    in the last :data:`SETTLED_S` seconds is surveyed afresh every time (its modification
    time has the file system's coarse resolution, so it may not change with a quick second
    write).  Treat the result as read-only.
    """
    st = os.stat(path)
    if time.time_ns() - st.st_mtime_ns < SETTLED_S * 1e9:
        return _survey.__wrapped__(str(path), st.st_ino, st.st_size, st.st_mtime_ns)
    return _survey(str(path), st.st_ino, st.st_size, st.st_mtime_ns)


@functools.lru_cache(maxsize=8)
def _survey(path: str, _ino: int, _size: int, _mtime_ns: int) -> StreamState:
    state = StreamState(Path(path))
    for _ in stream_records(Path(path), state, messages=False):
        pass
    return state


__all__ = ["MAX_RECORD_BYTES", "MAX_SUMMARY_BYTES", "MCAP_MAGIC", "Damage", "StreamState",
           "stream_records", "survey"]
