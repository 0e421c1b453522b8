"""The demo's own rclpy node: sends the goal, follows odom, bumper and arrival over ROS.

It measures what a user would: the path from the start (after a reset of the simulator),
the simulated time, the collisions reported on ``bumper`` and the arrival on
``goal_reached``.
"""

from __future__ import annotations

import contextlib
import math
import time
from collections.abc import Iterator, Sequence
from typing import Any

import rclpy
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Range
from std_srvs.srv import Trigger

from fuzzy_avoid.core.interfaces import BUMPER, GOAL_POSE, GOAL_REACHED, ODOM, SIM_RESET
from fuzzy_avoid.errors import DemoError
from fuzzy_avoid.ros.convert import stamp_to_seconds
from fuzzy_avoid.ros.qos import POSE_QOS

#: The navigation also ends when the robot has not moved for this long (simulated s).
STUCK_TIME = 20.0


class Observer:
    """The demo's own rclpy node: sends the goal, follows odom, bumper and arrival."""

    def __init__(self) -> None:

        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node("demo_observer", context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.goal_pub = self.node.create_publisher(PoseStamped, GOAL_POSE, POSE_QOS)
        # Reliable and deep: the simulator in lockstep runs at ~100 steps/s and every odom
        # and bumper message counts (path length, collisions).
        every_message = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000,
                                   reliability=ReliabilityPolicy.RELIABLE)
        self.node.create_subscription(Odometry, ODOM, self._on_odom, every_message)
        self.node.create_subscription(Range, BUMPER, self._on_bumper, every_message)
        self.node.create_subscription(PoseStamped, GOAL_REACHED, self._on_reached, POSE_QOS)
        self.reset_client = self.node.create_client(Trigger, SIM_RESET)
        self._from: tuple[float, float] | None = None  # measure from the first odom here
        self.xy: list[tuple[float, float]] = []
        self.path = 0.0
        self.collisions = 0
        self.reached = False
        self._t0: float | None = None
        self._t = 0.0
        self._bump_stamps: set[tuple[int, int]] = set()
        self._goal_sent = False
        self._moved_at = 0.0

    def stuck(self) -> bool:
        """No movement for STUCK_TIME simulated seconds (e.g. pushing against an obstacle)."""
        return self._goal_sent and self._t - self._moved_at > STUCK_TIME

    def spin(self) -> None:
        self.executor.spin_once(timeout_sec=0.05)

    def spin_for(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.01)

    def connected(self) -> bool:
        self.spin()
        return self.goal_pub.get_subscription_count() > 0 and bool(self.xy)

    def sim_time(self) -> float:
        self.spin()
        return self._t

    def send_goal(self, goal: Sequence[float]) -> None:
        msg = PoseStamped()
        msg.header.frame_id = "map"
        msg.pose.position.x, msg.pose.position.y = float(goal[0]), float(goal[1])
        msg.pose.orientation.w = 1.0
        self.goal_pub.publish(msg)
        self._goal_sent = True

    def restart_at(self, start: Sequence[float]) -> None:
        """Call the simulator's ``reset`` (robot back to ``start``, its start pose) and
        measure path, time and collisions from the first odometry there."""
        if not self.reset_client.wait_for_service(timeout_sec=10.0):
            raise DemoError("navigate: the simulator's reset service did not appear")
        self._from = (float(start[0]), float(start[1]))
        self.reached = False
        self.path = 0.0
        self.xy = []
        self.collisions = 0
        self._t0 = None
        self._t = 0.0
        self._moved_at = 0.0
        future = self.reset_client.call_async(Trigger.Request())
        end = time.monotonic() + 10.0
        while not future.done():
            if time.monotonic() > end:
                raise DemoError("navigate: the simulator did not answer the reset call")
            self.executor.spin_once(timeout_sec=0.05)

    def measuring(self) -> bool:
        """The robot has been seen back at the start since :meth:`restart_at`."""
        self.spin()
        return self._from is None

    def _on_odom(self, msg: Any) -> None:
        x, y = msg.pose.pose.position.x, msg.pose.pose.position.y
        t = stamp_to_seconds(msg.header.stamp)
        if self._from is not None:
            if math.hypot(x - self._from[0], y - self._from[1]) > 1e-6:
                return  # still a message from before the reset
            self._from = None  # restart_at cleared the measurement; it starts here
        if self._goal_sent:
            if self._t0 is None:
                self._t0 = t
            self._t = t - self._t0
        if self.xy:
            px, py = self.xy[-1]
            if (x, y) == (px, py):
                return
            self.path += math.hypot(x - px, y - py)
        self.xy.append((x, y))
        self._moved_at = self._t

    def _on_bumper(self, msg: Any) -> None:
        key = (msg.header.stamp.sec, msg.header.stamp.nanosec)
        if (msg.range == -math.inf and key not in self._bump_stamps and self._goal_sent
                and self._from is None):
            self._bump_stamps.add(key)
            self.collisions += 1

    def _on_reached(self, _msg: Any) -> None:
        self.reached = True

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
        if self.context.ok():
            rclpy.shutdown(context=self.context)


@contextlib.contextmanager
def ros_observer() -> Iterator[Observer]:
    obs = Observer()
    try:
        yield obs
    finally:
        obs.close()
