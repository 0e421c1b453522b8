"""Raw messages out of rosbag2 bags: :func:`iter_bag_messages` and :func:`bag_info`.

One bag is a rosbag2 directory (``metadata.yaml`` + MCAP or sqlite3 storage), a bare
``.mcap`` file or a bare ``.db3`` file.  sqlite3 bags are read with ``rosbags``.  MCAP files
are read chunk by chunk with :func:`fuzzy_avoid.bag.mcap_stream.stream_records` (``mcap``'s
record classes), which keeps every good chunk: a file is first surveyed (counts, damage)
and then streamed, its messages in log-time order as rosbags gives them.  A bag that was
truncated or never closed (an MCAP file without its summary/footer, or a recorder
directory without ``metadata.yaml``) is read as far as it is readable, and one with
damaged chunks around them -- ``BagInfo.complete`` is then False and ``BagInfo.warnings``
says how many messages were recovered and what was lost.  An unreadable ``metadata.yaml``
beside intact MCAP files is read around, with a warning.  Strings from the bag in messages
are escaped (:mod:`fuzzy_avoid.bag.text`).  Every problem with a bag raises
:class:`~fuzzy_avoid.errors.BagError` with one line naming the path.  Training pairs are
:mod:`fuzzy_avoid.bag.pairs`' job.
"""

from __future__ import annotations

import bisect
import contextlib
import functools
import itertools
import math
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

from fuzzy_avoid.bag.mcap_stream import MCAP_MAGIC, StreamState, stream_records, survey
from fuzzy_avoid.bag.metadata import (
    MAX_QOS_TEXT,
    RECOVERY_RECORD,
    incomplete_metadata,
    listed_files,
    read_metadata,
)
from fuzzy_avoid.bag.text import shell_quote, shown_text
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

    def topics_text(self, limit: int = 40) -> str:
        """The topics as ``name (type)``, comma separated and escaped, for error messages
        (at most ``limit`` of them)."""
        if not self.topics:
            return "(none)"
        shown = [f"{shown_text(t.name)} ({shown_text(t.msgtype)})"
                 for t in list(self.topics.values())[:limit]]
        more = len(self.topics) - limit
        return ", ".join(shown) + (f", ... ({more} more)" if more > 0 else "")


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

    ``topics`` restricts the messages to those topic names.  Messages come in log-time
    order (as rosbags gives them; messages with the same log time in file order).
    Raises :class:`BagError` for a missing path, something that is not a bag, or an
    unreadable one.
    """
    source = _open(Path(path))
    wanted = None if topics is None else frozenset(topics)
    return source.info, source.messages(wanted)


def open_bag(path: str | os.PathLike[str]
             ) -> tuple[BagInfo, Callable[[Iterable[str] | None], Iterator[BagMessage]]]:
    """Open a bag: its info, and a function that iterates its messages of some topics
    (or all, given None) -- for readers that choose the topics from the info."""
    source = _open(Path(path))

    def messages(topics: Iterable[str] | None) -> Iterator[BagMessage]:
        return source.messages(None if topics is None else frozenset(topics))

    return source.info, messages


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
                    f"{shell_quote(path)}` rewrites metadata.yaml)" if unreadable
                    else "no metadata.yaml: the recorder was not closed?")
            return _read_mcap_files(path, mcaps, note=note, always_warn=True)
        if unreadable:
            raise BagError(unreadable)
        if len(db3s) == 1:
            return _open_with_rosbags(db3s[0], storage="sqlite3", report_path=path)
        raise BagError(f"{path}: not a bag (no metadata.yaml and no .mcap or .db3 file in it)")
    storage = str(meta.get("storage_identifier", ""))
    if storage == "sqlite3" or not mcaps:
        return _open_with_rosbags(path, storage=storage or "mcap")
    expected = meta.get("message_count")
    lacking = incomplete_metadata(path / "metadata.yaml", meta)
    advice = (f"{lacking}: rosbag2 cannot open it (`fuzzy-avoid bag recover "
              f"{shell_quote(path)}` rewrites metadata.yaml)" if lacking else None)
    return _read_mcap_files(path, mcaps, note=advice, always_warn=bool(lacking),
                            expected=expected if isinstance(expected, int) else None)


def _open_mcap_file(path: Path) -> _Source:
    with path.open("rb") as fh:
        head = fh.read(len(MCAP_MAGIC))
    if head != MCAP_MAGIC:
        raise BagError(f"{path}: not a bag (not an MCAP file: bad magic bytes)")
    return _read_mcap_files(path, [path], note=None)


def _open_with_rosbags(path: Path, *, storage: str, report_path: Path | None = None) -> _Source:
    """Open a sqlite3 bag with ``rosbags``' reader; BagError if it cannot."""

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
                    raise BagError(f"{shown}: topic {shown_text(name)} has several types: "
                                   f"{shown_text(sorted(types))}")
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
    except (ReaderError, OSError, KeyError, ValueError, TypeError, AssertionError,
            RecursionError) as exc:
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
    return shown_text(" ".join(text.split())[:300])


# ------------------------------------------------------------------------ MCAP storage


def _channel_qos(metadata: dict[str, str]) -> tuple[Any, ...]:
    text = metadata.get("offered_qos_profiles") if metadata else None
    if not text or len(text) > MAX_QOS_TEXT:
        return ()
    return _parsed_qos(text)


@functools.lru_cache(maxsize=64)
def _parsed_qos(text: str) -> tuple[Any, ...]:
    """rosbags' QoS profiles of one channel's text, parsed once per text."""
    try:
        return tuple(parse_qos(text))
    except Exception:  # noqa: BLE001 - a damaged QoS string must not hide the messages
        return ()


def _topics(shown: Path, states: Sequence[StreamState]) -> dict[str, TopicInfo]:
    """The topics of the files' readable channels, with their readable message counts."""
    topics: dict[str, TopicInfo] = {}
    counts: dict[str, int] = defaultdict(int)
    for state in states:
        for cid, channel in state.channels.items():
            if channel.message_encoding and channel.message_encoding != "cdr":
                raise BagError(f"{shown}: topic {shown_text(channel.topic)} uses encoding "
                               f"{shown_text(channel.message_encoding)}, not cdr")
            schema = state.schemas.get(channel.schema_id)
            msgtype = schema.name if schema is not None else ""
            prev = topics.get(channel.topic)
            if prev is not None and prev.msgtype != msgtype:
                raise BagError(f"{shown}: topic {shown_text(channel.topic)} has several "
                               f"types: {shown_text(prev.msgtype)}, {shown_text(msgtype)}")
            counts[channel.topic] += state.counts.get(cid, 0)
            if prev is None:
                topics[channel.topic] = TopicInfo(
                    name=channel.topic, msgtype=msgtype, count=0,
                    offered_qos=_channel_qos(channel.metadata),
                    msgdef=schema.data.decode("utf-8", "replace") if schema is not None else "",
                    msgdef_format=schema.encoding if schema is not None else "")
    return {name: replace(t, count=counts[name]) for name, t in sorted(topics.items())}


def loss_lines(shown: Path, states: Sequence[StreamState], limit: int = 3) -> list[str]:
    """What the files lost inside them (damaged chunks), at most ``limit`` lines + a total."""
    losses = [line for state in states for line in state.losses()]
    if not losses:
        return []
    lines = losses[:limit]
    if len(losses) > limit:
        lines.append(f"... and {len(losses) - limit} more")
    lost = [s.lost for s in states if s.losses()]
    total = "an unknown number of" if any(n is None for n in lost) else str(
        sum(n or 0 for n in lost))
    return [f"{shown}: damaged: {line}" for line in lines] + [
        f"{shown}: damaged bag: {total} messages lost, {sum(s.message_count for s in states)} "
        f"read (`fuzzy-avoid bag recover {shell_quote(_bag_dir(shown))}` rewrites it "
        "without the damaged parts)"]


def _bag_dir(shown: Path) -> Path:
    return shown if shown.is_dir() else shown.parent


def _read_mcap_files(shown: Path, files: Sequence[Path], *, note: str | None,
                     expected: int | None = None, always_warn: bool = False) -> _Source:
    """Open MCAP files: survey them (counts, damage), then stream their good chunks."""
    states: list[StreamState] = []
    for f in files:
        state = survey(f)
        if state.header is not None and state.profile != "ros2":
            raise BagError(f"{f}: not a ROS 2 bag (MCAP profile {shown_text(state.profile)})")
        states.append(state)
    topics = _topics(shown, states)
    total = sum(s.message_count for s in states)
    complete = all(s.closed for s in states)
    details = [note] if note else []
    details += [s.ending() for s in states if not s.closed]
    of = f" of {expected} listed in metadata.yaml" if expected else ""
    warnings: list[str] = []
    if not all(s.closed for s in states) or always_warn:
        warnings.append(f"{shown}: incomplete bag ({'; '.join(details) or 'read to the end'}"
                        f"): recovered {total} messages{of}")
    warnings += loss_lines(shown, states)
    warnings += recovery_notes(shown, states)
    starts = [s.start_ns for s in states if s.start_ns is not None]
    ends = [s.end_ns for s in states if s.end_ns is not None]
    intact = complete and not any(s.losses() for s in states)
    info = BagInfo(
        path=shown, storage="mcap", files=tuple(files), topics=topics, message_count=total,
        start_ns=min(starts) if starts else None, end_ns=max(ends) if ends else None,
        complete=intact, recovered=None if intact and not always_warn else total,
        warnings=tuple(warnings),
    )

    def messages(wanted: frozenset[str] | None) -> Iterator[BagMessage]:
        for f in files:
            yield from _in_time_order(f, wanted)

    return _Source(info, messages)


def recovery_notes(shown: Path, states: Sequence[StreamState]) -> list[str]:
    """What an earlier ``bag recover`` of these files said it dropped (nothing if none)."""
    notes = []
    for state in states:
        for meta in state.metadata:
            if meta.name == RECOVERY_RECORD and meta.metadata.get("dropped"):
                notes.append(f"{shown}: {state.path.name} was rebuilt by `fuzzy-avoid bag "
                             f"recover`, which dropped: {shown_text(meta.metadata['dropped'])}")
    return notes


def _in_time_order(path: Path, wanted: frozenset[str] | None) -> Iterator[BagMessage]:
    """The good messages of one file in log-time order (ties in file order), holding only
    the messages of chunks whose time ranges overlap."""
    pending: list[tuple[int, int, BagMessage]] = []  # sorted, not yet yielded
    current: list[tuple[int, int, BagMessage]] = []  # the chunk being read
    order = itertools.count()
    for kind, rec in stream_records(path, raw=True, topics=wanted):
        if kind == "chunk":
            if current:  # the previous chunk is whole: merge it in (two sorted runs)
                current.sort()
                pending += current
                pending.sort()
                current = []
            cut = bisect.bisect_right(pending, (rec, math.inf))
            for item in pending[:cut]:
                yield item[2]
            del pending[:cut]
        elif kind == "raw":
            topic, msgtype, log_time, data = rec
            current.append((log_time, next(order), BagMessage(topic, msgtype, log_time, data)))
    current.sort()
    pending += current
    pending.sort()
    for item in pending:
        yield item[2]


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


__all__ = ["BagInfo", "BagMessage", "Decoder", "TopicInfo", "bag_info", "iter_bag_messages",
           "open_bag"]
