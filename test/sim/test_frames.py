"""The TF tree as numbers: base_link -> sonar_NN on the rim, odom -> base_link; composing
them gives the simulator's sensor poses."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fuzzy_avoid.core.constants import ROBOT_RADIUS
from fuzzy_avoid.core.interfaces import SONAR_FRAMES
from fuzzy_avoid.core.sensing import SONAR_ANGLES
from sim_node.frames import Transform, odom_transform, sonar_transforms, static_transforms
from sim_node.sonar import sensor_poses
from sim_node.world import Pose


def rotate(q: tuple[float, float, float, float], v: np.ndarray) -> np.ndarray:
    """v rotated by the unit quaternion q = (x, y, z, w)."""
    x, y, z, w = q
    u = np.array([x, y, z])
    return v + 2.0 * np.cross(u, np.cross(u, v) + w * v)


def compose(a: Transform, b: Transform) -> tuple[np.ndarray, tuple[float, ...]]:
    """a * b: translation and quaternion of b's child in a's parent."""
    qa = (a.qx, a.qy, a.qz, a.qw)
    t = np.array([a.x, a.y, a.z]) + rotate(qa, np.array([b.x, b.y, b.z]))
    x1, y1, z1, w1 = qa
    x2, y2, z2, w2 = b.qx, b.qy, b.qz, b.qw
    q = (w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2, w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
         w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2, w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2)
    return t, q


def test_every_sonar_sits_on_the_rim_looking_along_its_axis() -> None:
    tfs = sonar_transforms()
    assert [t.child for t in tfs] == list(SONAR_FRAMES)
    assert {t.parent for t in tfs} == {"base_link"}
    for t, a in zip(tfs, SONAR_ANGLES, strict=True):
        assert math.hypot(t.x, t.y) == pytest.approx(ROBOT_RADIUS, abs=1e-15)
        assert t.z == 0.0
        q = (t.qx, t.qy, t.qz, t.qw)
        assert math.fsum(c * c for c in q) == pytest.approx(1.0, abs=1e-15)
        # the frame's x axis (the Range cone's axis) points along the sonar's axis,
        # outward from the centre
        axis = rotate(q, np.array([1.0, 0.0, 0.0]))
        np.testing.assert_allclose(axis, [math.cos(a), math.sin(a), 0.0], atol=1e-15)
        np.testing.assert_allclose([t.x, t.y], ROBOT_RADIUS * axis[:2], atol=1e-15)
    # s8 straight ahead, s2 to the left, s20 behind
    assert (tfs[7].x, tfs[7].y) == pytest.approx((ROBOT_RADIUS, 0.0))
    assert (tfs[1].x, tfs[1].y) == pytest.approx((0.0, ROBOT_RADIUS))
    assert (tfs[19].x, tfs[19].y) == pytest.approx((-ROBOT_RADIUS, 0.0))


@pytest.mark.parametrize("pose", [Pose(0.0, 0.0, 0.0), Pose(3.2, -1.5, 2.9),
                                  Pose(-4.0, 7.0, -math.pi)])
def test_odom_to_sonar_is_where_the_simulator_measures_from(pose: Pose) -> None:
    odom = odom_transform(pose)
    assert (odom.parent, odom.child) == ("odom", "base_link")
    expected = sensor_poses(pose)
    for k, t in enumerate(sonar_transforms()):
        position, q = compose(odom, t)
        axis = rotate(q, np.array([1.0, 0.0, 0.0]))  # type: ignore[arg-type]
        np.testing.assert_allclose(position, [expected[k, 0], expected[k, 1], 0.0],
                                   atol=1e-12)
        bearing = expected[k, 2]
        np.testing.assert_allclose(axis, [math.cos(bearing), math.sin(bearing), 0.0],
                                   atol=1e-12)


def test_frame_names_can_be_given() -> None:
    t = odom_transform((1.0, 2.0, 0.5), odom_frame="robot1/odom", base_frame="robot1/base")
    assert (t.parent, t.child) == ("robot1/odom", "robot1/base")
    assert (t.x, t.y, t.z) == (1.0, 2.0, 0.0)
    assert {s.parent for s in sonar_transforms("robot1/base")} == {"robot1/base"}


def test_the_static_tree_joins_map_and_odom() -> None:
    first, *sonars = static_transforms()
    assert (first.parent, first.child) == ("map", "odom")
    assert first[2:] == (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0)  # identity: exact odometry
    assert sonars == sonar_transforms()
