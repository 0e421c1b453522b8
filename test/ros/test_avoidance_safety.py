"""The avoidance node's guard over real DDS (issue 12): what it must never command.

The node runs with its shipped defaults (the ``default`` rule base, ``safety`` on); the
scans are the integrator's cases -- a blocked front, everything blocked, a wall close
ahead -- published again and again with advancing stamps, as a driver would while the
robot stands there, and every command that comes back is checked.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from functools import partial
from typing import Any

import numpy as np
import pytest
from support.avoidance_probe import Probe, expected_command

from conftest import RosHarness
from fuzzy_avoid.core.constants import TIME_STEP, Y2_MAX
from fuzzy_avoid.files.rulebase_json import load_rulebase

pytestmark = pytest.mark.ros

#: The robot's turn limit (rad/s): 30 deg per 0.3 s step.
TURN_LIMIT = Y2_MAX / TIME_STEP
FREE = 2.3


@pytest.fixture
def start_node(avoidance_nodes: Callable[..., Any]) -> Callable[..., Any]:
    """An in-process avoidance node with this module's defaults; overrides win."""
    return partial(avoidance_nodes, sensor_timeout=10.0)


def _scan(**sonars: float) -> list[float]:
    """Every sonar at FREE but the ones named s01..s24."""
    values = [FREE] * 24
    for name, value in sonars.items():
        values[int(name[1:]) - 1] = value
    return values


def _commands(ros: RosHarness, values: Sequence[float], scans: int = 8) -> list[Any]:
    probe = Probe(ros)
    probe.wait_connected()
    for i in range(scans):
        probe.scan(values, stamp=1.0 + i * TIME_STEP)
        probe.wait_cmds(i + 1)
    return list(probe.cmds)


@pytest.mark.parametrize("blocked", [-math.inf, math.nan, 0.0])
def test_a_blocked_front_never_moves_forward_and_turns(ros: RosHarness, start_node: Any,
                                                       blocked: float) -> None:
    start_node()
    values = _scan(s07=blocked, s08=blocked, s09=blocked)
    # what the rule base alone would do: drive on (the defect this guards against)
    assert expected_command(load_rulebase("default"), values)[0] > 0.1
    cmds = _commands(ros, values)
    assert all(c.linear.x <= 0.0 for c in cmds), [c.linear.x for c in cmds]
    assert all(abs(c.angular.z) > 0.5 for c in cmds), [c.angular.z for c in cmds]
    assert all(abs(c.angular.z) <= TURN_LIMIT + 1e-9 for c in cmds)
    assert len({math.copysign(1.0, c.angular.z) for c in cmds}) == 1  # one side, kept


def test_everything_blocked_means_no_linear_velocity(ros: RosHarness, start_node: Any) -> None:
    start_node()
    cmds = _commands(ros, [-math.inf] * 24)
    assert all(c.linear.x == 0.0 for c in cmds), [c.linear.x for c in cmds]


def test_a_wall_close_ahead_caps_the_speed(ros: RosHarness, start_node: Any) -> None:
    start_node()
    values = _scan(**{f"s{k:02d}": 0.12 for k in range(6, 11)})
    assert expected_command(load_rulebase("default"), values)[0] > 0.1
    cmds = _commands(ros, values)
    assert all(c.linear.x <= 0.10 for c in cmds), [c.linear.x for c in cmds]


def test_random_scans_stay_within_the_turn_limit_and_report_interventions(
        ros: RosHarness, start_node: Any) -> None:
    node = start_node()
    probe = Probe(ros)
    probe.wait_connected()
    rng = np.random.default_rng(7)
    for i in range(40):
        values = rng.uniform(0.05, 2.5, 24)
        values[rng.random(24) < 0.1] = -math.inf
        probe.scan(values.tolist(), stamp=1.0 + i * TIME_STEP)
        probe.wait_cmds(i + 1)
    assert all(math.isfinite(c.linear.x) and abs(c.angular.z) <= TURN_LIMIT + 1e-9
               for c in probe.cmds)
    assert node.interventions > 0 and node.turns > 0


def test_safety_false_serves_the_paper_method_unguarded(ros: RosHarness,
                                                        start_node: Any) -> None:
    start_node(safety=False)
    values = _scan(s07=-math.inf, s08=-math.inf, s09=-math.inf)
    cmd = _commands(ros, values, scans=1)[0]
    lin, ang = expected_command(load_rulebase("default"), values)
    ang = max(-TURN_LIMIT, min(TURN_LIMIT, ang))  # the robot's turn limit holds either way
    assert (cmd.linear.x, cmd.angular.z) == pytest.approx((lin, ang), abs=1e-12)
    assert cmd.linear.x > 0.1


def test_diagnostics_count_the_safety_interventions(ros: RosHarness, start_node: Any) -> None:
    from diagnostic_msgs.msg import DiagnosticArray

    start_node()
    seen: list[Any] = []
    ros.node("diag_listener").create_subscription(DiagnosticArray, "/diagnostics",
                                                  seen.append, 10)
    _commands(ros, _scan(s07=-math.inf, s08=-math.inf, s09=-math.inf), scans=5)

    def safety() -> dict[str, str]:
        for msg in reversed(seen):
            for status in msg.status:
                if status.name == "avoidance: safety":
                    return {kv.key: kv.value for kv in status.values} | {"": status.message}
        return {}

    ros.spin_until(lambda: int(safety().get("safety interventions", "0")) >= 5, timeout=30,
                   what="/diagnostics counting the interventions")
    values = safety()
    assert int(values["turns in place"]) >= 5
    assert values[""] == "turning in place: path ahead blocked"
    assert "safety layer" in values["guard"]


def test_a_stop_the_navigation_asks_for_is_not_turned_into_a_turn(ros: RosHarness,
                                                                  start_node: Any) -> None:
    """At the goal (or with a goal and no odom) the robot stops, even with its front blocked:
    the safety layer's turn in place is for a robot that wants to go forward."""
    node = start_node(goal_tolerance=0.2)
    probe = Probe(ros)
    probe.wait_connected()
    ros.spin_until(lambda: probe.goal_pub.get_subscription_count() > 0, timeout=30,
                   what="the goal subscription")
    probe.odom(0.0, 0.0, 0.0)
    goal = probe.PoseStamped()
    goal.header.frame_id = "odom"
    goal.pose.position.x = 0.05  # within goal_tolerance: arrived at the first decision
    probe.goal_pub.publish(goal)
    ros.spin_until(lambda: node.tracker.goal is not None and node.tracker.pose is not None,
                   timeout=30, what="goal and odom")
    blocked = _scan(s07=-math.inf, s08=-math.inf, s09=-math.inf)
    for i in range(5):
        probe.odom(0.0, 0.0, 0.0)
        probe.scan(blocked, stamp=1.0 + i * TIME_STEP)
        probe.wait_cmds(i + 1)
    assert node.tracker.arrived
    assert all(c.linear.x == 0.0 and c.angular.z == 0.0 for c in probe.cmds), \
        [(c.linear.x, c.angular.z) for c in probe.cmds]
