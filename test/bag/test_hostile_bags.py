"""Issue 21's bag rows: every good chunk kept, every loss named, bounded work, input untouched.

The bags are the issue's (13 chunks, about 8150 messages; see ``fuzz/corpus.py``), damaged
after recording; what each chunk held is counted with ``mcap``'s own reader on the intact
bag, so the expected numbers do not come from the code under test.
"""

from __future__ import annotations

import hashlib
import os
import resource
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest
from fuzz.corpus import (
    big_metadata_bag,
    chunk_spans,
    chunk_topic_counts,
    corrupt_zstd_bag,
    demo_bag,
    escape_topic_bag,
    flip_bit,
    mcap_of,
    nested_metadata_bag,
    zstd_bomb,
    zstd_rle_frame,
)

from conftest import REPO, exe
from fuzzy_avoid.bag.inspect import scan_bag
from fuzzy_avoid.bag.mcap_chunks import (
    MAX_CHUNK_BYTES,
    ChunkHead,
    DamagedChunkError,
    inflate,
)
from fuzzy_avoid.bag.pairs import read_pairs
from fuzzy_avoid.bag.reader import bag_info
from fuzzy_avoid.bag.recovery import recover_bag
from fuzzy_avoid.cli.app import main

CMD = "/cmd_vel"


def _digest(path: Path) -> dict[str, str]:
    """Every file under ``path`` (or ``path`` itself) and the SHA-256 of its bytes."""
    files = [path] if path.is_file() else sorted(p for p in path.rglob("*") if p.is_file())
    return {str(p): hashlib.sha256(p.read_bytes()).hexdigest() for p in files}


def _damaged_copy(tmp_path: Path, chunk: int, *, close: bool = True
                  ) -> tuple[Path, list[dict[str, int]], int]:
    """A demonstration bag with one flipped bit in the compressed data of ``chunk``; the
    per-chunk topic counts of the intact bag; the damaged chunk's file offset."""
    bag = demo_bag(tmp_path / ("closed" if close else "unclosed"), close=close)
    mcap = mcap_of(bag)
    counts = chunk_topic_counts(mcap)
    offset, length = chunk_spans(mcap)[chunk]
    flip_bit(mcap, offset + length // 2)
    return bag, counts, offset


def test_a_flipped_bit_costs_its_chunk_only_and_train_sl_says_what_was_lost(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bag, counts, offset = _damaged_copy(tmp_path, 6)
    assert len(counts) == 13
    lost = sum(counts[6].values())
    total = sum(sum(c.values()) for c in counts)
    before = _digest(bag)

    pairs = read_pairs(bag)
    commands = sum(c.get(CMD, 0) for c in counts)
    assert len(pairs) == commands - counts[6][CMD]  # every command of the 12 good chunks
    text = "\n".join(pairs.warnings)
    assert f"{mcap_of(bag).name}: chunk at byte {offset}" in text
    assert "checksum mismatch" in text and f"{lost} messages lost" in text
    info = bag_info(bag)
    assert not info.complete and info.message_count == total - lost

    out = tmp_path / "sl.json"
    assert main(["train-sl", str(bag), "-o", str(out), "--png", "none", "--quiet"]) == 0
    err = capsys.readouterr().err
    assert out.is_file() and f"{lost} messages lost" in err and "damaged" in err
    assert _digest(bag) == before  # reading changed nothing


def test_recover_of_a_closed_damaged_bag_says_what_it_could_not_keep(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bag, counts, offset = _damaged_copy(tmp_path, 6)
    lost = sum(counts[6].values())
    damaged = mcap_of(bag).read_bytes()
    assert main(["bag", "recover", str(bag)]) == 0
    out = capsys.readouterr().out
    assert f"NOT everything was kept: {lost} messages lost" in out
    assert f"chunk at byte {offset}" in out
    assert (bag / (mcap_of(bag).name + ".unrecovered")).read_bytes() == damaged  # kept as is
    scan = scan_bag(bag)
    assert scan.closed and not scan.damaged
    assert scan.message_count == sum(sum(c.values()) for c in counts) - lost
    assert main(["bag", "info", str(bag)]) == 0
    info = capsys.readouterr().out
    assert "closed cleanly" not in info and "dropped data" in info and f"{lost} messages" in info
    # rosbags, the other reader users have, reads the recovered bag whole
    from rosbags.rosbag2 import Reader

    with Reader(bag) as reader:
        assert reader.message_count == scan.message_count


def test_an_unclosed_bag_with_a_bad_chunk_is_salvaged_around_it(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bag, counts, offset = _damaged_copy(tmp_path, 1, close=False)  # chunk 2 of 13
    lost = sum(counts[1].values())
    report = recover_bag(bag)
    assert report.recovered and report.lost == lost
    assert report.message_count == sum(sum(c.values()) for c in counts) - lost
    assert any(f"chunk at byte {offset}" in d and f"{lost} messages lost" in d
               for d in report.dropped)
    pairs = read_pairs(bag)
    assert len(pairs) == sum(c.get(CMD, 0) for c in counts) - counts[1][CMD]
    assert any("bag recover" in w and "dropped" in w for w in pairs.warnings)
    assert main(["bag", "info", str(bag)]) == 0
    out = capsys.readouterr().out
    assert "closed cleanly" not in out and f"{lost} messages lost" in out


def test_corrupt_zstd_data_is_a_damaged_chunk_not_a_traceback(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bag = corrupt_zstd_bag(tmp_path / "z", chunk=4)
    assert main(["bag", "info", str(bag)]) == 0
    assert "corrupt zstd data" in capsys.readouterr().out
    out = tmp_path / "sl.json"
    assert main(["train-sl", str(bag), "-o", str(out), "--png", "none", "--quiet"]) == 0
    assert "corrupt zstd data" in capsys.readouterr().err
    assert main(["bag", "recover", str(bag)]) == 0
    capsys.readouterr()
    assert main(["train-sl", str(bag), "-o", str(out), "--png", "none", "--quiet"]) == 0
    err = capsys.readouterr().err
    assert "corrupt zstd data" in err and "was rebuilt by `fuzzy-avoid bag recover`" in err


@pytest.mark.parametrize("length", [0, 1, 6000, 10**12], ids=["0", "1", "short", "huge"])
def test_a_wrong_chunk_record_length_costs_no_message(tmp_path: Path, length: int) -> None:
    """The chunk's own records length (and its CRC) say what it holds: a bad record length
    is noted, the chunk is read, and reading goes on after it."""
    bag = demo_bag(tmp_path / "b")
    mcap = mcap_of(bag)
    total = sum(sum(c.values()) for c in chunk_topic_counts(mcap))
    offset, _ = chunk_spans(mcap)[5]
    data = bytearray(mcap.read_bytes())
    data[offset + 1:offset + 9] = length.to_bytes(8, "little")
    mcap.write_bytes(bytes(data))
    scan = scan_bag(bag)
    assert scan.message_count == total and scan.files[0].lost == 0
    assert scan.damaged and "read by its records' length; 0 messages lost" in \
        scan.files[0].losses[0]
    report = recover_bag(bag)
    assert report.message_count == total and report.lost == 0
    assert not scan_bag(bag).damaged


def test_a_bag_damaged_right_after_it_was_read_is_read_afresh(tmp_path: Path) -> None:
    """Surveys are kept per version of a file; a same-size write within the file system's
    time resolution must not hide behind one."""
    bag = demo_bag(tmp_path / "b")
    assert not scan_bag(bag).damaged
    offset, length = chunk_spans(mcap_of(bag))[2]
    flip_bit(mcap_of(bag), offset + length // 2)  # same size, at once
    assert scan_bag(bag).damaged and not bag_info(bag).complete


@pytest.mark.parametrize(("make", "limit"), [
    (nested_metadata_bag, "nested more than 32 levels deep (at line 1, column 61): refused (the "
                          "limit is MAX_DEPTH = 32)"),
    (big_metadata_bag, "over the limit of 262144 bytes for YAML (MAX_YAML_BYTES): refused"),
], ids=["nested-20000-deep", "1.8MB"])
def test_a_hostile_metadata_yaml_is_one_line_and_the_mcap_is_still_read(
        tmp_path: Path, capsys: pytest.CaptureFixture[str], make: Any, limit: str) -> None:
    bag = make(tmp_path / "m")
    meta = (bag / "metadata.yaml").read_bytes()
    assert main(["bag", "info", str(bag)]) == 0
    out = capsys.readouterr().out
    lines = [ln for ln in out.splitlines() if ln.startswith("metadata:")]
    assert len(lines) == 1 and f"{bag / 'metadata.yaml'}: unreadable metadata" in lines[0]
    assert limit in lines[0]
    out_json = tmp_path / "sl.json"
    assert main(["train-sl", str(bag), "-o", str(out_json), "--png", "none", "--quiet"]) == 0
    assert limit in capsys.readouterr().err and out_json.is_file()
    assert main(["bag", "recover", str(bag)]) == 0
    assert (bag / "metadata.yaml.unrecovered").read_bytes() == meta  # kept as it was
    assert scan_bag(bag).closed and len(read_pairs(bag)) == 40


def _limit_memory() -> None:  # in the child: 1 GiB of address space, however it decompresses
    resource.setrlimit(resource.RLIMIT_AS, (1 << 30, 1 << 30))


@pytest.mark.parametrize("size", [99_000, 10_000], ids=["99KB", "10KB"])
def test_a_zstd_bomb_is_refused_chunk_by_chunk_within_bounded_memory(
        tmp_path: Path, size: int) -> None:
    bomb = zstd_bomb(tmp_path / "bomb.mcap", size=size)
    res = subprocess.run([*exe("fuzzy-avoid"), "bag", "info", str(bomb)], capture_output=True,
                         text=True, timeout=120, preexec_fn=_limit_memory)
    assert res.returncode == 0, res.stderr
    assert "Traceback" not in res.stderr
    assert "inflates beyond the 102400 bytes the chunk declares" in res.stdout
    assert "messages:   175" in res.stdout  # the good chunk before the bombs


def test_chunk_sizes_are_capped_before_decompressing() -> None:
    frame = zstd_rle_frame(4)  # 512 KiB of zeros in 18 bytes
    with pytest.raises(DamagedChunkError, match="MAX_CHUNK_RATIO"):
        inflate(ChunkHead(0, 0, 512 * 1024, 0, "zstd", 0, len(frame)), frame)
    with pytest.raises(DamagedChunkError, match="MAX_CHUNK_BYTES"):
        inflate(ChunkHead(0, 0, MAX_CHUNK_BYTES + 1, 0, "zstd", 0, 10**6), frame)
    with pytest.raises(DamagedChunkError, match="inflates beyond the 4096 bytes"):
        inflate(ChunkHead(0, 0, 4096, 0, "zstd", 0, len(frame)), frame)
    assert inflate(ChunkHead(0, 0, 4 * 128 * 1024, 0, "zstd", 0, 10**4), frame) == bytes(
        4 * 128 * 1024)


def test_recover_under_umask_077_writes_files_only_the_owner_reads(tmp_path: Path) -> None:
    bag, _, _ = _damaged_copy(tmp_path, 3, close=False)
    res = subprocess.run([*exe("fuzzy-avoid"), "bag", "recover", str(bag)],
                         capture_output=True, text=True, timeout=120,
                         preexec_fn=lambda: os.umask(0o077))
    assert res.returncode == 0, res.stderr
    for name in ("metadata.yaml", mcap_of(bag).name):
        assert (bag / name).stat().st_mode & 0o777 == 0o600, name
    # and so does a recording closed by the recorder
    made = tmp_path / "recorded"
    script = (f"import sys; sys.path.insert(0, {str(REPO / 'test')!r}); from pathlib import "
              f"Path; from fuzz.corpus import demo_bag; demo_bag(Path({str(made)!r}), "
              "steps=10, per_chunk=5)")
    subprocess.run([sys.executable, "-c", script], check=True, timeout=120,
                   preexec_fn=lambda: os.umask(0o077))
    for name in ("metadata.yaml", mcap_of(made).name):
        assert (made / name).stat().st_mode & 0o777 == 0o600, name


def test_topic_names_with_terminal_escapes_are_printed_escaped(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bag = escape_topic_bag(tmp_path / "esc")
    assert main(["bag", "info", str(bag)]) == 0
    out = capsys.readouterr().out
    assert "\x1b" not in out and "\x07" not in out
    assert "/odd\\x1b[2J\\x1b[H\\x1b]0;owned\\x07" in out
    assert main(["bag", "info", "--json", str(bag)]) == 0
    assert "\x1b" not in capsys.readouterr().out  # JSON escapes it itself


def test_an_error_naming_a_topic_escapes_it(tmp_path: Path,
                                            capsys: pytest.CaptureFixture[str]) -> None:
    from support.bags import messages_of, recording, write_rosbag

    evil = "/evil\x1b[2J/cmd_vel"
    msgs = [(evil if t == CMD else t, ty, s, d) for t, ty, s, d in messages_of(recording(3))]
    bag = write_rosbag(tmp_path / "e", msgs)
    assert main(["train-sl", str(bag), "-o", str(tmp_path / "o.json"), "--quiet"]) != 0
    err = capsys.readouterr().err
    assert "\x1b" not in err and "\\x1b[2J" in err and len(err.strip().splitlines()) == 1
