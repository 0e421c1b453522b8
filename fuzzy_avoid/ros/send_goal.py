"""Send one navigation goal (``geometry_msgs/PoseStamped``) from the command line.

What RViz's "2D Goal Pose" or ``ros2 topic pub --once goal_pose ...`` does, for a pip
install that has neither: a short-lived node publishes one goal on ``goal_pose`` (relative,
so ``ROS_NAMESPACE``-free remapping is done with ``--topic``), once a subscriber is there,
and waits until every subscriber has acknowledged it (the goal QoS is reliable and volatile:
a goal published before anyone listens is lost, so waiting first is the point).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

from fuzzy_avoid.core.interfaces import GOAL_POSE, MAP_FRAME
from fuzzy_avoid.errors import FuzzyAvoidError


class GoalError(FuzzyAvoidError, RuntimeError):
    """The goal could not be delivered (no subscriber, or no acknowledgement in time)."""


@dataclass(frozen=True)
class GoalSent:
    """What was published: the resolved topic and how many subscribers it reached."""

    topic: str
    subscribers: int
    waited: float


def send_goal(x: float, y: float, *, yaw: float = 0.0, frame: str = MAP_FRAME,
              topic: str = GOAL_POSE, timeout: float = 10.0) -> GoalSent:
    """Publish one goal at (``x``, ``y``) m in ``frame``, heading ``yaw`` (rad).

    Waits up to ``timeout`` seconds for a subscriber and then for its acknowledgement;
    raises :class:`GoalError` naming the topic when there is none.
    """

    import rclpy
    from geometry_msgs.msg import PoseStamped
    from rclpy.executors import SingleThreadedExecutor

    from fuzzy_avoid.ros.qos import POSE_QOS

    for name, value in (("x", x), ("y", y), ("yaw", yaw)):
        if not math.isfinite(value):
            raise GoalError(f"goal: {name} must be a finite number, got {value!r}")
    if not frame:
        raise GoalError("goal: --frame must not be empty")
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node("fuzzy_avoid_goal", context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    try:
        pub = node.create_publisher(PoseStamped, topic, POSE_QOS)
        resolved = pub.topic_name
        t0 = time.monotonic()
        end = t0 + timeout
        while pub.get_subscription_count() == 0:
            if time.monotonic() > end:
                raise GoalError(
                    f"goal: no subscriber on {resolved} after {timeout:g} s (is the "
                    "avoidance node running, on this ROS_DOMAIN_ID, with this topic?); "
                    "nothing was sent")
            executor.spin_once(timeout_sec=0.05)
        msg = PoseStamped()
        msg.header.stamp = node.get_clock().now().to_msg()
        msg.header.frame_id = frame
        msg.pose.position.x, msg.pose.position.y = float(x), float(y)
        msg.pose.orientation.z = math.sin(yaw / 2.0)
        msg.pose.orientation.w = math.cos(yaw / 2.0)
        pub.publish(msg)
        count = pub.get_subscription_count()
        left = max(0.5, end - time.monotonic())
        if not pub.wait_for_all_acked(rclpy.duration.Duration(seconds=left)):
            raise GoalError(f"goal: sent on {resolved}, but not every subscriber "
                            f"acknowledged it within {timeout:g} s")
        return GoalSent(resolved, count, time.monotonic() - t0)
    finally:
        executor.remove_node(node)
        node.destroy_node()
        executor.shutdown()
        if context.ok():
            rclpy.shutdown(context=context)
