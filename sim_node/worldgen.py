"""Random worlds from a seed: circles, boxes, wall segments, corridors, doorways, dead ends.

For held-out evaluation (``fuzzy-avoid experiment generalize``): a world drawn from a seed
that no training or tuning run used tests the method, not how well it fits the shipped
worlds.  :func:`generate_world` returns a validated :class:`sim_node.world.World` -- the
same class :func:`sim_node.world.load_world` gives, built by the same parser from the same
YAML document (:func:`world_document`), so a generated world can be written to a file and
loaded, plotted or run in ``sim_node`` like any other (``python -m sim_node.worldgen SEED
[FILE]``).

A world (every draw from ``numpy.random.default_rng(seed)``, so one seed is one world):

* a floor of 6-10 m x 5-9 m closed by walls;
* optionally (half the worlds) a *partition*: a straight wall across the floor, parallel
  to one side, with one or two *doorways* 0.7-1.3 m wide;
* 6-12 *features*, each drawn from: a disc (r 0.1-0.5 m), a box (sides 0.3-1.5 m, any
  orientation), a thin wall segment (0.6-3 m, any orientation), a *corridor* (two
  parallel walls 1.5-4 m long, 0.7-1.4 m apart), a *dead end* (a U of three walls,
  0.7-1.4 m wide and 0.8-2 m deep, open on one side);
* one start pose ``start`` at a free place (0.3 m clearance to everything), random
  heading, so the file is a valid world; experiments draw further starts with
  :meth:`sim_node.world.World.sample_free_poses`.

Obstacles may overlap each other and the walls (as in any world file), and nothing
guarantees that every free place is reachable from every other: the worlds are for
driving without a goal.  Passages are at least 0.7 m wide where the generator makes them
(corridors, dead ends, doorways), so the 0.4 m robot fits; elsewhere the gaps are
whatever the draw gives.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from fuzzy_avoid.core.constants import ROBOT_RADIUS
from sim_node.world import World, WorldError, parse_world

#: Feature kinds, in the order :data:`FEATURE_WEIGHTS` gives their odds.
FEATURES = ("circle", "box", "wall", "corridor", "dead_end")
FEATURE_WEIGHTS = (0.25, 0.25, 0.2, 0.15, 0.15)
#: Clearance (m) of the file's start pose from every obstacle (centre to obstacle).
START_CLEARANCE = ROBOT_RADIUS + 0.3
#: Disjoint seed splits (world i of a split has seed base + i): ``train`` for learning
#: (reinforcement learning in many worlds), ``tune`` for choosing parameters and for
#: validation during training, ``report`` for the figures reported, never used otherwise.
SPLITS = {"tune": 0, "report": 1_000_000, "train": 2_000_000}


def split_seeds(split: str, count: int, first: int = 0) -> list[int]:
    """The world seeds of worlds ``first`` .. ``first + count - 1`` of ``split``."""
    if split not in SPLITS:
        raise WorldError(f"unknown world split {split!r} (known: {', '.join(SPLITS)})")
    return [SPLITS[split] + first + i for i in range(count)]


#: Passage widths (m) the generator makes: corridors, dead ends and doorways.
PASSAGE = (0.7, 1.4)
DOORWAY = (0.7, 1.3)


def _r(value: float) -> float:
    return round(float(value), 3)


def _rotated(cx: float, cy: float, angle: float,
             pts: list[tuple[float, float]]) -> list[list[float]]:
    c, s = math.cos(angle), math.sin(angle)
    return [[_r(cx + c * x - s * y), _r(cy + s * x + c * y)] for x, y in pts]


class _Draw:
    """One world's draw: keeps everything inside the floor with a small margin."""

    def __init__(self, rng: np.random.Generator, bounds: tuple[float, float, float, float]
                 ) -> None:
        self.rng = rng
        self.bounds = bounds
        self.walls: list[list[list[float]]] = []
        self.circles: list[list[float]] = []
        self.polygons: list[list[list[float]]] = []

    def inside(self, pts: list[list[float]], margin: float = 0.05) -> bool:
        xmin, ymin, xmax, ymax = self.bounds
        return all(xmin + margin <= x <= xmax - margin and ymin + margin <= y <= ymax - margin
                   for x, y in pts)

    def centre(self, pad: float) -> tuple[float, float]:
        xmin, ymin, xmax, ymax = self.bounds
        return (float(self.rng.uniform(xmin + pad, xmax - pad)),
                float(self.rng.uniform(ymin + pad, ymax - pad)))

    def add(self, kind: str) -> bool:
        """Try to place one feature of ``kind``; False if the draw did not fit."""
        rng = self.rng
        angle = float(rng.uniform(-math.pi, math.pi))
        if kind == "circle":
            r = float(rng.uniform(0.1, 0.5))
            cx, cy = self.centre(r + 0.1)
            self.circles.append([_r(cx), _r(cy), _r(r)])
            return True
        if kind == "box":
            w, h = (float(v) for v in rng.uniform(0.3, 1.5, 2))
            cx, cy = self.centre(0.3)
            pts = _rotated(cx, cy, angle, [(-w / 2, -h / 2), (w / 2, -h / 2), (w / 2, h / 2),
                                           (-w / 2, h / 2)])
            if not self.inside(pts):
                return False
            self.polygons.append(pts)
            return True
        if kind == "wall":
            length = float(rng.uniform(0.6, 3.0))
            cx, cy = self.centre(0.3)
            pts = _rotated(cx, cy, angle, [(-length / 2, 0.0), (length / 2, 0.0)])
            if not self.inside(pts):
                return False
            self.walls.append(pts)
            return True
        width = float(rng.uniform(*PASSAGE))
        if kind == "corridor":
            length = float(rng.uniform(1.5, 4.0))
            cx, cy = self.centre(0.5)
            a = _rotated(cx, cy, angle, [(-length / 2, -width / 2), (length / 2, -width / 2)])
            b = _rotated(cx, cy, angle, [(-length / 2, width / 2), (length / 2, width / 2)])
            if not (self.inside(a) and self.inside(b)):
                return False
            self.walls += [a, b]
            return True
        if kind == "dead_end":
            depth = float(rng.uniform(0.8, 2.0))
            cx, cy = self.centre(0.5)
            u = _rotated(cx, cy, angle, [(0.0, -width / 2), (depth, -width / 2),
                                         (depth, width / 2), (0.0, width / 2)])
            if not self.inside(u):
                return False
            self.walls.append(u)
            return True
        raise ValueError(f"unknown feature kind {kind!r} (choose from {', '.join(FEATURES)})")

    def partition(self) -> None:
        """A wall across the floor, parallel to a side, with one or two doorways."""
        rng = self.rng
        xmin, ymin, xmax, ymax = self.bounds
        vertical = bool(rng.integers(2))
        lo, hi = (ymin, ymax) if vertical else (xmin, xmax)
        across_lo, across_hi = (xmin, xmax) if vertical else (ymin, ymax)
        at = float(rng.uniform(across_lo + 0.35 * (across_hi - across_lo),
                               across_lo + 0.65 * (across_hi - across_lo)))
        doors = int(rng.integers(1, 3))
        cuts: list[tuple[float, float]] = []
        for i in range(doors):
            width = float(rng.uniform(*DOORWAY))
            seg_lo = lo + (hi - lo) * i / doors
            seg_hi = lo + (hi - lo) * (i + 1) / doors
            start = float(rng.uniform(seg_lo + 0.3, seg_hi - 0.3 - width))
            cuts.append((start, start + width))
        edges = [lo, *[v for c in cuts for v in c], hi]
        for a, b in zip(edges[0::2], edges[1::2], strict=True):
            if b - a < 0.05:
                continue
            if vertical:
                self.walls.append([[_r(at), _r(a)], [_r(at), _r(b)]])
            else:
                self.walls.append([[_r(a), _r(at)], [_r(b), _r(at)]])


def world_document(seed: int, name: str | None = None) -> dict[str, Any]:
    """The YAML document (a dict) of the world drawn from ``seed`` (module docstring)."""
    rng = np.random.default_rng(seed)
    width = _r(rng.uniform(6.0, 10.0))
    height = _r(rng.uniform(5.0, 9.0))
    bounds = (0.0, 0.0, width, height)
    draw = _Draw(rng, bounds)
    if rng.random() < 0.5:
        draw.partition()
    count = int(rng.integers(6, 13))
    placed = 0
    for _ in range(200):
        if placed >= count:
            break
        kind = str(rng.choice(FEATURES, p=FEATURE_WEIGHTS))
        placed += int(draw.add(kind))
    doc: dict[str, Any] = {
        "name": name or f"gen_{seed}",
        "description": f"generated by sim_node.worldgen from seed {seed}",
        "bounds": [0.0, 0.0, width, height],
    }
    if draw.walls:
        doc["walls"] = draw.walls
    if draw.circles:
        doc["circles"] = draw.circles
    if draw.polygons:
        doc["polygons"] = draw.polygons
    pose = _free_pose(doc, rng)
    doc["starts"] = {"start": {"x": _r(pose[0]), "y": _r(pose[1]), "theta": _r(pose[2])}}
    return doc


def _free_pose(doc: dict[str, Any], rng: np.random.Generator) -> Any:
    """A pose with START_CLEARANCE in the world of ``doc`` (which has no start yet).

    The world parser insists on a free start, so a world is first parsed with a random
    candidate start that it accepts; that world then samples the start properly.
    """

    _, _, width, height = doc["bounds"]
    for _ in range(1000):
        x, y = float(rng.uniform(0.3, width - 0.3)), float(rng.uniform(0.3, height - 0.3))
        try:
            probe = parse_world(_dump({**doc, "starts": {"probe": {"x": x, "y": y,
                                                                   "theta": 0.0}}}))
        except WorldError:
            continue
        return probe.sample_free_poses(1, rng, clearance=START_CLEARANCE)[0]
    raise WorldError(f"{doc['name']}: no free start found")  # pragma: no cover


def _dump(doc: dict[str, Any]) -> str:

    return str(yaml.safe_dump(doc, sort_keys=False, default_flow_style=None))


def generate_world(seed: int, name: str | None = None) -> World:
    """The world drawn from ``seed``: parsed and validated like a world file."""
    doc = world_document(seed, name)
    return parse_world(_dump(doc), f"{doc['name']} (sim_node.worldgen seed {seed})",
                       default_name=str(doc["name"]))


def write_world(seed: int, path: Path, name: str | None = None) -> Path:
    """Write the world of ``seed`` as a YAML file (loadable with ``load_world``)."""
    doc = world_document(seed, name or path.stem)
    header = (f"# Generated by `python -m sim_node.worldgen {seed}` (sim_node/worldgen.py);\n"
              "# format: docs/worlds.md.\n")
    path.write_text(header + _dump(doc), encoding="utf-8")
    return path


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    if not args or not args[0].lstrip("-").isdigit():
        print("usage: python -m sim_node.worldgen SEED [FILE.yaml]", file=sys.stderr)
        return 2
    seed = int(args[0])
    if len(args) > 1:
        print(write_world(seed, Path(args[1])))
    else:
        print(_dump(world_document(seed)), end="")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
