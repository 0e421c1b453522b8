"""A 2-D lidar at the robot centre: exact ray casting against a world, REP 117, noise.

``sim_node`` publishes it as ``sensor_msgs/LaserScan`` (``-p scan:=true``) so that the
LaserScan input path of the avoidance node can be tried on the same worlds as the sonars.

Beam i of ``beams`` points at bearing -pi + i * 2 pi / beams in ``base_link`` (the lidar
sits at the robot centre, so the scan needs no frame of its own).  Its true range is the
distance from the centre to the first obstacle point on the ray, in closed form, from the
world's :class:`~sim_node.geometry.WorldGeometry` (the complex-number form the sonar
kernels use):

* segment a + t d, t in [0, 1], against the ray z + s u: s = cross(a - z, d) / cross(u, d),
  t = cross(a - z, u) / cross(u, d), a hit when s >= 0 and 0 <= t <= 1 (a ray along the
  segment's own line meets it at its nearer end point);
* disc (c, rho): s = u.w - sqrt((u.w)^2 - |w|^2 + rho^2), w = c - z -- the formula of the
  sonar's boundary rays in :mod:`sim_node.sonar`.

Only obstacles within ``range_max`` of the centre take part (the centre distances the
simulator keeps).  Readings follow REP 117 as the sonars do (:func:`sim_node.sonar.
apply_rep117`), with the lidar's own limits: ``+inf`` when nothing lies within
``range_max``, ``-inf`` below ``range_min``; noise n gives d' = d (1 + n z), z ~ N(0, 1),
the limits applying to d'.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from fuzzy_avoid.errors import InputError
from sim_node.geometry import Floats, centre_distances_1, world_geometry
from sim_node.world import Pose, World

_INF = np.array(np.inf)


def beam_angles(beams: int) -> tuple[float, float]:
    """(angle_min, angle_increment) of a full turn of ``beams`` beams, from -pi."""
    if isinstance(beams, bool) or not isinstance(beams, (int, np.integer)) or beams < 1:
        raise InputError(f"beams must be a positive integer, got {beams!r}")
    return -math.pi, 2.0 * math.pi / int(beams)


def ray_distances(world: World, pose: Pose | tuple[float, float, float],
                  bearings: NDArray[np.float64], range_max: float) -> Floats:
    """Distance from the robot centre to the first obstacle along each bearing (N,).

    ``bearings`` (rad) are in base_link; +inf where nothing lies within ``range_max``.
    """
    x, y, theta = (float(v) for v in pose)
    z = complex(x, y)
    u = np.exp(1j * (theta + np.asarray(bearings, dtype=np.float64)))[:, None]  # (N, 1)
    geo = world_geometry(world)
    dist, _ = centre_distances_1(geo, z)
    m = geo.n_segments
    best = np.full(u.shape[0], np.inf)
    with np.errstate(divide="ignore", invalid="ignore"):
        seg = (dist[:m] <= range_max).nonzero()[0]
        if len(seg):
            w = geo.a[seg] - z  # (S,)
            d = geo.d[seg]
            den = (u.conj() * d).imag  # cross(u, d): (N, S)
            s = (w.conj() * d).imag / den  # cross(w, d) / cross(u, d)
            t = (w.conj() * u).imag / den  # cross(w, u) / cross(u, d)
            hit = np.where((den != 0.0) & (s >= 0.0) & (t >= 0.0) & (t <= 1.0), s, _INF)
            # along the segment's own line: the nearer end point in front, if any
            along = (den == 0.0) & ((u.conj() * w).imag == 0.0)
            if along.any():
                e0 = (u.conj() * w).real
                e1 = (u.conj() * (w + d)).real
                ends = np.minimum(np.where(e0 >= 0.0, e0, _INF), np.where(e1 >= 0.0, e1, _INF))
                hit = np.where(along, ends, hit)
            best = hit.min(axis=1)
        circ = (dist[m:] - geo.r <= range_max).nonzero()[0]
        if len(circ):
            w = geo.c[circ] - z
            proj = (u.conj() * w).real  # u.w: (N, C)
            disc = proj * proj - (w * w.conj()).real + geo.r2[circ]
            s = proj - np.sqrt(np.maximum(disc, 0.0))
            hit = np.where((disc >= 0.0) & (s >= 0.0), s, _INF)
            best = np.minimum(best, hit.min(axis=1))
    return np.where(best > range_max, _INF, best)


def laser_ranges(world: World, pose: Pose | tuple[float, float, float], beams: int,
                 range_min: float, range_max: float, noise: float = 0.0,
                 rng: np.random.Generator | None = None) -> Floats:
    """REP 117 ranges (beams,) of a full-turn scan from the robot centre (see above)."""
    if not (math.isfinite(range_min) and math.isfinite(range_max)
            and 0.0 <= range_min < range_max):
        raise InputError(f"need 0 <= range_min < range_max (finite), got {range_min!r}, "
                         f"{range_max!r}")
    if noise < 0 or not math.isfinite(noise):
        raise InputError(f"noise must be a finite number >= 0, got {noise!r}")
    angle_min, increment = beam_angles(beams)
    bearings = angle_min + increment * np.arange(beams, dtype=np.float64)
    d = ray_distances(world, pose, bearings, range_max)
    if noise:
        gen = rng if rng is not None else np.random.default_rng()
        echo = np.isfinite(d)
        d = np.where(echo, np.where(echo, d, 0.0) * (1.0 + noise * gen.standard_normal(d.shape)),
                     _INF)
    d = np.where(d < range_min, -np.inf, d)
    return np.where(d > range_max, _INF, d)


__all__ = ["beam_angles", "laser_ranges", "ray_distances"]
