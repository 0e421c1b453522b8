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

With several robots on one /tf each sim_node takes a ``frame_prefix`` (as
robot_state_publisher does): ``robot1/odom -> robot1/base_link -> robot1/sonar_NN``.  ``map``
is the world every robot lives in, so it is never prefixed: ``map -> robot1/odom``.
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


def sonar_transforms(base_frame: str = BASE_FRAME, prefix: str = "") -> list[Transform]:
    """base_link -> sonar_01 .. sonar_24: each sonar's pose on the rim (static); the sonar
    frames are named PREFIXsonar_NN."""
    poses = sensor_poses(Pose(0.0, 0.0, 0.0))
    return [planar(base_frame, prefix + frame, x, y, yaw)
            for frame, (x, y, yaw) in zip(SONAR_FRAMES, poses.tolist(), strict=True)]


def static_transforms(base_frame: str = BASE_FRAME, odom_frame: str = ODOM_FRAME,
                      map_frame: str = MAP_FRAME, *, prefix: str = "") -> list[Transform]:
    """Everything published once: map -> odom (identity) and base_link -> sonar_NN, with
    ``prefix`` (a frame_prefix) before every frame but map."""
    return [planar(map_frame, prefix + odom_frame, 0.0, 0.0, 0.0),
            *sonar_transforms(prefix + base_frame, prefix)]


def odom_transform(pose: Pose | Sequence[float], odom_frame: str = ODOM_FRAME,
                   base_frame: str = BASE_FRAME, *, prefix: str = "") -> Transform:
    """odom -> base_link for the robot at ``pose`` (x, y, theta), both under ``prefix``."""
    x, y, theta = (float(v) for v in pose)
    return planar(prefix + odom_frame, prefix + base_frame, x, y, theta)


__all__ = ["Transform", "odom_transform", "planar", "sonar_transforms", "static_transforms"]
