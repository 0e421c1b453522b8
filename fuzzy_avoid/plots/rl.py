"""Trajectory pictures of reinforcement learning runs, like the paper's Figs. 9 and 10.

A learning run is drawn over its world (walls as lines, circles and polygons filled), split
into consecutive time windows, one panel each ("(a)", "(b)", ... as in Fig. 9), with the
collisions marked (red crosses) and the line broken where the simulator backtracked.
matplotlib with the Agg backend: no display needed.
"""

from __future__ import annotations

import io
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import matplotlib
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.collections import LineCollection
from matplotlib.patches import Circle, Polygon
from numpy.typing import NDArray

from fuzzy_avoid.files.atomic import atomic_write_bytes

if TYPE_CHECKING:
    from matplotlib.axes import Axes

    from sim_node.world import World


def draw_world(ax: Axes, world: World) -> None:
    """Walls and obstacles of ``world`` on ``ax`` (metres, equal aspect)."""

    segs = np.asarray(world.segments, dtype=float).reshape(-1, 2, 2)
    ax.add_collection(LineCollection(list(segs), colors="black", linewidths=1.2))
    for cx, cy, r in np.asarray(world.circles, dtype=float).reshape(-1, 3):
        ax.add_patch(Circle((cx, cy), r, facecolor="0.6", edgecolor="black", linewidth=0.8))
    for poly in world.polygons:
        ax.add_patch(Polygon(np.asarray(poly), closed=True, facecolor="0.6",
                             edgecolor="black", linewidth=0.8))
    xmin, ymin, xmax, ymax = world.bounds
    pad = 0.02 * max(xmax - xmin, ymax - ymin)
    ax.set_xlim(xmin - pad, xmax + pad)
    ax.set_ylim(ymin - pad, ymax + pad)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")


def _pieces(poses: NDArray[np.float64], collided: NDArray[np.bool_]
            ) -> list[NDArray[np.float64]]:
    """Split a trajectory into pieces at collisions (where the pose jumps back)."""
    cuts = np.flatnonzero(collided) + 1
    return [p for p in np.split(poses[:, :2], cuts) if len(p) > 1]


def plot_trajectory(world: World, poses: NDArray[np.float64], collided: NDArray[np.bool_],
                    path: str | Path, *, title: str, panels: int = 4,
                    notes: Sequence[str] = (), moved: NDArray[np.bool_] | None = None,
                    failed: NDArray[np.bool_] | None = None) -> Path:
    """Write a PNG of one run: ``poses`` (T, 3) after each step, ``collided`` (T,).

    ``collided[t]`` marks that step t ended in a collision; ``poses[t]`` is then the pose
    after the simulator's collision policy (e.g. backtracked), so the collision is drawn
    at ``poses[t-1]``, the last pose before the colliding step.  ``moved[t]`` marks a
    relocation after step t (drawn as a break in the line and a hollow marker).
    ``failed[t]`` marks that step t entered eq. (9)'s failure zone and ended the trial
    (``failure="zone"``): drawn like a collision, with an orange triangle.
    """

    matplotlib.use("Agg")

    poses = np.asarray(poses, dtype=float)
    collided = np.asarray(collided, dtype=bool)
    jumps = np.asarray(moved, dtype=bool) if moved is not None else np.zeros_like(collided)
    fails = np.asarray(failed, dtype=bool) if failed is not None else np.zeros_like(collided)
    total = len(poses)
    panels = max(1, min(panels, total)) if total else 1
    cols = min(panels, 2)
    rows = math.ceil(panels / cols)
    xmin, ymin, xmax, ymax = world.bounds
    aspect = (ymax - ymin) / max(xmax - xmin, 1e-9)
    fig, axes = plt.subplots(rows, cols, figsize=(5.2 * cols, 5.2 * rows * aspect + 0.9),
                             squeeze=False)
    edges = np.linspace(0, total, panels + 1).astype(int)
    letters = "abcdefghijklmnopqrstuvwxyz"
    for k in range(rows * cols):
        ax = axes[k // cols][k % cols]
        if k >= panels:
            ax.axis("off")
            continue
        lo, hi = int(edges[k]), int(edges[k + 1])
        draw_world(ax, world)
        seg_poses, seg_hit = poses[lo:hi], collided[lo:hi]
        for piece in _pieces(seg_poses, seg_hit | jumps[lo:hi] | fails[lo:hi]):
            ax.plot(piece[:, 0], piece[:, 1], color="tab:blue", linewidth=0.6)
        hits = np.flatnonzero(seg_hit)
        before = np.clip(lo + hits - 1, 0, None)
        if len(hits):
            ax.plot(poses[before, 0], poses[before, 1], "x", color="red", markersize=6,
                    markeredgewidth=1.5, label=f"collision ({len(hits)})")
        zone = np.flatnonzero(fails[lo:hi])
        if len(zone):
            last = np.clip(lo + zone - 1, 0, None)
            ax.plot(poses[last, 0], poses[last, 1], "^", color="tab:orange", markersize=5,
                    label=f"eq. 9 failure ({len(zone)})")
        moves = np.flatnonzero(jumps[lo:hi])
        if len(moves):
            ax.plot(poses[lo + moves, 0], poses[lo + moves, 1], "o", markerfacecolor="none",
                    color="purple", markersize=6, label=f"relocated ({len(moves)})")
        if hi > lo:
            ax.plot(*seg_poses[0, :2], "o", color="green", markersize=5, label="start")
            ax.plot(*seg_poses[-1, :2], "s", color="black", markersize=4, label="end")
        label = f"({letters[k % 26]}) steps {lo}-{hi}" if panels > 1 else f"steps {lo}-{hi}"
        ax.set_title(label, fontsize=9)
        ax.legend(loc="upper right", fontsize=7, framealpha=0.8)
    fig.suptitle(title, fontsize=10)
    if notes:
        fig.text(0.01, 0.005, "\n".join(notes), fontsize=7, va="bottom")
    fig.tight_layout(rect=(0, 0.03 * max(1, len(notes)), 1, 0.97), h_pad=2.5)
    return _save(fig, path)


def plot_table5(path: str | Path, taus: Sequence[float], paper: Mapping[str, Sequence[float]],
                readings: Mapping[str, Sequence[Mapping[str, Any]]], *, title: str) -> Path:
    """Table V as a picture: collisions (contacts, eq. 9 failures), SE1, SE2 against tau.

    ``readings`` maps a reading's name to its per-tau records (``collisions_mean``,
    ``eq9_failures_mean``, ``se1_paper_units_mean``, ``se2_mean`` and their ``_sd``); the
    paper's values are drawn as black squares.
    """

    matplotlib.use("Agg")

    fig, axes = plt.subplots(1, 3, figsize=(14.0, 4.2))
    x = np.asarray(taus, dtype=float)
    colours = ["tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple"]
    panels = (("collisions per run", (("collisions", "contacts", "-"),
                                      ("eq9_failures", "eq. 9 failures", "--")), "collisions"),
              ("ave SE1 (paper units: ×100)", (("se1_paper_units", "", "-"),), "se1"),
              ("ave SE2", (("se2", "", "-"),), "se2"))
    for ax, (ylabel, series, paper_key) in zip(axes, panels, strict=True):
        for c, (name, rows) in enumerate(readings.items()):
            for key, what, style in series:
                mean = np.array([r[f"{key}_mean"] for r in rows])
                sd = np.array([r[f"{key}_sd"] for r in rows])
                n = max(1, len(rows[0].get("collisions", []))) if rows else 1
                ax.errorbar(x + 0.012 * c, mean, yerr=sd / np.sqrt(n), fmt="o" + style,
                            ms=3, lw=1.1, capsize=2, color=colours[c % len(colours)],
                            label=f"{name}{': ' + what if what else ''}")
        ax.plot(x, paper[paper_key], "s", color="black", ms=5, label="paper")
        ax.set_xlabel("τ")
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=6)
    fig.suptitle(title + " (mean ± standard error over the runs)", fontsize=10)
    fig.tight_layout()
    return _save(fig, path)


def plot_curves(series: dict[str, NDArray[np.float64]], path: str | Path, *, title: str,
                xlabel: str, ylabel: str) -> Path:
    """A simple line plot of named series over a common x (their index)."""

    matplotlib.use("Agg")

    fig, ax = plt.subplots(figsize=(7, 4))
    for name, ys in series.items():
        ax.plot(np.arange(len(ys)), ys, label=name, linewidth=1.0)
    ax.set_title(title, fontsize=10)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return _save(fig, path)


def plot_learning_curve(results: Sequence[Mapping[str, Any]], path: str | Path, *,
                        main: Sequence[str] = ()) -> Path:
    """``experiment learning-curve``: collision-free rate and speed against learning steps.

    One column per start, one line per variant (``main`` variants solid, the others
    dotted); the x axis is logarithmic, so step 0 is drawn at 300.
    """

    matplotlib.use("Agg")

    starts = list(dict.fromkeys(r["start"] for r in results))
    fig, axes = plt.subplots(2, len(starts), figsize=(6.0 * len(starts), 7.0), squeeze=False)
    for c, start in enumerate(starts):
        top, bottom = axes[0][c], axes[1][c]
        for res in results:
            if res["start"] != start:
                continue
            steps = np.array([max(r["step"], 300) for r in res["rows"]], dtype=float)
            style = "-" if res["variant"] in main else ":"
            top.plot(steps, [r["alone"]["collision_free"] for r in res["rows"]], style,
                     marker="o", ms=3, label=res["variant"])
            bottom.plot(steps, [r["alone"]["mean_speed"] for r in res["rows"]], style,
                        marker="o", ms=3, label=res["variant"])
        top.set_title(f"from {start}: collision-free runs, rule base alone", fontsize=10)
        bottom.set_title(f"from {start}: mean speed (m/s)", fontsize=10)
        for ax in (top, bottom):
            ax.set_xscale("log")
            ax.set_xlabel("learning steps (0 drawn at 300)")
            ax.grid(alpha=0.3)
        top.set_ylim(0, 1.02)
        top.legend(fontsize=7)
    fig.tight_layout()
    return _save(fig, path)


def _save(fig: Any, path: str | Path) -> Path:

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    plt.close(fig)
    return atomic_write_bytes(path, buf.getvalue())
