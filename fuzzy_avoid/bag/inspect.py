"""Inspect and repair rosbag2 MCAP bags: what ``fuzzy-avoid bag info`` and ``bag recover`` do.

:func:`scan_bag` describes a bag directory (or one ``.mcap`` file): topics, types, counts,
time span, whether it was closed.  A closed MCAP file is described from its summary; one
that was never closed (the recorder was killed) is read as a stream up to the last complete
record, which is exactly what a recovery keeps.

:func:`recover_bag` rebuilds what a clean close would have written -- chunk and message
indexes, statistics, the summary and footer, the ``rosbag2`` metadata record and
``metadata.yaml`` -- from an unclosed bag.  It never destroys data: the recovered file is
written beside the original, checked by reading it back, and only then put in its place; the
original is kept as ``*.mcap.unrecovered`` unless the caller asks otherwise.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml
from mcap.exceptions import EndOfFile
from mcap.reader import SeekingReader
from mcap.records import Channel, Chunk, Footer, Header, Message, Metadata, Schema
from mcap.stream_reader import StreamReader, breakup_chunk
from mcap.writer import CompressionType, Writer

from fuzzy_avoid.bag.writer import (
    CUSTOM_DATA_RECORD,
    TopicSpec,
    build_metadata,
    dump_yaml,
    library_identifier,
    parse_offered_qos,
)
from fuzzy_avoid.errors import BagError
from fuzzy_avoid.files.atomic import atomic_write_text


@dataclass
class TopicScan:
    """One topic of a bag as found in the file."""

    name: str
    msgtype: str
    count: int = 0
    offered_qos: tuple[dict[str, Any], ...] = ()
    type_hash: str = ""
    encoding: str = "cdr"


@dataclass
class FileScan:
    """One MCAP file of a bag."""

    path: Path
    size: int
    closed: bool  # has a summary and footer
    profile: str = ""
    library: str = ""
    compression: str = ""
    message_count: int = 0
    start_ns: int | None = None
    end_ns: int | None = None
    problem: str | None = None  # why a stream read stopped early (a truncated tail)


@dataclass
class BagScan:
    """What :func:`scan_bag` found."""

    path: Path  # the bag directory (or the file, when given one)
    files: list[FileScan]
    topics: dict[str, TopicScan]
    metadata_yaml: dict[str, Any] | None  # parsed rosbag2_bagfile_information, if present
    custom_data: dict[str, str] = field(default_factory=dict)

    @property
    def closed(self) -> bool:
        """Closed cleanly: every file has its summary and metadata.yaml exists."""
        return all(f.closed for f in self.files) and self.metadata_yaml is not None

    @property
    def message_count(self) -> int:
        return sum(f.message_count for f in self.files)

    @property
    def start_ns(self) -> int | None:
        starts = [f.start_ns for f in self.files if f.start_ns is not None]
        return min(starts) if starts else None

    @property
    def end_ns(self) -> int | None:
        ends = [f.end_ns for f in self.files if f.end_ns is not None]
        return max(ends) if ends else None

    @property
    def duration_s(self) -> float:
        if self.start_ns is None or self.end_ns is None:
            return 0.0
        return (self.end_ns - self.start_ns) / 1e9


def bag_files(path: str | os.PathLike[str]) -> tuple[Path, list[Path], dict[str, Any] | None]:
    """(bag directory or file, its MCAP files, parsed metadata.yaml or None)."""
    p = Path(path)
    if not p.exists():
        raise BagError(f"{p}: no such bag directory or file")
    if p.is_file():
        if p.suffix != ".mcap":
            raise BagError(f"{p}: not an MCAP file (expected a rosbag2 directory or .mcap)")
        return p, [p], None
    meta = read_metadata_yaml(p)
    files: list[Path] = []
    if meta is not None:
        files = [p / str(name) for name in meta.get("relative_file_paths") or []]
        files = [f for f in files if f.is_file()]
    if not files:
        files = sorted(p.glob("*.mcap"))
    if not files:
        raise BagError(f"{p}: no .mcap file in this directory (not an MCAP bag)")
    return p, files, meta


def read_metadata_yaml(bag_dir: Path) -> dict[str, Any] | None:
    """``rosbag2_bagfile_information`` of ``bag_dir/metadata.yaml``, None when absent."""
    meta_path = bag_dir / "metadata.yaml"
    if not meta_path.is_file():
        return None
    try:
        loaded = yaml.safe_load(meta_path.read_text(encoding="utf-8"))
    except (OSError, yaml.YAMLError) as exc:
        raise BagError(f"{meta_path}: unreadable metadata ({exc})") from None
    info = loaded.get("rosbag2_bagfile_information") if isinstance(loaded, dict) else None
    if not isinstance(info, dict):
        raise BagError(f"{meta_path}: no 'rosbag2_bagfile_information' mapping")
    return info


def scan_bag(path: str | os.PathLike[str]) -> BagScan:
    """Describe a bag; never modifies it."""
    bag_path, files, meta = bag_files(path)
    topics: dict[str, TopicScan] = {}
    custom: dict[str, str] = {}
    scans = [_scan_file(f, topics, custom) for f in files]
    if meta and isinstance(meta.get("custom_data"), dict):
        custom.update({str(k): str(v) for k, v in meta["custom_data"].items()})
    return BagScan(bag_path, scans, topics, meta, custom)


def _scan_file(path: Path, topics: dict[str, TopicScan], custom: dict[str, str]) -> FileScan:
    size = path.stat().st_size
    with path.open("rb") as fh:
        try:
            reader = SeekingReader(fh)
            header = reader.get_header()
        except Exception as exc:  # noqa: BLE001 -- any failure here means "not MCAP"
            raise BagError(f"{path}: not a readable MCAP file ({exc})") from None
        summary = None
        with contextlib.suppress(Exception):  # an unclosed file has no footer
            summary = reader.get_summary()
        if summary is not None and summary.statistics is not None:
            stats = summary.statistics
            scan = FileScan(path, size, True, header.profile, header.library)
            for cid, channel in summary.channels.items():
                topic = _topic_of(topics, channel, summary.schemas.get(channel.schema_id))
                topic.count += stats.channel_message_counts.get(cid, 0)
            scan.message_count = stats.message_count
            if stats.message_count:
                scan.start_ns, scan.end_ns = stats.message_start_time, stats.message_end_time
            scan.compression = ",".join(sorted({c.compression or "none"
                                                for c in summary.chunk_indexes})) or "none"
            with contextlib.suppress(Exception):
                for record in reader.iter_metadata():
                    if record.name == CUSTOM_DATA_RECORD:
                        custom.update(record.metadata)
            return scan
    scan = FileScan(path, size, False)
    compressions: set[str] = set()
    for item in _stream_records(path, scan, compressions):
        kind, payload = item
        if kind == "message":
            schema, channel, message = payload
            topic = _topic_of(topics, channel, schema)
            topic.count += 1
            scan.message_count += 1
            t = message.log_time
            scan.start_ns = t if scan.start_ns is None else min(scan.start_ns, t)
            scan.end_ns = t if scan.end_ns is None else max(scan.end_ns, t)
        elif kind == "metadata" and payload.name == CUSTOM_DATA_RECORD:
            custom.update(payload.metadata)
    scan.compression = ",".join(sorted(compressions)) or "none"
    return scan


def _topic_of(topics: dict[str, TopicScan], channel: Any, schema: Any) -> TopicScan:
    topic = topics.get(channel.topic)
    if topic is None:
        qos_text = channel.metadata.get("offered_qos_profiles", "")
        try:
            qos = parse_offered_qos(qos_text)
        except (ValueError, yaml.YAMLError):
            qos = ()
        topic = TopicScan(
            channel.topic,
            schema.name if schema is not None else "",
            0,
            qos,
            channel.metadata.get("topic_type_hash", ""),
            channel.message_encoding,
        )
        topics[channel.topic] = topic
    return topic


def _stream_records(path: Path, scan: FileScan,
                    compressions: set[str]) -> Iterator[tuple[str, Any]]:
    """Stream an MCAP file record by record up to its last complete record.

    Yields ("header", Header), ("schema", Schema), ("channel", Channel), ("metadata",
    Metadata) and ("message", (schema, channel, Message)) in file order; a truncated or
    corrupt tail ends the stream and is described in ``scan.problem``.
    """

    schemas: dict[int, Any] = {}
    channels: dict[int, Any] = {}
    with path.open("rb") as fh:
        reader = StreamReader(fh, emit_chunks=True)
        records = reader.records
        size = os.fstat(fh.fileno()).st_size
        while True:
            before = fh.tell()  # the end of the last complete record
            head = fh.read(9)
            fh.seek(before)
            if before >= 8 and len(head) == 9:  # (the first 8 bytes are the magic)
                length = int.from_bytes(head[1:], "little")
                if before + 9 + length > size and head[0] != 0x02:  # 0x02: footer, then magic
                    scan.problem = (f"the last {size - before} bytes are an incomplete record "
                                    f"(opcode 0x{head[0]:02x} of {length} bytes), dropped")
                    return
            try:
                record = next(records)
                inner = (breakup_chunk(record, validate_crc=True)
                         if isinstance(record, Chunk) else [record])
            except StopIteration:
                return
            except EndOfFile as exc:
                if before != size:  # else: unclosed, but ends on a record boundary
                    scan.problem = _tail_problem(exc, size - before)
                return
            except Exception as exc:  # noqa: BLE001 -- a corrupt tail: stop at the last record
                scan.problem = _tail_problem(exc, size - before)
                return
            if isinstance(record, Chunk):
                compressions.add(record.compression or "none")
            for rec in inner:
                if isinstance(rec, Header):
                    scan.profile, scan.library = rec.profile, rec.library
                    yield "header", rec
                elif isinstance(rec, Schema):
                    schemas[rec.id] = rec
                    yield "schema", rec
                elif isinstance(rec, Channel):
                    channels[rec.id] = rec
                    yield "channel", rec
                elif isinstance(rec, Message):
                    channel = channels.get(rec.channel_id)
                    if channel is None:
                        continue  # a message before its channel: not decodable
                    yield "message", (schemas.get(channel.schema_id), channel, rec)
                elif isinstance(rec, Metadata):
                    yield "metadata", rec
                elif isinstance(rec, Footer):
                    return


def _tail_problem(exc: Exception, tail_bytes: int) -> str:
    kind = type(exc).__name__
    detail = " ".join(str(exc).split())[:120]
    return (f"the last {tail_bytes} bytes are an incomplete or corrupt record, dropped "
            f"({kind}{': ' + detail if detail else ''})")


@dataclass
class RecoverReport:
    """What :func:`recover_bag` did."""

    bag: Path
    recovered: bool  # False: nothing needed doing
    message_count: int
    files: list[Path]
    backups: list[Path]
    dropped_tail: list[str]
    note: str = ""


def recover_bag(path: str | os.PathLike[str], *, keep_original: bool = True) -> RecoverReport:
    """Rebuild the index, summary and metadata.yaml of an unclosed bag directory."""
    bag_dir = Path(path)
    if bag_dir.is_file():
        raise BagError(f"{bag_dir}: give the bag directory, not the .mcap file")
    bag_dir, files, _ = bag_files(bag_dir)
    scan = scan_bag(bag_dir)
    if scan.closed:
        return RecoverReport(bag_dir, False, scan.message_count, files, [], [],
                             "bag is complete (summary and metadata.yaml present)")
    topics: dict[str, tuple[TopicSpec, int]] = {}
    start: int | None = None
    end: int | None = None
    backups: list[Path] = []
    dropped: list[str] = []
    total = 0
    custom: dict[str, str] = dict(scan.custom_data)
    for fscan in scan.files:
        if fscan.closed:
            count, t0, t1 = _topics_from_closed(fscan.path, topics)
        else:
            count, t0, t1 = _rewrite(fscan, topics, custom, keep_original, backups)
            if fscan.problem:
                dropped.append(f"{fscan.path.name}: {fscan.problem}")
        total += count
        if t0 is not None:
            start = t0 if start is None else min(start, t0)
        if t1 is not None:
            end = t1 if end is None else max(end, t1)
    metadata = build_metadata(
        file_name=files[0].name,
        topics=topics.values(),
        start_ns=start or 0,
        end_ns=end or 0,
        custom_data=custom or None,
    )
    info = metadata["rosbag2_bagfile_information"]
    info["relative_file_paths"] = [f.name for f in files]
    if len(files) > 1:
        info["files"] = [_file_entry(f) for f in files]

    written = atomic_write_text(bag_dir / "metadata.yaml", dump_yaml(metadata))
    os.chmod(written, 0o644)
    note = "rebuilt summary and metadata.yaml" if any(not f.closed for f in scan.files) \
        else "rebuilt metadata.yaml"
    return RecoverReport(bag_dir, True, total, files, backups, dropped, note)


def _file_entry(path: Path) -> dict[str, Any]:
    with path.open("rb") as fh:
        summary = SeekingReader(fh).get_summary()
    stats = summary.statistics if summary is not None else None
    start = stats.message_start_time if stats else 0
    end = stats.message_end_time if stats else 0
    return {
        "path": path.name,
        "starting_time": {"nanoseconds_since_epoch": start},
        "duration": {"nanoseconds": max(0, end - start)},
        "message_count": stats.message_count if stats else 0,
    }


def _spec_of(channel: Any, schema: Any) -> TopicSpec:
    try:
        qos = parse_offered_qos(channel.metadata.get("offered_qos_profiles", ""))
    except (ValueError, yaml.YAMLError):
        qos = ()
    return TopicSpec(
        channel.topic,
        schema.name if schema is not None else "",
        qos,
        channel.metadata.get("topic_type_hash", ""),
        schema.data.decode("utf-8", "replace") if schema is not None else "",
    )


def _add_count(topics: dict[str, tuple[TopicSpec, int]], spec: TopicSpec, n: int) -> None:
    old = topics.get(spec.name)
    topics[spec.name] = (old[0] if old else spec, (old[1] if old else 0) + n)


def _topics_from_closed(path: Path, topics: dict[str, tuple[TopicSpec, int]]
                        ) -> tuple[int, int | None, int | None]:

    with path.open("rb") as fh:
        summary = SeekingReader(fh).get_summary()
    assert summary is not None and summary.statistics is not None
    stats = summary.statistics
    for cid, channel in summary.channels.items():
        spec = _spec_of(channel, summary.schemas.get(channel.schema_id))
        _add_count(topics, spec, stats.channel_message_counts.get(cid, 0))
    if not stats.message_count:
        return 0, None, None
    return stats.message_count, stats.message_start_time, stats.message_end_time


def _rewrite(fscan: FileScan, topics: dict[str, tuple[TopicSpec, int]],
             custom: dict[str, str], keep_original: bool,
             backups: list[Path]) -> tuple[int, int | None, int | None]:
    """Copy the readable records of an unclosed file into a complete MCAP file."""

    src = fscan.path
    tmp = src.with_name(src.name + ".recovering")
    tmp.unlink(missing_ok=True)
    compression = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4}.get(
        fscan.compression.split(",")[0], CompressionType.ZSTD)
    counts: dict[str, int] = {}
    specs: dict[str, TopicSpec] = {}
    start: int | None = None
    end: int | None = None
    n = 0
    schema_map: dict[int, int] = {}
    source_schemas: dict[int, Any] = {}
    channel_map: dict[int, int] = {}
    with tmp.open("xb") as out:
        writer = Writer(out, compression=compression)
        profile = fscan.profile or "ros2"
        started = False
        for kind, payload in _stream_records(src, FileScan(src, fscan.size, False), set()):
            if kind == "header":
                profile = payload.profile or profile
                continue
            if not started:
                writer.start(profile=profile, library=library_identifier() + " (recovered)")
                started = True
            if kind == "schema" and payload.id not in schema_map:
                source_schemas[payload.id] = payload
                schema_map[payload.id] = writer.register_schema(
                    payload.name, payload.encoding, payload.data)
            elif kind == "channel" and payload.id not in channel_map:
                channel_map[payload.id] = writer.register_channel(
                    payload.topic, payload.message_encoding,
                    schema_map.get(payload.schema_id, 0), dict(payload.metadata))
                # Channels without messages still belong in the metadata (rosbag2 lists them).
                specs.setdefault(payload.topic,
                                 _spec_of(payload, source_schemas.get(payload.schema_id)))
            elif kind == "metadata":
                if payload.name == "rosbag2":
                    continue  # rebuilt below from what is actually in the file
                writer.add_metadata(payload.name, dict(payload.metadata))
            elif kind == "message":
                _, channel, message = payload
                writer.add_message(channel_map[channel.id], message.log_time, message.data,
                                   message.publish_time, message.sequence)
                counts[channel.topic] = counts.get(channel.topic, 0) + 1
                n += 1
                start = message.log_time if start is None else min(start, message.log_time)
                end = message.log_time if end is None else max(end, message.log_time)
        if not started:
            writer.start(profile=profile, library=library_identifier() + " (recovered)")
        for spec in specs.values():
            _add_count(topics, spec, counts.get(spec.name, 0))
        file_meta = build_metadata(
            file_name=src.name, topics=[(s, counts.get(s.name, 0)) for s in specs.values()],
            start_ns=start or 0, end_ns=end or 0, custom_data=custom or None,
        )
        writer.add_metadata("rosbag2", {
            "serialized_metadata": dump_yaml(file_meta["rosbag2_bagfile_information"])})
        writer.finish()
        out.flush()
        os.fsync(out.fileno())
    with tmp.open("rb") as fh:  # read it back before replacing anything
        summary = SeekingReader(fh).get_summary()
        if summary is None or summary.statistics is None or summary.statistics.message_count != n:
            tmp.unlink(missing_ok=True)
            raise BagError(f"{src}: recovered copy did not read back; original left as is")
    if keep_original:
        backup = src.with_name(src.name + ".unrecovered")
        if backup.exists():
            raise BagError(f"{backup} exists; move it away before recovering again")
        os.replace(src, backup)
        backups.append(backup)
    os.replace(tmp, src)
    return n, start, end

