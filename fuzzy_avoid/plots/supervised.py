"""Pictures of the supervised phase: the on-line learning curve and Fig. 8's J curves.

matplotlib with the Agg backend (no display needed); imported only by the commands that
draw, so :mod:`fuzzy_avoid.core.supervised` stays numpy-only.
"""

from __future__ import annotations

import io
from collections.abc import Mapping, Sequence
from pathlib import Path

import matplotlib
import matplotlib.pyplot as plt
import numpy as np
from numpy.typing import ArrayLike

from fuzzy_avoid.core.constants import J_CONVERGED
from fuzzy_avoid.core.supervised import ese_to_degrees
from fuzzy_avoid.files.atomic import atomic_write_bytes

#: The paper's ESE after 8000 pairs (§V-A).
PAPER_ESE = 0.002335


def _save(fig: object, path: Path) -> Path:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)  # type: ignore[attr-defined]

    plt.close(fig)  # type: ignore[arg-type]
    return atomic_write_bytes(path, buf.getvalue())


def plot_learning_curve(
    path: Path,
    ese_at: ArrayLike,
    ese: ArrayLike,
    *,
    title: str,
    held_out: Mapping[str, float] | None = None,
) -> Path:
    """ESE (log) and the steering error it stands for, against pairs seen."""

    matplotlib.use("Agg")

    x = np.asarray(ese_at)
    y = np.asarray(ese, dtype=np.float64)
    fig, ax = plt.subplots(figsize=(7.0, 4.2))
    ax.semilogy(x, np.maximum(y, 1e-12), "-", color="tab:blue", lw=1.4, label="ESE (ours)")
    ax.axhline(PAPER_ESE, color="tab:red", ls="--", lw=1.0,
               label=f"paper: ESE {PAPER_ESE} after 8000 pairs")
    ax.set_xlabel("training pairs seen (on-line scheme)")
    ax.set_ylabel("ensemble square error ESE")
    ax.grid(True, which="both", alpha=0.3)
    sec = ax.secondary_yaxis(
        "right",
        functions=(lambda e: np.degrees(np.sqrt(2 * np.maximum(e, 0)) * np.pi / 3),
                   lambda g: 0.5 * (np.radians(g) / (np.pi / 3)) ** 2),
    )
    sec.set_ylabel("RMS steering error (deg)")
    text = f"final ESE {y[-1]:.4g} ({ese_to_degrees(float(y[-1])):.2f} deg)" if len(y) else ""
    if held_out:
        text += "\nheld-out error: " + ", ".join(f"{k} {v:.2f} deg" for k, v in held_out.items())
    ax.set_title(title, fontsize=10)
    ax.legend(fontsize=8, loc="upper right", title=text, title_fontsize=8)
    fig.tight_layout()
    return _save(fig, path)


def plot_fig8(
    path: Path,
    curves: Mapping[str, Sequence[float]],
    grid: Mapping[str, Sequence[tuple[float, float, int]]],
    *,
    paper: Mapping[str, int],
) -> Path:
    """Left: J per iteration of each algorithm (η = α = 0.2). Right: iterations over the grid."""

    matplotlib.use("Agg")

    colours = {"gdrfpa": "tab:green", "gdr": "tab:blue", "dr": "tab:orange"}
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11.0, 4.2))
    for name, j in curves.items():
        ax.semilogy(np.arange(len(j)), j, "-", color=colours.get(name), lw=1.4,
                    label=f"{name.upper()}: {len(j) - 1} iterations (paper {paper.get(name)})")
    ax.axhline(J_CONVERGED, color="k", ls=":", lw=1.0, label="J = 1.389e-6")
    ax.set_xlabel("iteration k")
    ax.set_ylabel("J")
    ax.set_title("Fig. 8 pair, η = α = 0.2", fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    for name, rows in grid.items():
        labels = [f"{e:g}/{a:g}" for e, a, _ in rows]
        bx.plot(range(len(rows)), [n for _, _, n in rows], "o-", ms=3, color=colours.get(name),
                label=name.upper())
        bx.set_xticks(range(len(rows)), labels, rotation=90, fontsize=6)
    bx.set_yscale("log")
    bx.set_xlabel("η / α")
    bx.set_ylabel("iterations to J ≤ 1.389e-6")
    bx.set_title("sensitivity to the initial η and α", fontsize=10)
    bx.grid(True, which="both", alpha=0.3)
    bx.legend(fontsize=8)
    fig.tight_layout()
    return _save(fig, path)
