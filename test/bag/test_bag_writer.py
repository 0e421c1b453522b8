"""The bag writer and inspector without ROS: what a bag holds, crash safety, errors."""

from __future__ import annotations

import errno
import io
import os
from pathlib import Path
from typing import Any

import pytest
import yaml
from support.bag_messages import RANGE, T0, FakeClock, make_recorder, range_cdr, twist_cdr

from fuzzy_avoid.bag.inspect import scan_bag
from fuzzy_avoid.bag.recovery import recover_bag
from fuzzy_avoid.bag.writer import BagRecorder, message_definition
from fuzzy_avoid.errors import BagError, RecorderError


def test_closed_bag_is_rosbag2_v9_mcap_readable_by_rosbags_and_mcap(tmp_path: Path) -> None:
    from mcap.reader import make_reader
    from rosbags.rosbag2 import Reader

    bag = tmp_path / "run"
    rec = make_recorder(bag, custom_data={"source": "test"})
    sent = []
    for i in range(50):
        data = range_cdr(0.5 + 0.01 * i, sec=i)
        rec.write("/sonar/s01", T0 + i * 1000, data)
        sent.append(("/sonar/s01", T0 + i * 1000, data))
        cmd = twist_cdr(0.15, 0.1 * i)
        rec.write("/cmd_vel", T0 + i * 1000 + 500, cmd)
        sent.append(("/cmd_vel", T0 + i * 1000 + 500, cmd))
    rec.close()
    assert sorted(p.name for p in bag.iterdir()) == ["metadata.yaml", "run_0.mcap"]

    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["version"] == 9 and meta["storage_identifier"] == "mcap"
    assert meta["relative_file_paths"] == ["run_0.mcap"]
    assert meta["message_count"] == 100
    assert meta["starting_time"]["nanoseconds_since_epoch"] == T0
    assert meta["duration"]["nanoseconds"] == 49 * 1000 + 500
    assert meta["ros_distro"] == "jazzy" and meta["custom_data"]["source"] == "test"
    topics = {t["topic_metadata"]["name"]: t for t in meta["topics_with_message_count"]}
    assert topics["/cmd_vel"]["message_count"] == 50
    tm = topics["/sonar/s01"]["topic_metadata"]
    assert tm["type"] == RANGE and tm["serialization_format"] == "cdr"
    assert tm["type_description_hash"].startswith("RIHS01_")
    assert isinstance(tm["offered_qos_profiles"], list)  # v9: a list, not a YAML string
    assert tm["offered_qos_profiles"][0]["reliability"] == "reliable"
    assert tm["offered_qos_profiles"][0]["deadline"] == {"sec": 9223372036, "nsec": 854775807}

    with Reader(bag) as reader:
        got = [(c.topic, t, bytes(d)) for c, t, d in reader.messages()]
        qos = {c.topic: c.ext.offered_qos_profiles for c in reader.connections}
    assert got == sent  # bytes exactly as written, in log-time order
    assert qos["/cmd_vel"][0].depth == 0

    with (bag / "run_0.mcap").open("rb") as fh:
        reader = make_reader(fh)
        assert reader.get_header().profile == "ros2"
        summary = reader.get_summary()
        assert summary is not None and summary.statistics.message_count == 100
        schemas = {s.name: s for s in summary.schemas.values()}
        assert schemas[RANGE].encoding == "ros2msg"
        assert schemas[RANGE].data.decode() == message_definition(RANGE)[0]
        assert "MSG: std_msgs/Header" in schemas[RANGE].data.decode()  # full definition
        for ch in summary.channels.values():
            assert ch.message_encoding == "cdr"
            assert ch.metadata["topic_type_hash"].startswith("RIHS01_")
            offered = yaml.safe_load(ch.metadata["offered_qos_profiles"])
            assert offered[0]["history"] == "unknown"
        assert all(c.compression == "zstd" for c in summary.chunk_indexes)
        records = {m.name: m.metadata for m in reader.iter_metadata()}
        inner = yaml.safe_load(records["rosbag2"]["serialized_metadata"])
        assert inner["version"] == 9 and inner["message_count"] == 100
        assert records["fuzzy_avoid"] == {"source": "test"}
        assert [bytes(m.data) for _, _, m in reader.iter_messages(log_time_order=False)] == \
            [d for _, _, d in sent]


def test_messages_are_written_in_reception_order(tmp_path: Path) -> None:
    from rosbags.rosbag2 import Reader

    rec = make_recorder(tmp_path / "order")
    for t in (3, 1, 2):
        rec.write("/cmd_vel", T0 + t, twist_cdr(0.1 * t, 0.0))
    rec.close()
    from mcap.reader import make_reader

    with (tmp_path / "order" / "order_0.mcap").open("rb") as fh:
        file_order = [m.log_time for _, _, m in make_reader(fh).iter_messages(
            log_time_order=False)]
    assert file_order == [T0 + 1, T0 + 2, T0 + 3]
    with Reader(tmp_path / "order") as reader:
        assert [t for _, t, _ in reader.messages()] == [T0 + 1, T0 + 2, T0 + 3]


@pytest.mark.parametrize("compression", ["lz4", "none"])
def test_other_chunk_compressions_read_back(tmp_path: Path, compression: str) -> None:
    from rosbags.rosbag2 import Reader

    rec = make_recorder(tmp_path / "c", compression=compression)
    for i in range(10):
        rec.write("/cmd_vel", T0 + i, twist_cdr(0.15, float(i)))
    rec.close()
    with Reader(tmp_path / "c") as reader:
        assert reader.message_count == 10
    assert scan_bag(tmp_path / "c").files[0].compression == \
        ("lz4" if compression == "lz4" else "none")


def test_never_overwrites_an_existing_bag(tmp_path: Path) -> None:
    bag = tmp_path / "old"
    bag.mkdir()
    (bag / "keep.txt").write_text("precious")
    with pytest.raises(RecorderError, match="already exists"):
        BagRecorder(bag).open()
    assert (bag / "keep.txt").read_text() == "precious"
    assert sorted(p.name for p in bag.iterdir()) == ["keep.txt"]


def test_unwritable_path_is_a_clear_error(tmp_path: Path) -> None:
    blocker = tmp_path / "a_file"
    blocker.write_text("x")
    with pytest.raises(RecorderError, match=r"cannot create bag .*a_file/bag"):
        BagRecorder(blocker / "bag").open()


def test_flushes_to_the_kernel_within_the_flush_period(tmp_path: Path) -> None:
    """What a SIGKILL would leave: everything older than flush_period + reorder_window."""
    clock = FakeClock()
    rec = make_recorder(tmp_path / "k", clock, flush_period=0.5, reorder_window=0.1)
    for i in range(20):  # 2 s of data at 10 Hz
        rec.write("/sonar/s01", clock.ns, range_cdr(1.0, sec=i))
        clock.advance(0.1)
        rec.tick()
    # Read the file as it is on disk now, without closing the recorder (as after a kill).
    scan = scan_bag(tmp_path / "k")
    assert not scan.closed
    on_disk = scan.message_count
    assert on_disk == rec.written_count
    newest_missing_age = (clock.ns - (scan.end_ns or 0)) / 1e9
    assert newest_missing_age <= 0.5 + 0.1 + 0.1 + 1e-9
    assert on_disk >= 20 - 7
    rec.close()
    assert scan_bag(tmp_path / "k").message_count == 20


class FailingFile(io.BufferedWriter):
    """A real file that reports 'disk full' once more than ``limit`` bytes were written."""

    def __init__(self, path: Path, limit: int) -> None:
        super().__init__(io.FileIO(path, "xb"))
        self.limit = limit
        self.total = 0

    def write(self, data: Any) -> int:
        n = len(data)
        if self.total + n > self.limit:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        self.total += n
        return super().write(data)


def test_full_disk_keeps_what_was_written_and_refuses_more(tmp_path: Path) -> None:
    clock = FakeClock()
    bag = tmp_path / "full"
    rec = make_recorder(bag, clock, chunk_size=400,
                        opener=lambda p: FailingFile(p, limit=6000))
    written_before = 0
    with pytest.raises(RecorderError, match="no space left") as info:
        for i in range(1000):
            rec.write("/sonar/s01", clock.ns, range_cdr(1.0, sec=i))
            written_before = rec.written_count
            clock.advance(0.05)
            rec.tick()
    assert "fuzzy-avoid bag recover" in str(info.value)
    assert rec.error is not None
    with pytest.raises(RecorderError):
        rec.write("/sonar/s01", clock.ns, range_cdr(1.0))
    rec.close()  # does not raise again, writes nothing more
    scan = scan_bag(bag)
    assert scan.files[0].problem is None  # cut back to a record boundary
    assert scan.message_count == written_before > 0
    report = recover_bag(bag)
    assert report.recovered and report.message_count == written_before
    assert scan_bag(bag).closed


def test_recover_rebuilds_an_unclosed_bag_and_keeps_the_original(tmp_path: Path) -> None:
    from rosbags.rosbag2 import Reader

    clock = FakeClock()
    bag = tmp_path / "killed"
    rec = make_recorder(bag, clock, custom_data={"source": "test"})
    for i in range(30):
        rec.write("/sonar/s01", clock.ns, range_cdr(1.0, sec=i))
        rec.write("/cmd_vel", clock.ns + 10, twist_cdr(0.15, 0.2))
        clock.advance(0.1)
        rec.tick()
    rec.abort()  # as a kill would: no summary, no metadata.yaml
    mcap = bag / "killed_0.mcap"
    with mcap.open("ab") as fh:  # and a chunk cut off in the middle
        fh.write(b"\x06" + (500).to_bytes(8, "little") + b"\x00" * 100)
    before = scan_bag(bag)
    assert not before.closed and before.metadata_yaml is None
    assert before.files[0].problem is not None
    # abort() lost what was still in the 0.1 s reorder window, as a kill would
    assert before.message_count == rec.written_count == 59
    report = recover_bag(bag)
    assert report.recovered and report.message_count == 59
    assert report.dropped_tail and report.backups == [bag / "killed_0.mcap.unrecovered"]
    assert (bag / "killed_0.mcap.unrecovered").stat().st_size == before.files[0].size
    after = scan_bag(bag)
    assert after.closed and after.custom_data == {"source": "test"}
    with Reader(bag) as reader:
        assert reader.message_count == 59
        assert {c.topic: c.msgcount for c in reader.connections} == {
            "/sonar/s01": 30, "/cmd_vel": 29}
        assert all(c.ext.offered_qos_profiles for c in reader.connections)
    again = recover_bag(bag)
    assert not again.recovered and "complete" in again.note


def test_recover_without_metadata_yaml_only(tmp_path: Path) -> None:
    rec = make_recorder(tmp_path / "nometa")
    rec.write("/cmd_vel", T0, twist_cdr(0.1, 0.0))
    rec.close()
    (tmp_path / "nometa" / "metadata.yaml").unlink()
    report = recover_bag(tmp_path / "nometa")
    assert report.recovered and report.note == "rebuilt metadata.yaml" and not report.backups
    assert scan_bag(tmp_path / "nometa").closed


def test_bagtools_errors_name_the_path(tmp_path: Path) -> None:
    with pytest.raises(BagError, match="no such bag"):
        scan_bag(tmp_path / "missing")
    (tmp_path / "empty").mkdir()
    with pytest.raises(BagError, match=r"empty: no \.mcap file"):
        scan_bag(tmp_path / "empty")
    (tmp_path / "junk").mkdir()
    (tmp_path / "junk" / "junk_0.mcap").write_bytes(b"not an mcap file at all")
    with pytest.raises(BagError, match=r"junk_0\.mcap: not an MCAP file \(bad magic bytes\)"):
        scan_bag(tmp_path / "junk")
