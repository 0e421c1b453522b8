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

    from fuzzy_avoid.bags import read_pairs
    from fuzzy_avoid.ros_common import SENSOR_SUB_QOS
    from teleop.bagtools import scan_bag
    from teleop.demonstrator import avoid_steer

    poses: list[tuple[float, float]] = []
    listener = ros.node("odom_listener")
    listener.create_subscription(
        Odometry, "odom", lambda m: poses.append((m.pose.pose.position.x,
                                                  m.pose.pose.position.y)), SENSOR_SUB_QOS)
    sim = procs.start([*exe("sim_node"), "--ros-args", "-p", "world:=rooms",
                       "-p", "lockstep:=true", "-p", "start:=corridor"], name="sim_node")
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
