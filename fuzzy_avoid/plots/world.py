"""Pictures of worlds (and of robots in them) with matplotlib's Agg backend.

:func:`draw_world` draws a world onto an existing Axes, so trajectory plots elsewhere
(Figs. 9-11) use the same look; :func:`save_world_png` writes a stand-alone picture.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import matplotlib
import numpy as np
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Polygon
from numpy.typing import ArrayLike

from fuzzy_avoid.core.constants import ROBOT_RADIUS
from sim_node.world import World

if TYPE_CHECKING:
    from matplotlib.axes import Axes


def draw_world(ax: Axes, world: World, *, starts: bool = True, goals: bool = True,
               labels: bool = True) -> None:
    """Draw bounds, walls, polygons, circles and (optionally) starts and goals on ``ax``."""

    walls = world.segments[: world.wall_count]
    lines = [w.reshape(2, 2) for w in walls]
    ax.add_collection(LineCollection(lines, colors="black", linewidths=2.0))
    for poly in world.polygons:
        ax.add_patch(Polygon(poly, closed=True, facecolor="0.55", edgecolor="black", lw=1.0))
    for cx, cy, r in world.circles:
        ax.add_patch(Circle((cx, cy), r, facecolor="0.55", edgecolor="black", lw=1.0))
    if starts:
        for name, (x, y, theta) in world.starts.items():
            draw_robot(ax, (x, y, theta), color="tab:blue")
            if labels:
                ax.annotate(name, (x, y), xytext=(6, 6), textcoords="offset points",
                            color="tab:blue", fontsize=8)
    if goals:
        for name, (x, y) in world.goals.items():
            ax.plot([x], [y], marker="*", markersize=12, color="tab:red", linestyle="none")
            if labels:
                ax.annotate(name, (x, y), xytext=(6, -10), textcoords="offset points",
                            color="tab:red", fontsize=8)
    xmin, ymin, xmax, ymax = world.bounds
    pad = 0.02 * max(xmax - xmin, ymax - ymin)
    ax.set_xlim(xmin - pad, xmax + pad)
    ax.set_ylim(ymin - pad, ymax + pad)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")


def draw_robot(ax: Axes, pose: Sequence[float], color: str = "tab:blue") -> None:
    """The robot disc (R_v) with a heading line."""

    x, y, theta = (float(v) for v in pose)
    ax.add_patch(Circle((x, y), ROBOT_RADIUS, facecolor="none", edgecolor=color, lw=1.2))
    ax.plot([x, x + ROBOT_RADIUS * math.cos(theta)], [y, y + ROBOT_RADIUS * math.sin(theta)],
            color=color, lw=1.2)


def save_world_png(world: World, path: str | Path, *, trajectory: ArrayLike | None = None,
                   title: str | None = None, dpi: int = 120) -> Path:
    """Write a PNG of ``world`` (plus an optional trajectory (T, 2+)) to ``path``."""

    matplotlib.use("Agg")

    xmin, ymin, xmax, ymax = world.bounds
    aspect = (ymax - ymin) / (xmax - xmin)
    fig = Figure(figsize=(8.0, max(3.0, min(12.0, 8.0 * aspect + 0.8))))
    ax = fig.add_subplot(1, 1, 1)
    draw_world(ax, world)
    if trajectory is not None:
        traj = np.asarray(trajectory, dtype=np.float64)
        ax.plot(traj[:, 0], traj[:, 1], color="tab:green", lw=1.0)
    ax.set_title(title if title is not None else
                 f"{world.name}: {world.obstacle_count} obstacles"
                 + (f" -- {world.description}" if world.description else ""), fontsize=9)
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f".{out.name}.tmp")
    fig.savefig(tmp, dpi=dpi, format="png")
    tmp.replace(out)
    return out
