"""The QoS profiles the nodes share.

QoS (docs/design.md): sonar publishers are reliable with depth >= 24; sensor subscribers use the
sensor-data profile (best effort), which matches reliable and best-effort publishers alike,
so the avoidance node works behind real drivers.  Commands are reliable: in lockstep a lost
``cmd_vel`` would stall the simulator until its re-publish timer fires.
"""

from __future__ import annotations

from rclpy.qos import (
    DurabilityPolicy,
    HistoryPolicy,
    QoSProfile,
    ReliabilityPolicy,
    qos_profile_sensor_data,
)

#: Publisher QoS for sonar Range topics (and odom/bumper, which share a scan's stamp).
SENSOR_PUB_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=24,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)
#: Subscriber QoS for sensors: best effort, matches any publisher.
SENSOR_SUB_QOS = qos_profile_sensor_data
#: cmd_vel, both directions.
CMD_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST, depth=10, reliability=ReliabilityPolicy.RELIABLE
)
#: Static-ish visualisation: late-joining RViz still gets the world.
LATCHED_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
#: Goals and initial poses as RViz sends them (reliable, volatile).
POSE_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST, depth=10, reliability=ReliabilityPolicy.RELIABLE
)
