"""One MCAP chunk, checked before it is trusted: limits, bounded decompression, record walk.

A chunk is the unit a damaged MCAP file loses: a flipped bit, corrupt compressed data or an
impossible length spoils one chunk, and the chunks around it stay good.  Everything here
raises :class:`DamagedChunkError` (with the reason in words) instead of the libraries' own
errors, so the caller can skip that chunk and keep reading:

* the sizes a chunk declares are checked against :data:`MAX_CHUNK_BYTES` and
  :data:`MAX_CHUNK_RATIO` *before* anything is decompressed, and decompression stops one
  byte past the declared size (a "zstd bomb" that inflates without limit costs no more than
  an honest chunk);
* the CRC of the records is checked when the chunk has one;
* the records inside are walked with every length checked against the chunk's end.

The record classes are ``mcap``'s own (``Schema``, ``Channel``, ``Message``, ...), read from
exactly the bytes of one record, so a short or overlong field is damage, not a silent
truncation.  :func:`plausible_record` recognises the start of a Chunk or MessageIndex
record, for finding the next good record after a damaged one.
"""

from __future__ import annotations

import io
import struct
import sys
import zlib
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import lz4.frame
from mcap.data_stream import ReadDataStream
from mcap.exceptions import EndOfFile
from mcap.opcode import Opcode
from mcap.records import Channel, Message, Schema

if sys.version_info >= (3, 14):
    from compression import zstd
else:  # the package's dependency (backports.zstd) on older Pythons
    from backports import zstd

from fuzzy_avoid.errors import BagError

#: Largest decompressed chunk read (bytes); a chunk declaring more is refused unread.
MAX_CHUNK_BYTES = 64 * 1024 * 1024
#: Largest ratio of a chunk's decompressed size to its compressed size ...
MAX_CHUNK_RATIO = 100
#: ... for chunks that decompress to more than this many bytes (small ones may compress
#: better; the floor bounds what a file of many tiny chunks can cost).
CHUNK_RATIO_FLOOR = 4096
#: Compressions understood (MCAP's names; "" is none).
COMPRESSIONS = ("", "zstd", "lz4")
#: Bytes of a chunk record before its compression name: three u64 times/sizes and a u32 CRC.
_CHUNK_FIXED = struct.Struct("<QQQII")
_MESSAGE_HEAD = struct.Struct("<HIQQ")
#: channel id, sequence and log time at the start of a Message record's body.
MESSAGE_KEY = struct.Struct("<HIQ")
#: Bytes of a Message record's body before its data.
MESSAGE_BODY = _MESSAGE_HEAD.size
_RECORD_HEAD = struct.Struct("<BQ")


class DamagedChunkError(BagError):
    """One chunk (or record) that cannot be used; the message says why, in words."""


@dataclass(frozen=True)
class ChunkHead:
    """The fields of a Chunk record in front of its compressed records."""

    start_ns: int
    end_ns: int
    size: int  # declared decompressed size of the records
    crc: int
    compression: str
    records_offset: int  # where the compressed records start, within the record body
    records_length: int


def _fail(text: str) -> DamagedChunkError:
    return DamagedChunkError(text)


def chunk_head(body: bytes | memoryview, length: int | None = None) -> ChunkHead:
    """Parse the head of a Chunk record ``body`` (the bytes after opcode and length).

    ``length`` is the record length when only the start of the body is at hand; the head
    must describe records that end within it.
    """
    total = len(body) if length is None else length
    if len(body) < _CHUNK_FIXED.size:
        raise _fail("chunk record shorter than its header")
    start, end, size, crc, clen = _CHUNK_FIXED.unpack_from(body, 0)
    if clen > 8:
        raise _fail(f"chunk names a compression of {clen} bytes")
    at = _CHUNK_FIXED.size + clen
    if len(body) < at + 8:
        raise _fail("chunk record shorter than its header")
    try:
        compression = bytes(body[_CHUNK_FIXED.size:at]).decode("ascii")
    except UnicodeDecodeError:
        raise _fail("chunk names an unreadable compression") from None
    if compression not in COMPRESSIONS:
        raise _fail(f"chunk compression {compression!r} unknown")
    (records_length,) = struct.unpack_from("<Q", body, at)
    if at + 8 + records_length > total:
        raise _fail(f"chunk claims {records_length} bytes of records in a record of "
                    f"{total} bytes (impossible length)")
    if end < start:
        raise _fail("chunk ends before it starts (message times)")
    return ChunkHead(start, end, size, crc, compression, at + 8, records_length)


def check_limits(head: ChunkHead) -> None:
    """Refuse a chunk whose declared sizes exceed the caps (before decompressing it)."""
    if head.size > MAX_CHUNK_BYTES:
        raise _fail(f"chunk declares {head.size} bytes decompressed, over the limit of "
                    f"{MAX_CHUNK_BYTES} bytes (MAX_CHUNK_BYTES)")
    if head.compression == "":
        if head.size != head.records_length:
            raise _fail(f"uncompressed chunk declares {head.size} bytes but holds "
                        f"{head.records_length}")
        return
    if head.size > max(MAX_CHUNK_RATIO * head.records_length, CHUNK_RATIO_FLOOR):
        raise _fail(f"chunk declares {head.size} bytes decompressed from "
                    f"{head.records_length} compressed, a ratio over the limit of "
                    f"{MAX_CHUNK_RATIO} (MAX_CHUNK_RATIO; a decompression bomb?)")


def _decompressor(compression: str) -> Callable[[], Any]:
    if compression == "zstd":
        return zstd.ZstdDecompressor
    return lz4.frame.LZ4FrameDecompressor


def inflate(head: ChunkHead, data: bytes | memoryview) -> bytes:
    """The chunk's records decompressed to exactly ``head.size`` bytes, CRC checked.

    Decompression never produces more than ``head.size + 1`` bytes, whatever the data.
    """
    check_limits(head)
    out = bytes(data) if head.compression == "" else _bounded(head, bytes(data))
    if head.crc and zlib.crc32(out) != head.crc:
        raise _fail("chunk checksum mismatch (CRC of its records differs)")
    return out


def _bounded(head: ChunkHead, data: bytes) -> bytes:
    make = _decompressor(head.compression)
    size, name = head.size, head.compression
    parts: list[bytes] = []
    total = 0
    dec = make()
    pending = data
    while True:
        try:
            out = dec.decompress(pending, max_length=size + 1 - total)
        except Exception as exc:  # noqa: BLE001 - zstd/lz4 raise their own error types
            detail = " ".join(str(exc).split())[:80]
            raise _fail(f"corrupt {name} data ({type(exc).__name__}"
                        f"{': ' + detail if detail else ''})") from None
        total += len(out)
        parts.append(out)
        if total > size:
            raise _fail(f"{name} data inflates beyond the {size} bytes the chunk declares "
                        "(a decompression bomb?)")
        if dec.eof:
            rest = dec.unused_data
            if not rest or total == size:  # whole: what follows is not ours (a bad length)
                break
            dec, pending = make(), rest  # another frame follows
            continue
        if dec.needs_input:
            raise _fail(f"{name} data ends inside a frame (truncated)")
        if not out:
            raise _fail(f"{name} data does not decompress")
        pending = b""
    if total != size:
        raise _fail(f"{name} data inflates to {total} bytes, the chunk declares {size}")
    return b"".join(parts)


def walk(data: bytes) -> tuple[list[tuple[int, int]], list[tuple[int, int, int]]]:
    """The records of decompressed chunk ``data``: ``(body_start, body_end)`` of every
    Message record, and ``(opcode, body_start, body_end)`` of every other record."""
    messages: list[tuple[int, int]] = []
    others: list[tuple[int, int, int]] = []
    add_message, add_other = messages.append, others.append
    unpack = _RECORD_HEAD.unpack_from
    head, least, message_opcode = _RECORD_HEAD.size, _MESSAGE_HEAD.size, int(Opcode.MESSAGE)
    pos, n = 0, len(data)
    while pos < n:
        if pos + head > n:
            raise _fail("chunk records end inside a record header")
        opcode, length = unpack(data, pos)
        start = pos + head
        pos = start + length
        if pos > n:
            raise _fail(f"a record in the chunk claims {length} bytes, beyond the chunk's "
                        "end (impossible length)")
        if opcode == message_opcode:
            if length < least:
                raise _fail("a message record in the chunk is shorter than its header")
            add_message((start, pos))
        else:
            add_other((opcode, start, pos))
    return messages, others


def message(data: bytes | memoryview, start: int, end: int) -> Message:
    """The Message record whose body is ``data[start:end]``."""
    channel, sequence, log_time, publish_time = _MESSAGE_HEAD.unpack_from(data, start)
    return Message(channel_id=channel, log_time=log_time,
                   data=bytes(data[start + _MESSAGE_HEAD.size:end]),
                   publish_time=publish_time, sequence=sequence)


class _Exact(ReadDataStream):
    """A ReadDataStream that refuses a short read (``mcap``'s returns what there is)."""

    def read(self, length: int) -> bytes:
        data = super().read(length)
        if len(data) != length:
            raise EndOfFile()
        return data


def record(kind: Any, body: bytes | memoryview) -> Any:
    """An ``mcap`` record class's ``read`` on exactly ``body``; DamagedChunkError if it does
    not fit."""
    stream = _Exact(io.BytesIO(bytes(body)))
    try:
        rec = kind.read(stream)
    except (EndOfFile, UnicodeDecodeError, struct.error, ValueError) as exc:
        raise _fail(f"unreadable {kind.__name__} record ({type(exc).__name__})") from None
    if stream.count > len(body):  # pragma: no cover - _Exact refuses short reads first
        raise _fail(f"{kind.__name__} record overruns its length")
    return rec


def inner_records(data: bytes) -> tuple[list[tuple[int, int]], list[Schema], list[Channel]]:
    """Walk a decompressed chunk: its Message records' bodies, and the Schema and Channel
    records in it."""
    messages, others = walk(data)
    schemas: list[Schema] = []
    channels: list[Channel] = []
    for opcode, start, end in others:
        if opcode == Opcode.SCHEMA:
            schemas.append(record(Schema, memoryview(data)[start:end]))
        elif opcode == Opcode.CHANNEL:
            channels.append(record(Channel, memoryview(data)[start:end]))
    return messages, schemas, channels


def plausible_record(buf: bytes, i: int, file_left: int) -> bool:
    """True if ``buf[i:]`` looks like the start of a Chunk or MessageIndex record that fits
    in the ``file_left`` bytes from ``i`` to the end of the file.

    Both carry two lengths that must agree, so random bytes pass with negligible chance.
    """
    if i + 9 > len(buf):
        return False
    opcode, length = _RECORD_HEAD.unpack_from(buf, i)
    if 9 + length > file_left:
        return False
    if opcode == Opcode.MESSAGE_INDEX:
        if length < 6 or i + 15 > len(buf):
            return False
        (records_length,) = struct.unpack_from("<I", buf, i + 11)
        return length == 6 + records_length and records_length % 16 == 0
    if opcode == Opcode.CHUNK:
        try:
            head = chunk_head(memoryview(buf)[i + 9:i + 9 + 48], length)
        except DamagedChunkError:
            return False
        return head.records_offset + head.records_length == length
    return False


__all__ = [
    "CHUNK_RATIO_FLOOR",
    "COMPRESSIONS",
    "MAX_CHUNK_BYTES",
    "MAX_CHUNK_RATIO",
    "MESSAGE_BODY",
    "MESSAGE_KEY",
    "ChunkHead",
    "DamagedChunkError",
    "check_limits",
    "chunk_head",
    "inflate",
    "inner_records",
    "message",
    "plausible_record",
    "record",
    "walk",
]
