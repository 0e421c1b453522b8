"""The hostile inputs of issue 21, built on demand (small files, nothing big committed).

Each builder writes one case of the issue's table into a directory and returns its path;
the tests call them at test time.  As a script it writes the whole corpus, one directory
per case, for trying the commands by hand::

    .venv/bin/python test/fuzz/corpus.py OUT_DIR

Bags are real: recorded with the package's own ``BagRecorder`` (zstd chunks, message
indexes, summary) from synthetic demonstration steps (24 sonar ``Range`` messages and one
``Twist`` per step), then damaged the way the issue describes -- one flipped bit, corrupt
zstd data, a chunk that inflates without limit.  Chunk offsets come from ``mcap``'s own
summary reader, not from the code under test.
"""

from __future__ import annotations

import contextlib
import shutil
import struct
import sys
from pathlib import Path
from typing import Any

if __name__ == "__main__":  # run as a script: make test/ importable
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from support.bags import STEP_NS, T0, range_cdr, recording, twist_cdr

from fuzzy_avoid.bag.metadata import TopicSpec, qos_profile_dict
from fuzzy_avoid.bag.writer import BagRecorder
from fuzzy_avoid.core.constants import SONAR_COUNT

RANGE = "sensor_msgs/msg/Range"
TWIST = "geometry_msgs/msg/Twist"
#: The issue's bag: 13 chunks, 8152 messages (326 steps of 25 messages, and 2 more).
STEPS = 326
STEPS_PER_CHUNK = 26


class _Clock:
    def __init__(self) -> None:
        self.ns = T0
        self.mono = 0.0


def demo_bag(path: Path, *, steps: int = STEPS, per_chunk: int = STEPS_PER_CHUNK,
             close: bool = True, seed: int = 5, topic_suffix: str = "") -> Path:
    """A demonstration bag of ``steps`` decision steps, a chunk every ``per_chunk`` steps
    (13 chunks by default); ``close=False`` leaves it as a SIGKILL would (no summary, no
    metadata.yaml).  ``topic_suffix`` is appended to one extra topic's name."""
    rec_data = recording(steps, seed=seed)
    clock = _Clock()
    rec = BagRecorder(path, clock_ns=lambda: clock.ns, monotonic=lambda: clock.mono,
                      reorder_window=0.0)
    rec.open()
    offered = (qos_profile_dict(),)
    sonars = [f"/sonar/s{k:02d}" for k in range(1, SONAR_COUNT + 1)]
    for name in sonars:
        rec.add_topic(TopicSpec(name, RANGE, offered))
    rec.add_topic(TopicSpec("/cmd_vel", TWIST, offered))
    extra = None
    if topic_suffix:
        extra = "/odd" + topic_suffix
        rec.add_topic(TopicSpec(extra, TWIST, offered))
    for step in range(steps):
        t = T0 + step * STEP_NS
        clock.ns = t
        for k, name in enumerate(sonars, start=1):
            rec.write(name, t + k, range_cdr(rec_data.ranges[step, k - 1], k, t))
        rec.write("/cmd_vel", t + 10_000_000, twist_cdr(rec_data.angular_z[step]))
        if extra is not None:
            rec.write(extra, t + 20_000_000, twist_cdr(0.0))
        clock.ns = t + 30_000_000
        if (step + 1) % per_chunk == 0:
            rec.flush()
    if close:
        rec.close()
    else:
        rec.abort()
    return path


def mcap_of(bag: Path) -> Path:
    """The one MCAP file of a bag directory."""
    (mcap,) = sorted(bag.glob("*.mcap"))
    return mcap


def chunk_spans(mcap: Path) -> list[tuple[int, int]]:
    """(offset, length) of every Chunk record, from ``mcap``'s own reader: the summary of a
    closed file, else a record-by-record pass."""
    from mcap.exceptions import EndOfFile
    from mcap.reader import SeekingReader
    from mcap.records import Chunk
    from mcap.stream_reader import StreamReader

    with mcap.open("rb") as fh:
        try:
            summary = SeekingReader(fh).get_summary()
        except Exception:  # noqa: BLE001 - an unclosed file has no summary
            summary = None
        if summary is not None:
            return [(c.chunk_start_offset, c.chunk_length) for c in summary.chunk_indexes]
        fh.seek(0)
        spans: list[tuple[int, int]] = []
        pos = 8
        with contextlib.suppress(EndOfFile):  # the unclosed file's end
            for record in StreamReader(fh, emit_chunks=True).records:
                end = fh.tell()
                if isinstance(record, Chunk):
                    spans.append((pos, end - pos))
                pos = end
        return spans


def chunk_topic_counts(mcap: Path) -> list[dict[str, int]]:
    """Messages per topic in each chunk, in file order (read with ``mcap``'s
    ``breakup_chunk``, which knows nothing of the code under test)."""
    from mcap.exceptions import EndOfFile
    from mcap.records import Channel, Chunk, Message
    from mcap.stream_reader import StreamReader, breakup_chunk

    topics: dict[int, str] = {}
    out: list[dict[str, int]] = []
    with mcap.open("rb") as fh, contextlib.suppress(EndOfFile):
        for record in StreamReader(fh, emit_chunks=True).records:
            if not isinstance(record, Chunk):
                continue
            counts: dict[str, int] = {}
            for rec in breakup_chunk(record):
                if isinstance(rec, Channel):
                    topics[rec.id] = rec.topic
                elif isinstance(rec, Message):
                    name = topics[rec.channel_id]
                    counts[name] = counts.get(name, 0) + 1
            out.append(counts)
    return out


def flip_bit(path: Path, offset: int, bit: int = 3) -> None:
    data = bytearray(path.read_bytes())
    data[offset] ^= 1 << bit
    path.write_bytes(bytes(data))


def _compressed_payload(mcap: Path, chunk: int) -> tuple[int, int]:
    """(offset, length) of the compressed records of chunk number ``chunk``."""
    offset, _ = chunk_spans(mcap)[chunk]
    with mcap.open("rb") as fh:
        fh.seek(offset + 9 + 28)
        (clen,) = struct.unpack("<I", fh.read(4))
        fh.seek(offset + 9 + 32 + clen)
        (rlen,) = struct.unpack("<Q", fh.read(8))
    return offset + 9 + 32 + clen + 8, rlen


def flipped_bit_bag(path: Path, chunk: int = 6, *, close: bool = True) -> Path:
    """The issue's first row: one flipped bit in the compressed data of one chunk."""
    demo_bag(path, close=close)
    mcap = mcap_of(path)
    start, length = _compressed_payload(mcap, chunk)
    flip_bit(mcap, start + length // 2)
    return path


def corrupt_zstd_bag(path: Path, chunk: int = 4) -> Path:
    """A closed bag whose chunk's zstd frame is not zstd any more (its magic overwritten)."""
    demo_bag(path)
    mcap = mcap_of(path)
    start, _ = _compressed_payload(mcap, chunk)
    data = bytearray(mcap.read_bytes())
    data[start:start + 4] = b"\x00\xff\x00\xff"
    mcap.write_bytes(bytes(data))
    return path


def zstd_rle_frame(blocks: int, byte: int = 0) -> bytes:
    """A zstd frame of ``blocks`` RLE blocks of 128 KiB each, with no content size: four
    bytes of input per 128 KiB of output, and nothing in its header says how much."""
    block = 128 * 1024
    out = bytearray(struct.pack("<I", 0xFD2FB528))
    out += bytes([0x00, (17 - 10) << 3])  # no content size, no checksum; window 128 KiB
    for i in range(blocks):
        last = 1 if i == blocks - 1 else 0
        out += (last | (1 << 1) | (block << 3)).to_bytes(3, "little") + bytes([byte])
    return bytes(out)


def zstd_bomb(path: Path, *, size: int = 99_000, declared: int | None = None) -> Path:
    """A bare ``.mcap`` of about ``size`` bytes: one good chunk of a demonstration, then
    chunks whose zstd data inflates to 128 KiB per 4 bytes (gigabytes in all).

    ``declared`` is the uncompressed size the bomb chunks claim (default: a plausible
    100 KiB); the frame itself says nothing of its size.
    """
    bag = path.with_suffix("")
    demo_bag(bag, steps=8, per_chunk=8, close=False)
    good = mcap_of(bag).read_bytes()
    shutil.rmtree(bag)
    out = bytearray(good)
    # RLE blocks per chunk: 2000 (8 KB of zstd, 250 MiB decompressed), fewer in a small file
    frame = zstd_rle_frame(max(16, min(2000, (size - len(good) - 200) // 4)))
    claim = 100 * 1024 if declared is None else declared
    while len(out) + len(frame) + 64 < size:
        body = struct.pack("<QQQI", T0, T0 + 1, claim, 0)
        body += struct.pack("<I", 4) + b"zstd" + struct.pack("<Q", len(frame)) + frame
        out += struct.pack("<BQ", 0x06, len(body)) + body
    path.write_bytes(bytes(out))
    return path


def nested_yaml(depth: int = 20_000) -> str:
    """``[`` nested ``depth`` deep (never closed: the parser recurses before it could know)."""
    return "[" * depth + "\n"


def nested_metadata_bag(path: Path) -> Path:
    demo_bag(path, steps=40, per_chunk=20)
    (path / "metadata.yaml").write_text("rosbag2_bagfile_information: " + nested_yaml())
    return path


def big_metadata_bag(path: Path, size: int = 1_800_000) -> Path:
    """A bag whose metadata.yaml is valid YAML of about ``size`` bytes (topics repeated)."""
    demo_bag(path, steps=40, per_chunk=20)
    meta = path / "metadata.yaml"
    text = meta.read_text()
    first = text.index("  - topic_metadata:")
    entry = text[first:text.index("  - topic_metadata:", first + 1)]
    copies = "".join(entry.replace("/sonar/s01", f"/pad/t{i}")
                     for i in range(size // len(entry)))
    meta.write_text(text[:first] + copies + text[first:])
    return path


def circle_world(n: int = 100_000) -> str:
    """A world of ``n`` small circles (valid but for its size)."""
    lines = ["name: many", "bounds: [0, 0, 400, 400]", "starts:",
             "  s: {x: 399.5, y: 399.5, theta_deg: 0}", "circles:"]
    side = int(n ** 0.5) + 1
    lines += [f"  - [{1 + (i % side) * 0.9:.2f}, {1 + (i // side) * 0.9:.2f}, 0.05]"
              for i in range(n)]
    return "\n".join(lines) + "\n"


def bounds_world(low: float, high: float) -> str:
    """A world whose bounds are ``[low, low, high, high]`` with a start at the middle."""
    mid = (low + high) / 2
    return (f"name: odd\nbounds: [{low!r}, {low!r}, {high!r}, {high!r}]\n"
            f"starts:\n  s: {{x: {mid!r}, y: {mid!r}, theta_deg: 0}}\n")


def escape_topic_bag(path: Path) -> Path:
    """A closed bag with a topic whose name holds terminal escape sequences."""
    return demo_bag(path, steps=40, per_chunk=20, topic_suffix="\x1b[2J\x1b[H\x1b]0;owned\x07")


def write_corpus(out: Path) -> dict[str, Any]:
    """Every case above under ``out`` (which must not exist)."""
    out.mkdir(parents=True)
    made: dict[str, Any] = {
        "flipped_bit_closed": flipped_bit_bag(out / "flipped_bit_closed"),
        "flipped_bit_unclosed": flipped_bit_bag(out / "flipped_bit_unclosed", chunk=1,
                                                close=False),
        "corrupt_zstd": corrupt_zstd_bag(out / "corrupt_zstd"),
        "zstd_bomb_99k": zstd_bomb(out / "zstd_bomb_99k.mcap"),
        "zstd_bomb_10k": zstd_bomb(out / "zstd_bomb_10k.mcap", size=10_000),
        "nested_metadata": nested_metadata_bag(out / "nested_metadata"),
        "big_metadata": big_metadata_bag(out / "big_metadata"),
        "escape_topic": escape_topic_bag(out / "escape_topic"),
    }
    for name, text in (("nested_world.yaml", "name: n\nbounds: " + nested_yaml()),
                       ("circles_world.yaml", circle_world()),
                       ("tiny_world.yaml", bounds_world(0.0, 1e-300)),
                       ("huge_world.yaml", bounds_world(-1e300, 1e300))):
        (out / name).write_text(text)
        made[name] = out / name
    return made


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit("usage: corpus.py OUT_DIR (a directory that does not exist yet)")
    for case, where in write_corpus(Path(sys.argv[1])).items():
        print(f"{case}: {where}")
