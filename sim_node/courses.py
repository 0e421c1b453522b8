"""How the shipped obstacle courses ``course_0`` ... ``course_9`` (Table VI) were made.

The paper's Table VI runs nine navigation tasks on one floor plan with 0, 2, 3, ..., 9
obstacles between start and goal; their shortest paths p_e grow from 4.23 m (no obstacle)
to 8.78 m (nine).  Course k here is an 11 m x 7 m floor with the start (heading to the
goal) and the goal on the line y = 3.5, |start goal| = STRAIGHT[k] (from the table's p_e,
a little shorter because obstacles make the shortest path longer), and k obstacles
between them:

* shapes cycle through circles, boxes and triangles of 0.4-0.8 m;
* centres are drawn (seeded) over the middle of the start-goal line with a lateral spread
  of 0.6 m, and at least half of the obstacles block the straight line;
* every gap between two obstacles, an obstacle and a wall, or an obstacle and the robot
  at the start or goal is >= 0.8 m, so a careful robot (0.4 m wide) can pass everywhere.

``python -m sim_node.courses DIR`` rewrites ``DIR/course_K.yaml``; the files in
``sim_node/worlds`` were written this way (seeds below) and are the reference.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import yaml

from fuzzy_avoid.core.constants import ROBOT_RADIUS

BOUNDS = (0.0, 0.0, 11.0, 7.0)
START_X, LINE_Y = 1.0, 3.5
#: Straight start-goal distance (m) per number of obstacles (Table VI p_e, k = 1
#: interpolated, shortened for the detour the obstacles force).
STRAIGHT = {0: 4.23, 1: 4.45, 2: 4.75, 3: 5.30, 4: 5.95, 5: 6.55, 6: 7.25, 7: 7.60,
            8: 8.05, 9: 8.40}
MIN_GAP = 0.8


def _shape(kind: int, cx: float, cy: float, size: float, angle: float
           ) -> tuple[str, list[float] | list[list[float]]]:
    """('circle', [cx, cy, r]) or ('polygon', vertices) of obstacle number ``kind``."""
    if kind % 3 == 0:
        return "circle", [round(cx, 3), round(cy, 3), round(size / 2, 3)]
    if kind % 3 == 1:
        hw, hh = size / 2, size / 3
        corners = [(-hw, -hh), (hw, -hh), (hw, hh), (-hw, hh)]
    else:
        r = size / 1.8
        corners = [(r * math.cos(a), r * math.sin(a)) for a in (0.0, 2.1, 4.2)]
    c, s = math.cos(angle), math.sin(angle)
    return "polygon", [[round(cx + c * x - s * y, 3), round(cy + s * x + c * y, 3)]
                       for x, y in corners]


def _boundary(kind: str, geo: list[float] | list[list[float]]) -> np.ndarray:
    if kind == "circle":
        cx, cy, r = geo
        a = np.linspace(0.0, 2.0 * math.pi, 73)
        return np.column_stack([cx + r * np.cos(a), cy + r * np.sin(a)])
    pts = np.asarray(geo, dtype=np.float64)
    t = np.linspace(0.0, 1.0, 24)[:, None]
    return np.vstack([pts[i] + t * (pts[(i + 1) % len(pts)] - pts[i]) for i in range(len(pts))])


def _gap(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.min(np.hypot(a[:, None, 0] - b[None, :, 0], a[:, None, 1] - b[None, :, 1])))


def make_course(k: int, seed: int) -> dict[str, object]:
    """The world document (a dict for YAML) of course ``k`` drawn with ``seed``."""
    rng = np.random.default_rng(seed)
    length = STRAIGHT[k]
    sx, gx = START_X, START_X + length
    xmin, ymin, xmax, ymax = BOUNDS
    for _attempt in range(3000):
        shapes: list[tuple[str, list[float] | list[list[float]], np.ndarray]] = []
        blocking = 0
        for i in range(k):
            for _try in range(400):
                size = float(rng.uniform(0.4, 0.8))
                cx = float(rng.uniform(sx + 0.7, gx - 0.7))
                cy = LINE_Y + float(np.clip(rng.normal(0.0, 0.6), -1.4, 1.4))
                kind, geo = _shape(i, cx, cy, size, float(rng.uniform(0, math.pi)))
                pts = _boundary(kind, geo)
                walls_ok = (pts[:, 0].min() - xmin >= MIN_GAP and xmax - pts[:, 0].max() >= MIN_GAP
                            and pts[:, 1].min() - ymin >= MIN_GAP
                            and ymax - pts[:, 1].max() >= MIN_GAP)
                ends = np.asarray([[sx, LINE_Y], [gx, LINE_Y]])
                ends_ok = np.min(np.hypot(pts[:, None, 0] - ends[None, :, 0],
                                          pts[:, None, 1] - ends[None, :, 1])) >= (
                    ROBOT_RADIUS + MIN_GAP)
                if walls_ok and ends_ok and all(_gap(pts, o[2]) >= MIN_GAP for o in shapes):
                    shapes.append((kind, geo, pts))
                    blocking += int(pts[:, 1].min() < LINE_Y < pts[:, 1].max())
                    break
            else:
                break
        if len(shapes) == k and blocking >= math.ceil(k / 2):
            break
    else:  # pragma: no cover - the seeds below succeed
        raise RuntimeError(f"no layout for course_{k} with seed {seed}")
    doc: dict[str, object] = {
        "name": f"course_{k}",
        "description": f"obstacle course with {k} obstacles between start and goal "
                       f"(Table VI)",
        "bounds": list(BOUNDS),
    }
    circles = [geo for kind, geo, _ in shapes if kind == "circle"]
    polygons = [geo for kind, geo, _ in shapes if kind == "polygon"]
    if circles:
        doc["circles"] = circles
    if polygons:
        doc["polygons"] = polygons
    doc["starts"] = {"start": {"x": sx, "y": LINE_Y, "theta_deg": 0}}
    doc["goals"] = {"goal": [round(gx, 3), LINE_Y]}
    return doc


SEEDS = dict.fromkeys(range(10), 2003)


def write_courses(directory: Path) -> list[Path]:
    """Write course_0 ... course_9 into ``directory``; returns the paths."""

    out = []
    for k in range(10):
        doc = make_course(k, SEEDS[k] + k)
        header = (
            f"# Obstacle course {k} for Table VI: {k} obstacles between `start` and `goal`,\n"
            f"# straight distance {STRAIGHT[k]} m, gaps >= {MIN_GAP} m.  Written by\n"
            f"# `python -m sim_node.courses` (seed {SEEDS[k] + k}); format: docs/worlds.md.\n"
        )
        path = directory / f"course_{k}.yaml"
        path.write_text(header + yaml.safe_dump(doc, sort_keys=False, default_flow_style=None),
                        encoding="utf-8")
        out.append(path)
    return out


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    directory = Path(args[0]) if args else Path(__file__).resolve().parent / "worlds"
    for path in write_courses(directory):
        print(path)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
