"""The demonstrator over ROS: `sim_node` in lockstep + `teleop -p source:=demonstrator`.

What the shipped bags are made of, end to end: every command answers one scan, every
training pair the reader extracts is exactly the policy's f(d), episodes restart through
``initialpose``, nothing collides.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from conftest import ProcessLauncher, RosHarness, exe

pytestmark = pytest.mark.ros


def test_lockstep_demonstration_gives_exact_pairs(ros: RosHarness, procs: ProcessLauncher,
                                                  tmp_path: Path) -> None:
    from nav_msgs.msg import Odometry
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

    from fuzzy_avoid.bag.inspect import scan_bag
    from fuzzy_avoid.bag.pairs import read_pairs
    from teleop.demonstrator import avoid_steer

    poses: list[tuple[float, float]] = []
    listener = ros.node("odom_listener")
    # Reliable and deep: in lockstep the run is over in seconds, and this process may be
    # starved of CPU beside it; every pose must still arrive.
    every_pose = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=2000,
                            reliability=ReliabilityPolicy.RELIABLE)
    odom_sub = listener.create_subscription(
        Odometry, "odom", lambda m: poses.append((m.pose.pose.position.x,
                                                  m.pose.pose.position.y)), every_pose)
    sim = procs.start([*exe("sim_node"), "--ros-args", "-p", "world:=rooms",
                       "-p", "lockstep:=true", "-p", "start:=corridor"], name="sim_node")
    # The lockstep simulator re-publishes its first scan while it waits: once a pose has
    # arrived the listener is matched and sees every step that follows.
    ros.spin_until(lambda: odom_sub.get_publisher_count() > 0 and len(poses) > 0,
                   timeout=60, what="the simulator's first odom")
    bag = tmp_path / "demo"
    teleop = procs.start([*exe("teleop"), "--ros-args", "-p", "source:=demonstrator",
                          "-p", "world:=rooms", "-p", "max_steps:=300",
                          "-p", "episode_steps:=100", "-p", "seed:=4",
                          "-p", f"record:={bag}"], name="teleop")
    ros.spin_until(lambda: teleop.popen.poll() is not None, timeout=180,
                   what="the demonstrator to finish 300 steps")
    _, err = teleop.output()
    assert teleop.popen.returncode == 0, err
    # 100-command episodes plus the short near-field episodes of the demonstrator: every
    # new episode is one initialpose the simulator acted on
    summary = re.search(r"teleop: demonstrator: 300 commands, (\d+) new episodes, "
                        r"0 collisions", err)
    assert summary is not None, err
    episodes = int(summary.group(1))
    assert episodes >= 2
    assert sim.popen.poll() is None  # the simulator is still waiting for the next command
    sim.stop()
    _, sim_err = sim.output()
    assert len(re.findall(r"initialpose: robot at", sim_err)) == episodes
    assert re.search(r"stopping after \d+ steps, 0 collisions", sim_err), sim_err

    assert scan_bag(bag).closed
    pairs = read_pairs([bag])
    assert len(pairs) == 300 and not any(pairs.skipped.values()), pairs.summary()
    # every recorded command is the policy's answer to the scan it is paired with
    np.testing.assert_allclose(pairs.y2d, avoid_steer(pairs.d), rtol=0, atol=1e-12)
    assert np.ptp(pairs.d, axis=0).min() > 0.5  # the groups saw near and far
    xy = np.asarray(poses)
    assert np.ptp(xy[:, 0]) > 2.0 or np.ptp(xy[:, 1]) > 2.0  # episodes moved the robot

    # Log times on sim time (issue 15.3): /clock is recorded, and each sonar message is
    # logged within a step of its header stamp, so `ros2 bag play --clock` lines up.
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_JAZZY)
    lags = []
    with Reader(bag) as reader:
        assert "/clock" in {c.topic for c in reader.connections}
        for conn, log_time, raw in reader.messages():
            if conn.topic == "/sonar/s01":
                stamp = store.deserialize_cdr(raw, conn.msgtype).header.stamp
                lags.append(log_time - (stamp.sec * 1_000_000_000 + stamp.nanosec))
    assert len(lags) >= 300
    assert min(lags) >= -300_000_000 and max(lags) < 300_000_000, (min(lags), max(lags))
    assert "recording log times on sim time (/clock)" in err


def test_the_demonstrator_drives_a_lockstep_simulator_on_sim_time(
        ros_domain: int, procs: ProcessLauncher, tmp_path: Path) -> None:
    """use_sim_time:=true: /clock only moves when the demonstrator's command steps the
    simulator, so its timers must not run on that clock (they are on the steady clock)."""
    procs.start([*exe("sim_node"), "--ros-args", "-p", "world:=rooms", "-p", "lockstep:=true",
                 "-p", "use_sim_time:=true"], name="sim_node")
    teleop = procs.start([*exe("teleop"), "--ros-args", "-p", "source:=demonstrator",
                          "-p", "world:=rooms", "-p", "max_steps:=40", "-p", "episode_steps:=15",
                          "-p", f"record:={tmp_path / 'sim_time_bag'}",
                          "-p", "use_sim_time:=true"], name="teleop")
    assert teleop.wait(timeout=120) == 0, teleop.output()[1][-3000:]
    assert "teleop: demonstrator: 40 commands" in teleop.output()[1]
