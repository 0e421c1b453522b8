"""Crash-safe rosbag2 recording (metadata.yaml version 9 + one MCAP file), ROS-free.

What a bag directory ``NAME/`` written here holds, following rosbag2's MCAP storage plugin
(``rosbag2_storage_mcap``) so that ``ros2 bag play``/``info``, ``rosbags`` and ``mcap``'s
readers all accept it:

* ``NAME/NAME_0.mcap`` -- profile ``ros2``; one ``ros2msg`` schema per message type holding the
  full definition text (the type's own fields, then each nested type after a line of 80
  ``=`` and ``MSG: pkg/Type``, as rosbag2 stores it); one channel per topic with
  ``message_encoding: cdr`` and channel metadata ``offered_qos_profiles`` (the publishers'
  QoS, YAML in the version-9 form) and ``topic_type_hash`` (RIHS01); messages are the CDR
  bytes exactly as received.  On close: a ``rosbag2`` metadata record holding the serialized
  bag metadata (as rosbag2 writes it), then the summary (schemas, channels, statistics,
  chunk/metadata indexes) and the footer.
* ``NAME/metadata.yaml`` -- written on close: version 9, storage ``mcap``, per-topic
  metadata with ``offered_qos_profiles`` as a YAML list, counts, start time and duration.

Crash safety.  Messages go into zstd- (or lz4-) compressed chunks.  :meth:`BagRecorder.tick`
(called by the node a few times per second, and by every write) ends the current chunk and
hands it to the kernel at least every ``flush_period`` seconds, so a SIGKILL loses at most
``flush_period + reorder_window`` seconds of data (0.5 + 0.1 s by default) -- the kernel
keeps what was written even though the process dies.  A killed bag has no summary and no
``metadata.yaml``; :func:`fuzzy_avoid.bag.recovery.recover_bag` (``fuzzy-avoid bag recover``)
rebuilds both, and a streaming reader can read it as it is.

Order.  Messages are written in order of their ``log_time`` (the middleware's reception
time): they wait up to ``reorder_window`` in a small heap, because an executor can run the
callbacks of messages that arrived together in any order, and readers that pair a scan with
the command that answered it rely on file order being arrival order.

Errors.  The directory must not exist (a bag is never overwritten); creating or writing it
raises :class:`RecorderError` with one line naming the path.  When a write fails (full disk,
file size limit, I/O error) the file is cut back to the end of the last chunk that was
written completely, so everything recorded before that point stays readable and
recoverable; the recorder then refuses further writes.
"""

from __future__ import annotations

import contextlib
import errno
import heapq
import io
import itertools
import os
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import Any, BinaryIO

from mcap.writer import CompressionType, Writer
from rosbags.typesys import Stores, get_typestore

from fuzzy_avoid import __version__
from fuzzy_avoid.bag.metadata import (
    CUSTOM_DATA_RECORD,
    TopicSpec,
    build_metadata,
    dump_yaml,
)
from fuzzy_avoid.errors import RecorderError

#: Default chunk size: a chunk ends when it holds this many bytes or at the next flush.
DEFAULT_CHUNK_SIZE = 1024 * 1024
#: Default time between two forced flushes (end the chunk, hand it to the kernel).
DEFAULT_FLUSH_PERIOD = 0.5
#: Default time a message may wait to be put in order of reception.
DEFAULT_REORDER_WINDOW = 0.1
#: Chunk compressions the recorder offers (MCAP's names).
COMPRESSIONS = ("zstd", "lz4", "none")


def message_definition(msgtype: str) -> tuple[str, str]:
    """(full ros2msg definition text, RIHS01 hash) of a standard type, from rosbags' store.

    Returns ``("", "")`` for a type the store does not know (a custom message on a real
    robot): rosbag2 can still play such a topic, only decoders without the type miss it.
    """

    store = _typestore(get_typestore, Stores.ROS2_JAZZY)
    if msgtype not in store.types:
        return "", ""
    text, _ = store.generate_msgdef(msgtype, ros_version=2)
    return text, store.hash_rihs01(msgtype)


_STORE_CACHE: dict[str, Any] = {}


def _typestore(get_typestore: Callable[[Any], Any], which: Any) -> Any:
    key = str(which)
    if key not in _STORE_CACHE:
        _STORE_CACHE[key] = get_typestore(which)
    return _STORE_CACHE[key]


@dataclass
class TopicStats:
    """What has been recorded on one topic."""

    spec: TopicSpec
    channel_id: int
    count: int = 0


@dataclass(order=True)
class _Pending:
    log_time: int
    order: int
    channel_id: int = field(compare=False)
    data: bytes = field(compare=False)
    publish_time: int = field(compare=False)
    sequence: int = field(compare=False)


def bag_file_name(bag_dir: Path) -> str:
    """The storage file of a bag directory, as rosbag2 names it: ``NAME_0.mcap``."""
    return f"{bag_dir.name}_0.mcap"


def library_identifier() -> str:
    """The MCAP header's ``library`` field."""
    try:
        mcap_version = version("mcap")
    except PackageNotFoundError:  # pragma: no cover - mcap is a hard dependency
        mcap_version = "?"

    return f"fuzzy_avoid teleop recorder {__version__}; mcap-python {mcap_version}"


class BagRecorder:
    """Write one rosbag2 MCAP bag directory; see the module docstring for the guarantees.

    Typical use::

        rec = BagRecorder("bags/run1")            # nothing touches the disk yet
        rec.open()                                 # creates bags/run1/, or RecorderError
        rec.add_topic(TopicSpec("cmd_vel", "geometry_msgs/msg/Twist", (qos,)))
        rec.write("cmd_vel", log_time_ns, cdr_bytes)
        rec.tick()                                 # a few times per second
        rec.close()                                # summary + metadata.yaml
    """

    def __init__(
        self,
        path: str | os.PathLike[str],
        *,
        compression: str = "zstd",
        chunk_size: int = DEFAULT_CHUNK_SIZE,
        flush_period: float = DEFAULT_FLUSH_PERIOD,
        reorder_window: float = DEFAULT_REORDER_WINDOW,
        custom_data: Mapping[str, str] | None = None,
        clock_ns: Callable[[], int] = time.time_ns,
        monotonic: Callable[[], float] = time.monotonic,
        opener: Callable[[Path], BinaryIO] | None = None,
    ) -> None:
        if compression not in COMPRESSIONS:
            raise RecorderError(
                f"unknown compression {compression!r} (one of {', '.join(COMPRESSIONS)})"
            )
        if chunk_size <= 0 or flush_period <= 0 or reorder_window < 0:
            raise RecorderError("chunk_size and flush_period must be > 0, reorder_window >= 0")
        self.path = Path(path)
        self.file_path = self.path / bag_file_name(self.path)
        self.compression = compression
        self.chunk_size = int(chunk_size)
        self.flush_period = float(flush_period)
        self.reorder_window_ns = int(reorder_window * 1e9)
        self.custom_data = dict(custom_data or {})
        self._clock_ns = clock_ns
        self._monotonic = monotonic
        self._opener = opener or (lambda p: open(p, "xb"))  # noqa: SIM115 -- closed in close()
        self._stream: BinaryIO | None = None
        self._writer: Any = None
        self._schemas: dict[str, int] = {}
        self.topics: dict[str, TopicStats] = {}
        self._pending: list[_Pending] = []
        self._order = itertools.count()
        self._last_flush = 0.0
        self._good_offset = 0
        self.message_count = 0
        self.written_count = 0  # messages that reached the kernel
        self.start_ns: int | None = None
        self.end_ns: int | None = None
        self.error: RecorderError | None = None
        self.closed = False

    # -- life cycle ----------------------------------------------------------------------
    @property
    def is_open(self) -> bool:
        return self._writer is not None and not self.closed and self.error is None

    def open(self) -> None:
        """Create the bag directory and the MCAP file; RecorderError if that is impossible."""

        if self.path.exists() or self.path.is_symlink():
            raise RecorderError(f"bag {self.path} already exists; not overwriting it")
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
        except FileExistsError:  # a file where a directory should be
            raise RecorderError(f"cannot create bag {self.path}: "
                                f"{self.path.parent} is not a directory") from None
        except OSError as exc:
            raise RecorderError(f"cannot create bag {self.path}: {os_reason(exc)}") from None
        try:
            self.path.mkdir()
        except FileExistsError:
            raise RecorderError(f"bag {self.path} already exists; not overwriting it") from None
        except OSError as exc:
            raise RecorderError(f"cannot create bag {self.path}: {os_reason(exc)}") from None
        try:
            self._stream = self._opener(self.file_path)
        except OSError as exc:
            with contextlib.suppress(OSError):
                self.path.rmdir()
            raise RecorderError(f"cannot create {self.file_path}: {os_reason(exc)}") from None
        compression = {
            "zstd": CompressionType.ZSTD,
            "lz4": CompressionType.LZ4,
            "none": CompressionType.NONE,
        }[self.compression]
        self._writer = Writer(
            self._stream,
            chunk_size=self.chunk_size,
            compression=compression,
            enable_crcs=True,
        )
        self._guard(lambda: self._writer.start(profile="ros2", library=library_identifier()))
        if self.custom_data:
            # Kept from the start, so that a recovered bag still says how it was made.
            self._guard(lambda: self._writer.add_metadata(CUSTOM_DATA_RECORD, self.custom_data))
        self._sync()
        self._last_flush = self._monotonic()

    def add_topic(self, spec: TopicSpec) -> TopicStats:
        """Register a topic (a schema per type, a channel per topic); returns its stats."""
        self._require_open()
        if spec.name in self.topics:
            return self.topics[spec.name]
        msgdef, type_hash = spec.msgdef, spec.type_hash
        if msgdef is None or not type_hash:
            generated, generated_hash = message_definition(spec.msgtype)
            msgdef = generated if msgdef is None else msgdef
            type_hash = type_hash or generated_hash
        spec = TopicSpec(spec.name, spec.msgtype, tuple(spec.offered_qos), type_hash, msgdef)
        if spec.msgtype not in self._schemas:
            self._schemas[spec.msgtype] = self._guard(
                lambda: self._writer.register_schema(
                    name=spec.msgtype, encoding="ros2msg", data=(msgdef or "").encode("utf-8")
                )
            )
        channel_metadata = {
            "offered_qos_profiles": dump_yaml(list(spec.offered_qos)) if spec.offered_qos
            else "",
            "topic_type_hash": type_hash,
        }
        channel_id = self._guard(
            lambda: self._writer.register_channel(
                topic=spec.name,
                message_encoding="cdr",
                schema_id=self._schemas[spec.msgtype],
                metadata=channel_metadata,
            )
        )
        stats = TopicStats(spec, channel_id)
        self.topics[spec.name] = stats
        return stats

    def write(self, topic: str, log_time_ns: int, data: bytes | bytearray | memoryview,
              publish_time_ns: int | None = None, sequence: int = 0) -> None:
        """Queue one serialized message (CDR bytes as received) of a registered topic."""
        self._require_open()
        stats = self.topics.get(topic)
        if stats is None:
            raise RecorderError(f"topic {topic!r} was not added to bag {self.path}")
        log_time = int(log_time_ns)
        heapq.heappush(self._pending, _Pending(
            log_time, next(self._order), stats.channel_id, bytes(data),
            int(publish_time_ns if publish_time_ns is not None else log_time),
            int(sequence) & 0xFFFFFFFF,
        ))
        stats.count += 1
        self.message_count += 1
        self.start_ns = log_time if self.start_ns is None else min(self.start_ns, log_time)
        self.end_ns = log_time if self.end_ns is None else max(self.end_ns, log_time)
        self.tick()

    def tick(self) -> None:
        """Move messages older than the reorder window into the chunk; flush when due."""
        if not self.is_open:
            return
        self._drain(self._clock_ns() - self.reorder_window_ns)
        if self._monotonic() - self._last_flush >= self.flush_period:
            self.flush()

    def flush(self) -> None:
        """End the current chunk and hand everything written so far to the kernel."""
        self._require_open()
        self._guard(self._writer.flush)
        self._sync()
        self._last_flush = self._monotonic()

    def close(self) -> None:
        """Write the remaining messages, the summary and metadata.yaml; idempotent.

        After a write error nothing more is written (the bag stays as it was cut back to);
        the caller reports :attr:`error`.
        """
        if self.closed or self._writer is None:
            self.closed = True
            return
        if self.error is not None:
            self._close_stream()
            self.closed = True
            return
        try:
            self._drain(None)
            metadata = self.metadata()
            serialized = dump_yaml(metadata["rosbag2_bagfile_information"])
            self._guard(lambda: self._writer.add_metadata(
                "rosbag2", {"serialized_metadata": serialized}))
            self._guard(self._writer.finish)
            self._sync(fsync=True)
            self._close_stream()
            from fuzzy_avoid.files.atomic import atomic_write_text

            try:  # permissions: what the umask gives, as for the MCAP file
                atomic_write_text(self.path / "metadata.yaml", dump_yaml(metadata))
            except OSError as exc:
                raise self._fail(f"writing {self.path / 'metadata.yaml'} failed: "
                                 f"{os_reason(exc)}") from None
        finally:
            self._close_stream()
            self.closed = True

    def abort(self) -> None:
        """Stop without a summary (as a crash would): what was flushed stays recoverable."""
        with contextlib.suppress(RecorderError):
            if self.is_open:
                self.flush()
        self._close_stream()
        self.closed = True

    # -- metadata ------------------------------------------------------------------------
    def metadata(self) -> dict[str, Any]:
        """The ``metadata.yaml`` content for what has been recorded so far."""
        return build_metadata(
            file_name=self.file_path.name,
            topics=[(s.spec, s.count) for s in self.topics.values()],
            start_ns=self.start_ns or 0,
            end_ns=self.end_ns or 0,
            custom_data=self.custom_data,
        )

    # -- internals -----------------------------------------------------------------------
    def _require_open(self) -> None:
        if self.error is not None:
            raise self.error
        if self._writer is None or self.closed:
            raise RecorderError(f"bag {self.path} is not open")

    def _drain(self, until_ns: int | None) -> None:
        while self._pending and (until_ns is None or self._pending[0].log_time <= until_ns):
            msg = heapq.heappop(self._pending)
            self._guard(lambda m=msg: self._writer.add_message(  # type: ignore[misc]
                channel_id=m.channel_id, log_time=m.log_time, data=m.data,
                publish_time=m.publish_time, sequence=m.sequence,
            ))

    def _sync(self, fsync: bool = False) -> None:
        stream = self._stream
        assert stream is not None

        def do() -> None:
            stream.flush()
            if fsync:
                with contextlib.suppress(io.UnsupportedOperation, AttributeError):
                    os.fsync(stream.fileno())

        self._guard(do)
        self._good_offset = stream.tell()
        self.written_count = self.message_count - len(self._pending)

    def _guard(self, action: Callable[[], Any]) -> Any:
        """Run a write; on OSError cut the file back to the last good offset and fail."""
        try:
            return action()
        except OSError as exc:
            raise self._fail(f"writing {self.file_path} failed: {os_reason(exc)}") from None

    def _fail(self, message: str) -> RecorderError:
        kept = self.written_count
        self.error = RecorderError(
            f"{message}; recording stopped, the {kept} messages written before are kept "
            f"(run `fuzzy-avoid bag recover {self.path}` to index them)"
        )
        self._truncate_to_good()
        return self.error

    def _truncate_to_good(self) -> None:
        stream = self._stream
        if stream is None:
            return
        # Drop what the buffered writer still holds, then cut the file back.
        with contextlib.suppress(Exception):
            raw = getattr(stream, "raw", None)
            fd = (raw or stream).fileno()
            os.ftruncate(fd, self._good_offset)
        self._close_stream(discard=True)

    def _close_stream(self, discard: bool = False) -> None:
        stream, self._stream = self._stream, None
        if stream is None:
            return
        if discard:
            raw = getattr(stream, "raw", None)
            if raw is not None:
                # Closing the BufferedWriter would try to write its buffer again.
                with contextlib.suppress(Exception):
                    raw.close()
                return
        with contextlib.suppress(Exception):
            stream.close()


def os_reason(exc: OSError) -> str:
    """An OSError's reason in words (a full disk, a file size limit, ...)."""
    if exc.errno in (errno.ENOSPC, errno.EDQUOT):
        return "no space left on the device"
    if exc.errno == errno.EFBIG:
        return "file too large (file size limit reached)"
    return exc.strerror or str(exc)


def default_custom_data(extra: Mapping[str, str] | None = None,
                        argv: Sequence[str] | None = None) -> dict[str, str]:
    """custom_data that says how a bag was made (the recorder and its command line)."""

    data = {"recorded_by": f"fuzzy_avoid {__version__} teleop"}
    if argv:
        data["command"] = " ".join(argv)
    data.update(extra or {})
    return data
