"""Demonstration bags: raw messages out of rosbag2 bags, and (d, y2d) training pairs.

Two layers, both ROS-free (``rosbags`` and ``mcap`` read the files, no rclpy):

* :func:`iter_bag_messages` opens one bag -- a rosbag2 directory (``metadata.yaml`` +
  MCAP or sqlite3 storage), a bare ``.mcap`` file or a bare ``.db3`` file -- and returns
  its :class:`BagInfo` and an iterator of :class:`BagMessage` (raw CDR bytes).  A bag that
  was truncated or never closed (an MCAP file without its summary/footer, or a recorder
  directory without ``metadata.yaml``) is read record by record with the ``mcap`` stream
  reader as far as it is readable; ``BagInfo.complete`` is then False and
  ``BagInfo.warnings`` says how many messages were recovered.
* :func:`read_pairs` turns bags into the supervised-learning pairs of the paper's §IV:
  at each ``cmd_vel`` message (by log time) it takes the latest reading of every sonar
  logged at most 1.5·ΔT before it, forms d by eq. (1) with REP 117 handling
  (:func:`fuzzy_avoid.core.sensing.group_distances` with ``unusable="nan"``), and
  y2d = angular.z·ΔT clipped to [y2_min, y2_max].  A zero Twist (the operator stopping
  the robot) gives no pair: a robot standing still shows no steering decision.  Every
  command that does not give a pair is counted under a reason (:data:`SKIP_REASONS`).

Topics are recognised by name suffix (``.../sonar/sNN`` and ``.../cmd_vel``), so bags
recorded in a namespace work; each namespace that has both is paired on its own.

Every problem with a bag raises :class:`BagError` with one line naming the path.
"""

from __future__ import annotations

import contextlib
import math
import os
import struct
from collections import defaultdict
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, BinaryIO

import lz4.frame
import numpy as np
import yaml
from mcap.exceptions import InvalidMagic, McapError
from mcap.records import Channel, Chunk, Footer, Header, Message, Schema
from mcap.stream_reader import StreamReader, breakup_chunk
from numpy.typing import NDArray
from rosbags.rosbag2 import Reader
from rosbags.rosbag2.errors import ReaderError
from rosbags.rosbag2.metadata import parse_qos
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from fuzzy_avoid.core.constants import GROUP_COUNT, SONAR_COUNT, TIME_STEP, Y2_MAX, Y2_MIN
from fuzzy_avoid.core.interfaces import RANGE_TYPE, TWIST_TYPE, sonar_index_of_topic
from fuzzy_avoid.core.sensing import group_distances
from fuzzy_avoid.errors import BagError, InputError

FloatArray = NDArray[np.float64]

#: A sonar reading may be at most this many time steps older than the command it pairs with.
MAX_AGE_STEPS = 1.5
#: Sonars that feed the five groups of eq. (1): s01 .. s15.
FRONT_SONARS = tuple(range(1, 3 * GROUP_COUNT + 1))

#: Why a ``cmd_vel`` message gave no training pair.
SKIP_REASONS: dict[str, str] = {
    "stale_sonar": "a group sonar (s01..s15) had no reading within 1.5·ΔT before the command",
    "no_usable_reading": "all three sonars of a group read NaN (REP 117: invalid)",
    "invalid_command": "angular.z of the command is NaN or infinite",
    "stopped": "the command was a zero Twist (the operator stopped the robot: key released, "
    "stop key, Ctrl-C): no steering decision to learn from",
    "undecodable": "the cmd_vel message could not be deserialised",
}

_MCAP_MAGIC = b"\x89MCAP0\r\n"
_CMD_VEL = "cmd_vel"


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
    suffix = path.suffix.lower()
    if suffix == ".mcap":
        return _open_mcap_file(path)
    if suffix == ".db3":
        return _open_with_rosbags(path, storage="sqlite3")
    with contextlib.suppress(OSError), path.open("rb") as fh:
        if fh.read(8) == _MCAP_MAGIC:
            return _open_mcap_file(path)
    raise BagError(
        f"{path}: not a bag (expected a rosbag2 directory, a .mcap or a .db3 file)"
    )


def _open_directory(path: Path) -> _Source:
    meta_path = path / "metadata.yaml"
    mcaps = sorted(p for p in path.iterdir() if p.suffix.lower() == ".mcap" and p.is_file())
    db3s = sorted(p for p in path.iterdir() if p.suffix.lower() == ".db3" and p.is_file())
    if not meta_path.exists():
        if mcaps:
            return _recover_files(
                path, mcaps, note="no metadata.yaml: the recorder was not closed?"
            )
        if len(db3s) == 1:
            return _open_with_rosbags(db3s[0], storage="sqlite3", report_path=path)
        raise BagError(f"{path}: not a bag (no metadata.yaml and no .mcap or .db3 file in it)")
    meta = _read_metadata(meta_path)
    storage = str(meta.get("storage_identifier", "")) if meta else ""
    try:
        return _open_with_rosbags(path, storage=storage or "mcap")
    except BagError:
        if storage == "sqlite3" or (not mcaps and storage != "mcap"):
            raise
        listed = meta.get("relative_file_paths") if meta else None
        files = [path / Path(str(p)).name for p in listed] if isinstance(listed, list) else []
        files = [p for p in files if p.is_file()] or mcaps
        if not files:
            raise
        expected = meta.get("message_count") if meta else None
        return _recover_files(
            path, files, note=None,
            expected=expected if isinstance(expected, int) else None,
        )


def _read_metadata(meta_path: Path) -> dict[str, Any] | None:
    try:
        doc = yaml.safe_load(meta_path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, yaml.YAMLError):
        return None
    info = doc.get("rosbag2_bagfile_information") if isinstance(doc, dict) else None
    return info if isinstance(info, dict) else None


def _open_mcap_file(path: Path) -> _Source:
    with path.open("rb") as fh:
        head = fh.read(8)
    if head != _MCAP_MAGIC:
        raise BagError(f"{path}: not a bag (not an MCAP file: bad magic bytes)")
    try:
        return _open_with_rosbags(path, storage="mcap")
    except BagError as exc:
        recovered = _recover_files(path, [path], note=None)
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
            files = _storage_files(path)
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


def _storage_files(path: Path) -> tuple[Path, ...]:
    if path.is_dir():
        return tuple(sorted(p for p in path.iterdir() if p.suffix.lower() in (".mcap", ".db3")))
    return (path,)


def _format_name(fmt: Any) -> str:
    name = str(getattr(fmt, "name", fmt))
    return {"MSG": "ros2msg", "IDL": "ros2idl", "NONE": ""}.get(name, name.lower())


def _exc_text(exc: BaseException) -> str:
    text = str(exc) or type(exc).__name__
    return " ".join(text.split())


# ----------------------------------------------------------------- MCAP stream recovery


@dataclass
class _Channel:
    topic: str
    msgtype: str
    encoding: str
    qos: tuple[Any, ...]
    msgdef: str
    msgdef_format: str


@dataclass
class _ScanResult:
    channels: dict[int, _Channel] = field(default_factory=dict)
    counts: dict[int, int] = field(default_factory=lambda: defaultdict(int))
    start: int | None = None
    end: int | None = None
    complete: bool = False
    stop_reason: str = ""


def _decompress(data: bytes, compression: str, size: int) -> bytes:
    if compression == "":
        return data
    if compression == "zstd":
        try:
            from compression import zstd
        except ImportError:
            from backports import zstd
        return bytes(zstd.decompress(data))
    if compression == "lz4":
        return bytes(lz4.frame.decompress(data))
    raise InputError(f"unsupported chunk compression {compression!r}")


def _scan_mcap(
    fh: BinaryIO, path: Path, result: _ScanResult, want: Callable[[int], bool] | None
) -> Iterator[tuple[int, int, bytes]]:
    """Read an MCAP file record by record; yield (channel id, log time, data) of messages.

    Stops quietly at the first record that is cut off or damaged (noting why in
    ``result.stop_reason``); fills ``result`` with channels and per-channel counts.
    """

    schemas: dict[int, Any] = {}
    reader = StreamReader(fh, emit_chunks=True, record_size_limit=1 << 30)
    records = reader.records

    def handle(rec: Any) -> Iterator[tuple[int, int, bytes]]:
        if isinstance(rec, Schema):
            schemas[rec.id] = rec
        elif isinstance(rec, Channel):
            if rec.id not in result.channels:
                schema = schemas.get(rec.schema_id)
                result.channels[rec.id] = _Channel(
                    topic=rec.topic,
                    msgtype=schema.name if schema is not None else "",
                    encoding=rec.message_encoding,
                    qos=_channel_qos(rec.metadata),
                    msgdef=schema.data.decode("utf-8", "replace") if schema is not None else "",
                    msgdef_format=schema.encoding if schema is not None else "",
                )
        elif isinstance(rec, Message):
            result.counts[rec.channel_id] += 1
            t = int(rec.log_time)
            result.start = t if result.start is None else min(result.start, t)
            result.end = t if result.end is None else max(result.end, t)
            if want is None or want(rec.channel_id):
                yield rec.channel_id, t, bytes(rec.data)

    size = os.fstat(fh.fileno()).st_size
    good_end = 0  # file offset after the last record read whole
    try:
        for rec in records:
            if isinstance(rec, Header):
                if rec.profile != "ros2":
                    raise BagError(f"{path}: not a ROS 2 bag (MCAP profile {rec.profile!r})")
            elif isinstance(rec, Chunk):
                data = _decompress(rec.data, rec.compression, rec.uncompressed_size)
                plain = Chunk(
                    compression="", data=data, message_start_time=rec.message_start_time,
                    message_end_time=rec.message_end_time, uncompressed_crc=0,
                    uncompressed_size=len(data),
                )
                for inner in breakup_chunk(plain):
                    yield from handle(inner)
            elif isinstance(rec, Footer):
                result.complete = True
                break
            else:
                yield from handle(rec)
            good_end = fh.tell()
    except InvalidMagic as exc:
        if good_end == 0:
            raise BagError(f"{path}: not a bag (not an MCAP file: bad magic bytes)") from exc
        result.stop_reason = f"{path.name} has a damaged record after byte {good_end}"
    except BagError:
        raise
    except (McapError, EOFError, ValueError, struct.error, OSError, IndexError) as exc:
        if type(exc).__name__ != "EndOfFile":
            result.stop_reason = (
                f"{path.name} has a damaged record after byte {good_end} ({_exc_text(exc)})"
            )
        elif good_end >= size:
            result.stop_reason = (
                f"{path.name} ends after its last record (byte {good_end}) without the MCAP "
                "summary: the recorder was not closed"
            )
        else:
            result.stop_reason = (
                f"{path.name} is cut off inside a record at byte {good_end} of {size}: truncated"
            )


def _channel_qos(metadata: dict[str, str]) -> tuple[Any, ...]:
    text = metadata.get("offered_qos_profiles") if metadata else None
    if not text:
        return ()

    try:
        return tuple(parse_qos(text))
    except Exception:  # noqa: BLE001 - a damaged QoS string must not hide the messages
        return ()


def _recover_files(
    shown: Path, files: Sequence[Path], *, note: str | None, expected: int | None = None
) -> _Source:
    """Open MCAP files that rosbags cannot read (no summary/footer) by streaming them."""
    results: list[_ScanResult] = []
    for f in files:
        res = _ScanResult()
        with f.open("rb") as fh:
            for _ in _scan_mcap(fh, f, res, want=lambda _cid: False):
                pass
        results.append(res)

    topics: dict[str, TopicInfo] = {}
    counts: dict[str, int] = defaultdict(int)
    for res in results:
        for cid, ch in res.channels.items():
            if ch.encoding and ch.encoding != "cdr":
                raise BagError(f"{shown}: topic {ch.topic} uses encoding {ch.encoding!r}, not cdr")
            prev = topics.get(ch.topic)
            if prev is not None and prev.msgtype != ch.msgtype:
                raise BagError(
                    f"{shown}: topic {ch.topic} has several types: {prev.msgtype}, {ch.msgtype}"
                )
            counts[ch.topic] += res.counts.get(cid, 0)
            topics[ch.topic] = TopicInfo(
                name=ch.topic, msgtype=ch.msgtype, count=0, offered_qos=ch.qos,
                msgdef=ch.msgdef, msgdef_format=ch.msgdef_format,
            )
    topics = {
        name: TopicInfo(t.name, t.msgtype, counts[name], t.offered_qos, t.msgdef, t.msgdef_format)
        for name, t in sorted(topics.items())
    }
    total = sum(counts.values())
    starts = [r.start for r in results if r.start is not None]
    ends = [r.end for r in results if r.end is not None]
    complete = all(r.complete for r in results)
    details = [note] if note else []
    details += [r.stop_reason for r in results if r.stop_reason]
    of = f" of {expected} listed in metadata.yaml" if expected else ""
    warning = (
        f"{shown}: incomplete bag ({'; '.join(details) or 'read to the end'}): "
        f"recovered {total} messages{of}"
    )
    info = BagInfo(
        path=shown, storage="mcap", files=tuple(files), topics=topics, message_count=total,
        start_ns=min(starts) if starts else None, end_ns=max(ends) if ends else None,
        complete=complete, recovered=total, warnings=(warning,),
    )

    def messages(wanted: frozenset[str] | None) -> Iterator[BagMessage]:
        for f in files:
            res = _ScanResult()
            with f.open("rb") as fh:
                # Channels are known before their messages, so filter by id as we go.
                def want(cid: int, res: _ScanResult = res) -> bool:
                    ch = res.channels.get(cid)
                    return ch is not None and (wanted is None or ch.topic in wanted)

                for cid, stamp, data in _scan_mcap(fh, f, res, want=want):
                    ch = res.channels[cid]
                    yield BagMessage(ch.topic, ch.msgtype, stamp, data)

    return _Source(info, messages)


# ----------------------------------------------------------------------------- decoding


class _Decoder:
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


# ------------------------------------------------------------------------------- pairs


@dataclass(frozen=True)
class PairSet:
    """Training pairs (d, y2d) from one or more bags, in bag order then log-time order.

    ``d`` (N, 5) in metres, ``y2d`` (N,) steering per step in rad, ``log_time_ns`` (N,)
    the command's log time, ``source`` (N,) index into ``bags``.  ``skipped`` counts the
    commands that gave no pair, by reason (:data:`SKIP_REASONS`, all keys present);
    ``per_bag`` has, per bag, ``commands``, ``pairs``, ``clipped`` and the skip counts.
    ``clipped`` counts pairs whose y2d was clipped to ±0.5236 rad.
    """

    d: FloatArray
    y2d: FloatArray
    log_time_ns: NDArray[np.int64]
    source: NDArray[np.intp]
    bags: tuple[str, ...]
    skipped: dict[str, int]
    per_bag: dict[str, dict[str, int]]
    clipped: int = 0
    warnings: tuple[str, ...] = ()
    time_step: float = TIME_STEP

    def __len__(self) -> int:
        return int(self.d.shape[0])

    def subset(self, index: NDArray[np.intp] | NDArray[np.bool_] | slice) -> PairSet:
        """The pairs selected by ``index`` (counts and warnings are kept as they are)."""
        return PairSet(
            d=self.d[index], y2d=self.y2d[index], log_time_ns=self.log_time_ns[index],
            source=self.source[index], bags=self.bags, skipped=dict(self.skipped),
            per_bag={k: dict(v) for k, v in self.per_bag.items()}, clipped=self.clipped,
            warnings=self.warnings, time_step=self.time_step,
        )

    def summary(self) -> str:
        """One line: pairs, commands, skips by reason, clipped, incomplete bags."""
        commands = sum(v.get("commands", 0) for v in self.per_bag.values())
        skips = ", ".join(f"{k} {v}" for k, v in self.skipped.items() if v) or "none"
        text = (
            f"{len(self)} pairs from {commands} cmd_vel messages in {len(self.bags)} bag(s); "
            f"skipped: {skips}; y2d clipped: {self.clipped}"
        )
        if self.warnings:
            text += f"; {len(self.warnings)} warning(s)"
        return text


def _is_cmd_vel(topic: str) -> str | None:
    """Namespace prefix of a ``.../cmd_vel`` topic (e.g. '/', '/robot1/'), else None."""
    if topic == _CMD_VEL:
        return ""
    if topic.endswith("/" + _CMD_VEL):
        return topic[: -len(_CMD_VEL)]
    return None


def _sonar_prefix(topic: str) -> tuple[str, int] | None:
    k = sonar_index_of_topic(topic)
    if k is None:
        return None
    return topic[: -len(f"sonar/s{k:02d}")], k


@dataclass
class _Namespace:
    cmd_topic: str
    sonars: dict[int, str]  # sonar index -> topic


def _namespaces(info: BagInfo) -> list[_Namespace]:
    """Namespaces with both sonars and cmd_vel; BagError naming what is missing or wrong."""
    try:
        return _find_namespaces(info)
    except BagError as exc:
        if info.complete:
            raise
        # An incomplete bag may have lost the topics with its last chunk: say so.
        raise BagError(f"{exc.args[0]} ({info.warnings[0].split(': ', 1)[-1]})") from None


def _find_namespaces(info: BagInfo) -> list[_Namespace]:
    path = info.path
    sonar_topics: dict[str, dict[int, str]] = defaultdict(dict)
    cmd_topics: dict[str, str] = {}
    for name, t in info.topics.items():
        s = _sonar_prefix(name)
        if s is not None:
            if t.msgtype != RANGE_TYPE:
                raise BagError(f"{path}: topic {name} has type {t.msgtype}, expected {RANGE_TYPE}")
            sonar_topics[s[0]][s[1]] = name
            continue
        prefix = _is_cmd_vel(name)
        if prefix is not None:
            if t.msgtype != TWIST_TYPE:
                raise BagError(f"{path}: topic {name} has type {t.msgtype}, expected {TWIST_TYPE}")
            cmd_topics[prefix] = name
    if not sonar_topics:
        raise BagError(
            f"{path}: no sonar topics (…/sonar/s01..s24, {RANGE_TYPE}); "
            f"topics in the bag: {info.topics_text()}"
        )
    if not cmd_topics:
        raise BagError(
            f"{path}: no cmd_vel topic ({TWIST_TYPE}); topics in the bag: {info.topics_text()}"
        )
    spaces = []
    for prefix in sorted(set(sonar_topics) & set(cmd_topics)):
        sonars = sonar_topics[prefix]
        missing = [f"s{k:02d}" for k in FRONT_SONARS if k not in sonars]
        if missing:
            raise BagError(
                f"{path}: sonar topics {prefix}sonar/{{{','.join(missing)}}} are missing "
                f"(the five groups need s01..s15)"
            )
        spaces.append(_Namespace(cmd_topics[prefix], sonars))
    if not spaces:
        raise BagError(
            f"{path}: no namespace has both sonar and cmd_vel topics "
            f"(sonars under {sorted(sonar_topics)}, cmd_vel under {sorted(cmd_topics)}); "
            f"topics in the bag: {info.topics_text()}"
        )
    return spaces


def read_pairs(
    paths: str | os.PathLike[str] | Sequence[str | os.PathLike[str]],
    *,
    time_step: float = TIME_STEP,
) -> PairSet:
    """Training pairs from one or more bags (see the module docstring for the rule).

    Raises :class:`BagError` naming the first bad bag.  Incomplete bags are used as far
    as they were recovered; their warnings are in ``PairSet.warnings``.
    """
    if not math.isfinite(time_step) or time_step <= 0:
        raise InputError(f"time_step must be a positive number of seconds, got {time_step}")
    seq = [paths] if isinstance(paths, (str, os.PathLike)) else list(paths)
    if not seq:
        raise BagError("no bags given")
    decoder = _Decoder()
    ds, ys, ts, srcs = [], [], [], []
    skipped = dict.fromkeys(SKIP_REASONS, 0)
    per_bag: dict[str, dict[str, int]] = {}
    warnings: list[str] = []
    clipped = 0
    for index, p in enumerate(seq):
        info, msgs = iter_bag_messages(p)
        warnings.extend(info.warnings)
        spaces = _namespaces(info)
        d, y, t, counts = _pairs_of_bag(info, msgs, spaces, decoder, time_step)
        key = str(info.path)
        if key in per_bag:
            key = f"{key} #{index}"
        per_bag[key] = counts
        for reason in SKIP_REASONS:
            skipped[reason] += counts[reason]
        clipped += counts["clipped"]
        ds.append(d)
        ys.append(y)
        ts.append(t)
        srcs.append(np.full(len(y), index, dtype=np.intp))
    return PairSet(
        d=np.concatenate(ds) if ds else np.empty((0, GROUP_COUNT)),
        y2d=np.concatenate(ys),
        log_time_ns=np.concatenate(ts).astype(np.int64),
        source=np.concatenate(srcs),
        bags=tuple(per_bag),
        skipped=skipped,
        per_bag=per_bag,
        clipped=clipped,
        warnings=tuple(warnings),
        time_step=time_step,
    )


def _pairs_of_bag(
    info: BagInfo,
    msgs: Iterator[BagMessage],
    spaces: list[_Namespace],
    decoder: _Decoder,
    time_step: float,
) -> tuple[FloatArray, FloatArray, NDArray[np.int64], dict[str, int]]:
    """Decode the paired topics of one bag and apply the pairing rule per namespace.

    A sonar message that cannot be deserialised is dropped (counted in
    ``undecodable_sonar``): the pair then uses that sonar's previous reading if it is
    still fresh, else it is skipped as stale.  A command that cannot be deserialised is
    skipped as ``undecodable``.
    """
    sonar_of: dict[str, tuple[int, int]] = {}  # topic -> (namespace, sonar index)
    cmd_of: dict[str, int] = {}
    for n, sp in enumerate(spaces):
        cmd_of[sp.cmd_topic] = n
        for k, topic in sp.sonars.items():
            sonar_of[topic] = (n, k)
    readings: list[dict[int, tuple[list[int], list[float]]]] = [{} for _ in spaces]
    commands: list[tuple[list[int], list[float], list[bool]]] = [([], [], []) for _ in spaces]
    counts = {
        "commands": 0, "pairs": 0, "clipped": 0, "undecodable_sonar": 0,
        **dict.fromkeys(SKIP_REASONS, 0),
    }
    stores = {name: decoder.store_for(t) for name, t in info.topics.items()}
    for msg in msgs:
        if msg.topic in sonar_of:
            n, k = sonar_of[msg.topic]
            try:
                value = float(stores[msg.topic].deserialize_cdr(msg.data, RANGE_TYPE).range)
            except Exception:  # noqa: BLE001 - any decoding failure means "unusable"
                counts["undecodable_sonar"] += 1
                continue
            t_list, v_list = readings[n].setdefault(k, ([], []))
            t_list.append(msg.log_time_ns)
            v_list.append(value)
        elif msg.topic in cmd_of:
            n = cmd_of[msg.topic]
            counts["commands"] += 1
            try:
                twist = stores[msg.topic].deserialize_cdr(msg.data, TWIST_TYPE)
                z, x = float(twist.angular.z), float(twist.linear.x)
            except Exception:  # noqa: BLE001 - any decoding failure means "unusable"
                counts["undecodable"] += 1
                continue
            commands[n][0].append(msg.log_time_ns)
            commands[n][1].append(z)
            commands[n][2].append(x == 0.0 and z == 0.0)

    ds, ys, ts = [], [], []
    max_age = round(MAX_AGE_STEPS * time_step * 1e9)
    for n in range(len(spaces)):
        cmd_t = np.asarray(commands[n][0], dtype=np.int64)
        cmd_z = np.asarray(commands[n][1], dtype=np.float64)
        order = np.argsort(cmd_t, kind="stable")
        cmd_stop = np.asarray(commands[n][2], dtype=bool)
        cmd_t, cmd_z, cmd_stop = cmd_t[order], cmd_z[order], cmd_stop[order]
        ranges = np.full((len(cmd_t), SONAR_COUNT), np.nan)
        stale = np.zeros(len(cmd_t), dtype=bool)
        for k in range(1, SONAR_COUNT + 1):
            times_l, values_l = readings[n].get(k, ([], []))
            times = np.asarray(times_l, dtype=np.int64)
            values = np.asarray(values_l, dtype=np.float64)
            fresh = np.zeros(len(cmd_t), dtype=bool)
            if len(times):
                o = np.argsort(times, kind="stable")
                times, values = times[o], values[o]
                idx = np.searchsorted(times, cmd_t, side="right") - 1
                fresh = (idx >= 0) & (cmd_t - times[np.maximum(idx, 0)] <= max_age)
                ranges[fresh, k - 1] = values[idx[fresh]]
            if k in FRONT_SONARS:
                stale |= ~fresh
        d, _ok = group_distances(ranges, unusable="nan")
        skip_nan = np.isnan(d).any(axis=1) & ~stale
        skip_cmd = ~np.isfinite(cmd_z) & ~stale & ~skip_nan
        skip_stop = cmd_stop & ~stale & ~skip_nan
        keep = ~(stale | skip_nan | skip_cmd | skip_stop)
        counts["stale_sonar"] += int(stale.sum())
        counts["no_usable_reading"] += int(skip_nan.sum())
        counts["invalid_command"] += int(skip_cmd.sum())
        counts["stopped"] += int(skip_stop.sum())
        y = cmd_z[keep] * time_step
        counts["clipped"] += int(((y < Y2_MIN) | (y > Y2_MAX)).sum())
        ds.append(d[keep])
        ys.append(np.clip(y, Y2_MIN, Y2_MAX))
        ts.append(cmd_t[keep])
    counts["pairs"] = int(sum(len(y) for y in ys))
    return (
        np.concatenate(ds) if ds else np.empty((0, GROUP_COUNT)),
        np.concatenate(ys) if ys else np.empty(0),
        np.concatenate(ts) if ts else np.empty(0, dtype=np.int64),
        counts,
    )


__all__ = [
    "FRONT_SONARS",
    "MAX_AGE_STEPS",
    "SKIP_REASONS",
    "BagError",
    "BagInfo",
    "BagMessage",
    "PairSet",
    "TopicInfo",
    "bag_info",
    "iter_bag_messages",
    "read_pairs",
]
