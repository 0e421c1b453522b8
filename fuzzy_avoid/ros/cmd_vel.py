"""Velocity commands on ``cmd_vel``: ``geometry_msgs/Twist`` or ``TwistStamped``, one interface.

Since Jazzy many consumers (diff_drive_controller, Nav2 with ``enable_stamped_cmd_vel``)
take only ``TwistStamped``, while others (Stage, older drivers, our simulator by default)
take ``Twist``; every node that publishes commands has a ``stamped`` parameter and goes
through :class:`CmdVelPublisher`.
"""

from __future__ import annotations

from typing import Any

from geometry_msgs.msg import Twist, TwistStamped
from rclpy.node import Node

from fuzzy_avoid.core.interfaces import CMD_VEL
from fuzzy_avoid.ros.qos import CMD_QOS


class CmdVelPublisher:
    """Publishes (linear.x, angular.z) as Twist, or as TwistStamped with ``frame_id``."""

    def __init__(self, node: Node, *, stamped: bool = False, frame_id: str = "",
                 topic: str = CMD_VEL) -> None:
        self.node = node
        self.stamped = stamped
        self.frame_id = frame_id
        self.publisher = node.create_publisher(TwistStamped if stamped else Twist, topic,
                                               CMD_QOS)
        #: The last command published: (linear m/s, angular rad/s).
        self.last = (0.0, 0.0)

    def publish(self, linear: float, angular: float) -> None:
        twist = Twist()
        twist.linear.x = float(linear)
        twist.angular.z = float(angular)
        msg: Any = twist
        if self.stamped:
            msg = TwistStamped()
            msg.header.stamp = self.node.get_clock().now().to_msg()
            msg.header.frame_id = self.frame_id
            msg.twist = twist
        self.publisher.publish(msg)
        self.last = (float(linear), float(angular))

    def stop(self) -> None:
        """A zero command."""
        self.publish(0.0, 0.0)

    def get_subscription_count(self) -> int:
        return int(self.publisher.get_subscription_count())


__all__ = ["CmdVelPublisher"]
