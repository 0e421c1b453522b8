"""The avoidance node's navigation state (core.goal_tracker) without ROS."""

from __future__ import annotations

import math

import pytest

from fuzzy_avoid.core.goal_tracker import GoalTracker
from fuzzy_avoid.core.navigator import NavigatorParams

FREE = [math.inf] * 24


def _tracker() -> GoalTracker:
    return GoalTracker(NavigatorParams(goal_tolerance=0.2), pose_timeout=0.9)


def test_without_a_goal_the_avoidance_command_passes_through() -> None:
    t = _tracker()
    d = t.decide(FREE, 0.15, -0.1, now=0.0)
    assert (d.speed, d.steer, d.arrived, d.problem) == (0.15, -0.1, False, None)


def test_a_goal_needs_a_recent_pose() -> None:
    t = _tracker()
    assert t.set_goal(3.0, 0.0, "odom", now=0.0) is None
    assert t.decide(FREE, 0.15, 0.0, now=0.0).problem  # no pose yet: held
    assert t.set_pose(0.0, 0.0, 0.0, "odom", now=1.0)
    d = t.decide(FREE, 0.15, 0.0, now=1.5)
    assert d.problem is None and d.speed == pytest.approx(0.15) and d.steer == 0.0
    stale = t.decide(FREE, 0.15, 0.0, now=2.0)  # 1.0 s after the pose
    assert (stale.speed, stale.steer) == (0.0, 0.0) and stale.problem


def test_arrival_is_reported_once_then_the_robot_stays_stopped() -> None:
    t = _tracker()
    t.set_pose(0.0, 0.0, 0.0, "odom", now=0.0)
    t.set_goal(1.0, 0.0, "", now=0.0)
    for i, x in enumerate((0.3, 0.6, 0.85), start=1):
        t.set_pose(x, 0.0, 0.0, "odom", now=0.1 * i)
    first = t.decide(FREE, 0.15, 0.0, now=0.35)
    assert first.arrived and (first.speed, first.steer) == (0.0, 0.0)
    assert t.path == pytest.approx(0.85)
    again = t.decide(FREE, 0.15, 0.3, now=0.4)
    assert not again.arrived and (again.speed, again.steer) == (0.0, 0.0)
    t.set_pose(0.9, 0.0, 0.0, "odom", now=0.5)
    assert t.path == pytest.approx(0.85)  # no path is metered after arrival


def test_goals_in_other_frames_or_not_finite_are_refused() -> None:
    t = _tracker()
    assert "frame 'camera'" in (t.set_goal(1.0, 0.0, "camera", now=0.0) or "")
    assert "non-finite" in (t.set_goal(math.nan, 0.0, "map", now=0.0) or "")
    assert t.goal is None
    t.set_pose(0.0, 0.0, 0.0, "robot1/odom", now=0.0)
    assert t.set_goal(1.0, 0.0, "robot1/odom", now=0.0) is None  # odometry's own frame
    assert not t.set_pose(math.inf, 0.0, 0.0, "odom", now=0.1)  # ignored
    assert t.pose == (0.0, 0.0, 0.0)
