"""The QoS profiles the nodes share, and rclpy profiles to and from rosbag2's records.

QoS (docs/design.md): sonar publishers are reliable with depth >= 24; sensor subscribers use the
sensor-data profile (best effort), which matches reliable and best-effort publishers alike,
so the avoidance node works behind real drivers.  Commands are reliable: in lockstep a lost
``cmd_vel`` would stall the simulator until its re-publish timer fires.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from rclpy.qos import (
    DurabilityPolicy,
    HistoryPolicy,
    LivelinessPolicy,
    QoSProfile,
    ReliabilityPolicy,
    qos_profile_sensor_data,
)

from fuzzy_avoid.bag.metadata import duration_dict, qos_profile_dict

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


def _policy_name(enum: Any, value: Any) -> str:
    try:
        return str(enum(int(value)).name.lower())
    except (ValueError, TypeError):
        return "unknown"


def qos_to_dict(qos: QoSProfile) -> dict[str, Any]:
    """An rclpy QoSProfile as rosbag2 stores an offered profile (version-9 form)."""
    return qos_profile_dict(
        history=_policy_name(HistoryPolicy, qos.history),
        depth=int(qos.depth),
        reliability=_policy_name(ReliabilityPolicy, qos.reliability),
        durability=_policy_name(DurabilityPolicy, qos.durability),
        deadline=duration_dict(qos.deadline.nanoseconds),
        lifespan=duration_dict(qos.lifespan.nanoseconds),
        liveliness=_policy_name(LivelinessPolicy, qos.liveliness),
        liveliness_lease_duration=duration_dict(qos.liveliness_lease_duration.nanoseconds),
        avoid_ros_namespace_conventions=bool(qos.avoid_ros_namespace_conventions),
    )


def qos_from_dict(profile: Mapping[str, Any]) -> QoSProfile:
    """A subscription QoSProfile from history/depth/reliability/durability names."""
    return QoSProfile(
        history=HistoryPolicy[str(profile.get("history", "keep_last")).upper()],
        depth=int(profile.get("depth", 10)),
        reliability=ReliabilityPolicy[str(profile.get("reliability", "reliable")).upper()],
        durability=DurabilityPolicy[str(profile.get("durability", "volatile")).upper()],
    )
