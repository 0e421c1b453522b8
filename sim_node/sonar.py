"""The 24-sonar ring: exact cone readings against a world, REP 117, Gaussian noise.

Sonar k (1..24) sits on the robot's rim at R_v along its axis, which points at
``fuzzy_avoid.core.sensing.SONAR_ANGLES[k-1]`` in ``base_link``; its cone is 15 deg wide.  A
reading is the distance from the sensor to the nearest obstacle point inside the cone
(walls, polygon edges, discs), in closed form -- no ray fan.

Readings follow REP 117 (``sensor_msgs/Range``): ``+inf`` when nothing lies within
l_max = 2.10 m, ``-inf`` when the nearest point is closer than l_min = 0.10 m, the
distance otherwise.  Noise (Table VII): with ``noise = n > 0`` a reading d becomes
d' = d + n d z, z ~ N(0, 1), drawn for every sonar of every scan from the given generator;
the limits then apply to d' (a noisy echo can fall below l_min or beyond l_max).  Without
an echo within l_max there is nothing to perturb: the reading stays ``+inf``.

Cone geometry.  The cone of a sonar is the wedge of half-angle h = 7.5 deg around its
axis u with apex at the sensor p.  With l = u e^{+ih}, r = u e^{-ih} its boundary rays, a
point q is inside iff it is right of l and left of r (for h < 90 deg these two
half-planes meet in the forward wedge only).

* Segment a + t d, t in [0, 1]: both half-plane conditions are linear in t, so the part
  inside the cone is an interval [lo, hi]; the distance to p is convex in t, so the
  nearest point is the foot of the perpendicular clamped into [lo, hi].
* Disc (c, rho): if the direction to c is inside the cone, the nearest point is on the
  line to c, at |c - p| - rho.  Otherwise it lies on the boundary ray on c's side, at the
  ray's first intersection with the circle, s = v.w - sqrt((v.w)^2 - |w|^2 + rho^2)
  (w = c - p), when that exists in front of the sensor.

All of it is evaluated in ``base_link`` (points as complex numbers x + iy), where the
sonar-side quantities are constants; the cross and dot products of the sonar vectors with
the obstacle vectors are what the single-robot path gets from one small matrix product.

Speed.  A robot only sees obstacles within R_v + l_max of its centre, and a point inside
sonar k's cone (apex on the rim) always lies inside the 15 deg *sector* of bearings
``SONAR_ANGLES[k-1] +- 7.5 deg`` seen from the robot centre -- the 24 sectors tile the
circle.  The batch path keeps the (robot, obstacle) pairs within range, then the sectors
each obstacle spans, and evaluates the cone geometry only for those (robot, sonar,
obstacle) triples.  The single-robot path evaluates 24 sonars x K obstacles densely
(numpy-call overhead, not arithmetic, is its cost).  Both evaluate the same formulas; the
single path's matrix product may round differently (BLAS), by ~1e-15 m.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fuzzy_avoid.core.constants import L_MAX, L_MIN, ROBOT_RADIUS, SONAR_COUNT, SONAR_FOV
from fuzzy_avoid.core.sensing import SONAR_ANGLES
from fuzzy_avoid.errors import InputError
from sim_node.geometry import (
    CentreDistances,
    Complex,
    Floats,
    WorldGeometry,
    centre_distances,
    centre_distances_1,
    world_geometry,
)
from sim_node.world import Pose, World

#: Half the cone angle of one sonar (7.5 deg).
HALF_FOV = SONAR_FOV / 2.0
#: A robot sees only obstacles within this distance of its centre.
SENSING_RADIUS = ROBOT_RADIUS + L_MAX
_SECTOR = 2.0 * math.pi / SONAR_COUNT  # 15 deg
_SECTOR_EPS = 1e-7  # widen sector spans a little: rounding must never drop a sonar
_INF = np.array(np.inf)
_NINF = np.array(-np.inf)
_ZERO = np.array(0.0)
_ONE = np.array(1.0)
_LMIN = np.array(L_MIN)
_LMAX = np.array(L_MAX)

# --- sonar ring constants in base_link (complex x + iy); index 0 = sonar 1 ------------
_U: Complex = np.exp(1j * SONAR_ANGLES)
_P: Complex = ROBOT_RADIUS * _U  # sensor positions on the rim
_L: Complex = _U * np.exp(1j * HALF_FOV)  # left boundary rays
_R: Complex = _U * np.exp(-1j * HALF_FOV)  # right boundary rays
_UC: Complex = _U.conj()


def _cross_row(v: Complex) -> Floats:
    """Rows [-v.y, v.x]: row . (X.re, X.im) = Im(conj(v) X) = cross(v, X)."""
    return np.column_stack([-v.imag, v.real])


def _dot_row(v: Complex) -> Floats:
    """Rows [v.x, v.y]: row . (X.re, X.im) = Re(conj(v) X) = dot(v, X)."""
    return np.column_stack([v.real, v.imag])


#: Row groups of the sonar-side matrix (24 rows each):
#: 0 cross with l, 1 cross with -r, 2 dot with l, 3 dot with r, 4 dot with P, 5 dot with 2P.
_V: Floats = np.ascontiguousarray(np.vstack([
    _cross_row(_L), _cross_row(-_R), _dot_row(_L), _dot_row(_R), _dot_row(_P),
    _dot_row(2.0 * _P),
]))
_VX: Floats = _V[:, 0].reshape(6, SONAR_COUNT).copy()
_VY: Floats = _V[:, 1].reshape(6, SONAR_COUNT).copy()
#: cross(v, P) for v in (l, -r), and dot(v, P) for v in (l, r): (2, 24) each.
_KP: Floats = np.stack([(_L.conj() * _P).imag, (-_R.conj() * _P).imag])
_KD: Floats = np.stack([(_L.conj() * _P).real, (_R.conj() * _P).real])
_VT: Floats = np.ascontiguousarray(_V.T)  # (2, 144): obstacle rows (re, im) @ _VT
_KP48 = _KP.reshape(2 * SONAR_COUNT)
_KD48 = _KD.reshape(2 * SONAR_COUNT)
#: What the circle path subtracts from a row of (obstacle rows @ _VT): the cross and dot
#: products of the sonar vectors with P (column groups 0-3), nothing (4), and R_v^2 (5).
_K144 = np.concatenate([_KP48, _KD48, np.zeros(SONAR_COUNT),
                        np.full(SONAR_COUNT, ROBOT_RADIUS**2)])
_RV2 = ROBOT_RADIUS**2
_MIN = np.minimum.reduce
#: The same sonar-side vectors for the ragged (batch) path, gathered per triple:
#: conj(l), conj(-r), conj(P), P (segments) and conj(l), conj(-r), conj(l), conj(r),
#: conj(2P) (circles).  Im(conj(v) X) = cross(v, X) and Re(conj(v) X) = dot(v, X) are the
#: same products and sums as the rows of _V, so both paths compute the same numbers.
_SEG_TAB: Complex = np.stack([_L.conj(), -_R.conj(), _P.conj(), _P])
_CIRC_TAB: Complex = np.stack([_L.conj(), -_R.conj(), _L.conj(), _R.conj(), 2.0 * _P.conj()])


def as_poses(poses: ArrayLike | Pose) -> tuple[Floats, bool]:
    """Poses as a float array (N, 3), and whether a single pose (3,) was given."""
    arr = np.asarray(poses, dtype=np.float64)
    if arr.shape == (3,):
        return arr[None, :], True
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise InputError(f"poses must have shape (3,) or (N, 3), got {arr.shape}")
    return arr, False


def sonar_ranges(world: World, poses: ArrayLike | Pose, noise: float = 0.0,
                 rng: np.random.Generator | None = None) -> Floats:
    """REP 117 readings (24,) for one pose (x, y, theta) or (N, 24) for poses (N, 3).

    ``noise`` is n of sigma = n d (>= 0); ``rng`` draws it (a fresh unseeded generator when
    None).  Poses overlapping an obstacle are allowed (readings then include -inf).
    """
    arr, single = as_poses(poses)
    if not np.isfinite(arr).all():
        raise InputError("poses must be finite")
    geo = world_geometry(world)
    if single:
        x, y, theta = (float(v) for v in arr[0])
        raw = dense_scan(geo, x, y, theta, *centre_distances_1(geo, complex(x, y)))
    else:
        raw = ragged_scan(geo, arr)
    return apply_rep117(raw, noise, rng)


def nearest_in_cones(world: World, poses: ArrayLike | Pose) -> Floats:
    """Exact distance to the nearest obstacle point in each cone, (24,) or (N, 24).

    +inf where nothing lies within l_max; no noise and no l_min limit (negative when a
    sensor is inside a disc).
    """
    arr, single = as_poses(poses)
    geo = world_geometry(world)
    if single:
        x, y, theta = (float(v) for v in arr[0])
        raw = dense_scan(geo, x, y, theta, *centre_distances_1(geo, complex(x, y)))
    else:
        raw = ragged_scan(geo, arr)
    return np.where(raw > _LMAX, _INF, raw)


def apply_rep117(raw: Floats, noise: float = 0.0,
                 rng: np.random.Generator | None = None) -> Floats:
    """From true distances (..., 24) to REP 117 readings, with noise sigma = noise * d."""
    return rep117_in_place(raw if noise else raw.copy(), noise, rng)


def rep117_in_place(raw: Floats, noise: float = 0.0,
                    rng: np.random.Generator | None = None, near: bool = True) -> Floats:
    """:func:`apply_rep117` that may overwrite ``raw`` (for callers that own it).

    ``near=False`` says that no distance in ``raw`` is below l_min (the caller knows the
    clearance), so without noise the -inf test can be skipped.
    """
    d = raw
    if noise:
        if noise < 0 or not math.isfinite(noise):
            raise InputError(f"noise must be a finite number >= 0, got {noise!r}")
        gen = rng if rng is not None else np.random.default_rng()
        z = gen.standard_normal(raw.shape)
        echo = raw <= _LMAX
        d = np.where(echo, raw, _ZERO)
        d *= 1.0 + noise * z
        np.putmask(d, ~echo, _INF)
    if near or noise:
        np.putmask(d, d < _LMIN, _NINF)
    np.putmask(d, d > _LMAX, _INF)
    return d


# --------------------------------------------------------------------------- kernels


#: The kernels take their inputs stacked on a first axis of two: [0] from the left
#: boundary ray l, [1] from the right one r; (2, K, 24) in the dense path, (2, T) in the
#: ragged one, each half contiguous.  They combine the halves with np.minimum/np.maximum
#: (min and max are exact, so the order does not matter).
_KP2 = _KP[:, None, :]  # (2, 1, 24): broadcasts over (2, K, 24)
_KD2 = _KD[:, None, :]


def _segment_kernel(nc: Floats, nb: Floats, tf: Floats, w: Complex, d: Complex,
                    out: Floats | None = None) -> Floats:
    """Distance from the sensor to the nearest point of segment a + t d in its cone.

    The cone's two conditions are t * b <= c (b, c from the left ray l and from -r);
    ``nc``, ``nb`` (stacked, see above) are -c and -b, ``nb`` made by negating b (so b = 0
    gives nb = -0.0).  ``tf`` is the unclamped foot parameter, ``w = a - p``; all in one
    frame.  +inf where the segment misses the cone.  ``out`` receives the result when given.
    """
    # b < 0 bounds t from below (t >= c / b), b > 0 and b = 0 from above; b is never -0.0
    # (one of its two products is non-zero), so the sign of nb tells which: +inf picks
    # the bound out of (ratio, +inf) for the lower bounds, -inf for the upper ones.
    if not np.count_nonzero(nb == _ZERO):
        ratio = nc / nb  # = c / b
        side = nb * _INF
    else:  # b == 0 (parallel to a boundary): no bound if c >= 0, else nothing is inside
        c = _ZERO - nc  # exactly c, +0.0 included
        ratio = np.divide(c, np.negative(nb), out=np.copysign(_INF, c), where=nb != _ZERO)
        side = np.copysign(_INF, nb)
    upper = np.maximum(ratio, side)
    np.minimum(ratio, side, out=ratio)
    hi = np.minimum(upper[0], upper[1])
    np.minimum(hi, _ONE, out=hi)
    lo = np.maximum(ratio[0], ratio[1])
    np.maximum(lo, _ZERO, out=lo)  # a -0.0 here is 0.0 there: t only scales d below
    t = np.maximum(tf, lo)
    np.minimum(t, hi, out=t)
    dist = np.abs(w + t * d, out=out)
    np.putmask(dist, lo > hi, _INF)
    return dist


def _circle_kernel(zi: Floats, zr: Floats, w2: Floats, r: Floats, r2: Floats,
                   out: Floats | None = None) -> Floats:
    """Distance from the sensor to the nearest point of a disc in its cone.

    ``zi`` (stacked): cross(l, w), cross(-r, w); ``zr`` (stacked): dot(l, w), dot(r, w);
    ``w2 = |w|^2`` with w = c - p.  Negative when the sensor is inside the disc, +inf
    where the disc misses the cone.  ``out`` receives the result when given.

    Centre direction inside the cone: |w| - r.  Otherwise the nearest point of disc and
    cone is the first point where a boundary ray enters the disc, s = v.w - sqrt(disc),
    disc = (v.w)^2 - |w|^2 + r^2, taken over both rays (the one away from the centre
    never hits first).  All inputs are finite, so "not >= 0" is "< 0" below.
    """
    disc = zr * zr
    disc -= (w2 - r2)[None]  # |w|^2 - r^2, per sonar
    miss = np.minimum(disc, zr) < _ZERO
    hit = np.maximum(disc, _ZERO)
    np.sqrt(hit, out=hit)
    np.subtract(zr, hit, out=hit)
    np.putmask(hit, miss, _INF)
    rays = np.minimum(hit[0], hit[1])
    off_cone = np.maximum(zi[0], zi[1]) > _ZERO  # not (right of l and left of r)
    dist = np.sqrt(np.abs(w2), out=out)
    dist -= r
    off_cone &= dist > _ZERO
    np.putmask(dist, off_cone, rays)
    return dist


def dense_scan(geo: WorldGeometry, x: float, y: float, theta: float, dist: Floats,
               tproj: Floats, specular: float | None = None) -> Floats:
    """Nearest distances (24,) for one robot (values beyond l_max are not yet +inf).

    ``dist``, ``tproj``: the robot centre's distances in the single-robot layout
    (:func:`sim_node.geometry.centre_distances_1`); only obstacles within sensing range
    take part.  ``specular``: cos of the critical incidence angle, when walls met beyond
    it give no echo (:mod:`sim_node.artifacts`).
    """
    near = dist <= geo.all_reach
    sel = near.nonzero()[0]
    n = len(sel)
    if n == 0:
        return np.full(SONAR_COUNT, np.inf)
    k = int(np.count_nonzero(near[:geo.n_segments]))  # sel is sorted: segments first
    y3 = geo.all_g3.take(sel, axis=1)  # (3, n), C-contiguous
    y3[0] -= complex(x, y)
    y3 *= complex(math.cos(theta), -math.sin(theta))  # world -> base_link
    # rows [a - z | c - z], [d | 0], [conj(dn) | 0] (base_link) against the sonar rows of _V
    mat = y3.view(np.float64).reshape(-1, 2) @ _VT
    each = np.empty((n, SONAR_COUNT))  # per obstacle and sonar, reduced once at the end
    # The column groups of _V as halves (2, n, 24), made contiguous (numpy's loops over
    # strided views cost about twice as much): -c = cross(v, a - p) for segments,
    # cross(v, c - p) for circles, in one subtraction.
    cross = np.empty((2, n, SONAR_COUNT))
    np.subtract(_halves(mat[:n]), _KP2, out=cross)
    if k:
        nb = np.negative(_halves(mat[n:n + k]), order="C")
        tf = tproj.take(sel[:k])[:, None] - mat[2 * n:2 * n + k, 96:120]
        w = y3[0, :k, None] - _P
        _segment_kernel(cross[:, :k], nb, tf, w, y3[1, :k, None], out=each[:k])
        if specular is not None:
            _specular_misses(each[:k], y3[1, :k, None], specular * geo.dlen.take(sel[:k])[:, None],
                             _UC)
    if k < n:
        ci = sel[k:]
        # dot(v, c - p) and 2 P.c - R_v^2 from the rows of _V
        zr = np.subtract(_halves(mat[k:n], 4)[2:], _KD2, order="C")
        cz = dist.take(ci)
        w2 = (cz * cz)[:, None] - (mat[k:n, 120:144] - _RV2)  # |c|^2 - 2 P.c + R_v^2
        _circle_kernel(cross[:, k:], zr, w2, geo.all_r.take(ci)[:, None],
                       geo.all_r2.take(ci)[:, None], out=each[k:])
    return _MIN(each, axis=0)


def _specular_misses(dist: Floats, d: Complex, limit: Floats, uc: Complex) -> None:
    """+inf in ``dist`` where a sonar meets the wall of direction ``d`` beyond the critical
    incidence: |cos(incidence)| = |cross(u, d)| / |d| below ``limit`` / |d| (``uc`` =
    conj of the sonar axes u, broadcasting like ``dist``)."""
    cos_len = (uc * d).imag  # cross(u, d) = |d| cos(angle between u and the wall's normal)
    np.abs(cos_len, out=cos_len)
    np.putmask(dist, cos_len < limit, _INF)


def _halves(rows: Floats, groups: int = 2) -> Floats:
    """The first ``groups`` column groups of 24 of matrix rows (K, 144), as (groups, K, 24)
    (a view)."""
    return rows[:, :groups * SONAR_COUNT].reshape(len(rows), groups, SONAR_COUNT).transpose(
        1, 0, 2)


def _sector_range(lo: Floats, hi: Floats) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    """First sonar index and count of sonars whose sectors meet bearings [lo, hi] (rad).

    Sonar j (0-based) covers bearings (7 - j) * 15 deg +- 7.5 deg, so bearing b lies in
    sector round(7 - b / 15 deg); spans are widened by a tiny margin (never too narrow).
    """
    first = np.floor(7.5 - hi / _SECTOR - _SECTOR_EPS).astype(np.intp)
    last = np.floor(7.5 - lo / _SECTOR + _SECTOR_EPS).astype(np.intp)
    return first, np.minimum(last - first + 1, SONAR_COUNT)


def _expand(first: NDArray[np.intp], count: NDArray[np.intp]
            ) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    """For pairs with sonar spans (first, count): (pair index, sonar index) per triple."""
    pair = np.repeat(np.arange(len(count)), count)
    starts = np.cumsum(count) - count
    offset = np.arange(len(pair)) - np.repeat(starts, count)
    sonar = (first[pair] + offset) % SONAR_COUNT
    return pair, sonar


def ragged_scan(geo: WorldGeometry, poses: Floats,
                dists: CentreDistances | None = None,
                specular: float | None = None) -> Floats:
    """Nearest distances (N, 24) for N robots (values beyond l_max are not yet +inf).

    ``dists`` are the robots' centre distances when already known; ``specular`` as for
    :func:`dense_scan`.
    """
    n = len(poses)
    z = poses[:, 0] + 1j * poses[:, 1]
    rot = np.cos(poses[:, 2]) - 1j * np.sin(poses[:, 2])
    if dists is None:
        dists = centre_distances(geo, z)
    best = np.full(n * SONAR_COUNT, np.inf)
    with np.errstate(divide="ignore", invalid="ignore"):  # only for degenerate poses
        ri, si = (dists.seg <= SENSING_RADIUS).nonzero()
        if len(ri):
            rr = rot[ri]
            w = (geo.a[si] - z[ri]) * rr
            d = geo.d[si] * rr
            yn = geo.g3[2, si] * rr
            # bearings (base_link) of the part of the segment within the sensing radius
            tp = dists.tproj[ri, si]
            foot = np.abs(w + tp * d)
            half = np.sqrt(np.maximum(SENSING_RADIUS**2 - foot * foot, 0.0) / geo.dd[si])
            b1 = np.angle(w + np.maximum(tp - half, 0.0) * d)
            b2 = np.angle(w + np.minimum(tp + half, 1.0) * d)
            span = (b2 - b1 + math.pi) % (2.0 * math.pi) - math.pi
            lo = b1 + np.minimum(span, 0.0)
            first, count = _sector_range(lo, lo + np.abs(span))
            touching = dists.seg[ri, si] < ROBOT_RADIUS  # robot on the segment: all sonars
            first = np.where(touching, 0, first)
            count = np.where(touching, SONAR_COUNT, count)
            pair, j = _expand(first, count)
            sv = _SEG_TAB[:, j]
            wp, dp, ynp = np.stack([w, d, yn])[:, pair]
            nc = (sv[:2] * wp).imag - _KP[:, j]
            nb = np.negative((sv[:2] * dp).imag)
            tf = tp[pair] - (sv[2] * ynp).real
            dist = _segment_kernel(nc, nb, tf, wp - sv[3], dp)
            if specular is not None:
                _specular_misses(dist, dp, specular * geo.dlen[si[pair]], _UC[j])
            np.minimum.at(best, ri[pair] * SONAR_COUNT + j, dist)
        ri, ci = (dists.circ <= geo.reach).nonzero()
        if len(ri):
            w = (geo.c[ci] - z[ri]) * rot[ri]
            cz = dists.circ[ri, ci]
            half = np.arcsin(np.minimum(geo.r[ci] / cz, 1.0))
            bearing = np.angle(w)
            first, count = _sector_range(bearing - half, bearing + half)
            inside = cz <= geo.r[ci]
            first = np.where(inside, 0, first)
            count = np.where(inside, SONAR_COUNT, count)
            pair, j = _expand(first, count)
            wp, cp, czp = w[pair], ci[pair], cz[pair]
            prod = _CIRC_TAB[:, j] * wp
            zi = prod[:2].imag - _KP[:, j]
            zr = prod[2:4].real - _KD[:, j]
            w2 = (czp * czp + _RV2) - prod[4].real
            dist = _circle_kernel(zi, zr, w2, geo.r[cp], geo.r2[cp])
            np.minimum.at(best, ri[pair] * SONAR_COUNT + j, dist)
    return best.reshape(n, SONAR_COUNT)


def sensor_poses(pose: Pose | Sequence[float]) -> Floats:
    """World-frame position and axis bearing of every sonar (24, 3): x, y, bearing."""
    x, y, theta = (float(v) for v in pose)
    bearing = theta + SONAR_ANGLES
    return np.column_stack([
        x + ROBOT_RADIUS * np.cos(bearing), y + ROBOT_RADIUS * np.sin(bearing), bearing,
    ])
