"""Pictures shared by the navigation experiments (Tables VI, VII; Figs. 11, 12).

matplotlib with the Agg backend, imported only here (and only when an experiment runs).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib
import matplotlib.pyplot as plt
import numpy as np

#: One colour per controller, in the order of fuzzy_avoid.experiments.baselines.BASELINES.
COLOURS = ("tab:blue", "tab:gray", "tab:green", "tab:orange", "tab:red", "tab:purple",
           "tab:brown", "tab:pink")


def pyplot() -> Any:
    matplotlib.use("Agg")

    return plt


def draw_world(ax: Any, world: Any) -> None:
    """Walls and polygon edges as lines, circles as filled discs, bounds as the frame."""
    plt = pyplot()
    segs = np.asarray(world.segments).reshape(-1, 4)
    for x1, y1, x2, y2 in segs:
        ax.plot([x1, x2], [y1, y2], color="black", lw=1.2, solid_capstyle="round")
    for poly in getattr(world, "polygons", ()):
        ax.add_patch(plt.Polygon(np.asarray(poly), closed=True, color="0.6", zorder=1))
    for cx, cy, r in np.asarray(world.circles).reshape(-1, 3):
        ax.add_patch(plt.Circle((cx, cy), r, color="0.6", zorder=1))
    xmin, ymin, xmax, ymax = world.bounds
    pad = 0.1
    ax.set_xlim(xmin - pad, xmax + pad)
    ax.set_ylim(ymin - pad, ymax + pad)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")


def draw_task(ax: Any, start: Sequence[float], goal: Sequence[float], shortest: Any,
              tolerance: float, p_e: float | None = None, decimals: int = 2) -> None:
    """Start (triangle), goal (star + tolerance circle), shortest path (solid black).

    The label gives p_e, the shortest path's length to the goal region (the disc of radius
    ``tolerance`` around the goal, where the robot stops), as the experiments' text does:
    ``p_e`` when the caller has it (so picture and table print one number), else measured
    on ``shortest``, which must then know its goal.  ``decimals`` as the text prints it.
    """
    plt = pyplot()
    length = shortest.length_to_region(tolerance) if p_e is None else p_e
    ax.plot(shortest.points[:, 0], shortest.points[:, 1], color="black", lw=1.5,
            label=f"shortest path, p_e = {length:.{decimals}f} m to the goal region "
                  f"({tolerance:g} m around the goal)", zorder=3)
    ax.plot([start[0]], [start[1]], marker="^", color="black", ms=8, zorder=4)
    ax.plot([goal[0]], [goal[1]], marker="*", color="black", ms=12, zorder=4)
    ax.add_patch(plt.Circle(tuple(goal[:2]), tolerance, fill=False, ls=":", color="black"))


def draw_trajectory(ax: Any, traj: Any, colour: str, label: str, collided: bool) -> None:
    ax.plot(traj[:, 0], traj[:, 1], color=colour, lw=1.2, label=label, zorder=5)
    if collided:
        ax.plot([traj[-1, 0]], [traj[-1, 1]], marker="x", color=colour, ms=10, mew=2,
                zorder=6)


def plot_demo_navigation(world: Any, shortest: Any, trajectory: Sequence[tuple[float, float]],
                         tolerance: float, label: str, collided: bool, title: str,
                         path: Path) -> Path:
    """The demo's picture: the course, the shortest path and the robot's path over ROS."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(8, 5.5))
    draw_world(ax, world)
    draw_task(ax, world.start("start"), world.goal("goal"), shortest, tolerance)
    if trajectory:
        draw_trajectory(ax, np.asarray(trajectory), "tab:blue", label, collided)
    ax.legend(fontsize=8)
    ax.set_title(title)
    return save(fig, path)


def save(fig: Any, path: Path) -> Path:
    plt = pyplot()
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return path
