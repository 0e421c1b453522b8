"""The real `teleop` executable driven through a pseudo-terminal: keys in, cmd_vel out, bag.

The in-test node plays the robot: it publishes the 24 sonars and odom (as a driver or the
simulator would), listens on cmd_vel (decoded, and raw to compare bytes with the bag).
"""

from __future__ import annotations

import termios
import time
from pathlib import Path

import numpy as np
import pytest
from support.fake_robot import CmdListener, FakeScanner
from support.pty_process import PtyProcess, pty_process

from conftest import ProcessLauncher, RosHarness, exe

pytestmark = pytest.mark.ros


def spin_while_typing(ros: RosHarness, proc: PtyProcess, key: bytes, seconds: float,
                      every: float = 0.15) -> None:
    """Type ``key`` every ``every`` s for ``seconds`` (a held key's auto-repeat)."""
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        proc.type(key)
        ros.spin_for(every)


def test_keyboard_drives_records_and_restores_the_terminal(
        ros: RosHarness, tmp_path: Path) -> None:
    from mcap.reader import make_reader
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore

    scanner = FakeScanner(ros, rate=10.0)
    cmds = CmdListener(ros)
    bag = tmp_path / "drive"
    argv = [*exe("teleop"), "--ros-args", "-p", f"record:={bag}", "-p", "rate:=10.0",
            "-p", "key_timeout:=0.6"]
    with pty_process(argv, tmp_path / "teleop.err") as proc:
        ros.spin_until(lambda: cmds.sub.get_publisher_count() >= 1, timeout=30,
                       what="teleop's cmd_vel publisher")
        ros.spin_until(lambda: "REC" in proc.text() and "s01 0.60" in proc.text(),
                       timeout=20, what="the screen showing the recording and the sonars")
        # The recorder subscribes to each topic once it has seen its publisher: every
        # sonar, odom, and cmd_vel (teleop's own; our listener holds two subscriptions).
        ros.spin_until(lambda: all(p.get_subscription_count() > 0
                                   for p in (*scanner.pubs, scanner.odom))
                       and cmds.node.count_subscribers("cmd_vel") >= 3,
                       timeout=30, what="the recorder subscribing to every topic")

        spin_while_typing(ros, proc, b"i", 1.2)  # forward
        ros.spin_until(lambda: (0.15, 0.0) in cmds.values, what="forward command")
        spin_while_typing(ros, proc, b"j", 1.0)  # turn left in place
        ros.spin_until(lambda: (0.0, 1.0) in cmds.values, what="turn-left command")
        proc.type(b"q")  # speed and turn x1.1
        spin_while_typing(ros, proc, b"u", 1.0)
        ros.spin_until(lambda: any(v == pytest.approx((0.165, 1.1)) for v in cmds.values),
                       what="scaled forward-left command")
        proc.type(b"k")  # stop at once
        ros.spin_until(lambda: cmds.values[-1] == (0.0, 0.0), what="the stop command")
        n_after_stop = len(cmds.values)
        ros.spin_for(1.0)
        assert len(cmds.values) == n_after_stop  # stopped: nothing more is published

        proc.type(b",")  # one press, no repeat: held for key_timeout, then one zero
        ros.spin_until(lambda: len(cmds.values) > n_after_stop and cmds.values[-1] == (0, 0),
                       timeout=30, what="the key timeout stop")
        held = cmds.values[n_after_stop:-1]
        assert len(held) >= 2 and all(v == pytest.approx((-0.165, 0.0)) for v in held)

        proc.type(b"\x03")  # Ctrl-C on the terminal
        code = proc.popen.wait(timeout=20)
        ros.spin_until(lambda: "\x1b[?1049l" in proc.text(), timeout=30,
                       what="the alternate screen to be left")
        screen = proc.text()
        err = (tmp_path / "teleop.err").read_text()
        assert code == 0, err
        mode = termios.tcgetattr(proc.slave)
        assert mode[3] & termios.ICANON and mode[3] & termios.ECHO  # terminal restored
        assert mode == proc.saved
    assert "\x1b[?1049h" in screen and "\x1b[?1049l" in screen  # alternate screen left
    assert "@" in screen and "speed 0.15 m/s" in screen and "turn 1.10 rad/s" in screen
    assert f"bag {bag} closed" in err

    # The bag: rosbag2 v9 + MCAP, readable by rosbags and mcap, exactly what was sent.
    store = get_typestore(Stores.ROS2_JAZZY)
    with Reader(bag) as reader:
        topics = {c.topic: c for c in reader.connections}
        assert {"/cmd_vel", "/odom", *(f"/sonar/s{k:02d}" for k in range(1, 25))} <= \
            set(topics)
        recorded = [bytes(d) for c, _, d in reader.messages() if c.topic == "/cmd_vel"]
        decoded = [store.deserialize_cdr(d, "geometry_msgs/msg/Twist") for d in recorded]
        sonar = [store.deserialize_cdr(d, c.msgtype) for c, _, d in reader.messages()
                 if c.topic == "/sonar/s01"]
        offered = topics["/cmd_vel"].ext.offered_qos_profiles
    # teleop waited for our reliable listener to acknowledge its last commands before it
    # ended; they may still wait in our reader's queue.
    ros.spin_until(lambda: len(cmds.raw) >= len(recorded) and len(cmds.values) >= len(recorded),
                   what=f"the {len(recorded)} recorded commands at the listener")
    assert recorded == cmds.raw  # the CDR bytes as published, none missing, none extra
    assert [(m.linear.x, m.angular.z) for m in decoded] == cmds.values
    assert cmds.values[-1] == (0.0, 0.0)  # Ctrl-C sent a zero Twist
    assert len(sonar) >= 10 and all(m.range == pytest.approx(0.6) for m in sonar)
    assert offered and offered[0].reliability.name == "RELIABLE"
    with (bag / "drive_0.mcap").open("rb") as fh:
        reader = make_reader(fh)
        assert reader.get_header().profile == "ros2"
        summary = reader.get_summary()
        assert summary is not None
        assert {s.encoding for s in summary.schemas.values()} == {"ros2msg"}
        assert {c.message_encoding for c in summary.channels.values()} == {"cdr"}
        n_cmd = sum(1 for _, ch, _ in reader.iter_messages(topics=["/cmd_vel"]))
    assert n_cmd == len(cmds.values)
    assert scanner.scans > 0


def test_keyboard_source_needs_a_terminal(ros_domain: int, procs: ProcessLauncher) -> None:
    proc = procs.start([*exe("teleop")], name="teleop-notty")
    assert proc.wait(timeout=60) == 1
    _, err = proc.output()
    assert "needs a terminal" in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1


def test_existing_bag_is_refused_untouched(ros_domain: int, procs: ProcessLauncher,
                                           tmp_path: Path) -> None:
    bag = tmp_path / "taken"
    bag.mkdir()
    (bag / "metadata.yaml").write_text("precious: true\n")
    proc = procs.start([*exe("teleop"), "--ros-args", "-p", "source:=demonstrator",
                        "-p", f"record:={bag}", "-p", "world:=''"], name="teleop-exists")
    assert proc.wait(timeout=60) == 1
    _, err = proc.output()
    assert f"bag {bag} already exists; not overwriting it" in err and "Traceback" not in err
    assert (bag / "metadata.yaml").read_text() == "precious: true\n"
    assert [p.name for p in bag.iterdir()] == ["metadata.yaml"]


@pytest.mark.parametrize(("param", "message"), [
    ("speed:=2.0", "parameter 'speed' must be in [0.01, 0.5], got 2.0"),
    ("source:=joystick", "parameter 'source' must be one of keyboard, demonstrator"),
    ("world:=no_such_world", "parameter 'world'"),
])
def test_bad_parameters_are_one_line_errors(ros_domain: int, procs: ProcessLauncher,
                                            param: str, message: str) -> None:
    proc = procs.start([*exe("teleop"), "--ros-args", "-p", "source:=demonstrator",
                        "-p", param], name="teleop-bad")
    assert proc.wait(timeout=60) == 1
    _, err = proc.output()
    assert message in err and "Traceback" not in err, err


def test_keyboard_drives_the_real_simulator_and_the_trainer_reads_the_bag(
        ros: RosHarness, procs: ProcessLauncher, tmp_path: Path) -> None:
    """Two terminals: sim_node (real time) and teleop; drive with keys; read_pairs the bag."""
    from nav_msgs.msg import Odometry

    from fuzzy_avoid.bag.pairs import read_pairs
    from fuzzy_avoid.ros.qos import SENSOR_SUB_QOS

    poses: list[tuple[float, float]] = []
    listener = ros.node("odom_listener")
    listener.create_subscription(
        Odometry, "odom", lambda m: poses.append((m.pose.pose.position.x,
                                                  m.pose.pose.position.y)), SENSOR_SUB_QOS)
    procs.start([*exe("sim_node"), "--ros-args", "-p", "world:=rooms", "-p", "start:=l2"],
                name="sim_node")
    bag = tmp_path / "keyboard"
    with pty_process([*exe("teleop"), "--ros-args", "-p", f"record:={bag}"],
                     tmp_path / "teleop.err") as proc:
        ros.spin_until(lambda: "world+sonar" in proc.text() and len(poses) > 3, timeout=60,
                       what="the view drawing the world from world_markers and odom")
        start = poses[-1]
        screen = proc.text()
        assert screen.count("#") > 50  # walls and furniture around the robot
        # The recorder has subscribed to the sonars and cmd_vel (beside sim_node).
        ros.spin_until(lambda: listener.count_subscribers("cmd_vel") >= 2
                       and all(listener.count_subscribers(f"sonar/s{k:02d}") >= 1
                               for k in range(1, 25)),
                       timeout=30, what="teleop's recorder subscribing")

        def moved() -> float:
            return float(np.hypot(poses[-1][0] - start[0], poses[-1][1] - start[1]))

        deadline = time.monotonic() + 60
        while moved() < 0.45:  # hold 'i': ~10 commands of 0.3 s at 0.15 m/s
            assert time.monotonic() < deadline, f"the robot moved only {moved():.2f} m"
            spin_while_typing(ros, proc, b"i", 0.3)
        ros.spin_for(1.0)  # key timeout: teleop sends its stop
        proc.type(b"\x03")
        assert proc.popen.wait(timeout=20) == 0, (tmp_path / "teleop.err").read_text()
    pairs = read_pairs([bag])
    assert len(pairs) >= 5
    assert np.all(np.abs(pairs.y2d[:-1]) < 1e-9)  # straight ahead ('i'), then the stop


def test_stamped_keyboard_commands_are_stamped_and_recorded_as_such(
        ros: RosHarness, tmp_path: Path) -> None:
    from geometry_msgs.msg import TwistStamped
    from rosbags.rosbag2 import Reader

    from fuzzy_avoid.ros.qos import CMD_QOS

    FakeScanner(ros, rate=10.0)
    node = ros.node("stamped_listener")
    got: list[TwistStamped] = []
    node.create_subscription(TwistStamped, "cmd_vel", got.append, CMD_QOS)
    bag = tmp_path / "stamped"
    argv = [*exe("teleop"), "--ros-args", "-p", f"record:={bag}", "-p", "stamped:=true",
            "-p", "frame_id:=robot1/base_link"]
    with pty_process(argv, tmp_path / "teleop.err") as proc:
        ros.spin_until(lambda: "s01 0.60" in proc.text(), timeout=60, what="the sonars")
        ros.spin_until(lambda: node.count_subscribers("cmd_vel") >= 2, timeout=30,
                       what="the recorder subscribing to cmd_vel")
        spin_while_typing(ros, proc, b"i", 1.0)
        ros.spin_until(lambda: any(m.twist.linear.x == pytest.approx(0.15) for m in got),
                       what="a stamped forward command")
        proc.type(b"\x03")
        assert proc.popen.wait(timeout=30) == 0, (tmp_path / "teleop.err").read_text()
    assert {m.header.frame_id for m in got} == {"robot1/base_link"}
    assert all(m.header.stamp.sec > 0 for m in got)
    with Reader(bag) as reader:
        types = {c.topic: c.msgtype for c in reader.connections}
        n = sum(1 for c, _, _ in reader.messages() if c.topic == "/cmd_vel")
    assert types["/cmd_vel"] == "geometry_msgs/msg/TwistStamped"
    assert n >= len([m for m in got if m.twist.linear.x > 0])
