"""Issue 21's goal row over ROS: 380 goals/s to a real avoidance process give a few log
lines, not 380 a second, and a goal at (1e308, 1e308) is refused with a warning."""

from __future__ import annotations

import time

import pytest

from conftest import ProcessLauncher, RosHarness, exe

pytestmark = pytest.mark.ros


def test_a_goal_flood_is_logged_throttled_and_an_absurd_goal_refused(
        ros: RosHarness, procs: ProcessLauncher) -> None:
    from geometry_msgs.msg import PoseStamped

    from fuzzy_avoid.ros.qos import POSE_QOS

    proc = procs.start([*exe("avoidance")], name="avoidance")
    node = ros.node("goal_flood")
    pub = node.create_publisher(PoseStamped, "goal_pose", POSE_QOS)
    ros.spin_until(lambda: pub.get_subscription_count() > 0, timeout=60,
                   what="the avoidance node's goal_pose subscription")
    sent = 0
    start = time.monotonic()
    while time.monotonic() - start < 2.0:  # 380 goals a second for two seconds
        goal = PoseStamped()
        goal.pose.position.x, goal.pose.position.y = 1.0 + sent * 1e-3, 2.0
        pub.publish(goal)
        sent += 1
        time.sleep(max(0.0, start + sent / 380.0 - time.monotonic()))
    absurd = PoseStamped()
    absurd.pose.position.x = absurd.pose.position.y = 1e308
    pub.publish(absurd)
    ros.spin_until(lambda: "beyond 1e+06 m" in proc.output()[1], timeout=60,
                   what="the warning about the absurd goal")
    proc.stop()
    err = proc.output()[1]
    logged = [ln for ln in err.splitlines() if "navigating to goal" in ln]
    assert sent >= 700
    assert 1 <= len(logged) <= 4, logged  # one a second (GOAL_LOG_PERIOD), not one a goal
    assert "goals since the last one logged" in err
    warnings = [ln for ln in err.splitlines() if "ignored a goal at (1e+308, 1e+308)" in ln]
    assert len(warnings) == 1 and "WARN" in warnings[0]
    assert "Traceback" not in err
