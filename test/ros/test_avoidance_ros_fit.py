"""The avoidance node in a robot's ROS system (issue 15), over real DDS: a sonar ring under
another topic prefix, and sim time (``use_sim_time``: freshness on ``/clock`` against the
header stamps, not on the wall clock)."""

from __future__ import annotations

import time
from collections.abc import Callable
from functools import partial
from typing import Any

import pytest
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Range
from support.avoidance_probe import Probe, expected_command

from conftest import RosHarness
from fuzzy_avoid.core.constants import TIME_STEP
from fuzzy_avoid.files.rulebase_json import load_rulebase
from fuzzy_avoid.ros.qos import SENSOR_PUB_QOS

pytestmark = pytest.mark.ros


@pytest.fixture
def start_node(avoidance_nodes: Callable[..., Any]) -> Callable[..., Any]:
    """An in-process avoidance node with this module's defaults; overrides win."""
    return partial(avoidance_nodes, rule_base="paper-initial", safety=False)


def test_a_sonar_ring_under_another_prefix(ros: RosHarness, start_node: Any) -> None:
    node = start_node(sonar_prefix="ring", sensor_timeout=10.0)
    assert node.topics[0] == "/ring/s01" and node.topics[-1] == "/ring/s24"
    probe = Probe(ros)  # listens to cmd_vel; its own sonar topics are not read
    side = ros.node("ring_driver")
    pubs = [side.create_publisher(Range, f"ring/s{k:02d}", SENSOR_PUB_QOS)
            for k in range(1, 25)]
    ros.spin_until(lambda: all(p.get_subscription_count() > 0 for p in pubs), timeout=30,
                   what="the node's ring subscriptions")
    values = [1.5] * 24
    values[7] = 0.4
    for k, pub in enumerate(pubs):
        msg = Range(range=values[k], min_range=0.1, max_range=2.1)
        msg.header.frame_id = f"sonar_{k + 1:02d}"
        msg.header.stamp.sec = 5
        pub.publish(msg)
    probe.wait_cmds(1)
    lin, ang = expected_command(load_rulebase("paper-initial"), values)
    assert (probe.cmds[0].linear.x, probe.cmds[0].angular.z) == pytest.approx((lin, ang))
    # the default topics are not read
    probe.scan([1.5] * 24, stamp=6.0)
    ros.spin_for(0.5)
    assert len(probe.cmds) == 1


def test_on_sim_time_freshness_follows_the_clock_not_the_wall(ros: RosHarness,
                                                              start_node: Any) -> None:
    node = start_node(use_sim_time=True, sensor_timeout=0.9)
    clock_pub = ros.node("sim_clock").create_publisher(Clock, "/clock", 10)
    probe = Probe(ros)
    probe.wait_connected()
    t = 100.0

    ticked = [0.0]

    def tick(seconds: float) -> None:
        ticked[0] = time.monotonic()
        msg = Clock()
        msg.clock.sec, msg.clock.nanosec = int(seconds), round(seconds % 1 * 1e9)
        clock_pub.publish(msg)

    def clock_at(seconds: float) -> bool:
        return abs(node.clock.now()[0] - seconds) < 1e-6

    ros.spin_until(lambda: clock_pub.get_subscription_count() > 0, timeout=30,
                   what="the node's /clock subscription")
    # a lockstep simulator: clock and scan advance together, one command per scan
    for i in range(3):
        tick(t)
        ros.spin_until(partial(clock_at, t), timeout=30, what=f"the node's clock at {t}")
        probe.scan([1.5] * 24, stamp=t)
        probe.wait_cmds(i + 1)
        assert probe.cmds[i].linear.x > 0
        t += TIME_STEP
    # the clock stands still: sim time stops every staleness check that runs on it, so the
    # wall says when /clock has stopped -- sensor_timeout after its last tick
    n = len(probe.cmds)
    ros.spin_until(lambda: node.stops > 0, timeout=30, what="a stop for a /clock that stopped")
    assert time.monotonic() - ticked[0] >= 0.9
    assert all(c.linear.x == 0.0 and c.angular.z == 0.0 for c in probe.cmds[n:])
    assert len(probe.cmds) > n
    # the clock moves on past sensor_timeout without a scan: the robot is stopped
    tick(t + 1.5)
    ros.spin_until(lambda: len(probe.cmds) > n and probe.cmds[-1].linear.x == 0.0,
                   timeout=30, what="the watchdog's zero command on sim time")
    assert probe.cmds[-1].angular.z == 0.0
    # a scan whose stamps are 1.5 s old on the clock is not driven on
    m = len(probe.cmds)
    probe.scan([1.5] * 24, stamp=t)
    ros.spin_until(lambda: len(probe.cmds) > m, timeout=30, what="an answer to an old scan")
    assert all(c.linear.x == 0.0 and c.angular.z == 0.0 for c in probe.cmds[m:])
