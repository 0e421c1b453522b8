"""Describe rosbag2 MCAP bags without changing them: what ``fuzzy-avoid bag info`` shows.

:func:`scan_bag` describes a bag directory (or one ``.mcap`` file): topics, types, counts,
time span, whether it was closed, and what is damaged.  Every MCAP file is surveyed with
:func:`fuzzy_avoid.bag.mcap_stream.survey`: the counts are those of the messages that are
readable -- exactly what ``bag recover`` (:mod:`fuzzy_avoid.bag.recovery`) keeps -- and a
damaged chunk is named with the messages it held (:attr:`FileScan.losses`).  A bag
directory is closed when every file has its summary and its ``metadata.yaml`` is readable,
holds the fields rosbag2 needs to open the bag (:data:`REQUIRED_METADATA`) and lists only
files that exist; a single ``.mcap`` file is closed when it has its summary.  A closed bag
may still be damaged (:attr:`BagScan.damaged`).  What is wrong with a ``metadata.yaml`` is
kept in :attr:`BagScan.metadata_problem`, so ``bag info`` can say it.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from fuzzy_avoid.bag.mcap_stream import MCAP_MAGIC, survey
from fuzzy_avoid.bag.metadata import (
    CUSTOM_DATA_RECORD,
    RECOVERY_RECORD,
    incomplete_metadata,
    listed_files,
    parse_offered_qos,
    read_metadata,
)
from fuzzy_avoid.errors import BagError, InputError
from fuzzy_avoid.files.atomic import not_regular

SQLITE_NOTE = ("a sqlite3 bag: `bag info` and `bag recover` handle MCAP storage only "
               "(train-sl and the trainer read sqlite3 bags as they are)")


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
    losses: list[str] = field(default_factory=list)  # damaged chunks skipped inside it
    lost: int | None = 0  # messages lost in them (None: some count unknown)
    summary_problem: str | None = None  # it has a footer, but its summary is not usable
    dropped_by_recovery: str = ""  # what an earlier `bag recover` said it dropped


@dataclass
class BagScan:
    """What :func:`scan_bag` found."""

    path: Path  # the bag directory (or the file, when given one)
    files: list[FileScan]
    topics: dict[str, TopicScan]
    metadata_yaml: dict[str, Any] | None  # parsed rosbag2_bagfile_information, if present
    custom_data: dict[str, str] = field(default_factory=dict)
    single_file: bool = False  # given one .mcap file, not a bag directory
    metadata_problem: str | None = None  # metadata.yaml present but unreadable or incomplete
    missing_files: list[str] = field(default_factory=list)  # listed, but not there

    @property
    def closed(self) -> bool:
        """Closed cleanly (see the module docstring)."""
        files_closed = all(f.closed for f in self.files)
        if self.single_file:
            return files_closed
        return (files_closed and self.metadata_yaml is not None
                and self.metadata_problem is None and not self.missing_files)

    @property
    def damaged(self) -> bool:
        """Some file has chunks (or records) that could not be read."""
        return any(f.losses for f in self.files)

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


@dataclass(frozen=True)
class BagFiles:
    """Where a bag's data is: its directory (or file), MCAP files, metadata.yaml."""

    path: Path
    files: list[Path]
    metadata: dict[str, Any] | None
    metadata_problem: str | None = None
    missing: tuple[str, ...] = ()


def bag_files(path: str | os.PathLike[str]) -> BagFiles:
    """The MCAP files of a bag directory or a single ``.mcap`` file; BagError if none."""
    p = Path(path)
    if not p.exists():
        raise BagError(f"{p}: no such bag directory or file")
    problem = None if p.is_dir() else not_regular(p)
    if problem:
        raise BagError(f"{p}: {problem}")
    if p.is_file():
        if p.suffix.lower() == ".db3":
            raise BagError(f"{p}: {SQLITE_NOTE}")
        if p.suffix.lower() != ".mcap":
            raise BagError(f"{p}: not an MCAP file (expected a rosbag2 directory or .mcap)")
        return BagFiles(p, [p], None)
    problem = None
    try:
        meta = read_metadata(p)
    except BagError as exc:
        meta, problem = None, str(exc)
    if meta is not None:
        problem = incomplete_metadata(p / "metadata.yaml", meta)
    files = listed_files(p, meta)
    listed = meta.get("relative_file_paths") if meta else None
    missing = tuple(str(n) for n in listed if not (p / Path(str(n)).name).is_file()) \
        if isinstance(listed, list) else ()
    if not files:
        if any(q.suffix.lower() == ".db3" for q in p.iterdir()) or \
                (meta or {}).get("storage_identifier") == "sqlite3":
            raise BagError(f"{p}: {SQLITE_NOTE}")
        raise BagError(f"{p}: no .mcap file in this directory (not an MCAP bag)")
    return BagFiles(p, files, meta, problem, missing)


def scan_bag(path: str | os.PathLike[str]) -> BagScan:
    """Describe a bag; never modifies it."""
    found = bag_files(path)
    topics: dict[str, TopicScan] = {}
    custom: dict[str, str] = {}
    scans = [_scan_file(f, topics, custom) for f in found.files]
    meta = found.metadata
    if meta and isinstance(meta.get("custom_data"), dict):
        custom.update({str(k): str(v) for k, v in meta["custom_data"].items()})
    return BagScan(found.path, scans, topics, meta, custom, single_file=found.path.is_file(),
                   metadata_problem=found.metadata_problem, missing_files=list(found.missing))


def _scan_file(path: Path, topics: dict[str, TopicScan], custom: dict[str, str]) -> FileScan:
    size = path.stat().st_size
    with path.open("rb") as fh:
        head = fh.read(len(MCAP_MAGIC))
    if size < len(MCAP_MAGIC):
        raise BagError(f"{path}: not an MCAP file ({size} bytes: "
                       f"{'empty' if size == 0 else 'shorter than the MCAP magic'})")
    if head != MCAP_MAGIC:
        if head.startswith(b"SQLite f"):
            raise BagError(f"{path}: {SQLITE_NOTE}")
        raise BagError(f"{path}: not an MCAP file (bad magic bytes)")
    state = survey(path)
    scan = FileScan(path, size, state.closed, state.profile, state.library,
                    message_count=state.message_count, start_ns=state.start_ns,
                    end_ns=state.end_ns, problem=state.problem, losses=state.losses(),
                    lost=state.lost, summary_problem=state.summary_problem)
    for cid, channel in state.channels.items():
        topic = _topic_of(topics, channel, state.schemas.get(channel.schema_id))
        topic.count += state.counts.get(cid, 0)
    for record in state.metadata:
        if record.name == CUSTOM_DATA_RECORD:
            custom.update(record.metadata)
        elif record.name == RECOVERY_RECORD:
            scan.dropped_by_recovery = record.metadata.get("dropped", "")
    scan.compression = ",".join(sorted(state.compressions)) or "none"
    return scan


def topic_qos(channel: Any) -> tuple[dict[str, Any], ...]:
    """A channel's offered QoS profiles (v9 dicts); () when absent or unreadable."""
    try:
        return parse_offered_qos(channel.metadata.get("offered_qos_profiles", ""))
    except InputError:
        return ()


def _topic_of(topics: dict[str, TopicScan], channel: Any, schema: Any) -> TopicScan:
    topic = topics.get(channel.topic)
    if topic is None:
        topic = TopicScan(
            channel.topic,
            schema.name if schema is not None else "",
            0,
            topic_qos(channel),
            channel.metadata.get("topic_type_hash", ""),
            channel.message_encoding,
        )
        topics[channel.topic] = topic
    return topic


__all__ = ["BagFiles", "BagScan", "FileScan", "TopicScan", "bag_files",
           "scan_bag", "topic_qos"]
