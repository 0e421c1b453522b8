"""World files: loading, validation errors that name file and field, shipped worlds, queries."""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import numpy as np
import pytest

from fuzzy_avoid.core.constants import ROBOT_RADIUS
from fuzzy_avoid.errors import WorldError
from sim_node.world import Pose, load_world, parse_world, world_names

GOOD = """
bounds: [0, 0, 6, 4]
walls:
  - [1.0, 0.0, 1.0, 1.0]
  - [[3, 4], [3, 3], [4, 3]]
circles:
  - [2.0, 2.0, 0.3]
  - {x: 5.0, y: 1.0, r: 0.2}
polygons:
  - [[4.5, 2.5], [5.5, 2.5], [5.0, 3.5]]
boxes:
  - [0.0, 3.0, 0.5, 4.0]
starts:
  a: {x: 0.5, y: 2.0, theta_deg: 90}
  b: {x: 3.0, y: 1.0, theta: -3.0}
goals:
  g: [5.0, 2.0]
  h: {x: 2.0, y: 3.2}
"""


def test_parse_good_world() -> None:
    w = parse_world(GOOD, "good.yaml", default_name="good")
    assert w.name == "good" and w.source == "good.yaml"
    assert w.bounds == (0.0, 0.0, 6.0, 4.0)
    # 4 bound walls + 1 wall + 2 polyline pieces, then 3 triangle + 4 box edges
    assert w.wall_count == 7
    assert w.segments.shape == (7 + 3 + 4, 4)
    assert w.segments[:4].tolist() == [[0, 0, 6, 0], [6, 0, 6, 4], [6, 4, 0, 4], [0, 4, 0, 0]]
    assert w.circles.tolist() == [[2.0, 2.0, 0.3], [5.0, 1.0, 0.2]]
    assert len(w.polygons) == 2 and w.polygons[1].shape == (4, 2)
    assert w.starts["a"] == Pose(0.5, 2.0, pytest.approx(math.pi / 2))
    assert w.starts["b"].theta == pytest.approx(-3.0)
    assert list(w.starts) == ["a", "b"] and w.default_start == w.starts["a"]
    assert w.goals == {"g": (5.0, 2.0), "h": (2.0, 3.2)}
    assert w.obstacle_count == 3 + 2 + 2
    assert not w.segments.flags.writeable


def test_distance_to_obstacles_known_points() -> None:
    w = parse_world(GOOD, "good.yaml")
    d = w.distance_to_obstacles([
        [2.0, 2.6],    # 0.3 above the circle of radius 0.3 at (2, 2)
        [2.0, 2.1],    # inside that circle
        [5.0, 2.8],    # inside the triangle
        [1.5, 0.5],    # 0.5 from the wall x = 1 (y in [0, 1])
        [7.0, 1.0],    # outside the bounds
    ])
    assert d[0] == pytest.approx(0.3)
    assert d[1] == 0.0 and d[2] == 0.0 and d[4] == 0.0
    assert d[3] == pytest.approx(0.5)
    free = w.is_free([[2.0, 2.6], [2.0, 2.45]])
    assert free.tolist() == [True, False]  # the robot disc (0.2) touches at 0.15


def test_sample_free_poses_are_free() -> None:
    w = parse_world(GOOD, "good.yaml")
    poses = w.sample_free_poses(200, np.random.default_rng(3), clearance=0.3)
    assert poses.shape == (200, 3)
    assert (w.distance_to_obstacles(poses[:, :2]) > 0.3).all()
    assert (np.abs(poses[:, 2]) <= math.pi).all()


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        ("circles:\n  - [2, 2, 0.3]\n  - [1, 1, 0.2]\n  - [3, 1, 0.2]\n  - [4, 1, -0.1]",
         "bad.yaml: circles[3].r: must be > 0"),
        ("circles:\n  - {x: 1, y: 1, radius: 0.2}", "bad.yaml: circles[0].radius: unknown field"),
        ("circles:\n  - [1, 1]", "bad.yaml: circles[0]: must be [cx, cy, r]"),
        ("circles:\n  - [5.9, 1, 0.2]", "bad.yaml: circles[0]: circle at (5.9, 1) r=0.2 leaves"),
        ("walls:\n  - [1, 1, 1, 1]", "bad.yaml: walls[0]: has zero length"),
        ("walls:\n  - [1, 1, 9, 1]", "bad.yaml: walls[0]: point (9, 1) lies outside the bounds"),
        ("walls:\n  - [1, 1, true, 2]", "bad.yaml: walls[0][2]: must be a number"),
        ("walls:\n  - [[1, 1]]", "bad.yaml: walls[0]: a polyline needs at least 2 points"),
        ("polygons:\n  - [[1, 1], [2, 2]]", "bad.yaml: polygons[0]: needs at least 3 vertices"),
        ("polygons:\n  - [[1, 1], [2, 1], [1, 2], [2, 2]]",
         "bad.yaml: polygons[0]: edges 1 and 3 cross"),
        ("polygons:\n  - [[1, 1], [2, 2], [3, 3]]", "bad.yaml: polygons[0]: has zero area"),
        ("boxes:\n  - [2, 2, 1, 3]", "bad.yaml: boxes[0]: needs xmax > xmin"),
        ("colour: red", "bad.yaml: colour: unknown field"),
        ("goals:\n  g: [0.1, 0.1]", "bad.yaml: goals.g: a robot centred on the goal"),
        ("goals: [1, 2]", "bad.yaml: goals: must be a mapping"),
    ],
)
def test_errors_name_file_and_field(edit: str, message: str) -> None:
    text = "bounds: [0, 0, 6, 4]\nstarts:\n  s: {x: 3, y: 3, theta_deg: 0}\n" + edit + "\n"
    with pytest.raises(WorldError) as err:
        parse_world(text, "bad.yaml")
    assert str(err.value).startswith(message), str(err.value)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("bounds: [0, 0, 6]\nstarts: {s: {x: 1, y: 1, theta: 0}}",
         "bad.yaml: bounds: must be [xmin, ymin, xmax, ymax]"),
        ("bounds: [0, 0, 0, 4]\nstarts: {s: {x: 1, y: 1, theta: 0}}",
         "bad.yaml: bounds: xmax (0) must be > xmin (0)"),
        ("starts: {s: {x: 1, y: 1, theta: 0}}", "bad.yaml: bounds: missing"),
        ("bounds: [0, 0, 6, 4]", "bad.yaml: starts: missing"),
        ("bounds: [0, 0, 6, 4]\nstarts: {s: {x: 1, y: 1}}",
         "bad.yaml: starts.s: give exactly one of theta (rad) or theta_deg"),
        ("bounds: [0, 0, 6, 4]\nstarts: {s: {x: 1, y: 1, theta: 0, theta_deg: 0}}",
         "bad.yaml: starts.s: give exactly one of"),
        ("bounds: [0, 0, 6, 4]\nstarts: {s: {x: 0.1, y: 1, theta: 0}}",
         "bad.yaml: starts.s: the robot disc (radius 0.2 m) at (0.1, 1) touches an obstacle"),
        ("bounds: [0, 0, 6, 4]\nstarts: {s: {x: 9, y: 1, theta: 0}}",
         "bad.yaml: starts.s: point (9, 1) lies outside the bounds"),
        ("bounds: [0, 0, 6, 4]\nstarts: {s: {x: .nan, y: 1, theta: 0}}",
         "bad.yaml: starts.s.x: must be finite"),
        ("- just\n- a list", "bad.yaml: must be a YAML mapping"),
        ("bounds: [0, 0, 6, 4\nstarts: {}", "bad.yaml: invalid YAML at line"),
        ("name: 'two words'\nbounds: [0, 0, 6, 4]\nstarts: {s: {x: 1, y: 1, theta: 0}}",
         "bad.yaml: name: must be a word"),
    ],
)
def test_structural_errors(text: str, message: str) -> None:
    with pytest.raises(WorldError) as err:
        parse_world(text, "bad.yaml")
    assert str(err.value).startswith(message), str(err.value)


def test_load_by_path_and_errors(tmp_path: Path) -> None:
    path = tmp_path / "mine.yaml"
    path.write_text(GOOD)
    w = load_world(path)
    assert w.name == "mine" and w.source == str(path)
    assert load_world(str(path)).segments.shape == w.segments.shape
    with pytest.raises(WorldError, match=r"missing.yaml: no such file"):
        load_world(tmp_path / "missing.yaml")
    with pytest.raises(WorldError, match=r"unknown world 'nowhere': give a shipped name"):
        load_world("nowhere")
    bad = tmp_path / "bad.yaml"
    bad.write_text(GOOD.replace("[2.0, 2.0, 0.3]", "[2.0, 2.0, 0]"))
    with pytest.raises(WorldError, match=rf"^{bad}: circles\[0\].r: must be > 0"):
        load_world(bad)


def test_shipped_worlds_load() -> None:
    names = world_names()
    expected = {"rooms", "rl_arena", "corridor", "lab_l4", *(f"course_{k}" for k in range(10))}
    assert expected <= set(names)
    assert names.index("course_2") < names.index("course_9")
    for name in names:
        w = load_world(name)
        assert w.name == name and w.source == f"{name}.yaml"
        for pose in w.starts.values():
            assert w.distance_to_obstacles([pose[:2]])[0] > ROBOT_RADIUS


def test_rl_arena_and_lab_l4_named_poses() -> None:
    arena = load_world("rl_arena")
    assert arena.start("start") == Pose(4.6, 2.6, pytest.approx(math.pi / 2))
    lab = load_world("lab_l4")
    assert "s1" in lab.starts and "g1" in lab.goals
    with pytest.raises(WorldError, match=r"no goal named 'g9' \(have: g1\)"):
        lab.goal("g9")


def test_corridor_is_a_closed_loop_one_metre_wide() -> None:
    w = load_world("corridor")
    xmin, ymin, xmax, ymax = w.bounds
    (block,) = w.polygons
    bx0, by0 = block.min(axis=0)
    bx1, by1 = block.max(axis=0)
    assert [bx0 - xmin, xmax - bx1, by0 - ymin, ymax - by1] == pytest.approx([1.0] * 4)
    # the middle line of the corridor is free all the way round, 0.5 m from both sides
    t = np.linspace(0, 1, 50)[:, None]
    corners = np.array([[0.5, 0.5], [7.5, 0.5], [7.5, 4.5], [0.5, 4.5], [0.5, 0.5]])
    loop = np.vstack([a + t * (b - a) for a, b in itertools.pairwise(corners)])
    assert w.distance_to_obstacles(loop).min() == pytest.approx(0.5)


def test_rooms_doorways_are_wide() -> None:
    w = load_world("rooms")
    # centres of the three corridor doorways and the two inner doors: a robot disc with
    # 0.3 m to spare on each side fits (doorways >= 1.0 m)
    doors = [[2.5, 3.0], [6.9, 3.0], [11.3, 3.0], [4.6, 7.25], [9.4, 4.85]]
    assert (w.distance_to_obstacles(doors) >= 0.6).all()
    assert len(w.starts) >= 3


def test_courses_have_k_obstacles_with_passable_gaps() -> None:
    for k in range(10):
        w = load_world(f"course_{k}")
        assert w.obstacle_count == k and w.wall_count == 4
        start, goal = w.start("start"), np.asarray(w.goal("goal"))
        straight = float(np.hypot(*(goal - start[:2])))
        assert 4.2 <= straight <= 9.3
        shapes = []
        for cx, cy, r in w.circles:
            a = np.linspace(0, 2 * np.pi, 90)
            shapes.append(np.column_stack([cx + r * np.cos(a), cy + r * np.sin(a)]))
        for poly in w.polygons:
            t = np.linspace(0, 1, 30)[:, None]
            shapes.append(np.vstack([poly[i] + t * (poly[(i + 1) % len(poly)] - poly[i])
                                     for i in range(len(poly))]))
        xmin, ymin, xmax, ymax = w.bounds
        for i, pts in enumerate(shapes):
            assert pts[:, 0].min() - xmin >= 0.79 and xmax - pts[:, 0].max() >= 0.79
            assert pts[:, 1].min() - ymin >= 0.79 and ymax - pts[:, 1].max() >= 0.79
            for other in shapes[i + 1:]:
                gap = np.hypot(pts[:, None, 0] - other[None, :, 0],
                               pts[:, None, 1] - other[None, :, 1]).min()
                assert gap >= 0.79, f"course_{k}: gap {gap:.2f} m"
        assert w.distance_to_obstacles([start[:2], goal])[0] > ROBOT_RADIUS + 0.6
