"""Bags that are odd, broken or on a full disk: clear answers, nothing lost, nothing left over."""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import numpy as np
import pytest
from support.bag_messages import FakeClock, make_recorder, range_cdr, twist_cdr
from support.bags import messages_of, recording, write_rosbag

from conftest import exe
from fuzzy_avoid.bag.inspect import scan_bag
from fuzzy_avoid.bag.pairs import read_pairs
from fuzzy_avoid.bag.reader import bag_info
from fuzzy_avoid.bag.recovery import recover_bag
from fuzzy_avoid.errors import BagError


def _killed_bag(path: Path, steps: int = 600) -> Path:
    """A recording that ended as a kill would: no summary, no metadata.yaml."""
    rng = np.random.default_rng(7)
    clock = FakeClock()
    rec = make_recorder(path, clock, compression="none")
    for i in range(steps):
        rec.write("/sonar/s01", clock.ns, range_cdr(float(rng.uniform(0.1, 2.1)), sec=i))
        rec.write("/cmd_vel", clock.ns + 10, twist_cdr(0.15, float(rng.normal())))
        clock.advance(0.1)
        rec.tick()
    rec.abort()
    return path


def test_info_on_the_mcap_file_of_a_closed_bag_says_closed(tmp_path: Path) -> None:
    bag = write_rosbag(tmp_path / "b", messages_of(recording(5, seed=1)))
    (mcap,) = bag.glob("*.mcap")
    assert scan_bag(mcap).closed and scan_bag(bag).closed
    res = subprocess.run([*exe("fuzzy-avoid"), "bag", "info", str(mcap)], capture_output=True,
                         text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    assert "NOT CLOSED" not in res.stdout and "recover" not in res.stdout, res.stdout


def test_metadata_listing_a_missing_file_is_not_closed(tmp_path: Path) -> None:
    bag = write_rosbag(tmp_path / "b", messages_of(recording(5, seed=2)))
    meta = bag / "metadata.yaml"
    meta.write_text(meta.read_text().replace("  relative_file_paths:\n",
                                             "  relative_file_paths:\n  - gone_1.mcap\n"))
    scan = scan_bag(bag)
    assert scan.missing_files == ["gone_1.mcap"] and not scan.closed


def test_garbage_metadata_is_read_around_with_a_warning_and_rebuilt_by_recover(
        tmp_path: Path) -> None:
    rec = recording(20, seed=3)
    bag = write_rosbag(tmp_path / "b", messages_of(rec))
    (bag / "metadata.yaml").write_text("rosbag2_bagfile_information: [not, a, mapping\n")
    info = bag_info(bag)
    assert info.warnings and "metadata.yaml" in info.warnings[0]
    assert "bag recover" in info.warnings[0]
    pairs = read_pairs(bag)
    assert len(pairs) == 20 and pairs.warnings  # trained on, but not silently
    scan = scan_bag(bag)
    assert not scan.closed and scan.metadata_problem
    report = recover_bag(bag)
    assert report.recovered and report.note == "rebuilt metadata.yaml"
    assert scan_bag(bag).closed and not bag_info(bag).warnings


def test_a_5000_digit_integer_in_metadata_names_file_and_field(tmp_path: Path) -> None:
    bag = write_rosbag(tmp_path / "mb", messages_of(recording(5, seed=6)))
    meta = bag / "metadata.yaml"
    lines = meta.read_text().splitlines()
    k = next(i for i, ln in enumerate(lines) if re.fullmatch(r"  message_count: \d+", ln))
    lines[k] = "  message_count: " + "9" * 5000
    meta.write_text("\n".join(lines) + "\n")
    problem = (f"{meta}: unreadable metadata (rosbag2_bagfile_information.message_count "
               f"(line {k + 1}): an integer of 5000 digits, beyond the range of any number)")
    assert scan_bag(bag).metadata_problem == problem
    pairs = read_pairs(bag)  # what train-sl reads: trained on, with the warning
    assert len(pairs) == 5 and problem in pairs.warnings[0]
    res = subprocess.run([*exe("fuzzy-avoid"), "bag", "info", str(bag)], capture_output=True,
                         text=True, timeout=120)
    assert res.returncode == 0 and "Traceback" not in res.stderr, res.stderr
    assert f"metadata:   {problem}\n" in res.stdout


def test_a_metadata_yaml_cut_short_is_incomplete_and_rebuilt_by_recover(tmp_path: Path) -> None:
    bag = write_rosbag(tmp_path / "cut", messages_of(recording(8, seed=7)))
    meta = bag / "metadata.yaml"
    text = meta.read_text()
    cut = text[:text.index("  relative_file_paths:")]  # still valid YAML, but cut short
    meta.write_text(cut)
    scan = scan_bag(bag)
    assert not scan.closed and scan.metadata_yaml is not None
    assert scan.metadata_problem is not None
    assert scan.metadata_problem.startswith(f"{meta}: incomplete metadata (no ")
    assert "relative_file_paths" in scan.metadata_problem
    report = recover_bag(bag)
    assert report.recovered and report.note == "rebuilt metadata.yaml"
    assert scan_bag(bag).closed and len(read_pairs(bag)) == 8


@pytest.mark.parametrize(("content", "needle"), [
    (b"", "0 bytes: empty"),
    (b"\x89MCA", "4 bytes: shorter than the MCAP magic"),
    (b"garbage!" * 4, "not an MCAP file (bad magic bytes)"),
])
def test_files_that_are_not_mcap_say_what_they_are(tmp_path: Path, content: bytes,
                                                  needle: str) -> None:
    f = tmp_path / "x.mcap"
    f.write_bytes(content)
    with pytest.raises(BagError) as exc:
        scan_bag(f)
    assert str(f) in str(exc.value) and needle in str(exc.value)


def test_an_mcap_file_with_only_its_magic_is_an_empty_unclosed_recording(tmp_path: Path) -> None:
    f = tmp_path / "x.mcap"
    f.write_bytes(b"\x89MCAP0\r\n")
    scan = scan_bag(f)
    assert not scan.closed and scan.message_count == 0


def test_sqlite3_bags_are_named_as_such_by_info_and_recover(tmp_path: Path) -> None:
    bag = write_rosbag(tmp_path / "s", messages_of(recording(3, seed=4)), storage="sqlite3")
    for action in (scan_bag, recover_bag):
        with pytest.raises(BagError, match="sqlite3 bag: `bag info` and `bag recover` handle "
                                           "MCAP storage only"):
            action(bag)
    (db3,) = bag.glob("*.db3")
    with pytest.raises(BagError, match="sqlite3 bag"):
        scan_bag(db3)
    assert len(read_pairs(bag)) == 3  # and training reads it as it is


def test_a_garbled_sonar_payload_is_counted_as_undecodable_not_stale(tmp_path: Path) -> None:
    rec = recording(6, seed=5, specials=False)
    msgs = messages_of(rec)
    garbled = [(t, ty, st, b"\x00\x01garbage" if (t == "/sonar/s02" and i == 2 * 25 + 1) else d)
               for i, (t, ty, st, d) in enumerate(msgs)]
    pairs = read_pairs(write_rosbag(tmp_path / "g", garbled))
    assert pairs.skipped["undecodable_sonar"] == 1 and pairs.skipped["stale_sonar"] == 0
    assert len(pairs) == 5


LIMIT = 8_000


def _limit_file_size() -> None:  # runs in the child: no file may grow beyond LIMIT bytes
    import resource

    resource.setrlimit(resource.RLIMIT_FSIZE, (LIMIT, LIMIT))


def test_recover_on_a_full_disk_leaves_the_bag_as_it_was(tmp_path: Path) -> None:
    bag = _killed_bag(tmp_path / "killed")
    (mcap,) = bag.glob("*.mcap")
    before = mcap.read_bytes()
    twin = _killed_bag(tmp_path / "twin")  # the same recording, recovered with room to spare
    recover_bag(twin, keep_original=False)
    assert (twin / "twin_0.mcap").stat().st_size > LIMIT  # so the limit does bite
    res = subprocess.run([*exe("fuzzy-avoid"), "bag", "recover", str(bag)], capture_output=True,
                         text=True, timeout=120, preexec_fn=_limit_file_size)
    assert res.returncode == 1
    assert "killed_0.mcap" in res.stderr and "file too large" in res.stderr, res.stderr
    assert "Traceback" not in res.stderr
    assert sorted(p.name for p in bag.iterdir()) == ["killed_0.mcap"]  # no .recovering left
    assert mcap.read_bytes() == before
    # with room again, the same bag recovers
    assert recover_bag(bag).recovered and scan_bag(bag).closed
