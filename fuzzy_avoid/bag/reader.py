"""Raw messages out of rosbag2 bags: :func:`iter_bag_messages` and :func:`bag_info`.

One bag is a rosbag2 directory (``metadata.yaml`` + MCAP or sqlite3 storage), a bare
``.mcap`` file or a bare ``.db3`` file.  Intact bags are read with ``rosbags``; a bag that
was truncated or never closed (an MCAP file without its summary/footer, or a recorder
directory without ``metadata.yaml``) is read record by record with
:func:`fuzzy_avoid.bag.mcap_stream.stream_records` as far as it is readable --
``BagInfo.complete`` is then False and ``BagInfo.warnings`` says how many messages were
recovered.  An unreadable ``metadata.yaml`` beside intact MCAP files is read around, with a
warning.  Every problem with a bag raises :class:`~fuzzy_avoid.errors.BagError` with one
line naming the path.  Training pairs are :mod:`fuzzy_avoid.bag.pairs`' job.
"""

from __future__ import annotations

import contextlib
import os
from collections import defaultdict
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from rosbags.rosbag2 import Reader
from rosbags.rosbag2.errors import ReaderError
from rosbags.rosbag2.metadata import parse_qos
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from fuzzy_avoid.bag.mcap_stream import MCAP_MAGIC, StreamState, stream_records
from fuzzy_avoid.bag.metadata import listed_files, read_metadata
from fuzzy_avoid.errors import BagError
from fuzzy_avoid.files.atomic import not_regular


@dataclass(frozen=True)
class TopicInfo:
    """One topic of a bag.

    ``offered_qos`` holds rosbags ``Qos`` tuples (what the recorder saw offered; empty when
    the bag does not say), usable as ``offered_qos_profiles`` of rosbags' ``Writer``.
    ``msgdef`` is the message definition stored in the bag (``ros2msg`` text), or "".
    """

    name: str
    msgtype: str
    count: int
    offered_qos: tuple[Any, ...] = ()
    msgdef: str = ""
    msgdef_format: str = ""


@dataclass(frozen=True)
class BagInfo:
    """What a bag holds.  For an incomplete bag the counts are those recovered."""

    path: Path
    storage: str  # "mcap" or "sqlite3"
    files: tuple[Path, ...]
    topics: dict[str, TopicInfo]
    message_count: int
    start_ns: int | None
    end_ns: int | None
    complete: bool = True
    recovered: int | None = None
    warnings: tuple[str, ...] = ()

    @property
    def duration_s(self) -> float:
        """Time between the first and the last message, seconds (0 for an empty bag)."""
        if self.start_ns is None or self.end_ns is None:
            return 0.0
        return (self.end_ns - self.start_ns) / 1e9

    def topics_text(self) -> str:
        """The topics as ``name (type)``, comma separated, for error messages."""
        if not self.topics:
            return "(none)"
        return ", ".join(f"{t.name} ({t.msgtype})" for t in self.topics.values())


@dataclass(frozen=True)
class BagMessage:
    """One message: topic, type, log (receive) time in ns, serialized CDR bytes."""

    topic: str
    msgtype: str
    log_time_ns: int
    data: bytes


# --------------------------------------------------------------------------- opening bags


@dataclass
class _Source:
    """An opened bag: its info and a function that yields its messages (optionally filtered)."""

    info: BagInfo
    messages: Callable[[frozenset[str] | None], Iterator[BagMessage]]


def iter_bag_messages(
    path: str | os.PathLike[str], topics: Iterable[str] | None = None
) -> tuple[BagInfo, Iterator[BagMessage]]:
    """Open a bag; return its info and an iterator over its messages.

    ``topics`` restricts the messages to those topic names.  Complete bags yield in
    log-time order (rosbags merges the chunks); recovered MCAP files yield in file order,
    which is the order the recorder wrote (log-time order within each chunk).
    Raises :class:`BagError` for a missing path, something that is not a bag, or an
    unreadable one.
    """
    source = _open(Path(path))
    wanted = None if topics is None else frozenset(topics)
    return source.info, source.messages(wanted)


def bag_info(path: str | os.PathLike[str]) -> BagInfo:
    """Only the :class:`BagInfo` of a bag (recovering an incomplete MCAP scans it once)."""
    return _open(Path(path)).info


def _open(path: Path) -> _Source:
    if not path.exists():
        raise BagError(f"{path}: no such file or directory")
    if path.is_file() and path.name == "metadata.yaml":
        path = path.parent
    if path.is_dir():
        return _open_directory(path)
    problem = not_regular(path)
    if problem:
        raise BagError(f"{path}: {problem}")
    suffix = path.suffix.lower()
    if suffix == ".mcap":
        return _open_mcap_file(path)
    if suffix == ".db3":
        return _open_with_rosbags(path, storage="sqlite3")
    with contextlib.suppress(OSError), path.open("rb") as fh:
        if fh.read(8) == MCAP_MAGIC:
            return _open_mcap_file(path)
    raise BagError(
        f"{path}: not a bag (expected a rosbag2 directory, a .mcap or a .db3 file)"
    )


def _open_directory(path: Path) -> _Source:
    db3s = sorted(p for p in path.iterdir() if p.suffix.lower() == ".db3" and p.is_file())
    try:
        meta = read_metadata(path)
        unreadable = None
    except BagError as exc:
        meta, unreadable = None, str(exc)
    mcaps = listed_files(path, meta)
    if meta is None:
        if mcaps:
            note = (f"{unreadable}; reading the MCAP files directly (`fuzzy-avoid bag recover "
                    f"{path}` rewrites metadata.yaml)" if unreadable
                    else "no metadata.yaml: the recorder was not closed?")
            return _stream_files(path, mcaps, note=note, always_warn=True)
        if unreadable:
            raise BagError(unreadable)
        if len(db3s) == 1:
            return _open_with_rosbags(db3s[0], storage="sqlite3", report_path=path)
        raise BagError(f"{path}: not a bag (no metadata.yaml and no .mcap or .db3 file in it)")
    storage = str(meta.get("storage_identifier", ""))
    try:
        return _open_with_rosbags(path, storage=storage or "mcap")
    except BagError as exc:
        if storage == "sqlite3" or not mcaps:
            raise
        expected = meta.get("message_count")
        return _stream_files(path, mcaps, note=f"rosbags cannot read it ({exc})",
                             expected=expected if isinstance(expected, int) else None,
                             always_warn=True)


def _open_mcap_file(path: Path) -> _Source:
    with path.open("rb") as fh:
        head = fh.read(len(MCAP_MAGIC))
    if head != MCAP_MAGIC:
        raise BagError(f"{path}: not a bag (not an MCAP file: bad magic bytes)")
    try:
        return _open_with_rosbags(path, storage="mcap")
    except BagError as exc:
        recovered = _stream_files(path, [path], note=None)
        if recovered.info.complete:  # rosbags refused an intact file: report its reason
            raise exc
        return recovered


def _open_with_rosbags(path: Path, *, storage: str, report_path: Path | None = None) -> _Source:
    """Open with ``rosbags``' reader (needs an intact bag); BagError if it cannot."""

    shown = report_path or path
    try:
        with Reader(path) as reader:
            topics: dict[str, TopicInfo] = {}
            for name, t in sorted(reader.topics.items()):
                conn = t.connections[0] if t.connections else None
                qos = tuple(getattr(conn.ext, "offered_qos_profiles", ()) or ()) if conn else ()
                msgdef = t.msgdef
                types = {c.msgtype for c in t.connections}
                if len(types) > 1:
                    raise BagError(f"{shown}: topic {name} has several types: {sorted(types)}")
                topics[name] = TopicInfo(
                    name=name,
                    msgtype=t.msgtype or (types.pop() if types else ""),
                    count=int(t.msgcount),
                    offered_qos=qos,
                    msgdef=msgdef.data if msgdef is not None else "",
                    msgdef_format=_format_name(msgdef.format) if msgdef is not None else "",
                )
            count = int(reader.message_count)
            start = int(reader.start_time) if count else None
            end = int(reader.end_time) - 1 if count else None
            files = (tuple(listed_files(path, None, (".mcap", ".db3"))) if path.is_dir()
                     else (path,))
    except BagError:
        raise
    except (ReaderError, OSError, KeyError, ValueError, TypeError, AssertionError) as exc:
        raise BagError(f"{shown}: {_exc_text(exc)}") from exc
    info = BagInfo(
        path=shown, storage=storage, files=files, topics=topics, message_count=count,
        start_ns=start, end_ns=end,
    )

    def messages(wanted: frozenset[str] | None) -> Iterator[BagMessage]:
        try:
            with Reader(path) as reader:
                conns = [c for c in reader.connections if wanted is None or c.topic in wanted]
                if not conns:
                    return
                for conn, stamp, raw in reader.messages(connections=conns):
                    yield BagMessage(conn.topic, conn.msgtype, int(stamp), bytes(raw))
        except (ReaderError, OSError, ValueError) as exc:
            raise BagError(f"{shown}: {_exc_text(exc)}") from exc

    return _Source(info, messages)


def _format_name(fmt: Any) -> str:
    name = str(getattr(fmt, "name", fmt))
    return {"MSG": "ros2msg", "IDL": "ros2idl", "NONE": ""}.get(name, name.lower())


def _exc_text(exc: BaseException) -> str:
    text = str(exc) or type(exc).__name__
    return " ".join(text.split())


# ----------------------------------------------------------------- MCAP stream recovery


def _channel_qos(metadata: dict[str, str]) -> tuple[Any, ...]:
    text = metadata.get("offered_qos_profiles") if metadata else None
    if not text:
        return ()
    try:
        return tuple(parse_qos(text))
    except Exception:  # noqa: BLE001 - a damaged QoS string must not hide the messages
        return ()


def _stream_files(shown: Path, files: Sequence[Path], *, note: str | None,
                  expected: int | None = None, always_warn: bool = False) -> _Source:
    """Open MCAP files that rosbags cannot read (no summary/footer) by streaming them."""
    topics: dict[str, TopicInfo] = {}
    counts: dict[str, int] = defaultdict(int)
    states: list[StreamState] = []
    starts: list[int] = []
    ends: list[int] = []
    for f in files:
        state = StreamState(f)
        schemas: dict[int, Any] = {}
        for kind, rec in stream_records(f, state):
            if kind == "header" and rec.profile != "ros2":
                raise BagError(f"{f}: not a ROS 2 bag (MCAP profile {rec.profile!r})")
            if kind == "schema":
                schemas[rec.id] = rec
            elif kind == "channel":
                if rec.message_encoding and rec.message_encoding != "cdr":
                    raise BagError(f"{shown}: topic {rec.topic} uses encoding "
                                   f"{rec.message_encoding!r}, not cdr")
                schema = schemas.get(rec.schema_id)
                msgtype = schema.name if schema is not None else ""
                prev = topics.get(rec.topic)
                if prev is not None and prev.msgtype != msgtype:
                    raise BagError(f"{shown}: topic {rec.topic} has several types: "
                                   f"{prev.msgtype}, {msgtype}")
                topics[rec.topic] = TopicInfo(
                    name=rec.topic, msgtype=msgtype, count=0,
                    offered_qos=_channel_qos(rec.metadata),
                    msgdef=schema.data.decode("utf-8", "replace") if schema is not None else "",
                    msgdef_format=schema.encoding if schema is not None else "")
            elif kind == "message":
                message = rec[2]
                counts[rec[1].topic] += 1
                starts.append(message.log_time)
                ends.append(message.log_time)
        states.append(state)
    topics = {name: replace(t, count=counts[name]) for name, t in sorted(topics.items())}
    total = sum(counts.values())
    complete = all(s.closed for s in states)
    details = [note] if note else []
    details += [s.ending() for s in states if not s.closed]
    of = f" of {expected} listed in metadata.yaml" if expected else ""
    warnings: tuple[str, ...] = ()
    if not complete or always_warn:
        warnings = (f"{shown}: incomplete bag ({'; '.join(details) or 'read to the end'}): "
                    f"recovered {total} messages{of}",)
    info = BagInfo(
        path=shown, storage="mcap", files=tuple(files), topics=topics, message_count=total,
        start_ns=min(starts) if starts else None, end_ns=max(ends) if ends else None,
        complete=complete, recovered=total, warnings=warnings,
    )

    def messages(wanted: frozenset[str] | None) -> Iterator[BagMessage]:
        for f in files:
            for kind, rec in stream_records(f):
                if kind == "message":
                    schema, channel, message = rec
                    if wanted is None or channel.topic in wanted:
                        yield BagMessage(channel.topic, schema.name if schema else "",
                                         int(message.log_time), bytes(message.data))

    return _Source(info, messages)


# ----------------------------------------------------------------------------- decoding


class Decoder:
    """Deserialise CDR with the bag's own message definition when it has one (else Jazzy's)."""

    def __init__(self) -> None:
        self._default = get_typestore(Stores.ROS2_JAZZY)
        self._stores: dict[tuple[str, str], Any] = {}

    def store_for(self, topic: TopicInfo) -> Any:
        key = (topic.msgtype, topic.msgdef)
        store = self._stores.get(key)
        if store is None:
            store = self._default
            if topic.msgdef and topic.msgdef_format == "ros2msg":
                try:
                    custom = get_typestore(Stores.EMPTY)
                    custom.register(get_types_from_msg(topic.msgdef, topic.msgtype))
                    store = custom
                except Exception:  # noqa: BLE001 - unparsable definition: fall back to Jazzy's
                    store = self._default
            self._stores[key] = store
        return store


__all__ = ["BagInfo", "BagMessage", "Decoder", "TopicInfo", "bag_info", "iter_bag_messages"]
