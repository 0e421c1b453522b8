"""Which echoes lie in the robot's way: the contact distance along a direction (numpy only).

The safety layer (:mod:`fuzzy_avoid.core.safety`) and the navigator's free-path check along the
goal direction (:mod:`fuzzy_avoid.core.navigator`) ask the same question of a scan: how far can
the robot move along a direction before it touches something a sonar sees?  Only the
sonars whose cones reach the robot's swept path answer it; every other reading is
irrelevant to that path.

Sonar k's reading l says the nearest obstacle point of its 15deg cone is at distance l
from the sensor (on the rim, at R_v along the sonar's axis): somewhere on the arc of
radius l across the cone.  The contact distance along a direction psi is how far the
robot's centre can move along psi before a disc of the given radius touches any point of
any echo arc (each arc sampled at :data:`ARC_SAMPLES` bearings).  +inf (no echo)
contributes nothing; -inf (closer than l_min: anywhere from the rim out to l_min), a
finite reading below l_min and NaN (unusable: could be anything) are taken at the worst
case, an echo on the rim at the sensor.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fuzzy_avoid.core.constants import L_MAX, L_MIN, ROBOT_RADIUS, SONAR_COUNT
from fuzzy_avoid.core.sensing import SONAR_ANGLES
from fuzzy_avoid.core.sonar_filter import rep117_ordered

FloatArray = NDArray[np.float64]

#: Bearings at which each sonar's echo arc is sampled (across its 15deg cone).
ARC_SAMPLES = 7
_ARC = np.deg2rad(np.linspace(-7.5, 7.5, ARC_SAMPLES))
#: Sensor positions on the rim (complex x + iy in base_link), shape (24,).
_SENSORS = ROBOT_RADIUS * np.exp(1j * SONAR_ANGLES)
#: Unit vectors of the arc samples, shape (24, ARC_SAMPLES).
_ARC_UNITS = np.exp(1j * (SONAR_ANGLES[:, None] + _ARC[None, :]))


def as_scans(ranges: ArrayLike) -> FloatArray:
    """Scans as a float array (N, 24); a single scan (24,) becomes (1, 24)."""
    raw = np.asarray(ranges, dtype=np.float64)
    if raw.shape[-1:] != (SONAR_COUNT,):
        raise ValueError(f"expected {SONAR_COUNT} readings per scan, got shape {raw.shape}")
    return raw.reshape(-1, SONAR_COUNT)


def echo_arcs(ranges: ArrayLike) -> tuple[NDArray[np.complex128], NDArray[np.bool_]]:
    """Echo arc samples (N, 24, ARC_SAMPLES) in base_link and which sonars have an echo.

    +inf: no echo (False); -inf, finite below l_min and NaN: an echo on the rim at the
    sensor (the worst case); finite readings are clipped to l_max.
    """
    raw = rep117_ordered(as_scans(ranges))
    echo = raw != np.inf
    worst = ~(raw >= L_MIN)  # -inf or NaN
    dist = np.where(worst | ~echo, 0.0, np.minimum(raw, L_MAX))
    pts = _SENSORS[None, :, None] + dist[..., None] * _ARC_UNITS[None]
    return pts, echo


def echo_points(ranges: ArrayLike) -> NDArray[np.complex128]:
    """The echo arc samples as one point set per robot, (N, 24 * ARC_SAMPLES) complex.

    Sonars without an echo give NaN points (which never block anything).
    """
    pts, echo = echo_arcs(ranges)
    pts = np.where(echo[..., None], pts, np.nan + 0j)
    return pts.reshape(pts.shape[0], -1)


#: A point counts as ahead of the direction of motion only beyond this (m): one exactly
#: abeam (rounding leaves it a few 1e-17 m either side) is not brought closer by the move.
_AHEAD = 1e-9
#: Points sampled along each bridge between adjacent echo arcs.
BRIDGE_SAMPLES = 5
_BRIDGE_T = np.linspace(0.0, 1.0, BRIDGE_SAMPLES + 2)[1:-1]
_NEXT = (np.arange(SONAR_COUNT) + 1) % SONAR_COUNT


def bridge_points(ranges: ArrayLike, max_gap: float) -> NDArray[np.complex128]:
    """Points (N, 24 * BRIDGE_SAMPLES) closing the gaps between adjacent echo arcs.

    Between two adjacent cones lies a strip no sonar sees.  Where both neighbours have an
    echo (finite, at least l_min) and the facing ends of their arcs are less than
    ``max_gap`` apart -- too narrow for the robot to pass anyway -- the straight segment
    between those ends is taken as obstacle too (a wall seen by both cones also runs
    through the strip between them).  NaN points elsewhere.
    """
    raw = rep117_ordered(as_scans(ranges))
    ok = (raw >= L_MIN) & np.isfinite(raw)
    dist = np.where(ok, np.minimum(raw, L_MAX), 0.0)
    arcs = _SENSORS[None, :, None] + dist[..., None] * _ARC_UNITS[None]
    low_end = arcs[:, :, 0]  # sonar k's arc end toward sonar k + 1 (lower bearing)
    high_end = arcs[:, _NEXT, -1]  # sonar k + 1's end toward sonar k
    both = ok & ok[:, _NEXT] & (np.abs(high_end - low_end) < max_gap)
    pts = low_end[..., None] + (high_end - low_end)[..., None] * _BRIDGE_T
    pts = np.where(both[..., None], pts, np.nan + 0j)
    return pts.reshape(pts.shape[0], -1)


def points_contact(points: ArrayLike, directions: ArrayLike,
                   radius: float = ROBOT_RADIUS) -> FloatArray:
    """How far (m) each robot's centre can move along each direction before its disc of
    ``radius`` touches one of its obstacle ``points`` (N, P) complex in base_link.

    A point q at a along and c across the direction is touched after a - sqrt(radius^2 -
    c^2) when |c| < radius and a > 0 (0 if the disc already overlaps a point ahead);
    points behind never are, NaN points never.  ``directions`` (N,) or (N, K) rad; the
    result has the same shape, +inf where nothing is in the way.
    """
    pts = np.asarray(points)
    dirs = np.asarray(directions, dtype=np.float64)
    flat = dirs.ndim <= 1
    rot = np.exp(-1j * dirs.reshape(pts.shape[0], -1))  # (N, K)
    z = pts[:, None, :] * rot[:, :, None]  # (N, K, P)
    a = z.real
    c = z.imag
    hit = (np.abs(c) < radius) & (a > _AHEAD)
    s = np.where(hit, a - np.sqrt(np.maximum(radius * radius - c * c, 0.0)), np.inf)
    out = np.maximum(s.min(axis=2, initial=np.inf), 0.0)
    return out[:, 0] if flat else out


def contact_distance(ranges: ArrayLike, directions: ArrayLike,
                     radius: float = ROBOT_RADIUS) -> FloatArray:
    """How far (m) each robot's centre can move along each direction before contact with
    an echo of its scan (module docstring): :func:`points_contact` of the echo arcs.

    ``ranges`` (N, 24) REP 117 scans; ``directions`` (N,) or (N, K) headings in base_link
    (rad); shape (N,) or (N, K) like ``directions``; +inf where no echo is in the way.
    """
    return points_contact(echo_points(ranges), directions, radius)


__all__ = ["ARC_SAMPLES", "BRIDGE_SAMPLES", "as_scans", "bridge_points", "contact_distance",
           "echo_arcs", "echo_points", "points_contact"]
