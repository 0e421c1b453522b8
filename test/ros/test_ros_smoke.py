"""A real message crosses DDS between two processes, on loopback, in the test's domain."""

from __future__ import annotations

import math
import sys

import pytest

from conftest import ProcessLauncher, RosHarness

PUBLISHER = r"""
import sys, rclpy
from rclpy.node import Node
from sensor_msgs.msg import Range
rclpy.init()
node = Node("smoke_publisher")
pub = node.create_publisher(Range, "sonar/s08", 10)
msg = Range(radiation_type=Range.ULTRASOUND, field_of_view=0.2618, min_range=0.1,
            max_range=2.1, range=1.234)
msg.header.frame_id = "sonar_08"
timer = node.create_timer(0.05, lambda: pub.publish(msg))
try:
    rclpy.spin(node)
except (KeyboardInterrupt, rclpy.executors.ExternalShutdownException):
    pass
"""


@pytest.mark.ros
def test_range_message_between_processes(ros: RosHarness, procs: ProcessLauncher) -> None:
    from sensor_msgs.msg import Range

    received: list[Range] = []
    listener = ros.node("smoke_listener")
    listener.create_subscription(Range, "sonar/s08", received.append, 10)
    pub = procs.start([sys.executable, "-c", PUBLISHER], name="publisher")
    ros.spin_until(lambda: bool(received), timeout=30, what="a Range from the publisher process")
    msg = received[0]
    assert msg.header.frame_id == "sonar_08"
    assert math.isclose(msg.range, 1.234, rel_tol=1e-6)
    assert pub.popen.poll() is None  # still running: the fixture must reap it
