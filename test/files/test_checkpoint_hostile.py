"""Issue 21's checkpoint rows: every malformed checkpoint is one CheckpointError naming the
file (and the field), whatever was changed -- also when the SHA-256 was made to match."""

from __future__ import annotations

import hashlib
import io
import json
import struct
import zipfile
from collections.abc import Callable
from pathlib import Path

import pytest

from fuzzy_avoid.core.reinforcement import ReinforcementLearner
from fuzzy_avoid.core.rulebase import paper_initial
from fuzzy_avoid.errors import CheckpointError
from fuzzy_avoid.files.checkpoint import load_checkpoint, save_checkpoint


@pytest.fixture
def saved(tmp_path: Path) -> Path:
    lrn = ReinforcementLearner(paper_initial(), 2, seed=4)
    return save_checkpoint(tmp_path / "ck", lrn)


def _rehash(json_path: Path, npz: bytes) -> None:
    """Write ``npz`` as the checkpoint's arrays and make the JSON's SHA-256 match it."""
    doc = json.loads(json_path.read_text())
    (json_path.parent / doc["arrays"]).write_bytes(npz)
    doc["arrays_sha256"] = hashlib.sha256(npz).hexdigest()
    json_path.write_text(json.dumps(doc))


def _npz(json_path: Path) -> bytes:
    return (json_path.parent / json.loads(json_path.read_text())["arrays"]).read_bytes()


def _edit(json_path: Path, change: Callable[[dict], None]) -> None:  # type: ignore[type-arg]
    doc = json.loads(json_path.read_text())
    change(doc)
    json_path.write_text(json.dumps(doc))


def _one_line(path: Path, match: str) -> str:
    with pytest.raises(CheckpointError, match=match) as exc:
        load_checkpoint(path)
    text = str(exc.value)
    assert "\n" not in text and str(path.parent) in text
    return text


def test_a_bad_crc_under_a_matching_hash_is_one_line(saved: Path) -> None:
    data = bytearray(_npz(saved))
    info = zipfile.ZipFile(io.BytesIO(bytes(data))).infolist()[0]
    data[info.header_offset + 30 + len(info.filename) + len(info.extra) + 90] ^= 0xFF
    _rehash(saved, bytes(data))
    _one_line(saved, r"ck\.0\.npz: corrupt arrays \(BadZipFile: Bad CRC-32")


def test_learner_counters_out_of_range_name_the_field(saved: Path) -> None:
    _edit(saved, lambda d: d["learner"].update(t=-1e308))
    _one_line(saved, r"learner\.t: must be a whole number in \[0, 9007199254740992\], got "
                     r"-1e\+308")
    _edit(saved, lambda d: d["learner"].update(t=5, n=10**9))
    _one_line(saved, r"learner\.n: must be a whole number in \[1, 100000\]")
    _edit(saved, lambda d: d["learner"].update(n=2, seed="x"))
    _one_line(saved, r"learner\.seed")


def test_an_arrays_name_outside_the_directory_is_refused(saved: Path) -> None:
    _edit(saved, lambda d: d.update(arrays="../../etc/passwd"))
    _one_line(saved, r"arrays: must name a file beside it, got '\.\./\.\./etc/passwd'")


def test_deeply_nested_json_is_one_line(saved: Path) -> None:
    saved.write_text("[" * 100_000)
    _one_line(saved, r"not a readable checkpoint \(JSON nested too deep\)")


def test_an_array_header_that_lies_about_its_size_allocates_nothing(saved: Path) -> None:
    data = _npz(saved)
    zin = zipfile.ZipFile(io.BytesIO(data))
    out = io.BytesIO()
    with zipfile.ZipFile(out, "w") as zout:
        for info in zin.infolist():
            raw = zin.read(info)
            if info.filename == "w.npy":  # claim 10**12 elements in the header
                raw = _with_shape(raw, "(1000000000000,)")
            zout.writestr(info.filename, raw)
    _rehash(saved, out.getvalue())
    _one_line(saved, r"array 'w': its header says 8000000000000 bytes of data, the member "
                     r"holds \d+")


def _with_shape(npy: bytes, shape: str) -> bytes:
    """An .npy v1 member with its header's shape replaced (header length kept)."""
    (hlen,) = struct.unpack("<H", npy[8:10])
    header = npy[10:10 + hlen].decode("latin1")
    start = header.index("'shape': ") + len("'shape': ")
    end = header.index(")", start) + 1
    new = (header[:start] + shape + header[end:]).rstrip(" \n")
    new = new.ljust(hlen - 1) + "\n"
    assert len(new) == hlen
    return npy[:10] + new.encode("latin1") + npy[10 + hlen:]


def test_members_declaring_far_more_than_the_file_holds_are_refused_unread(saved: Path) -> None:
    out = io.BytesIO()
    with zipfile.ZipFile(out, "w", compression=zipfile.ZIP_DEFLATED) as zout, \
            zout.open("w.npy", "w") as member:
        for _ in range(32):  # 32 MiB of zeros, deflated to a few tens of kilobytes
            member.write(bytes(1 << 20))
    _rehash(saved, out.getvalue())
    _one_line(saved, r"its members declare 33554432 bytes in a file of \d+: over the limit "
                     r"of 64x")
