"""A robot played from the test process for the avoidance node: sonars, odom, goals in;
cmd_vel (Twist or TwistStamped) and goal_reached out."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from conftest import RosHarness
from fuzzy_avoid.core.constants import TIME_STEP
from fuzzy_avoid.core.interfaces import AVOIDANCE_RELOAD, SONAR_FRAMES, SONAR_TOPICS
from fuzzy_avoid.core.sensing import group_distances


def expected_command(rb: Any, ranges: Sequence[float]) -> tuple[float, float]:
    """(linear.x, angular.z) the node must publish for one raw scan, without a goal.

    ``Range.range`` is a float32: the node sees the readings rounded to float32.
    """
    raw = np.asarray(ranges, dtype=np.float32).astype(np.float64)
    d, _ = group_distances(raw, unusable="very_near")
    speed, steer = rb.infer(d)
    return float(speed), float(steer) / TIME_STEP


class Probe:
    """A node that plays the robot: 24 sonar publishers, odom, goal; listens to cmd_vel."""

    def __init__(self, ros: RosHarness, stamped: bool = False) -> None:
        from geometry_msgs.msg import PoseStamped, Twist, TwistStamped
        from nav_msgs.msg import Odometry
        from rcl_interfaces.srv import SetParameters
        from sensor_msgs.msg import Range
        from std_srvs.srv import Trigger

        from fuzzy_avoid.ros.qos import CMD_QOS, POSE_QOS, SENSOR_PUB_QOS

        self.ros = ros
        self.Range = Range
        self.node = ros.node("probe")
        self.pubs = [self.node.create_publisher(Range, t, SENSOR_PUB_QOS) for t in SONAR_TOPICS]
        self.odom_pub = self.node.create_publisher(Odometry, "odom", SENSOR_PUB_QOS)
        self.goal_pub = self.node.create_publisher(PoseStamped, "goal_pose", POSE_QOS)
        self.cmds: list[Twist] = []
        self.stamped_cmds: list[TwistStamped] = []
        self.reached: list[PoseStamped] = []
        if stamped:
            def on_stamped(msg: TwistStamped) -> None:
                self.stamped_cmds.append(msg)
                self.cmds.append(msg.twist)

            self.node.create_subscription(TwistStamped, "cmd_vel", on_stamped, CMD_QOS)
        else:
            self.node.create_subscription(Twist, "cmd_vel", self.cmds.append, CMD_QOS)
        self.params = self.node.create_client(SetParameters, "avoidance/set_parameters")
        self.SetParameters = SetParameters
        self.node.create_subscription(PoseStamped, "goal_reached", self.reached.append, POSE_QOS)
        self.reload = self.node.create_client(Trigger, AVOIDANCE_RELOAD)
        self.Odometry, self.PoseStamped, self.Trigger = Odometry, PoseStamped, Trigger

    def wait_connected(self, timeout: float = 30.0) -> None:
        self.ros.spin_until(
            lambda: all(p.get_subscription_count() > 0 for p in self.pubs)
            and self.node.count_publishers("cmd_vel") > 0,
            timeout=timeout, what="the avoidance node's subscriptions",
        )

    def scan(self, values: Sequence[float], stamp: float,
             frames: Sequence[str] | None = None, skip: Sequence[int] = ()) -> None:
        sec = math.floor(stamp)
        for k, value in enumerate(values):
            if k + 1 in skip:
                continue
            msg = self.Range(radiation_type=0, field_of_view=0.2618, min_range=0.1,
                             max_range=2.1, range=float(value))
            msg.header.stamp.sec = int(sec)
            msg.header.stamp.nanosec = round((stamp - sec) * 1e9) % 1_000_000_000
            msg.header.frame_id = frames[k] if frames else SONAR_FRAMES[k]
            self.pubs[k].publish(msg)

    def wait_cmds(self, n: int, timeout: float = 30.0) -> None:
        self.ros.spin_until(lambda: len(self.cmds) >= n, timeout=timeout,
                            what=f"{n} cmd_vel messages (got {len(self.cmds)})")

    def odom(self, x: float, y: float, yaw: float) -> None:
        msg = self.Odometry()
        msg.header.frame_id = "odom"
        msg.pose.pose.position.x, msg.pose.pose.position.y = x, y
        msg.pose.pose.orientation.z = math.sin(yaw / 2)
        msg.pose.pose.orientation.w = math.cos(yaw / 2)
        self.odom_pub.publish(msg)

    def call_reload(self) -> Any:
        assert self.reload.wait_for_service(timeout_sec=30.0)
        future = self.reload.call_async(self.Trigger.Request())
        self.ros.spin_until(future.done, timeout=30.0, what="the reload response")
        return future.result()

    def set_parameter(self, name: str, value: Any) -> Any:
        """Set one parameter of the avoidance node as `ros2 param set` does; its result."""
        from rclpy.parameter import Parameter

        assert self.params.wait_for_service(timeout_sec=30.0)
        request = self.SetParameters.Request(
            parameters=[Parameter(name, value=value).to_parameter_msg()])
        future = self.params.call_async(request)
        self.ros.spin_until(future.done, timeout=30.0, what=f"setting {name}")
        return future.result().results[0]

    def set_rule_base(self, source: str) -> Any:
        return self.set_parameter("rule_base", source)

    def scan_until(self, values: Sequence[float], condition: Any, what: str,
                   stamp: float = 1.0, timeout: float = 60.0) -> float:
        """Publish scans with advancing stamps every 0.1 s until ``condition()``; the last
        stamp.  (A single best-effort scan right after discovery may be lost.)"""
        import time

        end = time.monotonic() + timeout
        while not condition():
            assert time.monotonic() < end, f"timed out after {timeout} s waiting for {what}"
            self.scan(values, stamp=stamp)
            stamp += TIME_STEP
            self.ros.spin_for(0.1)
        return stamp
