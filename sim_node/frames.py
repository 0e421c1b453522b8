"""The simulator's TF tree as plain numbers: map -> odom -> base_link -> sonar_NN (ROS-free).

``sim_node`` publishes these where ``tf2_msgs`` is importable, so RViz can place the Range
cones and the robot; the node shell only copies the numbers into messages.

* ``base_link -> sonar_NN`` (static): sonar k on the rim at R_v along its axis
  ``SONAR_ANGLES[k-1]``, its x axis along the cone's axis (as ``sensor_msgs/Range``
  expects), taken from :func:`sim_node.sonar.sensor_poses` -- the positions the simulator
  measures from;
* ``map -> odom`` (static, identity): the simulator's odometry is exact, so its odom frame
  is the world frame, in which ``world_markers`` are drawn (``map``); with it RViz shows
  markers, robot and cones in either fixed frame;
* ``odom -> base_link``: the robot's pose.

The sensors lie in the robot's plane (z = 0), like the simulation.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

from fuzzy_avoid.core.angles import quaternion_of_yaw
from fuzzy_avoid.core.interfaces import BASE_FRAME, MAP_FRAME, ODOM_FRAME, SONAR_FRAMES
from sim_node.sonar import sensor_poses
from sim_node.world import Pose


class Transform(NamedTuple):
    """One transform: parent and child frame, translation (m), rotation quaternion."""

    parent: str
    child: str
    x: float
    y: float
    z: float
    qx: float
    qy: float
    qz: float
    qw: float


def planar(parent: str, child: str, x: float, y: float, yaw: float) -> Transform:
    """A transform in the plane: translation (x, y, 0), rotation yaw about z."""
    qz, qw = quaternion_of_yaw(yaw)
    return Transform(parent, child, float(x), float(y), 0.0, 0.0, 0.0, float(qz), float(qw))


def sonar_transforms(base_frame: str = BASE_FRAME) -> list[Transform]:
    """base_link -> sonar_01 .. sonar_24: each sonar's pose on the rim (static)."""
    poses = sensor_poses(Pose(0.0, 0.0, 0.0))
    return [planar(base_frame, frame, x, y, yaw)
            for frame, (x, y, yaw) in zip(SONAR_FRAMES, poses.tolist(), strict=True)]


def static_transforms(base_frame: str = BASE_FRAME, odom_frame: str = ODOM_FRAME,
                      map_frame: str = MAP_FRAME) -> list[Transform]:
    """Everything published once: map -> odom (identity) and base_link -> sonar_NN."""
    return [planar(map_frame, odom_frame, 0.0, 0.0, 0.0), *sonar_transforms(base_frame)]


def odom_transform(pose: Pose | Sequence[float], odom_frame: str = ODOM_FRAME,
                   base_frame: str = BASE_FRAME) -> Transform:
    """odom -> base_link for the robot at ``pose`` (x, y, theta)."""
    x, y, theta = (float(v) for v in pose)
    return planar(odom_frame, base_frame, x, y, theta)


__all__ = ["Transform", "odom_transform", "planar", "sonar_transforms", "static_transforms"]
