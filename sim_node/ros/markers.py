"""The ``world_markers`` MarkerArray of sim_node (frame ``map``), for RViz and the teleop screen.

Namespaces (the teleop screen parses the first two, keep them so):

* ``world_segments`` -- ONE ``LINE_LIST`` marker (id 0) holding every wall and polygon edge
  of the world as a pair of points;
* ``world_circles`` -- one ``CYLINDER`` per circle (id = index), pose = centre,
  ``scale.x = scale.y = 2 r``;
* ``robot`` -- a ``CYLINDER`` (id 0, the disc of R_v) and an ``ARROW`` (id 1, the heading);
* ``sonar_cones`` -- one ``TRIANGLE_LIST`` (id 0) with the 24 cones, each drawn from its
  sensor out to its reading (to l_max for ``+inf``, l_min for ``-inf``), red when near,
  green when far.

The world markers are built once; :meth:`MarkerBuilder.build` only updates the robot and
the cones.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from geometry_msgs.msg import Point
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from fuzzy_avoid.core.constants import L_MAX, L_MIN, ROBOT_RADIUS
from fuzzy_avoid.core.interfaces import MAP_FRAME
from fuzzy_avoid.core.sensing import SONAR_ANGLES
from sim_node.sonar import HALF_FOV
from sim_node.world import World

HEIGHT = 0.3


class MarkerBuilder:
    """Builds the MarkerArray of one world; reuse it for every publish."""

    def __init__(self, world: World) -> None:
        self.array = MarkerArray()

        walls = self._marker("world_segments", 0, Marker.LINE_LIST, (0.1, 0.1, 0.1, 1.0))
        walls.scale.x = 0.03
        walls.pose.position.z = 0.0
        walls.points = [Point(x=float(x), y=float(y), z=0.0)
                        for x1, y1, x2, y2 in world.segments for x, y in ((x1, y1), (x2, y2))]
        self.array.markers.append(walls)
        for i, (cx, cy, r) in enumerate(world.circles):
            m = self._marker("world_circles", i, Marker.CYLINDER, (0.45, 0.45, 0.45, 1.0))
            m.pose.position.x, m.pose.position.y = float(cx), float(cy)
            m.pose.position.z = HEIGHT / 2
            m.scale.x = m.scale.y = float(2 * r)
            m.scale.z = HEIGHT
            self.array.markers.append(m)
        self.robot = self._marker("robot", 0, Marker.CYLINDER, (0.1, 0.3, 0.9, 0.9))
        self.robot.scale.x = self.robot.scale.y = 2 * ROBOT_RADIUS
        self.robot.scale.z = HEIGHT / 2
        self.arrow = self._marker("robot", 1, Marker.ARROW, (1.0, 0.8, 0.1, 1.0))
        self.arrow.scale.x, self.arrow.scale.y, self.arrow.scale.z = 0.35, 0.05, 0.05
        self.cones = self._marker("sonar_cones", 0, Marker.TRIANGLE_LIST, (1.0, 1.0, 1.0, 0.35))
        self.cones.scale.x = self.cones.scale.y = self.cones.scale.z = 1.0
        self.cones.points = [Point() for _ in range(3 * len(SONAR_ANGLES))]
        self.cones.colors = [ColorRGBA(a=0.35) for _ in range(3 * len(SONAR_ANGLES))]
        self.array.markers += [self.robot, self.arrow, self.cones]

    def _marker(self, ns: str, ident: int, kind: int,
                rgba: tuple[float, float, float, float]) -> Any:
        m = Marker()
        m.header.frame_id = MAP_FRAME
        m.ns = ns
        m.id = ident
        m.type = kind
        m.action = Marker.ADD
        m.pose.orientation.w = 1.0
        m.color = ColorRGBA(r=rgba[0], g=rgba[1], b=rgba[2], a=rgba[3])
        m.frame_locked = False
        return m

    def build(self, pose: Sequence[float], readings: Sequence[float], stamp: Any) -> Any:
        """The MarkerArray for the robot at ``pose`` with REP 117 ``readings`` (24)."""
        x, y, theta = (float(v) for v in pose)
        for m in self.array.markers:
            m.header.stamp = stamp
        self.robot.pose.position.x, self.robot.pose.position.y = x, y
        self.robot.pose.position.z = HEIGHT / 4
        a = self.arrow.pose
        a.position.x, a.position.y, a.position.z = x, y, HEIGHT / 2
        a.orientation.z, a.orientation.w = math.sin(theta / 2), math.cos(theta / 2)
        pts, cols = self.cones.points, self.cones.colors
        for j, (alpha, value) in enumerate(zip(SONAR_ANGLES, readings, strict=True)):
            reach = L_MAX if value == math.inf else L_MIN if value == -math.inf else value
            bearing = theta + float(alpha)
            sx, sy = x + ROBOT_RADIUS * math.cos(bearing), y + ROBOT_RADIUS * math.sin(bearing)
            near = max(0.0, min(1.0, (reach - L_MIN) / (L_MAX - L_MIN)))
            left, right = bearing + HALF_FOV, bearing - HALF_FOV
            corners = ((sx, sy),
                       (sx + reach * math.cos(left), sy + reach * math.sin(left)),
                       (sx + reach * math.cos(right), sy + reach * math.sin(right)))
            for k, (px, py) in enumerate(corners):
                p = pts[3 * j + k]
                p.x, p.y, p.z = px, py, 0.05
                c = cols[3 * j + k]
                c.r, c.g, c.b = 1.0 - near, near, 0.2
        return self.array
