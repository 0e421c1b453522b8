"""Sonar cone geometry against hand-computed cases, brute force, REP 117 and noise."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fuzzy_avoid.core.constants import L_MAX, L_MIN, ROBOT_RADIUS
from fuzzy_avoid.core.sensing import SONAR_ANGLES
from sim_node.sonar import HALF_FOV, nearest_in_cones, sensor_poses, sonar_ranges
from sim_node.world import World, load_world, parse_world

H = HALF_FOV  # 7.5 deg
S8, S7, S9, S20 = 7, 6, 8, 19  # 0-based indices: ahead, +15 deg, -15 deg, behind


def world(body: str, bounds: str = "[0, 0, 10, 10]") -> World:
    return parse_world(f"bounds: {bounds}\nstarts: {{s: {{x: 0.5, y: 0.5, theta: 0}}}}\n{body}",
                       "test.yaml")


def test_wall_straight_ahead_and_at_the_cone_edge() -> None:
    w = world("walls:\n  - [6.0, 0.0, 6.0, 10.0]")
    r = sonar_ranges(w, (5.0, 5.0, 0.0))
    # s8 looks straight at the wall: the perpendicular from its sensor (5.2, 5)
    assert r[S8] == pytest.approx(6.0 - (5.0 + ROBOT_RADIUS), abs=1e-12)
    # s7 points at +15 deg: the perpendicular (0 deg) is outside its cone [7.5, 22.5] deg,
    # so the nearest in-cone point is on the cone's edge at 7.5 deg
    px = 5.0 + ROBOT_RADIUS * math.cos(math.radians(15))
    assert r[S7] == pytest.approx((6.0 - px) / math.cos(H), abs=1e-12)
    assert r[S9] == pytest.approx(r[S7], abs=1e-12)  # symmetric on the right
    # s6 at +30 deg: edge at 22.5 deg -> (6 - px) / cos(22.5 deg)
    px6 = 5.0 + ROBOT_RADIUS * math.cos(math.radians(30))
    assert r[5] == pytest.approx((6.0 - px6) / math.cos(math.radians(22.5)), abs=1e-12)
    # the far walls of the 10 m room are beyond l_max: no echo
    assert r[S20] == math.inf and r[0] == math.inf


def test_wall_at_an_angle_inside_the_cone() -> None:
    # a wall through (7, 5) at 100 deg: its normal (10 deg) is inside s8's cone when the
    # robot heads 5 deg, so the reading is the perpendicular distance from the sensor
    theta = math.radians(5.0)
    d = np.array([math.cos(math.radians(100)), math.sin(math.radians(100))])
    a, b = np.array([7.0, 5.0]) - 4 * d, np.array([7.0, 5.0]) + 4 * d
    w = world(f"walls:\n  - [{a[0]}, {a[1]}, {b[0]}, {b[1]}]")
    r = sonar_ranges(w, (5.0, 5.0, theta))
    sensor = np.array([5.0 + ROBOT_RADIUS * math.cos(theta), 5.0 + ROBOT_RADIUS * math.sin(theta)])
    normal = np.array([math.cos(math.radians(10)), math.sin(math.radians(10))])
    assert r[S8] == pytest.approx(float(np.dot(np.array([7.0, 5.0]) - sensor, normal)),
                                  abs=1e-12)


def test_wall_segment_end_inside_the_cone() -> None:
    # a short wall ending on s8's axis: the nearest in-cone point is the end point itself
    w = world("walls:\n  - [6.5, 5.0, 6.5, 8.0]")
    r = sonar_ranges(w, (5.0, 5.0, 0.0))
    assert r[S8] == pytest.approx(6.5 - 5.2, abs=1e-12)
    # ... and one ending just left of s8's cone edge is not seen by s8
    y_edge = 5.0 + (6.5 - 5.2) * math.tan(H)
    w2 = world(f"walls:\n  - [6.5, {y_edge + 1e-6}, 6.5, 8.0]")
    assert sonar_ranges(w2, (5.0, 5.0, 0.0))[S8] == math.inf


# (Centres go into the YAML as plain floats: the repr of a numpy 2 scalar is
# 'np.float64(...)', which YAML reads as a string.)


def test_circle_centred_on_a_cone_edge() -> None:
    # circle centre exactly on s8's left edge ray: the centre is in the (closed) cone, so
    # the reading is |c - p| - r
    dist, radius = 1.2, 0.3
    p = np.array([5.2, 5.0])
    c = (p + dist * np.array([math.cos(H), math.sin(H)])).tolist()
    w = world(f"circles:\n  - [{c[0]!r}, {c[1]!r}, {radius}]")
    r = sonar_ranges(w, (5.0, 5.0, 0.0))
    assert r[S8] == pytest.approx(dist - radius, abs=1e-9)


def test_circle_just_outside_a_cone_is_seen_by_its_edge_ray() -> None:
    # centre 4 deg outside s8's left edge: the nearest in-cone point is where the edge
    # ray first meets the circle, s = D cos(delta) - sqrt(r^2 - D^2 sin^2(delta))
    dist, radius, delta = 1.0, 0.2, math.radians(4.0)
    p = np.array([5.2, 5.0])
    c = (p + dist * np.array([math.cos(H + delta), math.sin(H + delta)])).tolist()
    w = world(f"circles:\n  - [{c[0]!r}, {c[1]!r}, {radius}]")
    expected = dist * math.cos(delta) - math.sqrt(radius**2 - (dist * math.sin(delta)) ** 2)
    assert sonar_ranges(w, (5.0, 5.0, 0.0))[S8] == pytest.approx(expected, abs=1e-12)
    # a circle whose tangent from the sensor misses the cone edge gives no reading in s8
    far = math.asin(radius / dist) + 1e-4
    c2 = (p + dist * np.array([math.cos(H + far), math.sin(H + far)])).tolist()
    w2 = world(f"circles:\n  - [{c2[0]!r}, {c2[1]!r}, {radius}]")
    r2 = sonar_ranges(w2, (5.0, 5.0, 0.0))
    assert r2[S8] == math.inf and math.isfinite(r2[S7])


def test_polygon_edges_are_obstacles() -> None:
    w = world("boxes:\n  - [6.0, 4.0, 7.0, 6.0]")
    r = sonar_ranges(w, (5.0, 5.0, 0.0))
    assert r[S8] == pytest.approx(0.8, abs=1e-12)
    behind = sonar_ranges(w, (8.0, 5.0, 0.0))  # the box is behind: s20 sees its far edge
    assert behind[S20] == pytest.approx(8.0 - 0.2 - 7.0, abs=1e-12)


def test_rep117_limits() -> None:
    near = world("walls:\n  - [5.25, 0.0, 5.25, 10.0]")  # 0.05 m from s8's sensor
    assert sonar_ranges(near, (5.0, 5.0, 0.0))[S8] == -math.inf
    edge = 5.2 + L_MAX - 1e-9  # just inside the range (5.2 + L_MAX rounds either way)
    exact = world(f"walls:\n  - [{edge!r}, 0.0, {edge!r}, 10.0]")
    assert sonar_ranges(exact, (5.0, 5.0, 0.0))[S8] == pytest.approx(L_MAX)
    beyond = world(f"walls:\n  - [{5.2 + L_MAX + 1e-6}, 0.0, {5.2 + L_MAX + 1e-6}, 10.0]")
    assert sonar_ranges(beyond, (5.0, 5.0, 0.0))[S8] == math.inf
    low = 5.2 + L_MIN + 1e-9
    at_min = world(f"walls:\n  - [{low!r}, 0.0, {low!r}, 10.0]")
    assert sonar_ranges(at_min, (5.0, 5.0, 0.0))[S8] == pytest.approx(L_MIN)


def test_sensor_inside_a_circle_reads_minus_inf() -> None:
    w = world("circles:\n  - [5.3, 5.0, 0.3]")  # overlaps the robot (allowed here)
    assert nearest_in_cones(w, (5.0, 5.0, 0.0))[S8] < 0
    assert sonar_ranges(w, (5.0, 5.0, 0.0))[S8] == -math.inf


def test_rotation_moves_readings_round_the_ring() -> None:
    w = world("walls:\n  - [6.0, 0.0, 6.0, 10.0]")
    ahead = sonar_ranges(w, (5.0, 5.0, 0.0))
    turned = sonar_ranges(w, (5.0, 5.0, math.radians(-45.0)))  # wall now at +45 deg: s5
    assert turned[4] == pytest.approx(ahead[S8], abs=1e-12)


def _brute_force(w: World, pose: np.ndarray, step: float = 0.001) -> np.ndarray:
    """Nearest boundary point per cone by sampling every obstacle boundary finely."""
    pts = []
    for x1, y1, x2, y2 in w.segments:
        t = np.linspace(0, 1, int(math.hypot(x2 - x1, y2 - y1) / step) + 2)[:, None]
        pts.append(np.array([x1, y1]) + t * np.array([x2 - x1, y2 - y1]))
    for cx, cy, r in w.circles:
        a = np.linspace(0, 2 * math.pi, int(2 * math.pi * r / step) + 2)
        pts.append(np.column_stack([cx + r * np.cos(a), cy + r * np.sin(a)]))
    cloud = np.vstack(pts)
    out = np.full(24, np.inf)
    for j, (sx, sy, bearing) in enumerate(sensor_poses(pose)):
        v = cloud - [sx, sy]
        dist = np.hypot(v[:, 0], v[:, 1])
        off = (np.arctan2(v[:, 1], v[:, 0]) - bearing + math.pi) % (2 * math.pi) - math.pi
        inside = (np.abs(off) <= H) & (dist <= L_MAX)
        if inside.any():
            out[j] = dist[inside].min()
    return out


@pytest.mark.parametrize("name", ["rl_arena", "rooms"])
def test_agrees_with_brute_force_sampling(name: str) -> None:
    w = load_world(name)
    poses = w.sample_free_poses(6, np.random.default_rng(11), clearance=0.25)
    exact = nearest_in_cones(w, poses)
    for pose, row in zip(poses, exact, strict=True):
        brute = _brute_force(w, pose)
        finite = np.isfinite(brute)
        # sampling can only miss by one sampling step: never closer than exact
        assert np.isfinite(row[finite]).all()
        assert np.all(brute[finite] >= row[finite] - 1e-9)
        assert np.all(brute[finite] - row[finite] <= 0.0015)
        # where the samples saw nothing, the exact echo (if any) is at the range limit
        assert np.all(~np.isfinite(row[~finite]) | (row[~finite] > L_MAX - 0.0015))


def test_single_and_batch_give_the_same_readings() -> None:
    w = load_world("rl_arena")
    poses = w.sample_free_poses(300, np.random.default_rng(5), clearance=0.21)
    batch = sonar_ranges(w, poses)
    single = np.array([sonar_ranges(w, p) for p in poses])
    assert batch.shape == (300, 24)
    assert np.array_equal(np.isposinf(batch), np.isposinf(single))
    assert np.array_equal(np.isneginf(batch), np.isneginf(single))
    finite = np.isfinite(single)
    assert finite.sum() > 2000
    np.testing.assert_allclose(batch[finite], single[finite], rtol=0, atol=1e-12)


def test_noise_is_seeded_and_proportional_to_distance() -> None:
    w = world("walls:\n  - [6.2, 0.0, 6.2, 10.0]")  # s8 reads exactly 1.0 m
    poses = np.tile([5.0, 5.0, 0.0], (4000, 1))
    a = sonar_ranges(w, poses, noise=0.1, rng=np.random.default_rng(7))
    b = sonar_ranges(w, poses, noise=0.1, rng=np.random.default_rng(7))
    assert np.array_equal(a, b)
    s8 = a[:, S8]
    assert s8.mean() == pytest.approx(1.0, abs=0.01)
    assert s8.std() == pytest.approx(0.1, rel=0.05)
    assert np.isinf(a[:, S20]).all()  # no echo: nothing to perturb
    clean = sonar_ranges(w, poses[:1], noise=0.0)
    assert clean[0, S8] == pytest.approx(1.0)
    big = sonar_ranges(w, poses, noise=0.6, rng=np.random.default_rng(1))[:, S8]
    assert (big == -np.inf).any() and (big == np.inf).any()  # noisy echoes cross the limits
    assert np.isfinite(big).mean() > 0.8


def test_pose_shapes_and_errors() -> None:
    w = world("")
    assert sonar_ranges(w, [5.0, 5.0, 0.0]).shape == (24,)
    assert sonar_ranges(w, np.zeros((0, 3)) + 5).shape == (0, 24)
    with pytest.raises(ValueError, match="shape"):
        sonar_ranges(w, [[1.0, 2.0]])
    with pytest.raises(ValueError, match="noise"):
        sonar_ranges(w, [5.0, 5.0, 0.0], noise=-0.1)
    with pytest.raises(ValueError, match="finite"):
        sonar_ranges(w, [5.0, math.nan, 0.0])


def test_sensor_poses_sit_on_the_rim() -> None:
    s = sensor_poses((1.0, 2.0, 0.5))
    assert np.hypot(s[:, 0] - 1.0, s[:, 1] - 2.0) == pytest.approx(np.full(24, ROBOT_RADIUS))
    assert s[:, 2] == pytest.approx(0.5 + SONAR_ANGLES)
