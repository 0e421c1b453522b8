"""Read an MCAP file record by record, as far as it is whole: the one reader for unclosed bags.

A recording that was killed has no summary and no footer, and its last record may be cut
off; a damaged file may hold garbage after its last good record.  :func:`stream_records`
yields every record that is complete, in file order, and stops at the first one that is
not, saying why in :attr:`StreamState.problem` -- so what it yields is exactly what a
recovery keeps.  Chunks are opened (and their CRC checked) with ``mcap``'s own
``breakup_chunk``, which decompresses zstd and lz4.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from mcap.exceptions import EndOfFile, InvalidMagic
from mcap.records import Channel, Chunk, Footer, Header, Message, Metadata, Schema
from mcap.stream_reader import StreamReader, breakup_chunk

from fuzzy_avoid.errors import BagError

#: The 8 bytes every MCAP file starts (and a closed one ends) with.
MCAP_MAGIC = b"\x89MCAP0\r\n"
#: Records larger than this are taken as corruption, not allocated.
RECORD_SIZE_LIMIT = 1 << 30
_FOOTER_OPCODE = 0x02


@dataclass
class StreamState:
    """What a :func:`stream_records` pass found, filled in as it reads."""

    path: Path
    size: int = 0
    header: Header | None = None
    closed: bool = False  # the footer was reached: the file was closed cleanly
    problem: str | None = None  # why reading stopped before the end of the file
    compressions: set[str] = field(default_factory=set)
    good_end: int = 0  # file offset after the last record read whole

    @property
    def profile(self) -> str:
        return self.header.profile if self.header is not None else ""

    @property
    def library(self) -> str:
        return self.header.library if self.header is not None else ""

    def ending(self) -> str:
        """How the file ends, in words (for warnings and ``bag info``)."""
        if self.closed:
            return f"{self.path.name} is closed"
        if self.problem:
            return f"{self.path.name}: {self.problem}"
        return (f"{self.path.name} ends after its last record (byte {self.good_end}) without "
                "the MCAP summary: the recorder was not closed")


def stream_records(path: Path, state: StreamState | None = None
                   ) -> Iterator[tuple[str, Any]]:
    """Yield ``(kind, record)`` for every whole record of the MCAP file ``path``.

    Kinds: ``"header"`` (Header), ``"schema"`` (Schema), ``"channel"`` (Channel),
    ``"metadata"`` (Metadata) and ``"message"`` with ``(schema or None, channel, Message)``;
    a message whose channel came before it is the only kind of message yielded.  ``state``
    (created if not given) says afterwards whether the file was closed and, if reading
    stopped early, why.  A file that is not MCAP at all raises :class:`BagError`.
    """
    state = state if state is not None else StreamState(path)
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    with path.open("rb") as fh:
        state.size = os.fstat(fh.fileno()).st_size
        if fh.read(len(MCAP_MAGIC)) != MCAP_MAGIC:
            raise BagError(f"{path}: not an MCAP file (bad magic bytes)")
        fh.seek(0)
        records = StreamReader(fh, emit_chunks=True, record_size_limit=RECORD_SIZE_LIMIT).records
        while True:
            before = fh.tell()
            state.good_end = before
            head = fh.read(9)
            fh.seek(before)
            if before >= len(MCAP_MAGIC) and len(head) == 9:
                length = int.from_bytes(head[1:], "little")
                if before + 9 + length > state.size and head[0] != _FOOTER_OPCODE:
                    state.problem = (
                        f"cut off inside a record at byte {before} of {state.size}: the last "
                        f"{state.size - before} bytes are an incomplete record (opcode "
                        f"0x{head[0]:02x} of {length} bytes), dropped")
                    return
            try:
                record = next(records)
                inner = (breakup_chunk(record, validate_crc=True)
                         if isinstance(record, Chunk) else [record])
            except StopIteration:
                return
            except EndOfFile:
                if before < state.size:
                    state.problem = (f"cut off inside a record at byte {before} of "
                                     f"{state.size}: truncated")
                return
            except InvalidMagic as exc:
                if before == 0:
                    raise BagError(f"{path}: not an MCAP file (bad magic bytes)") from exc
                state.problem = _damaged(before, state.size, exc)
                return
            except Exception as exc:  # noqa: BLE001 -- any decoding failure: a damaged tail
                state.problem = _damaged(before, state.size, exc)
                return
            if isinstance(record, Chunk):
                state.compressions.add(record.compression or "none")
            for rec in inner:
                if isinstance(rec, Header):
                    state.header = rec
                    yield "header", rec
                elif isinstance(rec, Schema):
                    schemas[rec.id] = rec
                    yield "schema", rec
                elif isinstance(rec, Channel):
                    channels[rec.id] = rec
                    yield "channel", rec
                elif isinstance(rec, Message):
                    channel = channels.get(rec.channel_id)
                    if channel is not None:
                        yield "message", (schemas.get(channel.schema_id), channel, rec)
                elif isinstance(rec, Metadata):
                    yield "metadata", rec
                elif isinstance(rec, Footer):
                    state.closed = True
                    state.good_end = fh.tell()
                    return


def _damaged(offset: int, size: int, exc: BaseException) -> str:
    detail = " ".join(str(exc).split())[:120]
    return (f"a damaged record after byte {offset}: the last {size - offset} bytes are an "
            f"incomplete or corrupt record, dropped ({type(exc).__name__}"
            f"{': ' + detail if detail else ''})")


__all__ = ["MCAP_MAGIC", "StreamState", "stream_records"]
