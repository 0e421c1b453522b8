"""Shortest paths for the disc robot (experiments.visibility) against closed-form answers."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fuzzy_avoid.errors import PlanningError
from fuzzy_avoid.experiments.visibility import (
    Obstacles,
    ShortestPath,
    path_length,
    point_segment_distance,
    points_in_polygon,
    segment_segment_distance,
    shortest_path,
)

NO_SEGS = np.zeros((0, 4))
NO_CIRCLES = np.zeros((0, 3))


def _clearance(path: ShortestPath, obs: Obstacles) -> float:
    """Smallest distance of the path (densified) from any obstacle."""
    pts = [path.points[0]]
    for a, b in zip(path.points[:-1], path.points[1:], strict=True):
        n = max(2, int(np.hypot(*(b - a)) / 0.005) + 1)
        pts.extend(a + (b - a) * t for t in np.linspace(0, 1, n)[1:])
    p = np.array(pts)
    best = math.inf
    if len(obs.segments):
        best = min(best, float(point_segment_distance(p, obs.segments).min()))
    if len(obs.circles):
        d = np.hypot(p[:, None, 0] - obs.circles[:, 0], p[:, None, 1] - obs.circles[:, 1])
        best = min(best, float((d - obs.circles[:, 2]).min()))
    return best


def test_free_straight_line() -> None:
    obs = Obstacles(NO_SEGS, np.array([[5.0, 5.0, 0.3]]))
    p = shortest_path(obs, (0, 0), (3, 4))
    assert p.length == pytest.approx(5.0)
    assert p.points.shape == (2, 2)


def test_around_one_circle_matches_closed_form() -> None:
    obs = Obstacles(NO_SEGS, np.array([[2.0, 0.0, 0.5]]))
    p = shortest_path(obs, (0.0, 0.0), (4.0, 0.0), robot_radius=0.2, margin=0.0)
    r = 0.7
    expected = 2 * math.sqrt(4 - r * r) + r * (math.pi - 2 * math.acos(r / 2))
    assert p.length == pytest.approx(expected, rel=1e-9)
    assert path_length(p.points) == pytest.approx(expected, rel=1e-3)  # arcs sampled
    assert _clearance(p, obs) >= 0.2 - 1e-6


def test_around_a_square_polygon_matches_closed_form() -> None:
    sq = np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]])
    obs = Obstacles.from_world(type("W", (), {"segments": NO_SEGS, "circles": NO_CIRCLES,
                                              "polygons": [sq]})())
    assert len(obs.segments) == 4
    rho = 0.2
    p = shortest_path(obs, (-3.0, 0.0), (3.0, 0.0), robot_radius=rho, margin=0.0)
    # tangent from (-3, 0) to the corner disc at (-1, 1), the arc to the top, the top edge
    # offset by rho, then the mirror image.
    d = math.hypot(2.0, 1.0)
    tangent = math.sqrt(d * d - rho * rho)
    base = math.atan2(-1.0, -2.0) % (2 * math.pi)  # direction corner -> start
    t_angle = base - math.acos(rho / d)  # tangent point on the upper-left side (~122°)
    arc = rho * (t_angle - math.pi / 2)
    expected = 2 * (tangent + arc) + 2.0
    assert p.length == pytest.approx(expected, rel=1e-9)
    assert _clearance(p, obs) >= rho - 1e-6
    top = max(p.points[:, 1].max(), -p.points[:, 1].min())  # over the top or the bottom
    assert top == pytest.approx(1 + rho, abs=1e-6)


def test_path_never_enters_a_polygon() -> None:
    # A long thin wall: the path must go around its end, not through it.
    wall = np.array([[1.0, -3.0], [1.2, -3.0], [1.2, 3.0], [1.0, 3.0]])
    world = type("W", (), {"segments": NO_SEGS, "circles": NO_CIRCLES, "polygons": [wall]})()
    obs = Obstacles.from_world(world)
    p = shortest_path(obs, (0.0, 0.0), (2.0, 0.0), robot_radius=0.2, margin=0.0)
    assert p.length > 2 * math.hypot(1.0, 3.0)  # at least to the wall's end and back
    assert not points_in_polygon(p.points, wall).any()
    assert _clearance(p, obs) >= 0.2 - 1e-6


def test_room_with_obstacles_is_feasible_and_beats_a_grid_bound() -> None:
    walls = np.array([[0, 0, 5, 0], [5, 0, 5, 5], [5, 5, 0, 5], [0, 5, 0, 0]], float)
    circles = np.array([[2.5, 2.5, 0.5], [1.5, 3.5, 0.4], [3.5, 1.2, 0.3]])
    obs = Obstacles(walls, circles)
    p = shortest_path(obs, (0.5, 0.5), (4.5, 4.5))
    assert p.length >= math.hypot(4, 4)
    assert _clearance(p, obs) >= p.clearance - 1e-6
    # Compare with an 8-connected grid search on 2 cm cells (an upper bound up to ~8 %).
    h = 0.02
    xs = np.arange(0, 5 + h / 2, h)
    gx, gy = np.meshgrid(xs, xs, indexing="ij")
    pts = np.column_stack([gx.ravel(), gy.ravel()])
    dist = point_segment_distance(pts, walls).min(1)
    dist = np.minimum(dist, (np.hypot(pts[:, None, 0] - circles[:, 0],
                                      pts[:, None, 1] - circles[:, 1]) - circles[:, 2]).min(1))
    free = (dist >= p.clearance).reshape(gx.shape)
    grid = _grid_dijkstra(free, (25, 25), (225, 225)) * h
    assert p.length <= grid + 1e-9
    assert grid <= p.length * 1.09


def _grid_dijkstra(free: np.ndarray, s: tuple[int, int], g: tuple[int, int]) -> float:
    import heapq

    n, m = free.shape
    best = {s: 0.0}
    heap = [(0.0, s)]
    steps = [(dx, dy, math.hypot(dx, dy)) for dx in (-1, 0, 1) for dy in (-1, 0, 1)
             if dx or dy]
    while heap:
        d, (i, j) = heapq.heappop(heap)
        if (i, j) == g:
            return d
        if d > best.get((i, j), math.inf):
            continue
        for dx, dy, w in steps:
            a, b = i + dx, j + dy
            if 0 <= a < n and 0 <= b < m and free[a, b] and d + w < best.get((a, b), math.inf):
                best[(a, b)] = d + w
                heapq.heappush(heap, (d + w, (a, b)))
    return math.inf


def test_start_inside_clearance_and_no_path_are_errors() -> None:
    obs = Obstacles(NO_SEGS, np.array([[0.0, 0.0, 0.5]]))
    with pytest.raises(PlanningError, match="start"):
        shortest_path(obs, (0.6, 0.0), (3.0, 0.0))
    ring = np.array([[math.cos(t), math.sin(t)] for t in np.linspace(0, 2 * math.pi, 13)[:-1]])
    segs = np.hstack([ring * 2, np.roll(ring, -1, axis=0) * 2])
    with pytest.raises(PlanningError, match="no collision-free path"):
        shortest_path(Obstacles(segs, NO_CIRCLES), (0.0, 0.0), (4.0, 0.0))


def test_deviation_and_geometry_helpers() -> None:
    path = ShortestPath(2.0, np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]]), 0.2)
    dev = path.deviation([[0.5, 0.3], [1.5, 0.5], [0.0, 0.0]])
    assert np.allclose(dev, [0.3, 0.5, 0.0])
    d = segment_segment_distance(np.array([0.0, 0.0]), np.array([1.0, 0.0]),
                                 np.array([0.5, -1.0]), np.array([0.5, 1.0]))
    assert d == 0.0
    d = segment_segment_distance(np.array([0.0, 0.0]), np.array([1.0, 0.0]),
                                 np.array([2.0, 1.0]), np.array([2.0, 3.0]))
    assert d == pytest.approx(math.sqrt(2))
    assert path_length([[0, 0], [3, 4], [3, 5]]) == pytest.approx(6.0)
