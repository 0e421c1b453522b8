"""Issue 20, time that jumps, over real DDS: the avoidance node on ``use_sim_time`` when its
clock jumps back, goes to 0 or stops.

A probe plays a lockstep simulator: it ticks ``/clock`` and publishes the scan of that
time, one command per scan.  Then the clock misbehaves and the sonars fall silent, as
they do when a simulator restarts or its clock bridge dies.  The node must stop the robot
at once (the jump) or within sensor_timeout (a clock that stands: only the wall can tell),
forget its filter's history, and drive again only on fresh scans of the new time line.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from functools import partial
from typing import Any

import pytest
from rosgraph_msgs.msg import Clock
from support.avoidance_probe import Probe

from conftest import RosHarness
from fuzzy_avoid.core.constants import TIME_STEP

pytestmark = pytest.mark.ros

FREE = [2.3] * 24


class SimClock:
    """A /clock publisher and the node's view of it."""

    def __init__(self, ros: RosHarness, node: Any) -> None:
        self.ros = ros
        self.node = node
        self.pub = ros.node("sim_clock").create_publisher(Clock, "/clock", 10)
        ros.spin_until(lambda: self.pub.get_subscription_count() > 0, timeout=30,
                       what="the node's /clock subscription")

    def tick(self, seconds: float) -> None:
        msg = Clock()
        total = round(seconds * 1e9)
        msg.clock.sec, msg.clock.nanosec = total // 1_000_000_000, total % 1_000_000_000
        self.pub.publish(msg)
        self.ros.spin_until(partial(self._at, seconds), timeout=30,
                            what=f"the node's clock at {seconds}")

    def _at(self, seconds: float) -> bool:
        return abs(self.node.node.get_clock().now().nanoseconds * 1e-9 - seconds) < 1e-6


def _drive(probe: Probe, clock: SimClock, t: float, steps: int) -> float:
    """Lockstep: tick, scan, answer; ``steps`` times.  The next time."""
    for _ in range(steps):
        clock.tick(t)
        n = len(probe.cmds)
        probe.scan(FREE, stamp=t)
        probe.wait_cmds(n + 1)
        t += TIME_STEP
    return t


def _zero(cmd: Any) -> bool:
    return cmd.linear.x == 0.0 and cmd.angular.z == 0.0


@pytest.fixture
def on_sim_time(ros: RosHarness, avoidance_nodes: Callable[..., Any]) -> tuple[Any, Probe,
                                                                               SimClock]:
    node = avoidance_nodes(use_sim_time=True)
    clock = SimClock(ros, node)
    probe = Probe(ros)
    probe.wait_connected()
    return node, probe, clock


@pytest.mark.parametrize("to", ["30 s back", "0"])
def test_a_clock_that_jumps_back_stops_the_robot_at_once_and_forgets(
        ros: RosHarness, on_sim_time: tuple[Any, Probe, SimClock], to: str) -> None:
    """It used to go on with the last command, forward, for 30.8 s: the stamps of the old
    time line looked fresh until the clock caught up.  Now the jump stops the robot at once
    and resets the filter's history; silent sonars keep it stopped."""
    node, probe, clock = on_sim_time
    t = _drive(probe, clock, 100.0, 6)
    assert probe.cmds[-1].linear.x > 0.1  # driving forward
    n = len(probe.cmds)
    back = t - 30.0 if to == "30 s back" else 0.0
    msg = Clock()
    total = round(back * 1e9)
    msg.clock.sec, msg.clock.nanosec = total // 1_000_000_000, total % 1_000_000_000
    clock.pub.publish(msg)  # and the sonars fall silent
    ros.spin_until(lambda: len(probe.cmds) > n and _zero(probe.cmds[-1]), timeout=20,
                   what="a stop after the clock jumped")
    assert all(_zero(c) for c in probe.cmds[n:])
    assert int(node.step.guard._blocks.seen[0]) == 0  # the history is forgotten
    ros.spin_for(2.0)  # silent: stopped it stays
    assert all(_zero(c) for c in probe.cmds[n:])
    assert node.stops > 0


def test_after_a_jump_fresh_scans_of_the_new_time_line_drive_again(
        ros: RosHarness, on_sim_time: tuple[Any, Probe, SimClock]) -> None:
    """A simulator that restarts its clock goes on: scans stamped on the new time line are
    fresh again (free space confirmed anew first)."""
    _node, probe, clock = on_sim_time
    t = _drive(probe, clock, 100.0, 5)
    n = len(probe.cmds)
    _drive(probe, clock, 10.0, 6)
    new = probe.cmds[n:]
    assert _zero(new[0])  # the jump: stopped, the history forgotten
    assert all(c.linear.x == 0.0 for c in new[:3])  # confirming free space again
    assert new[-1].linear.x > 0.1
    assert t > 10.0


def test_a_clock_that_stands_while_a_scan_is_repeated_stops_the_robot(
        ros: RosHarness, on_sim_time: tuple[Any, Probe, SimClock]) -> None:
    """/clock stands while the last scan keeps coming, stamp and all -- a lockstep
    simulator that waits for a command it never got re-publishes its scan.  On the
    standing clock nothing ever gets old, so only the wall can tell: the robot is stopped
    sensor_timeout after the last tick (and in lockstep that zero command steps the
    simulator again)."""
    node, probe, clock = on_sim_time
    t = _drive(probe, clock, 50.0, 6) - TIME_STEP
    assert probe.cmds[-1].linear.x > 0.1
    ticked = time.monotonic()
    n = len(probe.cmds)
    end = time.monotonic() + 30.0
    while not (len(probe.cmds) > n and _zero(probe.cmds[-1])):
        assert time.monotonic() < end, "no stop for a /clock that stood"
        probe.scan(FREE, stamp=t)  # the same scan again
        ros.spin_for(0.1)
    assert time.monotonic() - ticked >= 0.9  # sensor_timeout on the wall, not before
    assert node.stops > 0
