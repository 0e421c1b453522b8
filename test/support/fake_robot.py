"""A robot played from the test process: 24 sonars + odom out, cmd_vel in (over DDS)."""

from __future__ import annotations

import time
from collections.abc import Sequence

from conftest import RosHarness


class FakeScanner:
    """24 sonars + odom, one scan of common stamp every 1/rate s, from a harness node."""

    def __init__(self, ros: RosHarness, rate: float = 10.0, ranges: Sequence[float] = ()) -> None:
        from nav_msgs.msg import Odometry
        from sensor_msgs.msg import Range

        from fuzzy_avoid.core.interfaces import ODOM, SONAR_TOPICS
        from fuzzy_avoid.ros.qos import SENSOR_PUB_QOS

        self.node = ros.node("fake_robot")
        self._Range, self._Odometry = Range, Odometry
        self.pubs = [self.node.create_publisher(Range, t, SENSOR_PUB_QOS) for t in SONAR_TOPICS]
        self.odom = self.node.create_publisher(Odometry, ODOM, SENSOR_PUB_QOS)
        self.ranges = list(ranges) or [0.6 + 0.05 * k for k in range(24)]
        self.sent: list[tuple[int, str]] = []  # (wall time ns at publish, topic)
        self.scans = 0
        self.enabled = True
        self.timer = self.node.create_timer(1.0 / rate, self.publish_scan)

    def publish_scan(self) -> None:
        if not self.enabled:
            return
        self.scans += 1
        stamp = self.node.get_clock().now().to_msg()
        for k, pub in enumerate(self.pubs):
            msg = self._Range(radiation_type=0, field_of_view=0.2618, min_range=0.1,
                              max_range=2.1, range=float(self.ranges[k]))
            msg.header.stamp = stamp
            msg.header.frame_id = f"sonar_{k + 1:02d}"
            pub.publish(msg)
            self.sent.append((time.time_ns(), pub.topic_name))
        odom = self._Odometry()
        odom.header.stamp = stamp
        odom.header.frame_id = "odom"
        odom.pose.pose.orientation.w = 1.0
        self.odom.publish(odom)
        self.sent.append((time.time_ns(), self.odom.topic_name))


class CmdListener:
    """cmd_vel as the robot sees it: decoded values and the raw CDR bytes."""

    def __init__(self, ros: RosHarness) -> None:
        from geometry_msgs.msg import Twist

        from fuzzy_avoid.ros.qos import CMD_QOS

        self.node = ros.node("cmd_listener")
        self.values: list[tuple[float, float]] = []
        self.raw: list[bytes] = []
        self.sub = self.node.create_subscription(
            Twist, "cmd_vel", lambda m: self.values.append((m.linear.x, m.angular.z)), CMD_QOS)
        self.raw_sub = self.node.create_subscription(
            Twist, "cmd_vel", lambda b: self.raw.append(bytes(b)), CMD_QOS, raw=True)
