"""Kill a real recording `teleop` with SIGKILL; measure what was lost; recover the bag.

The recording process is the demonstrator (no map) answering the scans of an in-test fake
robot (24 sonars + odom at 20 Hz).  After a few seconds the process gets SIGKILL; then:

* the unrecovered bag is read as it is (by :mod:`fuzzy_avoid.bag.inspect` and by the training
  reader :func:`fuzzy_avoid.bag.pairs.read_pairs`);
* the loss is measured: the time from the newest message in the bag to the kill, and the
  number of messages the fake robot published before the kill that the bag does not hold
  (counting from the first message the recorder subscribed to);
* ``fuzzy-avoid bag recover`` rebuilds the index and metadata.yaml; rosbags then reads the
  bag with exactly the messages that were readable before.

The figure is printed (``pytest -s``) and written to ``kill_loss.json`` in the test's tmp dir.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import time
from pathlib import Path

import pytest
from support.fake_robot import CmdListener, FakeScanner

from conftest import ProcessLauncher, RosHarness, exe

pytestmark = pytest.mark.ros

#: The recorder's promise: a SIGKILL loses at most the last second of data.
MAX_LOSS_S = 1.0


def test_sigkill_loses_at_most_one_second_and_recovers(
        ros: RosHarness, procs: ProcessLauncher, tmp_path: Path) -> None:
    from rosbags.rosbag2 import Reader

    from fuzzy_avoid.bag.inspect import scan_bag
    from fuzzy_avoid.bag.pairs import read_pairs

    scanner = FakeScanner(ros, rate=20.0)
    cmds = CmdListener(ros)
    bag = tmp_path / "killed"
    proc = procs.start([*exe("teleop"), "--ros-args", "-p", "source:=demonstrator",
                        "-p", "world:=''", "-p", f"record:={bag}"], name="teleop-kill")
    ros.spin_until(lambda: len(cmds.values) >= 20, timeout=60,
                   what="the demonstrator answering scans")
    ros.spin_for(3.0)  # record for a while
    assert proc.popen.poll() is None
    t_kill = time.time_ns()
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait(timeout=10)
    assert proc.popen.returncode == -signal.SIGKILL
    sent = list(scanner.sent)
    scanner.enabled = False

    # The bag as the kill left it: no summary, no metadata.yaml, but readable.
    assert not (bag / "metadata.yaml").exists()
    unrecovered = tmp_path / "unrecovered_copy"
    shutil.copytree(bag, unrecovered)
    scan = scan_bag(bag)
    assert not scan.closed and scan.message_count > 0
    in_bag = {name: t.count for name, t in scan.topics.items()}
    newest = scan.end_ns
    assert newest is not None
    loss_s = (t_kill - newest) / 1e9

    # Messages the robot published before the kill that the bag lacks, counted from the
    # moment the recorder heard every robot topic (before that: discovery, not the kill).
    from fuzzy_avoid.bag.reader import iter_bag_messages

    robot_topics = {topic for _, topic in sent}
    _, messages = iter_bag_messages(bag)
    first_seen: dict[str, int] = {}
    log_times: list[int] = []
    for m in messages:
        if m.topic in robot_topics:
            first_seen.setdefault(m.topic, m.log_time_ns)
            log_times.append(m.log_time_ns)
    assert set(first_seen) == robot_topics
    t_start = max(first_seen.values()) + 200_000_000
    published = sum(1 for t, _ in sent if t_start <= t < t_kill)
    recorded = sum(1 for t in log_times if t >= t_start)
    lost_msgs = published - recorded
    figure = {
        "loss_seconds": round(loss_s, 3),
        "messages_lost": lost_msgs,
        "robot_messages_published": published,
        "robot_messages_recorded": recorded,
        "messages_in_bag": scan.message_count,
        "rate_msgs_per_s": 20 * 25,
    }
    (tmp_path / "kill_loss.json").write_text(json.dumps(figure, indent=2))
    print(f"\nSIGKILL test: lost the last {loss_s:.3f} s of data "
          f"({lost_msgs} of {published} robot messages published before the kill)")
    assert 0 <= loss_s <= MAX_LOSS_S, figure
    assert 0 <= lost_msgs <= 25 * 20 * MAX_LOSS_S + 25, figure  # at most ~1 s of 20 Hz scans

    # The training reader takes the unrecovered bag as it is.
    pairs = read_pairs([unrecovered])
    assert len(pairs) > 0 and pairs.warnings
    assert len(pairs) + sum(pairs.skipped.values()) == in_bag["/cmd_vel"]

    # Recovery: the CLI, then rosbags reads exactly the messages that were readable.
    result = subprocess.run([*exe("fuzzy-avoid"), "bag", "recover", str(bag)],
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    assert f"{scan.message_count} messages indexed" in result.stdout
    with Reader(bag) as reader:
        assert reader.message_count == scan.message_count
        assert {c.topic: c.msgcount for c in reader.connections if c.msgcount} == \
            {k: v for k, v in in_bag.items() if v}
    assert scan_bag(bag).closed
    assert len(read_pairs([bag])) == len(pairs)


def _limit_file_size() -> None:  # runs in the child: files may not grow beyond 60 kB
    import resource

    resource.setrlimit(resource.RLIMIT_FSIZE, (60_000, 60_000))


def test_full_disk_stops_the_robot_and_keeps_what_was_recorded(
        ros: RosHarness, procs: ProcessLauncher, tmp_path: Path) -> None:
    """The file size limit stands in for a full disk: the write fails mid-recording."""
    import re

    from rosbags.rosbag2 import Reader

    from fuzzy_avoid.bag.inspect import scan_bag

    FakeScanner(ros, rate=50.0)
    cmds = CmdListener(ros)
    bag = tmp_path / "full"
    proc = procs.start([*exe("teleop"), "--ros-args", "-p", "source:=demonstrator",
                        "-p", "world:=''", "-p", f"record:={bag}"], name="teleop-full",
                       preexec_fn=_limit_file_size)
    ros.spin_until(lambda: proc.popen.poll() is not None, timeout=120,
                   what="teleop to stop when the bag cannot grow")
    assert proc.popen.returncode == 1
    # The robot was stopped: the zero Twist was delivered before the process ended.
    ros.spin_until(lambda: bool(cmds.values) and cmds.values[-1] == (0.0, 0.0), timeout=30,
                   what="the zero Twist after the failed write")
    _, err = proc.output()
    match = re.search(r"teleop: error: writing \S+ failed: file too large .*the (\d+) "
                      r"messages written before are kept \(run `fuzzy-avoid bag recover", err)
    assert match, err
    scan = scan_bag(bag)
    assert not scan.closed, scan
    assert scan.files[0].problem is None, scan.files[0]  # cut back to a clean record
    assert scan.message_count == int(match.group(1)) > 0, (scan.message_count, err)
    result = subprocess.run([*exe("fuzzy-avoid"), "bag", "recover", str(bag)],
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    with Reader(bag) as reader:
        assert reader.message_count == scan.message_count


def test_sigterm_and_sighup_close_the_bag_cleanly(
        ros: RosHarness, procs: ProcessLauncher, tmp_path: Path) -> None:
    from rosbags.rosbag2 import Reader

    from fuzzy_avoid.bag.inspect import scan_bag

    FakeScanner(ros, rate=20.0)
    cmds = CmdListener(ros)
    for sig in (signal.SIGTERM, signal.SIGHUP):
        bag = tmp_path / f"bag_{sig.name}"
        proc = procs.start([*exe("teleop"), "--ros-args", "-p", "source:=demonstrator",
                            "-p", "world:=''", "-p", f"record:={bag}"], name="teleop-term")
        n0 = len(cmds.values)
        ros.spin_until(lambda n0=n0: len(cmds.values) >= n0 + 10, timeout=60,
                       what="the demonstrator answering scans")
        os.kill(proc.pid, sig)
        ros.spin_until(lambda p=proc: p.popen.poll() is not None, timeout=30,
                       what=f"teleop to exit on {sig.name}")
        assert proc.popen.returncode == 0, proc.output()[1]
        # The last command is a stop: it was delivered before the process ended.
        ros.spin_until(lambda: cmds.values[-1] == (0.0, 0.0), timeout=30,
                       what=f"the zero Twist teleop sends on {sig.name}")
        assert scan_bag(bag).closed
        with Reader(bag) as reader:
            counts = {c.topic: c.msgcount for c in reader.connections}
        assert counts["/cmd_vel"] >= 10 and counts["/sonar/s24"] >= 10
