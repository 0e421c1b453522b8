"""What the avoidance node reports: /diagnostics gives its decision rate as it is (3.3 per
second at ΔT = 0.3 s), not the whole number of decisions that fell into the last 1-s tick
(3.0 or 4.0); with a lidar its log speaks of the scan, not of sonars."""

from __future__ import annotations

import time
from typing import Any

import pytest
from support.avoidance_probe import Probe

from conftest import ProcessLauncher, RosHarness, exe
from fuzzy_avoid.core.constants import TIME_STEP
from fuzzy_avoid.ros.rate import EventRate


@pytest.mark.parametrize("phase", [0.0, 0.05, 0.15, 0.29])
def test_a_steady_rate_is_reported_exactly_at_any_phase(phase: float) -> None:
    rate = EventRate(window=10.0)
    for k in range(60):
        rate.tick(0.3 * k)
        now = 0.3 * k + phase
        if k >= 4:
            assert rate.per_second(now) == pytest.approx(1 / 0.3), (k, phase)


def test_a_stop_shows_at_once_and_ends_at_zero() -> None:
    rate = EventRate(window=10.0)
    for k in range(40):
        rate.tick(0.3 * k)
    last = 0.3 * 39
    assert rate.per_second(last + 2.0) < 3.0  # two seconds without a decision
    assert rate.per_second(last + 10.5) == 0.0


@pytest.mark.ros
def test_diagnostics_rate_of_a_node_deciding_every_time_step(
        ros: RosHarness, avoidance_nodes: Any) -> None:
    from diagnostic_msgs.msg import DiagnosticArray

    avoidance_nodes(rule_base="paper-initial")
    seen: list[Any] = []
    ros.node("diag_listener").create_subscription(DiagnosticArray, "/diagnostics",
                                                  seen.append, 10)
    probe = Probe(ros)
    probe.wait_connected(timeout=60.0)
    t0 = time.monotonic()
    k = 0
    n0 = len(seen)
    while len(seen) < n0 + 4 or k < 12:  # a scan every TIME_STEP on a fixed schedule
        if time.monotonic() >= t0 + k * TIME_STEP:
            probe.scan([1.2] * 24, stamp=1.0 + k * TIME_STEP)
            k += 1
        ros.spin_for(0.01)
    status = {s.name: s for s in seen[-1].status}
    values = dict((kv.key, kv.value) for kv in status["avoidance: decisions"].values)
    assert float(values["decisions per second"]) == pytest.approx(1 / TIME_STEP, abs=0.25)


@pytest.mark.ros
def test_with_a_lidar_the_log_speaks_of_the_scan(ros: RosHarness,
                                                 procs: ProcessLauncher) -> None:
    from sensor_msgs.msg import LaserScan

    from fuzzy_avoid.ros.qos import SENSOR_PUB_QOS

    proc = procs.start([*exe("avoidance"), "--ros-args", "-p", "rule_base:=paper-initial",
                        "-p", "input:=scan", "-p", "sensor_timeout:=0.6"], name="avoidance")
    node = ros.node("lidar")
    pub = node.create_publisher(LaserScan, "scan", SENSOR_PUB_QOS)
    ros.spin_until(lambda: pub.get_subscription_count() > 0, timeout=60,
                   what="the avoidance node's scan subscription")

    def publish_for(seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            msg = LaserScan(angle_min=-3.14, angle_max=3.13, angle_increment=0.0175,
                            range_min=0.05, range_max=8.0, ranges=[1.5] * 359)
            msg.header.stamp = node.get_clock().now().to_msg()
            msg.header.frame_id = "base_link"
            pub.publish(msg)
            ros.spin_for(0.1)

    publish_for(1.0)
    ros.spin_until(lambda: "older than sensor_timeout" in proc.output()[1], timeout=30,
                   what="the watchdog's log line")
    publish_for(1.0)
    ros.spin_until(lambda: "fresh again" in proc.output()[1], timeout=30,
                   what="the resume log line")
    assert proc.stop() == 0
    err = proc.output()[1]
    assert "scan data older than sensor_timeout" in err and "the scan fresh again" in err
    assert "sonar data" not in err and "all sonars" not in err
