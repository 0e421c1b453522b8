"""Repair an unclosed or damaged rosbag2 MCAP bag: what ``fuzzy-avoid bag recover`` does.

:func:`recover_bag` rebuilds what a clean close would have written -- chunk and message
indexes, statistics, the summary and footer, the ``rosbag2`` metadata record and
``metadata.yaml`` -- from an unclosed bag, and rewrites an unreadable ``metadata.yaml``.  A
file with damaged chunks (closed or not) is rewritten with every good chunk's messages and
without the damaged ones.  What a recovery could not keep (a cut-off last record, damaged
chunks and the messages they held) is in :attr:`RecoverReport.dropped` and in a metadata
record of the rewritten file (:data:`~fuzzy_avoid.bag.metadata.RECOVERY_RECORD`), so
``bag info`` and the readers still say it later.  It never destroys data: the recovered
file is written beside the original, checked by reading it back, and only then put in its
place; the original is kept as ``*.mcap.unrecovered`` (and an unreadable or incomplete
``metadata.yaml`` as ``metadata.yaml.unrecovered``) unless the caller asks otherwise.  A
recovery that fails (a full disk) removes its partial copy and leaves the bag as it was.
Files it writes get the permissions the umask gives.
"""

from __future__ import annotations

import os
import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from mcap.writer import CompressionType, Writer

from fuzzy_avoid.bag.inspect import FileScan, bag_files, scan_bag, topic_qos
from fuzzy_avoid.bag.mcap_stream import StreamState, stream_records, survey
from fuzzy_avoid.bag.metadata import RECOVERY_RECORD, TopicSpec, build_metadata, dump_yaml
from fuzzy_avoid.bag.text import shell_quote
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
    dropped: list[str]  # what could not be kept, one line each (file name first)
    note: str = ""
    lost: int | None = 0  # messages lost with the dropped parts (None: not all counted)

    @property
    def dropped_tail(self) -> list[str]:
        """The same as :attr:`dropped` (its earlier name)."""
        return self.dropped


def recover_bag(path: str | os.PathLike[str], *, keep_original: bool = True) -> RecoverReport:
    """Rebuild the index, summary and metadata.yaml of an unclosed or damaged bag directory."""
    bag_dir = Path(path)
    if bag_dir.is_file():
        # The directory, not the file: recovery rewrites the directory's metadata.yaml too
        # (and `bag info FILE.mcap` advises the directory for the same reason).
        raise BagError(f"{bag_dir}: give the bag directory, not the .mcap file "
                       f"(`fuzzy-avoid bag recover {shell_quote(bag_dir.parent)}`)")
    files = bag_files(bag_dir).files
    scan = scan_bag(bag_dir)
    if scan.closed and not scan.damaged:
        return RecoverReport(bag_dir, False, scan.message_count, files, [], [],
                             "bag is complete (summary and metadata.yaml present)")
    meta_path = bag_dir / "metadata.yaml"
    meta_backup = meta_path.with_name("metadata.yaml.unrecovered")
    keep_meta = keep_original and meta_path.is_file() and bool(
        scan.metadata_problem or scan.missing_files)
    if keep_meta and meta_backup.exists():
        raise BagError(f"{meta_backup} exists; move it away before recovering again")
    topics: dict[str, tuple[TopicSpec, int]] = {}
    states: list[StreamState] = []
    backups: list[Path] = []
    dropped: list[str] = []
    lost: int | None = 0
    custom: dict[str, str] = dict(scan.custom_data)
    for fscan in scan.files:
        if fscan.closed and not fscan.losses:
            state = survey(fscan.path)
        else:
            state, source = _rewrite(fscan, custom, keep_original, backups)
            dropped += _dropped(source)
            if source.damage or source.orphans:
                lost = None if lost is None or source.lost is None else lost + source.lost
        _add_topics(topics, state)
        states.append(state)
    starts = [s.start_ns for s in states if s.start_ns is not None]
    ends = [s.end_ns for s in states if s.end_ns is not None]
    metadata = build_metadata(
        file_name=files[0].name,
        topics=topics.values(),
        start_ns=min(starts) if starts else 0,
        end_ns=max(ends) if ends else 0,
        custom_data=custom or None,
    )
    info = metadata["rosbag2_bagfile_information"]
    info["relative_file_paths"] = [f.name for f in files]
    if len(files) > 1:
        info["files"] = [_file_entry(s) for s in states]

    try:  # permissions: what the umask gives, as for every file written
        if keep_meta:  # an unreadable metadata.yaml is kept too: it may hold what we cannot
            shutil.copyfile(meta_path, meta_backup)
            backups.append(meta_backup)
        atomic_write_text(meta_path, dump_yaml(metadata))
    except OSError as exc:
        raise BagError(f"{meta_path}: cannot write it: {os_reason(exc)}") from None
    rewritten = any(not f.closed or f.losses for f in scan.files)
    note = ("rebuilt summary and metadata.yaml" if rewritten else "rebuilt metadata.yaml")
    total = sum(s.message_count for s in states)
    return RecoverReport(bag_dir, True, total, files, backups, dropped, note, lost)


def _file_entry(state: StreamState) -> dict[str, Any]:
    start = state.start_ns or 0
    end = state.end_ns or 0
    return {
        "path": state.path.name,
        "starting_time": {"nanoseconds_since_epoch": start},
        "duration": {"nanoseconds": max(0, end - start)},
        "message_count": state.message_count,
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


def _add_topics(topics: dict[str, tuple[TopicSpec, int]], state: StreamState) -> None:
    """Every channel of a (good, closed) file with its message count."""
    for cid, channel in state.channels.items():
        spec = _spec_of(channel, state.schemas.get(channel.schema_id))
        _add_count(topics, spec, state.counts.get(cid, 0))


def _dropped(source: StreamState) -> list[str]:
    """What a copy of ``source`` could not keep, one line each."""
    tail = [f"{source.path.name}: {source.problem}"] if source.problem else []
    return tail + source.losses()


def _rewrite(fscan: FileScan, custom: dict[str, str], keep_original: bool,
             backups: list[Path]) -> tuple[StreamState, StreamState]:
    """Copy the readable records of an unclosed or damaged file into a complete MCAP file;
    returns the surveys of the new file and of the source as it was read."""

    src = fscan.path
    tmp = src.with_name(src.name + ".recovering")
    tmp.unlink(missing_ok=True)
    try:
        source = _copy_records(fscan, tmp, custom)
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
    return survey(src), source


def _copy_records(fscan: FileScan, tmp: Path, custom: dict[str, str]) -> StreamState:
    """Write the readable records of ``fscan``'s file into ``tmp``, a complete MCAP file,
    and check it reads back.  Returns the source's state as it was read."""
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
    earlier = ""
    state = StreamState(src)
    with tmp.open("xb") as out:
        writer = Writer(out, compression=compression)
        profile = fscan.profile or "ros2"
        started = False
        for kind, payload in stream_records(src, state):
            if kind == "header":
                profile = payload.profile or profile
                continue
            if kind == "chunk":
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
                if payload.name == RECOVERY_RECORD:
                    earlier = payload.metadata.get("dropped", "")
                    continue  # merged into this recovery's record below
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
        dropped = _dropped(state)
        if dropped or earlier:
            lost = state.lost
            writer.add_metadata(RECOVERY_RECORD, {
                "dropped": "; ".join(([earlier] if earlier else []) + dropped),
                "lost_messages": "unknown" if lost is None else str(lost)})
        file_meta = build_metadata(
            file_name=src.name, topics=[(s, counts.get(s.name, 0)) for s in specs.values()],
            start_ns=start or 0, end_ns=end or 0, custom_data=custom or None,
        )
        writer.add_metadata("rosbag2", {
            "serialized_metadata": dump_yaml(file_meta["rosbag2_bagfile_information"])})
        writer.finish()
        out.flush()
        os.fsync(out.fileno())
    back = survey(tmp)  # read it back before replacing anything
    if not back.closed or back.losses() or back.message_count != n:
        tmp.unlink(missing_ok=True)
        raise BagError(f"{src}: recovered copy did not read back; original left as is")
    return state


__all__ = ["RecoverReport", "recover_bag"]
