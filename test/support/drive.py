"""A tiny demonstration drive for the learning tests (no test functions here).

A disc robot drives at 0.15 m/s through a 6 m x 5 m room with round pillars, steered by a
simple demonstrator law on the five group distances; its sonars are single rays along
each sonar axis, cast from the rim (REP 117: +inf beyond l_max).  So consecutive pairs are
correlated and d looks like real sonar data, as in a recorded demonstration -- without
depending on the simulator package.
"""

from __future__ import annotations

import numpy as np

from fuzzy_avoid.core.constants import L_MAX, L_MIN, ROBOT_RADIUS, SUPERVISED_SPEED, TIME_STEP
from fuzzy_avoid.core.sensing import SONAR_ANGLES, group_distances
from support.bags import steering_law

ROOM = (6.0, 5.0)
PILLARS = np.array([[2.0, 2.0, 0.35], [4.2, 3.1, 0.5], [4.5, 1.0, 0.3], [1.5, 3.9, 0.3]])


def _clearance(x: float, y: float) -> float:
    walls = min(x, y, ROOM[0] - x, ROOM[1] - y)
    pillars = np.hypot(PILLARS[:, 0] - x, PILLARS[:, 1] - y) - PILLARS[:, 2]
    return float(min(walls, pillars.min())) - ROBOT_RADIUS


def sonar_ranges(x: float, y: float, theta: float) -> np.ndarray:
    """(24,) readings: distance from the rim to the nearest obstacle along each sonar axis."""
    a = theta + SONAR_ANGLES
    c, s = np.cos(a), np.sin(a)
    ox, oy = x + ROBOT_RADIUS * c, y + ROBOT_RADIUS * s
    with np.errstate(divide="ignore", invalid="ignore"):
        tx = np.where(c > 0, (ROOM[0] - ox) / c, np.where(c < 0, -ox / c, np.inf))
        ty = np.where(s > 0, (ROOM[1] - oy) / s, np.where(s < 0, -oy / s, np.inf))
    best = np.minimum(tx, ty)
    for px, py, r in PILLARS:
        fx, fy = ox - px, oy - py
        b = fx * c + fy * s
        disc = b * b - (fx * fx + fy * fy - r * r)
        t = -b - np.sqrt(np.maximum(disc, 0.0))
        hit = (disc >= 0) & (t >= 0)
        best = np.where(hit & (t < best), t, best)
    out = best.copy()
    out[best > L_MAX] = np.inf
    out[best < L_MIN] = -np.inf
    return out


def drive(n: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """n steps of the demonstrator: (ranges (n, 24), d (n, 5), y2d (n,)).

    A step that would touch an obstacle puts the robot at a random free pose instead.
    """
    rng = np.random.default_rng(seed)

    def free_pose() -> tuple[float, float, float]:
        while True:
            x, y = rng.uniform(0.4, ROOM[0] - 0.4), rng.uniform(0.4, ROOM[1] - 0.4)
            if _clearance(x, y) > 0.3:
                return x, y, rng.uniform(-np.pi, np.pi)

    x, y, th = free_pose()
    ranges = np.empty((n, 24))
    ds = np.empty((n, 5))
    ys = np.empty(n)
    step = SUPERVISED_SPEED * TIME_STEP
    for t in range(n):
        r = sonar_ranges(x, y, th)
        d, _ = group_distances(r)
        y2 = float(steering_law(d)[0])
        ranges[t], ds[t], ys[t] = r, d, y2
        th += y2
        nx, ny = x + step * np.cos(th), y + step * np.sin(th)
        if _clearance(nx, ny) <= 0.0:
            x, y, th = free_pose()
        else:
            x, y = nx, ny
    return ranges, ds, ys


def held_out_blocks(n: int, every: int = 5, block: int = 100) -> np.ndarray:
    """Boolean mask: every ``every``-th block of ``block`` consecutive pairs is held out."""
    return (np.arange(n) // block) % every == every - 1
