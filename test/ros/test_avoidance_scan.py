"""The avoidance node on a lidar (issue 15.2): ``input:=scan`` reads one sensor_msgs/LaserScan,
binned into the 24 sonar cones, and answers each scan like a complete sonar scan; a scan
that stops coming stops the robot; a lidar off the robot centre is placed by its pose.
Real DDS: the node is the installed executable, the lidar a node of this test."""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np
import pytest

from conftest import ProcessLauncher, RosHarness, exe
from fuzzy_avoid.core.constants import TIME_STEP
from fuzzy_avoid.core.laserscan import scan_to_sonar
from fuzzy_avoid.core.sensing import group_distances
from fuzzy_avoid.files.rulebase_json import load_rulebase

pytestmark = pytest.mark.ros

BEAMS = 360
ANGLE_MIN = -math.pi
INCREMENT = 2 * math.pi / BEAMS


class Lidar:
    """A LaserScan publisher and a cmd_vel listener."""

    def __init__(self, ros: RosHarness) -> None:
        from geometry_msgs.msg import Twist
        from sensor_msgs.msg import LaserScan

        from fuzzy_avoid.ros.qos import CMD_QOS, SENSOR_PUB_QOS

        self.ros = ros
        self.LaserScan = LaserScan
        self.node = ros.node("lidar")
        self.pub = self.node.create_publisher(LaserScan, "scan", SENSOR_PUB_QOS)
        self.cmds: list[Any] = []
        self.node.create_subscription(Twist, "cmd_vel", self.cmds.append, CMD_QOS)

    def publish(self, ranges: np.ndarray, frame: str = "base_link") -> None:
        msg = self.LaserScan(angle_min=ANGLE_MIN, angle_max=ANGLE_MIN + INCREMENT * (BEAMS - 1),
                             angle_increment=INCREMENT, range_min=0.05, range_max=8.0)
        msg.header.stamp = self.node.get_clock().now().to_msg()
        msg.header.frame_id = frame
        msg.ranges = [float(r) for r in ranges]
        self.pub.publish(msg)

    def publish_until(self, ranges: np.ndarray, condition: Any, what: str,
                      frame: str = "base_link", timeout: float = 60.0) -> None:
        end = time.monotonic() + timeout
        while not condition():
            assert time.monotonic() < end, (
                f"timed out after {timeout} s waiting for {what}; last commands "
                f"{[(c.linear.x, c.angular.z) for c in self.cmds[-3:]]}")
            self.publish(ranges, frame)
            self.ros.spin_for(0.1)


def _room(half: float, ahead: float | None = None) -> np.ndarray:
    """Ranges from the centre of a square room of half-width ``half``; optionally a wall
    ``ahead`` m in front (perpendicular to x)."""
    a = ANGLE_MIN + INCREMENT * np.arange(BEAMS)
    c, s = np.abs(np.cos(a)), np.abs(np.sin(a))
    with np.errstate(divide="ignore"):
        r = np.minimum(half / np.where(c > 0, c, 1e-12), half / np.where(s > 0, s, 1e-12))
        if ahead is not None:
            front = np.cos(a) > 0
            r = np.where(front, np.minimum(r, ahead / np.maximum(np.cos(a), 1e-12)), r)
    return r


def _expected(ranges: np.ndarray, origin: tuple[float, float, float] = (0, 0, 0)) -> tuple:
    rb = load_rulebase("paper-initial")
    raw = np.asarray(ranges, dtype=np.float32).astype(np.float64)
    f32 = [float(np.float32(v)) for v in (ANGLE_MIN, INCREMENT, 0.05, 8.0)]  # the msg's floats
    readings = scan_to_sonar(raw, *f32, origin=origin)
    d, _ = group_distances(readings, unusable="very_near")
    speed, steer = rb.infer(d)
    return float(speed), float(steer) / TIME_STEP


def _start(procs: ProcessLauncher, *params: str) -> Any:
    args = [a for p in params for a in ("-p", p)]
    # safety:=false: the commands are compared with the rule base's on the binned cones
    return procs.start([*exe("avoidance"), "--ros-args", "-p", "rule_base:=paper-initial",
                        "-p", "input:=scan", "-p", "safety:=false", *args],
                       name="avoidance-scan")


def test_each_scan_is_one_decision_from_the_binned_cones(
        ros: RosHarness, procs: ProcessLauncher) -> None:
    proc = _start(procs)
    lidar = Lidar(ros)
    ros.spin_until(lambda: lidar.pub.get_subscription_count() > 0, timeout=60,
                   what="the avoidance node's scan subscription")
    for ranges in (_room(1.5), _room(1.5, ahead=0.5), _room(3.0, ahead=1.0)):
        want = _expected(ranges)
        lidar.publish_until(ranges, lambda w=want: any(  # type: ignore[misc]
            (c.linear.x, c.angular.z) == pytest.approx(w, abs=1e-9) for c in lidar.cmds),
            f"the command {want}")
    assert proc.stop() == 0
    _, err = proc.output()
    assert "LaserScan on /scan" in err and "Traceback" not in err


def test_a_lidar_that_stops_stops_the_robot(ros: RosHarness, procs: ProcessLauncher) -> None:
    proc = _start(procs, "sensor_timeout:=0.6")
    lidar = Lidar(ros)
    ros.spin_until(lambda: lidar.pub.get_subscription_count() > 0, timeout=60,
                   what="the avoidance node's scan subscription")
    lidar.publish_until(_room(1.5), lambda: any(c.linear.x > 0 for c in lidar.cmds),
                        "a forward command")
    n = len(lidar.cmds)
    ros.spin_until(lambda: any(c.linear.x == 0.0 and c.angular.z == 0.0
                               for c in lidar.cmds[n:]), timeout=30, what="the watchdog stop")
    assert proc.stop() == 0
    assert "stale: /scan" in proc.output()[1]


def test_an_offset_lidar_is_placed_by_its_pose_and_an_unplaced_frame_is_named(
        ros: RosHarness, procs: ProcessLauncher) -> None:
    origin = (0.1, -0.05, 0.3)
    proc = _start(procs, f"scan_x:={origin[0]}", f"scan_y:={origin[1]}",
                  f"scan_yaw:={origin[2]}")
    lidar = Lidar(ros)
    ros.spin_until(lambda: lidar.pub.get_subscription_count() > 0, timeout=60,
                   what="the avoidance node's scan subscription")
    ranges = _room(1.2, ahead=0.6)
    want = _expected(ranges, origin)
    assert want != pytest.approx(_expected(ranges), abs=1e-6)  # the pose matters here
    lidar.publish_until(ranges, lambda: any(
        (c.linear.x, c.angular.z) == pytest.approx(want, abs=1e-9) for c in lidar.cmds),
        "the command of the offset lidar", frame="laser")
    assert proc.stop() == 0
    assert "frame_id 'laser'" not in proc.output()[1]  # placed: nothing to warn about

    proc = _start(procs)
    lidar.publish_until(ranges, lambda: "frame_id 'laser'" in proc.output()[1],
                        "the warning about an unplaced lidar frame", frame="laser")
    assert proc.stop() == 0
