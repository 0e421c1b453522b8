"""Closed-form planar geometry for the simulator: obstacle distances and swept discs.

Points are complex numbers (x + iy): ``conj(a) * b`` holds the dot product of a and b in
its real part and their cross product in its imaginary part, and a rotation is one
multiplication, which keeps the number of numpy calls (what a single-robot step costs)
low.  The sonar cone geometry itself is in :mod:`sim_node.sonar`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from fuzzy_avoid.core.constants import L_MAX, ROBOT_RADIUS
from sim_node.world import World

Complex = NDArray[np.complex128]
Floats = NDArray[np.float64]
_ZERO = np.array(0.0)
_ONE = np.array(1.0)


@dataclass(frozen=True)
class WorldGeometry:
    """A world's obstacles in the complex form the kernels use (built once per world).

    Segments: start ``a`` (M,), direction ``d = b - a`` (M,), ``dn = -conj(d) / |d|^2``
    (so that ``Re(dn * (a - z))`` is the parameter of the point of the segment's line
    nearest to z), ``dd = |d|^2``, and ``g3`` (3, M) = [a, d, conj(dn)] stacked for the
    sonar code.  Circles: centre ``c`` (C,), radius ``r``, ``r2 = r^2``.
    """

    a: Complex
    d: Complex
    dn: Complex
    dd: Floats
    dlen: Floats  # |d|: the segments' lengths
    g3: Complex
    c: Complex
    r: Floats
    r2: Floats
    reach: Floats  # r + R_v + l_max: a circle centre farther than this is out of sonar range
    # Single-robot layout: segments then circles as degenerate segments (d = 0), so that one
    # set of numpy calls handles both: all_g3 (3, M + C) = [[a, c], [d, 0], [conj(dn), 0]].
    all_a: Complex
    all_d: Complex
    all_dn: Complex
    all_g3: Complex
    all_reach: Floats  # how far the centre of a robot that can see the obstacle may be
    all_r: Floats  # 0 for segments, r for circles
    all_r2: Floats

    @property
    def n_segments(self) -> int:
        return len(self.a)


def world_geometry(world: World) -> WorldGeometry:
    """The (cached) :class:`WorldGeometry` of ``world``."""
    geo = world._cache.get("geometry")
    if geo is None:
        seg = world.segments
        a = seg[:, 0] + 1j * seg[:, 1]
        d = (seg[:, 2] - seg[:, 0]) + 1j * (seg[:, 3] - seg[:, 1])
        dd = (d * d.conj()).real
        circ = world.circles
        dn = -d.conj() / dd
        c = circ[:, 0] + 1j * circ[:, 1]
        zeros = np.zeros(len(c), dtype=np.complex128)
        sensing = ROBOT_RADIUS + L_MAX
        all_a, all_d = np.concatenate([a, c]), np.concatenate([d, zeros])
        all_dn = np.concatenate([dn, zeros])
        geo = WorldGeometry(
            a=a, d=d, dn=dn, dd=dd, dlen=np.sqrt(dd), g3=np.stack([a, d, dn.conj()]),
            c=c, r=circ[:, 2].copy(), r2=circ[:, 2] ** 2, reach=circ[:, 2] + sensing,
            all_a=all_a, all_d=all_d, all_dn=all_dn,
            all_g3=np.stack([all_a, all_d, all_dn.conj()]),
            all_reach=np.concatenate([np.full(len(a), sensing), circ[:, 2] + sensing]),
            all_r=np.concatenate([np.zeros(len(a)), circ[:, 2]]),
            all_r2=np.concatenate([np.zeros(len(a)), circ[:, 2] ** 2]),
        )
        world._cache["geometry"] = geo
    return geo


class CentreDistances(NamedTuple):
    """Distances from robot centres z (N,) to every obstacle of a world.

    ``seg`` (N, M): to each segment; ``tproj`` (N, M): the parameter t of the point of each
    segment's line nearest to z (unclamped); ``circ`` (N, C): to each circle's *centre*.
    """

    seg: Floats
    tproj: Floats
    circ: Floats

    def nearest(self, r: Floats) -> Floats:
        """Distance (N,) from each centre to the nearest obstacle surface (r = radii)."""
        seg = self.seg.min(axis=1, initial=np.inf)
        if self.circ.shape[1]:
            return np.minimum(seg, (self.circ - r).min(axis=1))
        return seg


def centre_distances_1(geo: WorldGeometry, z: complex) -> tuple[Floats, Floats]:
    """Distances (M + C,) from one point z to every segment and circle *centre*, and
    ``tproj`` (M + C,) (0 for circles): :func:`centre_distances` in the single-robot layout.
    """
    w0 = geo.all_a - z
    tproj = (geo.all_dn * w0).real
    return np.abs(w0 + np.minimum(np.maximum(tproj, _ZERO), _ONE) * geo.all_d), tproj


def centre_distances(geo: WorldGeometry, z: Complex) -> CentreDistances:
    """:class:`CentreDistances` of points z (N,)."""
    w0 = geo.a - z[:, None]
    tproj = (geo.dn * w0).real
    t = np.minimum(np.maximum(tproj, 0.0), 1.0)
    seg = np.abs(w0 + t * geo.d)
    return CentreDistances(seg, tproj, np.abs(geo.c - z[:, None]))


def point_segment_distance(z: Complex, a: Complex, d: Complex) -> Floats:
    """Distance from points z to segments a + t d, t in [0, 1] (broadcasting; d != 0)."""
    w = z - a
    return _foot_distance(w, (d.conj() * w).real, (d * d.conj()).real, d)


def _foot_distance(w: Complex, num: Floats, den: Floats, d: Complex) -> Floats:
    """|w - t d| with t = num / den clamped into [0, 1]: the distance from a point to a
    segment, w = point - start, num = dot(d, w), den = |d|^2 (> 0)."""
    t = num / den
    np.maximum(t, _ZERO, out=t)  # a -0.0 here is 0.0 there: t only scales d below
    np.minimum(t, _ONE, out=t)
    return np.abs(w - t * d)


def segment_segment_distance(p: Complex, pd: Complex, a: Complex, d: Complex) -> Floats:
    """Distance between segments p + s pd and a + t d (equal shapes; d != 0).

    pd may be 0 (a point).  Zero where the segments cross.  The distance is the least of
    the four end-point-to-segment distances; the products those need also hold the cross
    products that decide whether the segments cross, so each is computed once.
    """
    moving = pd != 0
    still = not moving.all()
    safe_pd = np.where(moving, pd, 1.0) if still else pd
    dc = d.conj()
    dd = (d * dc).real
    w1 = p - a
    w2 = (p + pd) - a
    x1 = dc * w1  # dot(d, w1) + i cross(d, w1)
    x2 = dc * w2
    dist = np.minimum(_foot_distance(w1, x1.real, dd, d), _foot_distance(w2, x2.real, dd, d))
    pc = safe_pd.conj()
    ee = (safe_pd * pc).real
    v1 = a - p
    v2 = (a + d) - p
    y1 = pc * v1
    y2 = pc * v2
    back = np.minimum(_foot_distance(v1, y1.real, ee, safe_pd),
                      _foot_distance(v2, y2.real, ee, safe_pd))
    if still:
        np.putmask(dist, moving, np.minimum(dist, back))
    else:
        np.minimum(dist, back, out=dist)
    # proper crossing: the end points of each lie on opposite sides of the other
    cross = (x1.imag * x2.imag < _ZERO) & (y1.imag * y2.imag < _ZERO)
    if still:
        cross &= moving
    np.putmask(dist, cross, _ZERO)
    return dist
