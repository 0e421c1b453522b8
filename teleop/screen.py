"""The operator's top-down view, as text for an 80x24 terminal (ROS-free, numpy only).

The view is centred on the robot with its heading pointing up (so ``i`` moves "up" the
screen), one column = 0.12 m and one row = 0.24 m (a terminal cell is about twice as tall
as wide, so the picture is not squashed).  It shows the robot (``@``, ``^`` ahead of it),
the echo of each of the 24 sonars (``*``; ``!`` for an obstacle closer than the minimum
range; ``.`` at maximum range where a sonar hears nothing) and, when the simulator's
``world_markers`` and ``odom`` are available, the walls and obstacles around (``#``).  On a
real robot without markers the view falls back to the sonar echoes alone.

Beside the view: the 24 readings, the five group distances d of eq. (1) and the key help;
below it, two status lines supplied by the node (speed/turn, recording, elapsed time).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from fuzzy_avoid.core.constants import L_MAX, L_MIN, ROBOT_RADIUS, SONAR_COUNT
from fuzzy_avoid.core.sensing import SONAR_ANGLES, group_distances
from teleop.keys import HELP_LINES

#: Metres per column and per row of the view.
COL_M = 0.12
ROW_M = 0.24
#: Marker types used by sim_node (visualization_msgs/Marker constants).
MARKER_CYLINDER = 3
MARKER_LINE_LIST = 5
MARKER_DELETE = 2
MARKER_DELETEALL = 3


@dataclass
class WorldView:
    """Obstacles in the map frame: segments (M,4) [x1,y1,x2,y2] and circles (C,3) [x,y,r]."""

    segments: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 4)))
    circles: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 3)))

    @property
    def empty(self) -> bool:
        return len(self.segments) == 0 and len(self.circles) == 0


def world_from_markers(markers: Iterable[Any], previous: WorldView | None = None) -> WorldView:
    """The walls (ns ``world_segments``, LINE_LIST) and circles (ns ``world_circles``,
    CYLINDER, scale.x = diameter) of a MarkerArray's markers; other namespaces are ignored.

    Works on anything with the Marker fields (duck typing), so it needs no ROS import.
    """
    segments = [] if previous is None else [previous.segments]
    circles: dict[int, tuple[float, float, float]] = {}
    if previous is not None:
        circles = {i: (float(c[0]), float(c[1]), float(c[2]))
                   for i, c in enumerate(previous.circles)}
    new_segments: list[NDArray[np.float64]] | None = None
    for m in markers:
        if int(m.action) == MARKER_DELETEALL:
            segments, circles, new_segments = [], {}, None
            continue
        if m.ns == "world_segments" and int(m.type) == MARKER_LINE_LIST:
            pts = np.array([[p.x, p.y] for p in m.points], dtype=np.float64)
            n = len(pts) // 2 * 2
            seg = pts[:n].reshape(-1, 4) if n else np.zeros((0, 4))
            new_segments = [seg] if int(m.action) != MARKER_DELETE else []
        elif m.ns == "world_circles" and int(m.type) == MARKER_CYLINDER:
            if int(m.action) == MARKER_DELETE:
                circles.pop(int(m.id), None)
            else:
                circles[int(m.id)] = (float(m.pose.position.x), float(m.pose.position.y),
                                      float(m.scale.x) / 2.0)
    if new_segments is not None:
        segments = new_segments
    seg_arr = np.concatenate(segments) if segments else np.zeros((0, 4))
    circ_arr = np.array(list(circles.values()), dtype=np.float64).reshape(-1, 3)
    return WorldView(seg_arr, circ_arr)


@dataclass
class ViewState:
    """Everything the screen shows; any part may be missing."""

    ranges: NDArray[np.float64] | None = None  # (24,) REP 117 readings
    pose: tuple[float, float, float] | None = None  # (x, y, theta) in the map frame
    world: WorldView | None = None
    status: Sequence[str] = ()
    title: str = "teleop"


def _world_points(world: WorldView, pose: tuple[float, float, float],
                  radius: float) -> NDArray[np.float64]:
    """Points sampled along the world's obstacles within ``radius``, in the robot frame."""
    x, y, th = pose
    step = min(COL_M, ROW_M) / 2.0
    pts: list[NDArray[np.float64]] = []
    for x1, y1, x2, y2 in world.segments:
        # skip segments whose closest point is out of view
        dx, dy = x2 - x1, y2 - y1
        length = math.hypot(dx, dy)
        t = 0.0 if length == 0 else max(0.0, min(1.0, ((x - x1) * dx + (y - y1) * dy)
                                                 / (length * length)))
        if math.hypot(x1 + t * dx - x, y1 + t * dy - y) > radius:
            continue
        n = max(2, int(length / step) + 1)
        s = np.linspace(0.0, 1.0, n)
        pts.append(np.stack([x1 + s * dx, y1 + s * dy], axis=1))
    for cx, cy, r in world.circles:
        if math.hypot(cx - x, cy - y) - r > radius:
            continue
        n = max(8, int(2 * math.pi * r / step) + 1)
        a = np.linspace(0.0, 2 * math.pi, n, endpoint=False)
        pts.append(np.stack([cx + r * np.cos(a), cy + r * np.sin(a)], axis=1))
    if not pts:
        return np.zeros((0, 2))
    world_xy = np.concatenate(pts) - np.array([x, y])
    c, s_ = math.cos(th), math.sin(th)
    forward = world_xy[:, 0] * c + world_xy[:, 1] * s_
    left = -world_xy[:, 0] * s_ + world_xy[:, 1] * c
    return np.stack([forward, left], axis=1)


class _Canvas:
    def __init__(self, cols: int, rows: int) -> None:
        self.cols, self.rows = cols, rows
        self.cells = [[" "] * cols for _ in range(rows)]
        self.cx, self.cy = cols // 2, rows // 2

    def cell(self, forward: float, left: float) -> tuple[int, int] | None:
        col = self.cx + round(-left / COL_M)
        row = self.cy + round(-forward / ROW_M)
        if 0 <= col < self.cols and 0 <= row < self.rows:
            return row, col
        return None

    def put(self, forward: float, left: float, ch: str, over: str = "") -> None:
        rc = self.cell(forward, left)
        if rc is not None and (self.cells[rc[0]][rc[1]] in " " + over):
            self.cells[rc[0]][rc[1]] = ch


def render(state: ViewState, width: int = 80, height: int = 24) -> list[str]:
    """The screen as exactly ``height`` lines of at most ``width`` characters."""
    width, height = max(width, 60), max(height, 16)
    panel = 28
    view_cols = width - panel - 3  # two border columns, one gap
    view_rows = height - 4  # top and bottom border, two status lines
    canvas = _Canvas(view_cols, view_rows)
    # robot body and heading
    grid = np.linspace(-ROBOT_RADIUS, ROBOT_RADIUS, 5)
    r_cells = [(f, lt) for f in grid for lt in grid
               if f * f + lt * lt <= ROBOT_RADIUS ** 2 + 1e-9]
    for f, lt in r_cells:
        canvas.put(float(f), float(lt), "@")
    canvas.put(ROBOT_RADIUS + ROW_M, 0.0, "^")
    # sonar echoes
    if state.ranges is not None and len(state.ranges) == SONAR_COUNT:
        for bearing, reading in zip(SONAR_ANGLES, state.ranges, strict=True):
            if math.isnan(reading):
                continue
            if reading == math.inf:
                dist, ch = ROBOT_RADIUS + L_MAX, "."
            elif reading == -math.inf or reading < L_MIN:
                dist, ch = ROBOT_RADIUS + L_MIN, "!"
            else:
                dist, ch = ROBOT_RADIUS + min(float(reading), L_MAX), "*"
            canvas.put(dist * math.cos(bearing), dist * math.sin(bearing), ch, over="#.")
    # the world around, from the simulator's markers and odometry
    if state.world is not None and not state.world.empty and state.pose is not None:
        radius = math.hypot(view_cols * COL_M, view_rows * ROW_M) / 2 + 0.5
        for f, lt in _world_points(state.world, state.pose, radius):
            canvas.put(float(f), float(lt), "#")
    source = ("world+sonar" if state.world is not None and not state.world.empty
              and state.pose is not None else "sonar only")
    head = f" {state.title} | {source} | up = ahead | {COL_M:.2f} m/col "
    top = "+" + _centre(head, view_cols, "-") + "+"
    view_lines = ["|" + "".join(row) + "|" for row in canvas.cells]
    bottom = "+" + "-" * view_cols + "+"
    side = _panel_lines(state.ranges, panel, view_rows + 2)
    lines = [top, *view_lines, bottom]
    lines = [f"{a} {b}"[:width] for a, b in zip(lines, side, strict=True)]
    status = list(state.status)[:2]
    status += [""] * (2 - len(status))
    lines += [s[:width] for s in status]
    return lines


def _centre(text: str, width: int, fill: str) -> str:
    text = text[:width]
    left = (width - len(text)) // 2
    return fill * left + text + fill * (width - len(text) - left)


def _fmt_range(v: float) -> str:
    if math.isnan(v):
        return " n/a"  # not heard yet, or the driver said the reading is invalid
    if v == math.inf:
        return " ---"
    if v == -math.inf:
        return "<min"
    return f"{v:4.2f}"


def _panel_lines(ranges: NDArray[np.float64] | None, width: int, rows: int) -> list[str]:
    out = ["sonar ranges (m)"]
    if ranges is not None and len(ranges) == SONAR_COUNT:
        half = SONAR_COUNT // 2
        for k in range(half):
            a, b = k, k + half
            out.append(f"s{a + 1:02d} {_fmt_range(ranges[a])}   "
                       f"s{b + 1:02d} {_fmt_range(ranges[b])}")
        d, ok = group_distances(np.asarray(ranges, dtype=np.float64))
        out.append("d1..d5 (m, ? = no reading):")
        out.append(" ".join(f"{x:.2f}" if good else "  ? " for x, good in
                            zip(d.tolist(), ok.tolist(), strict=True)))
    else:
        out.append("no sonar data yet:")
        out.append("waiting for sonar/s01..s24")
    out.append("")
    out += list(HELP_LINES)
    out = [line[:width] for line in out[:rows]]
    return out + [""] * (rows - len(out))
