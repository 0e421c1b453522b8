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
from fuzzy_avoid.errors import InputError

FloatArray = NDArray[np.float64]

#: Bearings at which each sonar's echo arc is sampled (across its 15deg cone).
ARC_SAMPLES = 7
_ARC = np.deg2rad(np.linspace(-7.5, 7.5, ARC_SAMPLES))
#: Sensor positions on the rim (complex x + iy in base_link), shape (24,).
SENSORS = ROBOT_RADIUS * np.exp(1j * SONAR_ANGLES)
#: Unit vectors of the arc samples, shape (24, ARC_SAMPLES).
_ARC_UNITS = np.exp(1j * (SONAR_ANGLES[:, None] + _ARC[None, :]))
#: A point counts as ahead of the direction of motion only beyond this (m): one exactly
#: abeam (rounding leaves it a few 1e-17 m either side) is not brought closer by the move.
_AHEAD = 1e-9
#: Points sampled along each bridge between adjacent echo arcs.
BRIDGE_SAMPLES = 5
_BRIDGE_T = np.linspace(0.0, 1.0, BRIDGE_SAMPLES + 2)[1:-1]
_NEXT = (np.arange(SONAR_COUNT) + 1) % SONAR_COUNT


def as_scans(ranges: ArrayLike) -> FloatArray:
    """Scans as a float array (N, 24); a single scan (24,) becomes (1, 24)."""
    raw = np.asarray(ranges, dtype=np.float64)
    if raw.shape[-1:] != (SONAR_COUNT,):
        raise InputError(f"expected {SONAR_COUNT} readings per scan, got shape {raw.shape}")
    return raw.reshape(-1, SONAR_COUNT)


def echo_arcs(ranges: ArrayLike) -> tuple[NDArray[np.complex128], NDArray[np.bool_]]:
    """Echo arc samples (N, 24, ARC_SAMPLES) in base_link and which sonars have an echo.

    +inf: no echo (False); -inf, finite below l_min and NaN: an echo on the rim at the
    sensor (the worst case); finite readings are clipped to l_max.
    """
    raw = rep117_ordered(as_scans(ranges))
    dist, echo = arc_distances(raw)
    pts = SENSORS[None, :, None] + dist[..., None] * _ARC_UNITS[None]
    return pts, echo


def arc_distances(clean: FloatArray) -> tuple[FloatArray, NDArray[np.bool_]]:
    """The radius (N, 24) of each sonar's echo arc and which sonars have one, for readings
    ordered by :func:`fuzzy_avoid.core.sonar_filter.rep117_ordered`: finite readings up to
    l_max, 0 (the sensor itself, the worst case) for -inf and NaN, no arc for +inf."""
    echo = clean != np.inf
    worst = ~(clean >= L_MIN)  # -inf or NaN
    return np.where(worst | ~echo, 0.0, np.minimum(clean, L_MAX)), echo


def arc_samples(dist: FloatArray, sonars: NDArray[np.intp]) -> NDArray[np.complex128]:
    """The echo arc samples (M, ARC_SAMPLES) of arcs of radius ``dist`` (M,) of ``sonars``
    (M,) 0-based: the same points :func:`echo_arcs` gives for those sonars."""
    return SENSORS[sonars][:, None] + dist[:, None] * _ARC_UNITS[sonars]


def bridge_ends(clean: FloatArray, max_gap: float
                ) -> tuple[NDArray[np.complex128], NDArray[np.complex128], NDArray[np.bool_],
                           FloatArray]:
    """The facing ends of adjacent echo arcs and where a bridge joins them (N, 24 each), and
    the arc radii: for sonar k, its end toward sonar k + 1 and that sonar's end toward it
    (see :func:`bridge_points`)."""
    ok = (clean >= L_MIN) & np.isfinite(clean)
    dist = np.where(ok, np.minimum(clean, L_MAX), 0.0)
    low_end = SENSORS + dist * _ARC_UNITS[:, 0]  # sonar k's end toward k + 1
    high_end = (SENSORS + dist * _ARC_UNITS[:, -1])[:, _NEXT]  # sonar k + 1's end toward k
    both = ok & ok[:, _NEXT] & (np.abs(high_end - low_end) < max_gap)
    return low_end, high_end, both, dist


def bridge_samples(low_end: NDArray[np.complex128], high_end: NDArray[np.complex128]
                   ) -> NDArray[np.complex128]:
    """Points (..., BRIDGE_SAMPLES) along the segments from ``low_end`` to ``high_end``."""
    return low_end[..., None] + (high_end - low_end)[..., None] * _BRIDGE_T


def echo_points(ranges: ArrayLike) -> NDArray[np.complex128]:
    """The echo arc samples as one point set per robot, (N, 24 * ARC_SAMPLES) complex.

    Sonars without an echo give NaN points (which never block anything).
    """
    pts, echo = echo_arcs(ranges)
    pts = np.where(echo[..., None], pts, np.nan + 0j)
    return pts.reshape(pts.shape[0], -1)


def bridge_points(ranges: ArrayLike, max_gap: float) -> NDArray[np.complex128]:
    """Points (N, 24 * BRIDGE_SAMPLES) closing the gaps between adjacent echo arcs.

    Between two adjacent cones lies a strip no sonar sees.  Where both neighbours have an
    echo (finite, at least l_min) and the facing ends of their arcs are less than
    ``max_gap`` apart -- too narrow for the robot to pass anyway -- the straight segment
    between those ends is taken as obstacle too (a wall seen by both cones also runs
    through the strip between them).  NaN points elsewhere.
    """
    low_end, high_end, both, _ = bridge_ends(rep117_ordered(as_scans(ranges)), max_gap)
    pts = np.where(both[..., None], bridge_samples(low_end, high_end), np.nan + 0j)
    return pts.reshape(pts.shape[0], -1)


def point_contacts(points: ArrayLike, directions: ArrayLike,
                   radius: float = ROBOT_RADIUS) -> FloatArray:
    """How far (m) each robot's centre can move along its direction before its disc of
    ``radius`` touches each of its obstacle ``points`` (N, P) complex in base_link: (N, P).

    A point q at a along and c across the direction is touched after a - sqrt(radius^2 -
    c^2) when |c| < radius and a > 0 (a negative value: the disc already overlaps it);
    points behind never are, NaN points never (+inf).  ``directions`` (N,) rad.
    """
    pts = np.asarray(points)
    rot = np.exp(-1j * np.asarray(directions, dtype=np.float64).reshape(pts.shape[0], -1))
    # One rotation per robot, broadcast along its points: numpy's complex multiply rounds
    # a broadcast operand differently from two full arrays, and every caller must agree.
    return _touch(pts[:, None, :] * rot[:, :, None], radius)[:, 0]


def point_contacts_ahead(points: NDArray[np.complex128], radius: float = ROBOT_RADIUS
                         ) -> FloatArray:
    """:func:`point_contacts` straight ahead (direction 0): the points need no rotation."""
    return _touch(np.asarray(points), radius)


def _touch(z: NDArray[np.complex128], radius: float) -> FloatArray:
    a = z.real
    c = z.imag
    hit = (np.abs(c) < radius) & (a > _AHEAD)
    out = np.full(z.shape, np.inf)
    ah, ch = a[hit], c[hit]  # the few points in the swept path
    out[hit] = ah - np.sqrt(np.maximum(radius * radius - ch * ch, 0.0))
    return out


def points_contact(points: ArrayLike, directions: ArrayLike,
                   radius: float = ROBOT_RADIUS) -> FloatArray:
    """How far (m) each robot's centre can move along each direction before its disc of
    ``radius`` touches one of its obstacle ``points`` (N, P) complex in base_link.

    The smallest of :func:`point_contacts`, at least 0.  ``directions`` (N,) or (N, K)
    rad; the result has the same shape, +inf where nothing is in the way.
    """
    pts = np.asarray(points)
    dirs = np.asarray(directions, dtype=np.float64)
    flat = dirs.ndim <= 1
    rot = np.exp(-1j * dirs.reshape(pts.shape[0], -1))  # (N, K)
    s = _touch(pts[:, None, :] * rot[:, :, None], radius)  # (N, K, P)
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


__all__ = ["ARC_SAMPLES", "BRIDGE_SAMPLES", "SENSORS", "arc_distances", "arc_samples", "as_scans",
           "bridge_ends", "bridge_points", "bridge_samples", "contact_distance", "echo_arcs",
           "echo_points", "point_contacts", "point_contacts_ahead", "points_contact"]
