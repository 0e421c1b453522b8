"""Repair an unclosed rosbag2 MCAP bag: what ``fuzzy-avoid bag recover`` does.

:func:`recover_bag` rebuilds what a clean close would have written -- chunk and message
indexes, statistics, the summary and footer, the ``rosbag2`` metadata record and
``metadata.yaml`` -- from an unclosed bag, and rewrites an unreadable ``metadata.yaml``.  It
never destroys data: the recovered file is written beside the original, checked by reading
it back, and only then put in its place; the original is kept as ``*.mcap.unrecovered``
unless the caller asks otherwise.  A recovery that fails (a full disk) removes its partial
copy and leaves the bag as it was.
"""

from __future__ import annotations

import os
import shlex
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from mcap.reader import SeekingReader
from mcap.writer import CompressionType, Writer

from fuzzy_avoid.bag.inspect import FileScan, bag_files, scan_bag, topic_qos
from fuzzy_avoid.bag.mcap_stream import stream_records
from fuzzy_avoid.bag.metadata import TopicSpec, build_metadata, dump_yaml
from fuzzy_avoid.bag.writer import library_identifier, os_reason
from fuzzy_avoid.errors import BagError
from fuzzy_avoid.files.atomic import atomic_write_text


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
        # The directory, not the file: recovery rewrites the directory's metadata.yaml too
        # (and `bag info FILE.mcap` advises the directory for the same reason).
        raise BagError(f"{bag_dir}: give the bag directory, not the .mcap file "
                       f"(`fuzzy-avoid bag recover {shlex.quote(str(bag_dir.parent))}`)")
    files = bag_files(bag_dir).files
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

    try:
        written = atomic_write_text(bag_dir / "metadata.yaml", dump_yaml(metadata))
        os.chmod(written, 0o644)
    except OSError as exc:
        raise BagError(f"{bag_dir / 'metadata.yaml'}: cannot write it: {os_reason(exc)}") \
            from None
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
    return TopicSpec(
        channel.topic,
        schema.name if schema is not None else "",
        topic_qos(channel),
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
    try:
        n, start, end = _copy_records(fscan, tmp, topics, custom)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise BagError(f"{src}: recovery failed, bag left as it was: writing {tmp.name}: "
                       f"{os_reason(exc)}") from None
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    if keep_original:
        backup = src.with_name(src.name + ".unrecovered")
        if backup.exists():
            tmp.unlink(missing_ok=True)
            raise BagError(f"{backup} exists; move it away before recovering again")
        os.replace(src, backup)
        backups.append(backup)
    os.replace(tmp, src)
    return n, start, end


def _copy_records(fscan: FileScan, tmp: Path, topics: dict[str, tuple[TopicSpec, int]],
                  custom: dict[str, str]) -> tuple[int, int | None, int | None]:
    """Write the readable records of ``fscan``'s file into ``tmp``, a complete MCAP file,
    and check it reads back."""
    src = fscan.path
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
        for kind, payload in stream_records(src):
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
    return n, start, end



__all__ = ["RecoverReport", "recover_bag"]
