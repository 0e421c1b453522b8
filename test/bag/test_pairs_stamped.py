"""Bags whose cmd_vel is geometry_msgs/msg/TwistStamped (a node with stamped:=true) give the
same pairs as the Twist recording of the same drive: rosbags-written MCAP and sqlite3
bags, a bare MCAP file, mixed bags and namespaces, stop commands."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from support.bags import (
    STEP_NS,
    T0,
    TWIST,
    TWIST_STAMPED,
    messages_of,
    recording,
    twist_stamped_cdr,
    write_mcap_unfinished,
    write_rosbag,
)

from fuzzy_avoid.bag.pairs import read_pairs
from fuzzy_avoid.bag.reader import bag_info


@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_a_stamped_recording_pairs_like_the_twist_one(tmp_path: Path, storage: str) -> None:
    rec = recording(40, seed=21)
    plain = read_pairs(write_rosbag(tmp_path / "plain", messages_of(rec), storage=storage))
    bag = write_rosbag(tmp_path / "stamped", messages_of(rec, stamped=True), storage=storage)
    assert bag_info(bag).topics["/cmd_vel"].msgtype == TWIST_STAMPED
    stamped = read_pairs(bag)
    assert len(stamped) == 40
    np.testing.assert_allclose(stamped.d, rec.expected_d, rtol=0, atol=1e-12)
    np.testing.assert_allclose(stamped.y2d, rec.expected_y2d, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(stamped.log_time_ns, plain.log_time_ns)
    assert stamped.skipped == plain.skipped


def test_a_bare_mcap_file_with_stamped_commands(tmp_path: Path) -> None:
    # the mcap Writer stores each schema's own definition: the reader decodes TwistStamped
    # from the file's schema, header and all
    rec = recording(25, seed=22)
    path = write_mcap_unfinished(tmp_path / "s.mcap", messages_of(rec, stamped=True),
                                 finish=True)
    ps = read_pairs(path)
    np.testing.assert_allclose(ps.y2d, rec.expected_y2d, rtol=0, atol=1e-12)
    np.testing.assert_allclose(ps.d, rec.expected_d, rtol=0, atol=1e-12)


def test_twist_and_stamped_bags_and_namespaces_together(tmp_path: Path) -> None:
    a, b = recording(10, seed=23), recording(12, seed=24)
    pa = write_rosbag(tmp_path / "a", messages_of(a))
    pb = write_rosbag(tmp_path / "b", messages_of(b, stamped=True))
    ps = read_pairs([pa, pb])
    np.testing.assert_array_equal(ps.source, [0] * 10 + [1] * 12)
    np.testing.assert_allclose(ps.y2d, np.concatenate([a.expected_y2d, b.expected_y2d]),
                               atol=1e-12)
    # one bag, two robots: /r1 commands with Twist, /r2 with TwistStamped
    msgs = sorted(messages_of(a, namespace="/r1/") + messages_of(b, namespace="/r2/",
                                                                  stamped=True),
                  key=lambda m: m[2])
    both = write_rosbag(tmp_path / "both", msgs)
    info = bag_info(both)
    assert info.topics["/r1/cmd_vel"].msgtype == TWIST
    assert info.topics["/r2/cmd_vel"].msgtype == TWIST_STAMPED
    ps = read_pairs(both)
    assert len(ps) == 22
    assert sorted(ps.y2d.tolist()) == pytest.approx(
        sorted(np.concatenate([a.expected_y2d, b.expected_y2d]).tolist()), abs=1e-12)


def test_stamped_stop_commands_are_skipped_as_stopped(tmp_path: Path) -> None:
    rec = recording(6, seed=25, specials=False)
    out = []
    for topic, typ, t, data in messages_of(rec, stamped=True):
        if topic.endswith("cmd_vel") and (t - T0) // STEP_NS in (1, 4):
            data = twist_stamped_cdr(0.0, linear_x=0.0, stamp_ns=t)
        out.append((topic, typ, t, data))
    ps = read_pairs(write_rosbag(tmp_path / "b", out))
    assert ps.skipped["stopped"] == 2
    np.testing.assert_allclose(ps.y2d, rec.expected_y2d[[0, 2, 3, 5]], atol=1e-12)
