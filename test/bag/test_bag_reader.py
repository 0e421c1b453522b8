"""fuzzy_avoid.bag.reader on real bag files: rosbags-written MCAP and sqlite3 bags, bare MCAP,
namespaced topics, the pairing rule, and every named error on a real malformed file."""

from __future__ import annotations

import math
import shutil
from pathlib import Path

import numpy as np
import pytest
from support.bags import (
    CMD_DELAY_NS,
    RANGE,
    STEP_NS,
    T0,
    TWIST,
    messages_of,
    random_scans,
    range_cdr,
    recording,
    recording_of,
    twist_cdr,
    write_mcap_unfinished,
    write_rosbag,
)

from fuzzy_avoid.bag.pairs import read_pairs
from fuzzy_avoid.bag.reader import bag_info, iter_bag_messages
from fuzzy_avoid.core.constants import D_MAX, D_MIN, ROBOT_RADIUS, TIME_STEP, Y2_MAX, Y2_MIN
from fuzzy_avoid.errors import BagError


def _assert_pairs(ps, rec, rows=None) -> None:  # type: ignore[no-untyped-def]
    rows = np.arange(len(rec.angular_z)) if rows is None else np.asarray(rows)
    np.testing.assert_allclose(ps.d, rec.expected_d[rows], rtol=0, atol=1e-12)
    np.testing.assert_allclose(ps.y2d, rec.expected_y2d[rows], rtol=0, atol=1e-12)


@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_round_trip_through_rosbag2_directory(tmp_path: Path, storage: str) -> None:
    rec = recording(60, seed=1)
    bag = write_rosbag(tmp_path / "demo", messages_of(rec), storage=storage)
    ps = read_pairs(bag)
    assert len(ps) == 60
    _assert_pairs(ps, rec)
    assert ps.skipped == dict.fromkeys(ps.skipped, 0)
    assert ps.warnings == ()
    counts = ps.per_bag[str(bag)]
    assert counts["commands"] == 60 and counts["pairs"] == 60
    np.testing.assert_array_equal(ps.log_time_ns, T0 + np.arange(60) * STEP_NS + CMD_DELAY_NS)
    info = bag_info(bag)
    assert info.storage == storage and info.complete
    assert info.message_count == 60 * 25
    assert info.topics["/cmd_vel"].msgtype == TWIST and info.topics["/cmd_vel"].count == 60
    assert info.topics["/sonar/s07"].msgtype == RANGE


def test_rep117_values_and_bounds(tmp_path: Path) -> None:
    ranges = random_scans(200, np.random.default_rng(2))
    ranges[5, 0:3] = np.inf  # group 1 sees nothing: d1 = d_max
    ranges[6, 6:9] = [np.inf, -np.inf, np.nan]  # too close wins: d3 = d_min
    ranges[7, 12:15] = [np.nan, np.nan, 1.0]  # NaN readings are ignored: d5 = R_v + 1
    rec = recording_of(ranges)
    ps = read_pairs(write_rosbag(tmp_path / "b", messages_of(rec)))
    assert ps.d[5, 0] == pytest.approx(D_MAX)
    assert ps.d[6, 2] == pytest.approx(D_MIN)
    assert ps.d[7, 4] == pytest.approx(ROBOT_RADIUS + 1.0)
    # +inf -> l_max, -inf -> l_min: every distance lies in [d_min, d_max] and both ends occur.
    assert ps.d.min() == pytest.approx(D_MIN) and ps.d.max() == pytest.approx(D_MAX)
    # A group whose readings are all +inf reads exactly d_max.
    r = rec.ranges.reshape(200, 8, 3)[:, :5]
    all_inf = np.isposinf(r).all(axis=2)
    assert all_inf.any()
    np.testing.assert_allclose(ps.d[all_inf], D_MAX)


def test_bare_mcap_file_and_iter_messages(tmp_path: Path) -> None:
    rec = recording(20, seed=3)
    bag = write_rosbag(tmp_path / "b", messages_of(rec))
    mcap = next(bag.glob("*.mcap"))
    ps = read_pairs(mcap)
    _assert_pairs(ps, rec)
    info, msgs = iter_bag_messages(mcap, topics=["/cmd_vel"])
    got = list(msgs)
    assert [m.topic for m in got] == ["/cmd_vel"] * 20
    assert all(m.msgtype == TWIST for m in got)
    assert got[3].log_time_ns == T0 + 3 * STEP_NS + CMD_DELAY_NS
    assert got[3].data == twist_cdr(rec.angular_z[3])
    assert info.complete and info.recovered is None


def test_namespaced_topics(tmp_path: Path) -> None:
    rec = recording(15, seed=4)
    ps = read_pairs(write_rosbag(tmp_path / "ns", messages_of(rec, namespace="/robot1/")))
    _assert_pairs(ps, rec)


def test_two_bags_concatenate_in_order(tmp_path: Path) -> None:
    a, b = recording(10, seed=5), recording(7, seed=6)
    pa = write_rosbag(tmp_path / "a", messages_of(a))
    pb = write_rosbag(tmp_path / "b", messages_of(b), storage="sqlite3")
    ps = read_pairs([pa, pb])
    assert len(ps) == 17
    np.testing.assert_array_equal(ps.source, [0] * 10 + [1] * 7)
    np.testing.assert_allclose(ps.y2d, np.concatenate([a.expected_y2d, b.expected_y2d]))
    assert ps.bags == (str(pa), str(pb))


def test_stale_sonars_nan_groups_clipping_and_bad_commands(tmp_path: Path) -> None:
    rec = recording(12, seed=7, specials=False)
    # Step 3: sonar 5 missing, but its reading from step 2 is 0.3 s old (< 1.5 dT): pair kept,
    # using the older reading.  Steps 6 and 7: sonar 9 missing twice -> at step 7 its latest
    # reading (step 5) is 0.6 s old: stale.  Rear sonar 20 missing at step 8: irrelevant.
    skip = [(3, 5), (6, 9), (7, 9), (8, 20)]
    msgs = messages_of(rec, skip_sonar=skip)
    # Step 4: all three sonars of group 2 invalid (NaN); step 10: NaN steering command;
    # step 11: a command far beyond 30 deg per step (clipped).
    out = []
    for topic, typ, t, data in msgs:
        step = (t - T0) // STEP_NS
        k = int(topic[-2:]) if "sonar" in topic else 0
        if step == 4 and k in (4, 5, 6):
            data = range_cdr(math.nan, k, t)
        if step == 10 and topic.endswith("cmd_vel"):
            data = twist_cdr(math.nan)
        if step == 11 and topic.endswith("cmd_vel"):
            data = twist_cdr(-5.0)
        out.append((topic, typ, t, data))
    # A command before the first scan: stale.
    out.insert(0, ("/cmd_vel", TWIST, T0 - STEP_NS, twist_cdr(0.1)))
    ps = read_pairs(write_rosbag(tmp_path / "b", out))
    assert ps.skipped == {
        "stale_sonar": 2, "undecodable_sonar": 0, "no_usable_reading": 1, "invalid_command": 1,
        "stopped": 0, "undecodable": 0,
    }
    assert ps.clipped == 1
    kept = [0, 1, 2, 3, 5, 6, 8, 9, 11]
    assert len(ps) == len(kept)
    expected_d = rec.expected_d[kept].copy()
    # Step 3 used sonar 5's reading of step 2.
    stored = rec.ranges.astype(np.float32).astype(np.float64)
    g2 = min(stored[3, 3], stored[2, 4], stored[3, 5])
    expected_d[3, 1] = ROBOT_RADIUS + min(max(g2, 0.10), 2.10)
    # Step 6 used sonar 9's reading of step 5.
    g3 = min(stored[6, 6], stored[6, 7], stored[5, 8])
    expected_d[5, 2] = ROBOT_RADIUS + min(max(g3, 0.10), 2.10)
    np.testing.assert_allclose(ps.d, expected_d, atol=1e-12)
    np.testing.assert_allclose(ps.y2d[:-1], rec.expected_y2d[kept[:-1]], atol=1e-12)
    assert ps.y2d[-1] == pytest.approx(Y2_MIN)
    assert ps.y2d.max() <= Y2_MAX
    assert "stale_sonar 2" in ps.summary()


def test_sonar_reading_after_the_command_is_not_used(tmp_path: Path) -> None:
    rec = recording(3, seed=8, specials=False)
    msgs = messages_of(rec)
    # Move step 2's scan after its command (by 20 ms): the command pairs with step 1's scan
    # (0.3 s old, fresh enough).
    moved = [
        (tp, ty, t + 2 * CMD_DELAY_NS if "sonar" in tp and (t - T0) // STEP_NS == 2 else t, d)
        for tp, ty, t, d in msgs
    ]
    ps = read_pairs(write_rosbag(tmp_path / "b", moved))
    np.testing.assert_allclose(ps.d[2], rec.expected_d[1], atol=1e-12)
    np.testing.assert_allclose(ps.y2d[2], rec.expected_y2d[2], atol=1e-12)


# ----------------------------------------------------------------------- incomplete bags


def _multi_chunk_messages(n: int = 400):  # type: ignore[no-untyped-def]
    rec = recording(n, seed=9)
    return rec, messages_of(rec)


def test_unfinished_mcap_writer_file_is_recovered(tmp_path: Path) -> None:
    rec, msgs = _multi_chunk_messages(100)
    f = write_mcap_unfinished(tmp_path / "unfinished.mcap", msgs, chunk_size=2048)
    info, it = iter_bag_messages(f)
    assert not info.complete
    n = info.recovered
    assert n is not None and 0 < n < len(msgs)  # the open chunk was never written
    assert len(info.warnings) == 1 and f"recovered {n} messages" in info.warnings[0]
    assert "without the MCAP summary" in info.warnings[0]
    assert str(f) in info.warnings[0]
    got = list(it)
    assert len(got) == n
    assert [(m.topic, m.log_time_ns, m.data) for m in got] == [
        (tp, t, d) for tp, _, t, d in msgs[:n]
    ]
    ps = read_pairs(f)
    steps = n // 25
    _assert_pairs(ps, rec, rows=np.arange(steps))
    assert ps.warnings == info.warnings


@pytest.mark.parametrize("compression", ["zstd", "none"])
def test_unfinished_mcap_with_other_chunk_compressions(tmp_path: Path, compression: str) -> None:
    if compression == "zstd":
        pytest.importorskip("zstandard")  # the mcap Writer needs it to write zstd chunks
    rec, msgs = _multi_chunk_messages(40)
    f = write_mcap_unfinished(tmp_path / "u.mcap", msgs, chunk_size=2048,
                              compression=compression)
    info, it = iter_bag_messages(f)
    assert not info.complete and info.recovered
    assert [m.data for m in it] == [d for *_, d in msgs[: info.recovered]]
    _assert_pairs(read_pairs(f), rec, rows=np.arange(info.recovered // 25))


def test_finished_mcap_writer_file_reads_completely(tmp_path: Path) -> None:
    rec, msgs = _multi_chunk_messages(30)
    f = write_mcap_unfinished(tmp_path / "done.mcap", msgs, finish=True)
    info = bag_info(f)
    assert info.complete and info.message_count == len(msgs)
    _assert_pairs(read_pairs(f), rec)


def test_truncated_mcap_is_read_as_far_as_readable(tmp_path: Path) -> None:
    _rec, msgs = _multi_chunk_messages(100)
    f = write_mcap_unfinished(tmp_path / "full.mcap", msgs, chunk_size=2048, finish=True)
    data = f.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: len(data) // 2])
    info, it = iter_bag_messages(cut)
    assert not info.complete
    n = info.recovered
    assert n is not None and len(msgs) // 3 < n < len(msgs) * 2 // 3
    assert "cut off inside a record" in info.warnings[0]
    assert f"recovered {n} messages" in info.warnings[0]
    assert [m.data for m in it] == [d for *_, d in msgs[:n]]


def test_truncated_rosbag2_directory_mcap(tmp_path: Path) -> None:
    """A rosbags-written bag whose MCAP lost its end: metadata.yaml still lists the count."""
    rec = recording(1300, seed=10, specials=False)  # > 2 MiB: several 1 MiB chunks
    msgs = messages_of(rec)
    bag = write_rosbag(tmp_path / "b", msgs)
    mcap = next(bag.glob("*.mcap"))
    data = mcap.read_bytes()
    mcap.write_bytes(data[: int(len(data) * 0.8)])
    ps = read_pairs(bag)
    assert len(ps.warnings) == 1
    w = ps.warnings[0]
    assert w.startswith(f"{bag}: incomplete bag") and f"of {len(msgs)} listed in metadata.yaml" in w
    assert 0 < len(ps) < 1300
    _assert_pairs(ps, rec, rows=np.arange(len(ps)))


def test_mcap_cut_before_its_first_chunk(tmp_path: Path) -> None:
    _rec, msgs = _multi_chunk_messages(20)
    f = write_mcap_unfinished(tmp_path / "full.mcap", msgs, chunk_size=1 << 20, finish=True)
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(f.read_bytes()[:200])  # header only: the one chunk is lost
    text = _error(cut)
    assert "no sonar topics" in text and "incomplete bag" in text and "recovered 0 messages" in text


def test_directory_without_metadata_is_recovered(tmp_path: Path) -> None:
    rec = recording(10, seed=11)
    bag = write_rosbag(tmp_path / "b", messages_of(rec))
    (bag / "metadata.yaml").unlink()
    info = bag_info(bag)
    assert "no metadata.yaml" in info.warnings[0]
    _assert_pairs(read_pairs(bag), rec)


# -------------------------------------------------------------------------------- errors


def _error(path: Path) -> str:
    with pytest.raises(BagError) as exc:
        read_pairs(path)
    text = str(exc.value)
    assert "\n" not in text and str(path) in text
    return text


def test_error_missing_path(tmp_path: Path) -> None:
    assert "no such file or directory" in _error(tmp_path / "nope")


def test_error_directory_that_is_not_a_bag(tmp_path: Path) -> None:
    d = tmp_path / "photos"
    d.mkdir()
    (d / "a.txt").write_text("hello")
    assert "not a bag" in _error(d)


def test_error_file_that_is_not_a_bag(tmp_path: Path) -> None:
    f = tmp_path / "notes.txt"
    f.write_text("hello")
    assert "not a bag" in _error(f)
    g = tmp_path / "fake.mcap"
    g.write_bytes(b"PK\x03\x04 definitely a zip")
    assert "not an MCAP file" in _error(g)


def test_error_empty_mcap(tmp_path: Path) -> None:
    f = tmp_path / "empty.mcap"
    f.write_bytes(b"")
    assert "not an MCAP file" in _error(f)


def test_error_broken_metadata_sqlite_bag(tmp_path: Path) -> None:
    rec = recording(3, seed=12)
    bag = write_rosbag(tmp_path / "b", messages_of(rec), storage="sqlite3")
    (bag / "metadata.yaml").write_text("rosbag2_bagfile_information: [not, a, mapping\n")
    _error(bag)


def test_error_no_sonar_topics_lists_topics(tmp_path: Path) -> None:
    rec = recording(5, seed=13)
    msgs = [m for m in messages_of(rec) if "sonar" not in m[0]]
    bag = write_rosbag(tmp_path / "b", msgs, extra_topics=[("/odom", "nav_msgs/msg/Odometry")])
    text = _error(bag)
    assert "no sonar topics" in text
    assert "/cmd_vel (geometry_msgs/msg/Twist)" in text and "/odom (nav_msgs/msg/Odometry)" in text


def test_error_no_cmd_vel_lists_topics(tmp_path: Path) -> None:
    rec = recording(5, seed=14)
    msgs = [m for m in messages_of(rec) if "cmd_vel" not in m[0]]
    text = _error(write_rosbag(tmp_path / "b", msgs))
    assert "no cmd_vel topic" in text and "/sonar/s01 (sensor_msgs/msg/Range)" in text


def test_error_wrong_type_on_sonar_topic(tmp_path: Path) -> None:
    rec = recording(3, seed=15)
    msgs = [m for m in messages_of(rec) if m[0] != "/sonar/s04"]
    bag = write_rosbag(tmp_path / "b", msgs, extra_topics=[("/sonar/s04", "std_msgs/msg/Float32")])
    text = _error(bag)
    assert "/sonar/s04 has type std_msgs/msg/Float32, expected sensor_msgs/msg/Range" in text


def test_error_wrong_type_on_cmd_vel(tmp_path: Path) -> None:
    rec = recording(3, seed=16)
    msgs = [m for m in messages_of(rec) if "cmd_vel" not in m[0]]
    bag = write_rosbag(
        tmp_path / "b", msgs, extra_topics=[("/cmd_vel", "geometry_msgs/msg/Vector3")]
    )
    assert ("/cmd_vel has type geometry_msgs/msg/Vector3, expected geometry_msgs/msg/Twist "
            "or geometry_msgs/msg/TwistStamped") in _error(bag)


def test_error_missing_group_sonar(tmp_path: Path) -> None:
    rec = recording(3, seed=17)
    msgs = [m for m in messages_of(rec) if m[0] not in ("/sonar/s02", "/sonar/s11")]
    text = _error(write_rosbag(tmp_path / "b", msgs))
    assert "s02,s11" in text and "missing" in text


def test_error_names_the_bad_bag_among_several(tmp_path: Path) -> None:
    good = write_rosbag(tmp_path / "good", messages_of(recording(3, seed=18)))
    bad = tmp_path / "bad"
    shutil.copytree(good, bad)
    for f in bad.glob("*.mcap"):
        f.write_bytes(b"garbage!")
    with pytest.raises(BagError, match=str(bad)):
        read_pairs([good, bad])


def test_zero_twists_are_skipped_as_stopped_but_turns_in_place_are_kept(tmp_path: Path) -> None:
    # An operator who releases the keys (or presses k) sends zero Twists: the robot stands
    # still, so they say nothing about steering and must not teach "straight ahead".
    rec = recording(8, seed=9, specials=False)
    out = []
    for topic, typ, t, data in messages_of(rec):
        step = (t - T0) // STEP_NS
        if topic.endswith("cmd_vel") and step in (2, 5):
            data = twist_cdr(0.0, linear_x=0.0)
        if topic.endswith("cmd_vel") and step == 6:
            data = twist_cdr(0.4, linear_x=0.0)  # turning on the spot: a steering decision
        out.append((topic, typ, t, data))
    ps = read_pairs(write_rosbag(tmp_path / "b", out))
    assert ps.skipped["stopped"] == 2
    kept = [0, 1, 3, 4, 6, 7]
    assert len(ps) == len(kept)
    np.testing.assert_allclose(ps.d, rec.expected_d[kept], atol=1e-12)
    assert ps.y2d[kept.index(6)] == pytest.approx(0.4 * TIME_STEP)
    assert "stopped 2" in ps.summary()
