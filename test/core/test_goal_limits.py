"""Issue 21's goal row, without ROS: absurd goals are refused, goal logs are throttled."""

from __future__ import annotations

import itertools
import math

import pytest

from fuzzy_avoid.core.goal_tracker import GOAL_LOG_PERIOD, MAX_GOAL_DISTANCE, GoalTracker
from fuzzy_avoid.core.navigator import NavigatorParams


def _tracker() -> GoalTracker:
    return GoalTracker(NavigatorParams(), pose_timeout=1.0)


@pytest.mark.parametrize(("x", "y", "why"), [
    (1e308, 1e308, "beyond 1e+06 m"),
    (math.inf, 0.0, "non-finite"),
    (math.nan, 1.0, "non-finite"),
    (0.0, -MAX_GOAL_DISTANCE * 1.01, "beyond 1e+06 m"),
])
def test_absurd_goals_are_refused_and_the_current_goal_kept(x: float, y: float,
                                                            why: str) -> None:
    t = _tracker()
    assert t.set_goal(3.0, 4.0, "", now=0.0) is None
    problem = t.set_goal(x, y, "", now=1.0)
    assert problem is not None and why in problem
    assert t.goal == (3.0, 4.0)


def test_a_far_but_sane_goal_is_accepted() -> None:
    t = _tracker()
    assert t.set_goal(0.9 * MAX_GOAL_DISTANCE, 0.0, "odom", now=0.0) is None


def test_goals_are_logged_at_most_once_a_period_with_the_count_of_the_others() -> None:
    t = _tracker()
    logged = []
    rate = 380.0  # goals per second, as in the issue
    for i in range(int(3 * rate)):
        now = i / rate
        assert t.set_goal(1.0 + i * 1e-3, 2.0, "", now) is None
        due = t.goal_log_due(now)
        if due is not None:
            logged.append((now, due))
    assert len(logged) == math.ceil(3 / GOAL_LOG_PERIOD)
    assert logged[0] == (0.0, 0)
    assert all(b[0] - a[0] >= GOAL_LOG_PERIOD for a, b in itertools.pairwise(logged))
    assert sum(n for _, n in logged) + len(logged) <= int(3 * rate)
