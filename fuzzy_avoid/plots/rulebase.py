"""Pictures of a rule base: membership functions (like the paper's Fig. 4) and a surface.

The figure has three parts:

* top row: VN / NR / FR of each input d1..d5 over 0..2.5 m (eq. 2, tails included), with
  d_min and d_max marked -- Fig. 4(a) for each input separately, since learning moves each
  input's breakpoints on its own;
* bottom left: the steering output y2 (degrees per step) as a surface over two inputs
  (default d2, left-front, and d4, right-front) with the other inputs held at one distance
  (default d_max: open space);
* bottom right: the 243 output centres, steering (degrees) and speed (m/s), against the
  rule number j -- where Fig. 4(b, c) show the centres as triangles on the output axis.

Rendering uses matplotlib's object API with the Agg canvas (no pyplot, no display, no global
backend switch), and the file is written atomically.
"""

from __future__ import annotations

import io
import math
import os
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.gridspec import GridSpec
from mpl_toolkits.mplot3d import Axes3D  # noqa: F401  (registers the 3-D projection)

from fuzzy_avoid.core.constants import D_MAX, D_MIN, GROUP_COUNT, LABELS, RULE_COUNT
from fuzzy_avoid.core.rulebase import RuleBase, coverage_gaps, memberships
from fuzzy_avoid.errors import InputError
from fuzzy_avoid.files.atomic import atomic_write_bytes

#: File types the plot can be written as (matplotlib formats, chosen by suffix).
PLOT_SUFFIXES = (".png", ".pdf", ".svg")
_COLOURS = ("tab:red", "tab:orange", "tab:green")  # VN, NR, FR


def plot_rulebase(
    rb: RuleBase,
    path: str | os.PathLike[str],
    *,
    title: str | None = None,
    surface_inputs: tuple[int, int] = (1, 3),
    others: float = D_MAX,
    resolution: int = 61,
    dpi: int = 120,
) -> Path:
    """Draw the rule base to ``path`` (.png, .pdf or .svg) and return the path.

    ``surface_inputs`` are 0-based input indices (default (1, 3) = d2 and d4); ``others``
    (metres) is the distance given to the remaining inputs on the surface.
    """
    target = Path(path)
    suffix = target.suffix.lower()
    if suffix not in PLOT_SUFFIXES:
        raise InputError(f"{target}: plot type {suffix or '(none)'!r} not supported "
                         f"(use {', '.join(PLOT_SUFFIXES)})")
    i, j = surface_inputs
    if not (0 <= i < GROUP_COUNT and 0 <= j < GROUP_COUNT and i != j):
        raise InputError(f"surface inputs must be two different inputs of d1..d5, got "
                         f"d{i + 1}, d{j + 1}")
    if not math.isfinite(others):
        raise InputError(f"the fixed distance for the other inputs must be finite, got {others}")
    if resolution < 2:
        raise InputError(f"resolution must be at least 2, got {resolution}")

    fig = Figure(figsize=(15, 8.5), layout="constrained")
    FigureCanvasAgg(fig)
    grid = fig.add_gridspec(2, GROUP_COUNT, height_ratios=(1.0, 1.6))
    _draw_memberships(fig, grid, rb)
    _draw_surface(fig, grid, rb, (i, j), others, resolution)
    _draw_centres(fig, grid, rb)
    gaps = coverage_gaps(rb.breakpoints)
    heading = title or "Fuzzy rule base"
    if gaps:
        heading += f"  --  WARNING: {len(gaps)} coverage gap(s): " + "; ".join(gaps)
    fig.suptitle(heading, fontsize=11)

    buf = io.BytesIO()
    fig.savefig(buf, format=suffix[1:], dpi=dpi)
    return atomic_write_bytes(target, buf.getvalue())


def _draw_memberships(fig: Figure, grid: GridSpec, rb: RuleBase) -> None:
    d = np.linspace(0.0, 2.5, 501)
    for k in range(GROUP_COUNT):
        ax = fig.add_subplot(grid[0, k])
        inputs = np.full((d.size, GROUP_COUNT), D_MAX)
        inputs[:, k] = d
        m = memberships(rb.breakpoints, inputs)[:, k, :]  # (n, 3)
        for label, colour, values in zip(LABELS, _COLOURS, m.T, strict=True):
            ax.plot(d, values, color=colour, label=label)
        for bound in (D_MIN, D_MAX):
            ax.axvline(bound, color="0.6", linestyle=":", linewidth=1)
        ax.set_title(f"d{k + 1}")
        ax.set_xlabel("distance (m)")
        ax.set_ylim(-0.05, 1.08)
        ax.set_xlim(0.0, 2.5)
        if k == 0:
            ax.set_ylabel("membership")
            ax.legend(loc="center right", fontsize=8)
        ax.grid(alpha=0.3)


def _draw_surface(fig: Figure, grid: GridSpec, rb: RuleBase, inputs: tuple[int, int],
                  others: float, resolution: int) -> None:
    i, j = inputs
    axis = np.linspace(D_MIN, D_MAX, resolution)
    gi, gj = np.meshgrid(axis, axis, indexing="xy")
    d = np.full((gi.size, GROUP_COUNT), float(others))
    d[:, i] = gi.ravel()
    d[:, j] = gj.ravel()
    steer = np.degrees(rb.infer(d)[:, 1]).reshape(gi.shape)
    ax = fig.add_subplot(grid[1, :3], projection="3d")
    ax.plot_surface(gi, gj, steer, cmap="coolwarm", linewidth=0, antialiased=True)
    ax.set_xlabel(f"d{i + 1} (m)")
    ax.set_ylabel(f"d{j + 1} (m)")
    ax.set_zlabel("steer y2 (deg/step)")
    rest = ", ".join(f"d{k + 1}" for k in range(GROUP_COUNT) if k not in (i, j))
    ax.set_title(f"steering over d{i + 1}, d{j + 1} ({rest} = {others:g} m); "
                 "positive = left", fontsize=10)


def _draw_centres(fig: Figure, grid: GridSpec, rb: RuleBase) -> None:
    ax = fig.add_subplot(grid[1, 3:])
    rules = np.arange(RULE_COUNT)
    ax.plot(rules, np.degrees(rb.steer), ".", color="tab:blue", markersize=4,
            label="steer b_2j (deg)")
    ax.set_xlabel("rule j = 81 l1 + 27 l2 + 9 l3 + 3 l4 + l5")
    ax.set_ylabel("steer centre (deg/step)", color="tab:blue")
    ax.set_xlim(-2, RULE_COUNT + 1)
    ax.grid(alpha=0.3)
    twin = ax.twinx()
    twin.plot(rules, rb.speed, ".", color="tab:purple", markersize=4, label="speed b_1j")
    twin.set_ylabel("speed centre (m/s)", color="tab:purple")
    ax.set_title("output centres per rule", fontsize=10)


__all__ = ["PLOT_SUFFIXES", "plot_rulebase"]
