"""Worlds: YAML files of walls, circles and polygons with named start poses and goals.

A world is a rectangle of ``bounds`` closed by four walls, plus obstacles:

* ``walls`` -- zero-thickness wall segments ``[x1, y1, x2, y2]`` or polylines
  ``[[x, y], [x, y], ...]``;
* ``circles`` -- solid discs ``[cx, cy, r]`` or ``{x: .., y: .., r: ..}``;
* ``polygons`` -- solid simple polygons ``[[x, y], ...]`` (closed automatically);
* ``boxes`` -- axis-aligned solid rectangles ``[xmin, ymin, xmax, ymax]`` (stored as polygons);
* ``starts`` -- named robot poses ``{x, y, theta_deg}`` or ``{x, y, theta}`` (radians);
* ``goals`` -- named goal points ``[x, y]`` or ``{x, y}``.

Everything is in metres and radians (``theta_deg`` is the one exception, and says so).
The full format is in ``docs/worlds.md``.  :func:`load_world` validates a file and raises
:class:`WorldError` naming the file and the field (``rooms.yaml: circles[3].r: must be > 0``).

A world costs the simulator work per obstacle edge at every step, so its size is bounded
before anything in it is checked: at most :data:`MAX_OBSTACLES` obstacles and
:data:`MAX_POINTS` polygon and polyline vertices (:data:`MAX_POLYGON_VERTICES` in one
polygon), at most :data:`MAX_NAMED` starts and goals (and the YAML file at most
:data:`~fuzzy_avoid.files.yaml_safe.MAX_YAML_BYTES`); every coordinate lies within
:data:`MAX_COORDINATE` metres of the origin, and the bounds hold the robot.

This module is numpy only (no rclpy): the simulator, the learners and the evaluation all
load worlds through it.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fuzzy_avoid.core.constants import ROBOT_RADIUS
from fuzzy_avoid.errors import InputError, WorldError
from fuzzy_avoid.files.atomic import not_regular
from fuzzy_avoid.files.yaml_safe import YamlError, load_yaml, quote, read_yaml_file

#: Where the shipped world files live.
WORLDS_DIR = Path(__file__).resolve().parent / "worlds"

_TOP_KEYS = ("name", "description", "bounds", "walls", "circles", "polygons", "boxes",
             "starts", "goals")
_EPS = 1e-9
#: Most obstacles a world may hold: walls, circles, polygons and boxes together.
MAX_OBSTACLES = 1000
#: Most vertices of polygons and polyline walls a world may hold, all together.
MAX_POINTS = 4096
#: Most vertices of one polygon (its simplicity check compares every pair of edges).
MAX_POLYGON_VERTICES = 512
#: Largest distance of any coordinate from the origin, metres (and largest radius).
MAX_COORDINATE = 1e4
#: Most start poses and goals a world may name (each is checked against every obstacle).
MAX_NAMED = 1000
#: Largest |heading| of a start, in turns (theta_deg / 360, theta / 2 pi).
MAX_TURNS = 10


class Pose(NamedTuple):
    """A robot pose in the world frame: position (m) and heading (rad, CCW from +x)."""

    x: float
    y: float
    theta: float


@dataclass(frozen=True, eq=False)
class World:
    """A loaded, validated world.

    ``segments`` holds every straight obstacle edge as ``[x1, y1, x2, y2]`` rows: the four
    bound walls first, then the ``walls`` of the file, then the polygon (and box) edges.
    ``wall_count`` says how many leading rows are walls (bounds included).
    ``starts`` keep the file's order; the first is the default start.
    """

    name: str
    source: str
    bounds: tuple[float, float, float, float]
    segments: NDArray[np.float64]
    circles: NDArray[np.float64]
    polygons: tuple[NDArray[np.float64], ...]
    starts: dict[str, Pose]
    goals: dict[str, tuple[float, float]]
    description: str = ""
    wall_count: int = 4
    #: How to load it again from any directory: the shipped name, or an absolute path
    #: ("" for a world parsed from text).
    ref: str = ""
    _cache: dict[str, Any] = field(default_factory=dict, repr=False)

    @property
    def default_start(self) -> Pose:
        """The first start pose of the file."""
        return next(iter(self.starts.values()))

    @property
    def obstacle_count(self) -> int:
        """Walls (without the bounds), circles and polygons: the file's obstacles."""
        return (self.wall_count - 4) + len(self.circles) + len(self.polygons)

    def start(self, name: str) -> Pose:
        """The start pose called ``name``; KeyError-free: a WorldError naming the choices."""
        try:
            return self.starts[name]
        except KeyError:
            raise WorldError(
                f"{self.source}: starts: no start named {name!r} "
                f"(have: {', '.join(self.starts) or 'none'})"
            ) from None

    def goal(self, name: str) -> tuple[float, float]:
        """The goal called ``name``, or a WorldError naming the choices."""
        try:
            return self.goals[name]
        except KeyError:
            raise WorldError(
                f"{self.source}: goals: no goal named {name!r} "
                f"(have: {', '.join(self.goals) or 'none'})"
            ) from None

    def distance_to_obstacles(self, points: ArrayLike) -> NDArray[np.float64]:
        """Distance (m) from each point (N, 2) to the nearest obstacle, shape (N,).

        0 for a point inside a circle or polygon or outside the bounds.  A robot centred at
        ``p`` is free of contact when ``distance_to_obstacles(p) > ROBOT_RADIUS``.
        """
        pts = np.asarray(points, dtype=np.float64)
        single = pts.ndim == 1
        pts = np.atleast_2d(pts)
        if pts.shape[-1] != 2:
            raise InputError(f"points must have shape (N, 2), got {pts.shape}")
        dist = _points_to_segments(pts, self.segments).min(axis=1, initial=np.inf)
        if len(self.circles):
            cd = np.hypot(pts[:, None, 0] - self.circles[None, :, 0],
                          pts[:, None, 1] - self.circles[None, :, 1]) - self.circles[None, :, 2]
            dist = np.minimum(dist, cd.min(axis=1))
        inside = np.zeros(len(pts), dtype=bool)
        for poly in self.polygons:
            inside |= _points_in_polygon(pts, poly)
        xmin, ymin, xmax, ymax = self.bounds
        outside = (pts[:, 0] < xmin) | (pts[:, 0] > xmax) | (pts[:, 1] < ymin) | (
            pts[:, 1] > ymax)
        dist = np.where(inside | outside, 0.0, np.maximum(dist, 0.0))
        return dist[0:1] if single else dist

    def is_free(self, points: ArrayLike, radius: float = ROBOT_RADIUS) -> NDArray[np.bool_]:
        """True where a disc of ``radius`` centred at each point touches no obstacle."""
        return self.distance_to_obstacles(points) > radius

    def sample_free_poses(self, n: int, rng: np.random.Generator,
                          clearance: float = ROBOT_RADIUS + 0.05) -> NDArray[np.float64]:
        """``n`` random poses (n, 3), uniform over the free space with ``clearance`` (m).

        Rejection sampling over the bounds; headings uniform in [-pi, pi).
        """
        xmin, ymin, xmax, ymax = self.bounds
        out = np.empty((0, 3))
        for _ in range(1000):
            if len(out) >= n:
                break
            m = max(64, 2 * (n - len(out)))
            cand = np.column_stack([
                rng.uniform(xmin, xmax, m), rng.uniform(ymin, ymax, m),
                rng.uniform(-math.pi, math.pi, m),
            ])
            ok = self.distance_to_obstacles(cand[:, :2]) > clearance
            out = np.vstack([out, cand[ok]])
        if len(out) < n:
            raise WorldError(f"{self.source}: no free space with clearance {clearance} m")
        return out[:n]


# ----------------------------------------------------------------------------- geometry


def _points_to_segments(pts: NDArray[np.float64], seg: NDArray[np.float64]
                        ) -> NDArray[np.float64]:
    """Distances (N, M) from points (N, 2) to segments (M, 4)."""
    ax, ay = seg[:, 0], seg[:, 1]
    dx, dy = seg[:, 2] - ax, seg[:, 3] - ay
    dd = dx * dx + dy * dy
    wx = pts[:, None, 0] - ax[None, :]
    wy = pts[:, None, 1] - ay[None, :]
    t = np.clip((wx * dx + wy * dy) / dd, 0.0, 1.0)
    return np.hypot(wx - t * dx, wy - t * dy)


def _points_in_polygon(pts: NDArray[np.float64], poly: NDArray[np.float64]
                       ) -> NDArray[np.bool_]:
    """Even-odd rule point-in-polygon test for points (N, 2) against vertices (K, 2)."""
    x, y = pts[:, 0:1], pts[:, 1:2]
    x1, y1 = poly[:, 0], poly[:, 1]
    x2, y2 = np.roll(x1, -1), np.roll(y1, -1)
    crosses = (y1 > y) != (y2 > y)
    with np.errstate(divide="ignore", invalid="ignore"):
        xi = x1 + (y - y1) * (x2 - x1) / (y2 - y1)
    return np.asarray(((crosses & (x < xi)).sum(axis=1) % 2) == 1)


def _first_crossing(poly: NDArray[np.float64]) -> tuple[int, int] | None:
    """The first pair (a, c), a < c, of non-neighbouring edges of the closed polygon
    ``poly`` (K, 2) that cross properly, or None; all pairs at once."""
    k = len(poly)
    p1, p2 = poly, np.roll(poly, -1, axis=0)
    a, c = np.triu_indices(k, 1)
    keep = (c != a + 1) & ~((a == 0) & (c == k - 1))  # neighbours share a vertex
    a, c = a[keep], c[keep]

    def orient(p: NDArray[np.float64], q: NDArray[np.float64],
               r: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.asarray((q[:, 0] - p[:, 0]) * (r[:, 1] - p[:, 1])
                          - (q[:, 1] - p[:, 1]) * (r[:, 0] - p[:, 0]))

    d1, d2 = orient(p1[c], p2[c], p1[a]), orient(p1[c], p2[c], p2[a])
    d3, d4 = orient(p1[a], p2[a], p1[c]), orient(p1[a], p2[a], p2[c])
    hit = np.flatnonzero((d1 * d2 < 0) & (d3 * d4 < 0))
    if not len(hit):
        return None
    return int(a[hit[0]]), int(c[hit[0]])


# ----------------------------------------------------------------------------- loading


def world_names() -> list[str]:
    """Names of the shipped worlds, in natural order (course_2 before course_10)."""
    def key(name: str) -> list[Any]:
        return [int(p) if p.isdigit() else p for p in re.split(r"(\d+)", name)]

    return sorted((p.stem for p in WORLDS_DIR.glob("*.yaml")), key=key)


def world_path(name_or_path: str | Path) -> Path:
    """The file behind a shipped world name or a path (no loading)."""
    text = str(name_or_path)
    candidate = Path(text).expanduser()
    looks_like_path = (
        isinstance(name_or_path, Path) or "/" in text or text.endswith((".yaml", ".yml"))
    )
    if looks_like_path:
        shipped_file = WORLDS_DIR / text
        if "/" not in text and not candidate.exists() and shipped_file.is_file():
            return shipped_file  # e.g. "rl_arena.yaml", as older checkpoints name it
        return candidate
    shipped = WORLDS_DIR / f"{text}.yaml"
    if re.fullmatch(r"[A-Za-z0-9_.-]+", text) and shipped.is_file():
        return shipped
    if candidate.is_file():  # a bare file name that is not a shipped world
        return candidate
    raise WorldError(
        f"unknown world {text!r}: give a shipped name ({', '.join(world_names())}) "
        f"or a path to a .yaml file"
    )


def load_world(name_or_path: str | Path) -> World:
    """Load and validate a world: a shipped name (``rooms``) or a path to a YAML file."""
    path = world_path(name_or_path)
    label = path.name if path.parent == WORLDS_DIR else str(name_or_path)
    problem = not_regular(path)
    if problem:
        raise WorldError(f"{label}: {problem}")
    try:
        data = read_yaml_file(path)
    except FileNotFoundError:
        raise WorldError(f"{label}: no such file") from None
    except OSError as exc:
        raise WorldError(f"{label}: cannot read: {exc}") from None
    except YamlError as exc:
        raise WorldError(f"{label}: {exc}") from None
    world = _Builder(label).build(data, path.stem)
    return replace(world, ref=path.stem if path.parent == WORLDS_DIR else str(path.resolve()))


def parse_world(text: str, label: str = "<string>", default_name: str = "world") -> World:
    """Parse and validate world YAML ``text``; ``label`` names the file in errors."""

    try:
        data = load_yaml(text)
    except YamlError as exc:
        raise WorldError(f"{label}: {exc}") from None
    return _Builder(label).build(data, default_name)


class _Builder:
    """Validates the parsed YAML of one file; every error names the file and the field."""

    def __init__(self, label: str) -> None:
        self.label = label

    def fail(self, fieldname: str, message: str) -> WorldError:
        return WorldError(f"{self.label}: {fieldname}: {message}")

    # -- scalars and points --

    def number(self, value: Any, fieldname: str, limit: float = MAX_COORDINATE) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.fail(fieldname, f"must be a number, got {quote(value)}")
        if not math.isfinite(value):
            raise self.fail(fieldname, f"must be finite, got {quote(value)}")
        if abs(value) > limit:
            raise self.fail(fieldname, f"{value:g} is beyond the limit of {limit:g} "
                            f"({'MAX_COORDINATE, metres' if limit == MAX_COORDINATE else 'turns'})")
        return float(value)

    def seq(self, value: Any, fieldname: str, length: int | None = None,
            what: str = "a list") -> list[Any]:
        if not isinstance(value, list):
            raise self.fail(fieldname, f"must be {what}, got {quote(value)}")
        if length is not None and len(value) != length:
            raise self.fail(fieldname, f"must be {what}, got {len(value)} entries")
        return value

    def point(self, value: Any, fieldname: str) -> tuple[float, float]:
        if isinstance(value, dict):
            self.keys(value, fieldname, required=("x", "y"))
            return (self.number(value["x"], f"{fieldname}.x"),
                    self.number(value["y"], f"{fieldname}.y"))
        items = self.seq(value, fieldname, 2, "a point [x, y]")
        return (self.number(items[0], f"{fieldname}.x"), self.number(items[1], f"{fieldname}.y"))

    def keys(self, value: Mapping[str, Any], fieldname: str, required: Sequence[str],
             optional: Sequence[str] = ()) -> None:
        for key in value:
            if key not in required and key not in optional:
                allowed = ", ".join([*required, *optional])
                raise self.fail(f"{fieldname}.{key}", f"unknown field (allowed: {allowed})")
        for key in required:
            if key not in value:
                raise self.fail(f"{fieldname}.{key}", "missing")

    def inside(self, pt: tuple[float, float], fieldname: str) -> None:
        xmin, ymin, xmax, ymax = self.bounds
        tol = 1e-9
        if not (xmin - tol <= pt[0] <= xmax + tol and ymin - tol <= pt[1] <= ymax + tol):
            raise self.fail(
                fieldname,
                f"point ({pt[0]:g}, {pt[1]:g}) lies outside the bounds "
                f"[{xmin:g}, {ymin:g}, {xmax:g}, {ymax:g}]",
            )

    # -- sections --

    def build(self, data: Any, default_name: str) -> World:
        if not isinstance(data, dict):
            raise WorldError(f"{self.label}: must be a YAML mapping with at least "
                             f"'bounds' and 'starts', got {type(data).__name__}")
        for key in data:
            if key not in _TOP_KEYS:
                raise self.fail(str(key), f"unknown field (allowed: {', '.join(_TOP_KEYS)})")
        name = data.get("name", default_name)
        if not isinstance(name, str) or not re.fullmatch(r"[A-Za-z0-9_.-]+", name):
            raise self.fail("name", f"must be a word of letters, digits, '_', '-', got {name!r}")
        description = data.get("description", "")
        if not isinstance(description, str):
            raise self.fail("description", "must be a string")
        if "bounds" not in data:
            raise self.fail("bounds", "missing (give [xmin, ymin, xmax, ymax] in metres)")
        b = self.seq(data["bounds"], "bounds", 4, "[xmin, ymin, xmax, ymax]")
        xmin, ymin, xmax, ymax = (self.number(v, f"bounds[{i}]") for i, v in enumerate(b))
        if not xmax > xmin:
            raise self.fail("bounds", f"xmax ({xmax:g}) must be > xmin ({xmin:g})")
        if not ymax > ymin:
            raise self.fail("bounds", f"ymax ({ymax:g}) must be > ymin ({ymin:g})")
        room = 2 * ROBOT_RADIUS
        if not (xmax - xmin > room and ymax - ymin > room):
            raise self.fail("bounds", f"a floor of {xmax - xmin:g} x {ymax - ymin:g} m cannot "
                            f"hold the robot (diameter {room:g} m)")
        self.bounds = (xmin, ymin, xmax, ymax)
        self.check_size(data)
        segments: list[list[float]] = [
            [xmin, ymin, xmax, ymin], [xmax, ymin, xmax, ymax],
            [xmax, ymax, xmin, ymax], [xmin, ymax, xmin, ymin],
        ]
        segments += self.walls(data.get("walls"))
        wall_count = len(segments)
        circles = self.circles(data.get("circles"))
        polygons = self.polygons(data.get("polygons"), "polygons")
        polygons += self.boxes(data.get("boxes"))
        for poly in polygons:
            k = len(poly)
            segments += [[*poly[i], *poly[(i + 1) % k]] for i in range(k)]
        seg_arr = np.asarray(segments, dtype=np.float64).reshape(-1, 4)
        circ_arr = np.asarray(circles, dtype=np.float64).reshape(-1, 3)
        poly_arrs = tuple(np.asarray(p, dtype=np.float64) for p in polygons)
        for arr in (seg_arr, circ_arr, *poly_arrs):
            arr.setflags(write=False)
        world = World(
            name=name, source=self.label, bounds=self.bounds, segments=seg_arr,
            circles=circ_arr, polygons=poly_arrs, starts={}, goals={},
            description=description, wall_count=wall_count,
        )
        world.starts.update(self.starts(data.get("starts"), world))
        world.goals.update(self.goals(data.get("goals"), world))
        return world

    def check_size(self, data: Mapping[str, Any]) -> None:
        """Refuse a world beyond :data:`MAX_OBSTACLES` / :data:`MAX_POINTS` before any of
        its obstacles is checked (one look at each list)."""
        counts = {key: len(data[key]) for key in ("walls", "circles", "polygons", "boxes")
                  if isinstance(data.get(key), list)}
        total = sum(counts.values())
        if total > MAX_OBSTACLES:
            which = ", ".join(f"{k} {n}" for k, n in counts.items() if n)
            raise self.fail(max(counts, key=lambda k: counts[k]),
                            f"{total} obstacles ({which}), over the limit of {MAX_OBSTACLES} "
                            "(MAX_OBSTACLES)")
        points = 0
        for key in ("walls", "polygons"):
            items = data.get(key)
            for i, item in enumerate(items if isinstance(items, list) else ()):
                if isinstance(item, list) and item and isinstance(item[0], (list, dict)):
                    points += len(item)
                    if key == "polygons" and len(item) > MAX_POLYGON_VERTICES:
                        raise self.fail(f"polygons[{i}]", f"{len(item)} vertices, over the "
                                        f"limit of {MAX_POLYGON_VERTICES} "
                                        "(MAX_POLYGON_VERTICES)")
        if points > MAX_POINTS:
            raise self.fail("polygons", f"{points} polygon and polyline vertices, over the "
                            f"limit of {MAX_POINTS} (MAX_POINTS)")
        for key in ("starts", "goals"):
            named = data.get(key)
            if isinstance(named, dict) and len(named) > MAX_NAMED:
                raise self.fail(key, f"{len(named)} entries, over the limit of {MAX_NAMED} "
                                "(MAX_NAMED)")

    def walls(self, value: Any) -> list[list[float]]:
        if value is None:
            return []
        out: list[list[float]] = []
        for i, item in enumerate(self.seq(value, "walls")):
            f = f"walls[{i}]"
            items = self.seq(item, f, None, "[x1, y1, x2, y2] or a polyline [[x, y], ...]")
            if items and isinstance(items[0], (list, dict)):
                if len(items) < 2:
                    raise self.fail(f, "a polyline needs at least 2 points")
                pts = [self.point(p, f"{f}[{j}]") for j, p in enumerate(items)]
                for j, p in enumerate(pts):
                    self.inside(p, f"{f}[{j}]")
                for j in range(len(pts) - 1):
                    if math.dist(pts[j], pts[j + 1]) < 1e-6:
                        raise self.fail(f"{f}[{j + 1}]", "repeats the previous point")
                    out.append([*pts[j], *pts[j + 1]])
            else:
                if len(items) != 4:
                    raise self.fail(f, "must be [x1, y1, x2, y2] or a polyline [[x, y], ...]")
                x1, y1, x2, y2 = (self.number(v, f"{f}[{j}]") for j, v in enumerate(items))
                self.inside((x1, y1), f)
                self.inside((x2, y2), f)
                if math.hypot(x2 - x1, y2 - y1) < 1e-6:
                    raise self.fail(f, "has zero length")
                out.append([x1, y1, x2, y2])
        return out

    def circles(self, value: Any) -> list[list[float]]:
        if value is None:
            return []
        out: list[list[float]] = []
        for i, item in enumerate(self.seq(value, "circles")):
            f = f"circles[{i}]"
            if isinstance(item, dict):
                self.keys(item, f, required=("x", "y", "r"))
                raw = [item["x"], item["y"], item["r"]]
            else:
                raw = self.seq(item, f, 3, "[cx, cy, r] or {x, y, r}")
            cx, cy, r = (self.number(v, f"{f}.{k}") for v, k in zip(raw, "xyr", strict=True))
            if not r > 0:
                raise self.fail(f"{f}.r", f"must be > 0, got {r:g}")
            xmin, ymin, xmax, ymax = self.bounds
            if cx - r < xmin - _EPS or cx + r > xmax + _EPS or cy - r < ymin - _EPS or (
                    cy + r > ymax + _EPS):
                raise self.fail(f, f"circle at ({cx:g}, {cy:g}) r={r:g} leaves the bounds")
            out.append([cx, cy, r])
        return out

    def polygons(self, value: Any, section: str) -> list[list[tuple[float, float]]]:
        if value is None:
            return []
        out: list[list[tuple[float, float]]] = []
        for i, item in enumerate(self.seq(value, section)):
            f = f"{section}[{i}]"
            items = self.seq(item, f, None, "a list of vertices [[x, y], ...]")
            if len(items) < 3:
                raise self.fail(f, f"needs at least 3 vertices, got {len(items)}")
            pts = [self.point(p, f"{f}[{j}]") for j, p in enumerate(items)]
            if len(pts) > 3 and math.dist(pts[0], pts[-1]) < 1e-9:
                pts = pts[:-1]  # closing vertex repeated: fine
            for j, p in enumerate(pts):
                self.inside(p, f"{f}[{j}]")
            self.check_simple(pts, f)
            out.append(pts)
        return out

    def check_simple(self, pts: list[tuple[float, float]], f: str) -> None:
        k = len(pts)
        arr = np.asarray(pts)
        for j in range(k):
            if math.dist(pts[j], pts[(j + 1) % k]) < 1e-6:
                raise self.fail(f"{f}[{(j + 1) % k}]", "repeats the previous vertex")
        crossing = _first_crossing(arr)
        if crossing is not None:
            raise self.fail(f, f"edges {crossing[0]} and {crossing[1]} cross (the polygon must "
                            "be simple)")
        area = 0.5 * float(np.sum(arr[:, 0] * np.roll(arr[:, 1], -1)
                                  - np.roll(arr[:, 0], -1) * arr[:, 1]))
        if abs(area) < 1e-9:
            raise self.fail(f, "has zero area")

    def boxes(self, value: Any) -> list[list[tuple[float, float]]]:
        if value is None:
            return []
        out: list[list[tuple[float, float]]] = []
        for i, item in enumerate(self.seq(value, "boxes")):
            f = f"boxes[{i}]"
            raw = self.seq(item, f, 4, "[xmin, ymin, xmax, ymax]")
            x1, y1, x2, y2 = (self.number(v, f"{f}[{j}]") for j, v in enumerate(raw))
            if not (x2 > x1 and y2 > y1):
                raise self.fail(f, "needs xmax > xmin and ymax > ymin")
            self.inside((x1, y1), f)
            self.inside((x2, y2), f)
            out.append([(x1, y1), (x2, y1), (x2, y2), (x1, y2)])
        return out

    def starts(self, value: Any, world: World) -> dict[str, Pose]:
        if value is None:
            raise self.fail("starts", "missing: give at least one named start pose "
                            "{x, y, theta_deg}")
        if not isinstance(value, dict) or not value:
            raise self.fail("starts", "must be a non-empty mapping name -> {x, y, theta_deg}")
        out: dict[str, Pose] = {}
        for key, item in value.items():
            f = f"starts.{key}"
            if not isinstance(item, dict):
                raise self.fail(f, "must be {x, y, theta_deg} or {x, y, theta} (radians)")
            self.keys(item, f, required=("x", "y"), optional=("theta", "theta_deg"))
            if ("theta" in item) == ("theta_deg" in item):
                raise self.fail(f, "give exactly one of theta (rad) or theta_deg (degrees)")
            x = self.number(item["x"], f"{f}.x")
            y = self.number(item["y"], f"{f}.y")
            if "theta" in item:
                theta = self.number(item["theta"], f"{f}.theta", 2 * math.pi * MAX_TURNS)
            else:
                theta = math.radians(self.number(item["theta_deg"], f"{f}.theta_deg",
                                                 360.0 * MAX_TURNS))
            theta = math.atan2(math.sin(theta), math.cos(theta))
            self.clear_of_obstacles((x, y), f, world, "the robot disc")
            out[str(key)] = Pose(x, y, theta)
        return out

    def goals(self, value: Any, world: World) -> dict[str, tuple[float, float]]:
        if value is None:
            return {}
        if not isinstance(value, dict):
            raise self.fail("goals", "must be a mapping name -> [x, y]")
        out: dict[str, tuple[float, float]] = {}
        for key, item in value.items():
            f = f"goals.{key}"
            pt = self.point(item, f)
            self.clear_of_obstacles(pt, f, world, "a robot centred on the goal")
            out[str(key)] = pt
        return out

    def clear_of_obstacles(self, pt: tuple[float, float], f: str, world: World,
                           what: str) -> None:
        self.inside(pt, f)
        clearance = float(world.distance_to_obstacles(np.asarray([pt]))[0])
        if not clearance > ROBOT_RADIUS:  # NaN is no clearance
            raise self.fail(
                f, f"{what} (radius {ROBOT_RADIUS:g} m) at ({pt[0]:g}, {pt[1]:g}) touches an "
                f"obstacle (clearance {clearance:.3f} m)",
            )
