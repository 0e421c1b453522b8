"""rosbag2's ``metadata.yaml`` (version 9) and the offered-QoS records it holds.

One reader for every part of the package: :func:`read_metadata` returns ``None`` when a bag
directory has no ``metadata.yaml`` and raises :class:`~fuzzy_avoid.errors.BagError` naming
the file when one is there but unreadable; callers decide what an unreadable one means
(the reader falls back to the MCAP files and warns, ``bag recover`` rebuilds it).
"""

from __future__ import annotations

import copy
import functools
import time
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from fuzzy_avoid.bag.mcap_stream import SETTLED_S
from fuzzy_avoid.bag.text import shown_text
from fuzzy_avoid.errors import BagError, InputError
from fuzzy_avoid.files.yaml_safe import YamlError, load_yaml, read_yaml_file

#: Version of metadata.yaml written (rosbag2 Jazzy).
METADATA_VERSION = 9
#: ``ros_distro`` stored in the metadata.
ROS_DISTRO = "jazzy"
#: Name of the MCAP metadata record holding custom_data from the start of a recording.
CUSTOM_DATA_RECORD = "fuzzy_avoid"
#: Name of the MCAP metadata record in which ``bag recover`` says what it dropped.
RECOVERY_RECORD = "fuzzy_avoid.recovery"
#: Fields of ``rosbag2_bagfile_information`` without which rosbag2 cannot open a bag (the
#: later versions' additions are optional); a metadata.yaml cut short lacks some of them.
REQUIRED_METADATA = ("version", "storage_identifier", "relative_file_paths", "duration",
                     "starting_time", "message_count", "topics_with_message_count")
#: Longest ``offered_qos_profiles`` text parsed (a few profiles take a kilobyte or two).
MAX_QOS_TEXT = 64 * 1024
#: rmw's "infinite" duration, as rosbag2 writes it: 2**63 - 1 ns.
INFINITE_DURATION = {"sec": 9223372036, "nsec": 854775807}


@dataclass(frozen=True)
class TopicSpec:
    """A topic to record: name, type, the QoS its publishers offered, definition, hash.

    ``msgdef`` is the full ``ros2msg`` text; when None it is generated from rosbags' Jazzy
    type store, which also gives ``type_hash`` when that is empty.
    """

    name: str
    msgtype: str
    offered_qos: tuple[dict[str, Any], ...] = ()
    type_hash: str = ""
    msgdef: str | None = None


def qos_profile_dict(
    *,
    history: str = "keep_last",
    depth: int = 10,
    reliability: str = "reliable",
    durability: str = "volatile",
    deadline: Mapping[str, int] | None = None,
    lifespan: Mapping[str, int] | None = None,
    liveliness: str = "automatic",
    liveliness_lease_duration: Mapping[str, int] | None = None,
    avoid_ros_namespace_conventions: bool = False,
) -> dict[str, Any]:
    """One offered QoS profile in rosbag2's version-9 form (policy names, durations sec/nsec)."""
    return {
        "history": history,
        "depth": int(depth),
        "reliability": reliability,
        "durability": durability,
        "deadline": dict(deadline or INFINITE_DURATION),
        "lifespan": dict(lifespan or INFINITE_DURATION),
        "liveliness": liveliness,
        "liveliness_lease_duration": dict(liveliness_lease_duration or INFINITE_DURATION),
        "avoid_ros_namespace_conventions": bool(avoid_ros_namespace_conventions),
    }


def duration_dict(nanoseconds: int) -> dict[str, int]:
    """Nanoseconds -> rosbag2's ``{sec, nsec}`` (2**63 - 1 ns is rmw's infinity)."""
    ns = int(nanoseconds)
    return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}


class _PlainDumper(yaml.SafeDumper):
    """SafeDumper without anchors/aliases: every QoS profile is written out in full."""

    def ignore_aliases(self, data: Any) -> bool:
        return True


def dump_yaml(data: Any) -> str:
    """YAML in block style, keys in the given order, no aliases (as rosbag2 writes it)."""
    return yaml.dump(data, Dumper=_PlainDumper, default_flow_style=False, sort_keys=False,
                     allow_unicode=True)


def build_metadata(
    *,
    file_name: str,
    topics: Iterable[tuple[TopicSpec, int]],
    start_ns: int,
    end_ns: int,
    custom_data: Mapping[str, str] | None = None,
) -> dict[str, Any]:
    """rosbag2 version-9 ``metadata.yaml`` content for one MCAP file."""
    topic_list = list(topics)
    count = sum(n for _, n in topic_list)
    duration = max(0, end_ns - start_ns)
    return {
        "rosbag2_bagfile_information": {
            "version": METADATA_VERSION,
            "storage_identifier": "mcap",
            "duration": {"nanoseconds": duration},
            "starting_time": {"nanoseconds_since_epoch": start_ns},
            "message_count": count,
            "topics_with_message_count": [
                {
                    "topic_metadata": {
                        "name": spec.name,
                        "type": spec.msgtype,
                        "serialization_format": "cdr",
                        "offered_qos_profiles": [dict(q) for q in spec.offered_qos],
                        "type_description_hash": spec.type_hash,
                    },
                    "message_count": n,
                }
                for spec, n in topic_list
            ],
            "compression_format": "",
            "compression_mode": "",
            "relative_file_paths": [file_name],
            "files": [
                {
                    "path": file_name,
                    "starting_time": {"nanoseconds_since_epoch": start_ns},
                    "duration": {"nanoseconds": duration},
                    "message_count": count,
                }
            ],
            "custom_data": dict(custom_data) if custom_data else None,
            "ros_distro": ROS_DISTRO,
        }
    }


def parse_offered_qos(text: str) -> tuple[dict[str, Any], ...]:
    """The ``offered_qos_profiles`` channel metadata (YAML text) back to v9 dicts."""
    if not text.strip():
        return ()
    if len(text) > MAX_QOS_TEXT:
        raise InputError(f"offered_qos_profiles of {len(text)} characters, over the limit of "
                         f"{MAX_QOS_TEXT} (MAX_QOS_TEXT)")
    return copy.deepcopy(_qos_profiles(text))


@functools.lru_cache(maxsize=64)
def _qos_profiles(text: str) -> tuple[dict[str, Any], ...]:
    """Parsed once per text: a bag's channels mostly share one."""
    loaded = load_yaml(text)
    if not isinstance(loaded, list):
        raise InputError("offered_qos_profiles is not a YAML list")
    return tuple(dict(item) for item in loaded if isinstance(item, dict))


def read_metadata(bag_dir: Path) -> dict[str, Any] | None:
    """``rosbag2_bagfile_information`` of ``bag_dir/metadata.yaml``; None when there is none.

    An unreadable file, invalid YAML or a document without that mapping raise
    :class:`~fuzzy_avoid.errors.BagError` naming the file.
    """
    meta_path = bag_dir / "metadata.yaml"
    if not meta_path.is_file():
        return None
    try:
        st = meta_path.stat()
        key = (str(meta_path.resolve()), st.st_ino, st.st_size, st.st_mtime_ns)
        settled = time.time_ns() - st.st_mtime_ns >= SETTLED_S * 1e9  # see mcap_stream
        loaded = _parsed(key) if settled else read_yaml_file(meta_path)
    except (OSError, YamlError) as exc:
        detail = shown_text(" ".join(str(exc).split())[:200])
        raise BagError(f"{meta_path}: unreadable metadata ({detail})") from None
    info = loaded.get("rosbag2_bagfile_information") if isinstance(loaded, dict) else None
    if not isinstance(info, dict):
        raise BagError(f"{meta_path}: no 'rosbag2_bagfile_information' mapping")
    return copy.deepcopy(info)


@functools.lru_cache(maxsize=16)
def _parsed(key: tuple[str, int, int, int]) -> Any:
    """A metadata.yaml parsed once per version of the file (``bag info`` opens a bag twice
    or three times, and PyYAML is slow)."""
    return read_yaml_file(key[0])


def incomplete_metadata(meta_path: Path, meta: dict[str, Any]) -> str | None:
    """What a parsed ``metadata.yaml`` lacks for rosbag2 to open the bag; None if nothing."""
    lacking = [key for key in REQUIRED_METADATA if key not in meta]
    if lacking:
        return (f"{meta_path}: incomplete metadata (no {', '.join(lacking)} in "
                "rosbag2_bagfile_information)")
    if not isinstance(meta["relative_file_paths"], list):
        return f"{meta_path}: relative_file_paths is not a list of file names"
    return None


def listed_files(bag_dir: Path, info: Mapping[str, Any] | None,
                 suffixes: tuple[str, ...] = (".mcap",)) -> list[Path]:
    """The storage files of a bag directory: those metadata.yaml lists and that exist, else
    every file with one of ``suffixes``, sorted."""
    files: list[Path] = []
    listed = info.get("relative_file_paths") if info else None
    if isinstance(listed, list):
        files = [bag_dir / Path(str(name)).name for name in listed]
        files = [f for f in files if f.is_file()]
    if not files:
        files = sorted(p for p in bag_dir.iterdir()
                       if p.is_file() and p.suffix.lower() in suffixes)
    return files
