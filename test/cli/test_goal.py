"""`fuzzy-avoid goal X Y`: one PoseStamped on goal_pose over real DDS, or a clear refusal."""

from __future__ import annotations

import math
from typing import Any

import pytest

from conftest import ProcessLauncher, RosHarness, exe

pytestmark = pytest.mark.ros


def test_goal_reaches_a_subscriber(ros: RosHarness, procs: ProcessLauncher) -> None:
    from geometry_msgs.msg import PoseStamped

    from fuzzy_avoid.ros.qos import POSE_QOS

    got: list[Any] = []
    node = ros.node("goal_listener", namespace="/robot1")
    node.create_subscription(PoseStamped, "goal_pose", got.append, POSE_QOS)
    proc = procs.start([*exe("fuzzy-avoid"), "goal", "1.5", "-2", "--frame", "odom",
                        "--yaw", "90", "--topic", "/robot1/goal_pose", "--timeout", "30"],
                       name="goal")
    ros.spin_until(lambda: bool(got), timeout=30.0, what="the goal")
    assert proc.wait(timeout=30.0) == 0, proc.output()
    msg = got[0]
    assert msg.header.frame_id == "odom"
    assert (msg.pose.position.x, msg.pose.position.y) == (1.5, -2.0)
    assert 2 * math.atan2(msg.pose.orientation.z, msg.pose.orientation.w) == pytest.approx(
        math.pi / 2)
    assert len(got) == 1
    assert "sent on /robot1/goal_pose to 1 subscriber" in proc.output()[1]


def test_goal_without_a_subscriber_says_so(ros_domain: int, procs: ProcessLauncher) -> None:
    proc = procs.start([*exe("fuzzy-avoid"), "goal", "1", "2", "--timeout", "1"], name="goal")
    assert proc.wait(timeout=30.0) == 1
    err = proc.output()[1]
    assert "no subscriber on /goal_pose after 1 s" in err and "nothing was sent" in err
    assert "Traceback" not in err


def test_goal_rejects_a_non_finite_coordinate(ros_domain: int,
                                              procs: ProcessLauncher) -> None:
    proc = procs.start([*exe("fuzzy-avoid"), "goal", "nan", "2"], name="goal")
    assert proc.wait(timeout=30.0) == 1
    assert "x must be a finite number" in proc.output()[1]
