"""The echo points the safety layer weighs, for N robots: only those that can matter.

The safety layer (:mod:`fuzzy_avoid.core.safety`) asks of every robot's echo points how far
it can move along one direction before its disc touches one
(:func:`fuzzy_avoid.core.free_path.point_contacts`).  A robot far from everything has hardly
any point within reach, so the layer does not weigh a full ring of arcs per robot and
scan: a :class:`Cloud` holds each robot's points packed at the front of its row (NaN
after them), built from only the sonars whose arcs can come within a given *reach* of the
robot's centre, and :class:`EchoMemory` keeps the near-field memory (the echoes seen
close by in the last few scans, carried with the robot's motion) in the same form.

Each point carries the sonars it comes from as bits (bit k: sonar k + 1; a bridge across
the blind strip between two cones has both), so the layer can name the sonars behind a
decision.

Why a point beyond the reach cannot matter: a disc of radius r that touches a point q
after moving s along any direction has |q| <= s + r, so a point with |q| >= reach is not
touched before s = reach - r.  An arc of radius l of sonar k lies at least l + R_v cos 7.5deg
from the centre, and a bridge (shorter than the robot's width 2 r) at least min(l) - r.

Arithmetic: every point is computed as :func:`fuzzy_avoid.core.free_path.echo_arcs` and
:func:`fuzzy_avoid.core.free_path.bridge_points` compute it, and the rotations of the
memory by the robot's motion broadcast one complex number per robot over the row as the
full-ring layer always did -- numpy rounds a complex product of two full arrays
differently -- so the layer decides bit for bit what it decided on full rings.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fuzzy_avoid.core.constants import L_MAX, SONAR_COUNT
from fuzzy_avoid.core.free_path import (
    ARC_SAMPLES,
    BRIDGE_SAMPLES,
    arc_distances,
    arc_samples,
    bridge_ends,
    bridge_points,
    bridge_samples,
    echo_points,
    point_contacts,
    point_contacts_ahead,
    points_contact,
)
from fuzzy_avoid.core.robots import robot_indices

FloatArray = NDArray[np.float64]
ComplexArray = NDArray[np.complex128]

#: Sonar bit of each sonar (bit k: sonar k + 1) and of the bridge from sonar k to k + 1.
_BIT = (1 << np.arange(SONAR_COUNT)).astype(np.int32)
_BRIDGE_BITS = _BIT | np.roll(_BIT, -1)
_NO_POINT = np.nan + 0j
#: Up to this many robots the clouds are the full rings (no sorting out): for a few
#: robots numpy's per-call cost, not the points, is what a step pays.
DENSE_ROBOTS = 4
_ARC_ROW = np.repeat(_BIT, ARC_SAMPLES)
_BRIDGE_ROW = np.repeat(_BRIDGE_BITS, BRIDGE_SAMPLES)


@dataclass(frozen=True)
class Cloud:
    """Obstacle points of N robots: ``points`` (N, W) complex in base_link, each robot's
    first and NaN after them; ``sonars`` (N, W) the sonar bits of each point."""

    points: ComplexArray
    sonars: NDArray[np.int32]

    @classmethod
    def empty(cls, n: int) -> Cloud:
        """No point for any of ``n`` robots."""
        return cls(np.full((n, 0), _NO_POINT), np.zeros((n, 0), dtype=np.int32))

    @property
    def n(self) -> int:
        return int(self.points.shape[0])

    def take(self, robots: NDArray[np.intp]) -> Cloud:
        """The points of ``robots`` (indices), in that order."""
        return Cloud(self.points[robots], self.sonars[robots])

    def within(self, reach: FloatArray) -> Cloud:
        """Only the points closer than ``reach`` (N,) m to their robot's centre."""
        rows, cols = np.nonzero(np.abs(self.points) < reach[:, None])
        return pack(rows, self.n, self.points[rows, cols], self.sonars[rows, cols])

    def bits_where(self, mask: NDArray[np.bool_]) -> NDArray[np.int32]:
        """The sonar bits (N,) of the points where ``mask`` (N, W) holds, or-ed per robot."""
        return np.bitwise_or.reduce(np.where(mask, self.sonars, 0), axis=1,
                                    initial=0).astype(np.int32)


def join(*clouds: Cloud) -> Cloud:
    """The points of several clouds of the same robots side by side."""
    return Cloud(np.concatenate([c.points for c in clouds], axis=1),
                 np.concatenate([c.sonars for c in clouds], axis=1))


def pack(rows: NDArray[np.intp], n: int, points: ComplexArray, sonars: NDArray[np.int32]
         ) -> Cloud:
    """Points given flat with their robot (``rows`` (M,), ascending) as a :class:`Cloud`."""
    if len(rows) == 0:
        return Cloud.empty(n)
    counts = np.bincount(rows, minlength=n)
    width = int(counts.max())
    # position in the flat (n, width) array: the row's start plus the rank within the row
    at = np.arange(len(rows)) + (rows * width - (np.cumsum(counts) - counts)[rows])
    pts = np.full(n * width, _NO_POINT)
    bits = np.zeros(n * width, dtype=np.int32)
    pts[at] = points
    bits[at] = sonars
    return Cloud(pts.reshape(n, width), bits.reshape(n, width))


def arcs(clean: FloatArray, select: NDArray[np.bool_]) -> Cloud:
    """The echo arcs of the sonars ``select`` (N, 24) of readings ``clean`` (N, 24), ordered
    as by :func:`fuzzy_avoid.core.sonar_filter.rep117_ordered` (sonars without an echo
    are left out whatever ``select`` says)."""
    dist, echo = arc_distances(clean)
    rows, sonars = np.nonzero(select & echo)
    pts = arc_samples(dist[rows, sonars], sonars)
    return pack(np.repeat(rows, ARC_SAMPLES), len(clean), pts.reshape(-1),
                np.repeat(_BIT[sonars], ARC_SAMPLES))


def arcs_within(clean: FloatArray, reach: FloatArray) -> Cloud:
    """The echo arcs that may come closer than ``reach`` (N,) m to the centre (see the
    module docstring: arc radius below the reach); for a few robots, all of them."""
    if len(clean) <= DENSE_ROBOTS:
        return _ring(echo_points(clean), _ARC_ROW)
    dist, _ = arc_distances(clean)
    return arcs(clean, dist < reach[:, None])


def _ring(points: ComplexArray, bits: NDArray[np.int32]) -> Cloud:
    """A full ring of points (N, 24 * samples), NaN where no point, as a cloud."""
    key = (len(bits), points.shape[0])
    if key not in _RING_BITS:
        _RING_BITS[key] = np.broadcast_to(bits, points.shape)
    return Cloud(points, _RING_BITS[key])


_RING_BITS: dict[tuple[int, int], NDArray[np.int32]] = {}


def bridges_within(clean: FloatArray, max_gap: float, reach: FloatArray | None = None
                   ) -> Cloud:
    """The bridges of :func:`fuzzy_avoid.core.free_path.bridge_points` (``max_gap`` < 2 r
    for the bound of the module docstring), only those that may come closer than
    ``reach`` (N,) m to the centre (all with None)."""
    if len(clean) <= DENSE_ROBOTS:
        return _ring(bridge_points(clean, max_gap), _BRIDGE_ROW)
    low_end, high_end, both, dist = bridge_ends(clean, max_gap)
    if reach is not None:
        both &= np.minimum(dist, np.roll(dist, -1, axis=1)) < (reach + max_gap)[:, None]
    rows, sonars = np.nonzero(both)
    pts = bridge_samples(low_end[rows, sonars], high_end[rows, sonars])
    return pack(np.repeat(rows, BRIDGE_SAMPLES), len(clean), pts.reshape(-1),
                np.repeat(_BRIDGE_BITS[sonars], BRIDGE_SAMPLES))


def sonar_mask(bits: ArrayLike) -> NDArray[np.bool_]:
    """Sonar bits (N,) as a mask (N, 24): column k is sonar k + 1."""
    b = np.asarray(bits, dtype=np.int64).reshape(-1)
    return ((b[:, None] >> np.arange(SONAR_COUNT)) & 1).astype(bool)


def bits_of(mask: NDArray[np.bool_]) -> NDArray[np.int32]:
    """A sonar mask (N, 24) as sonar bits (N,)."""
    return np.bitwise_or.reduce(np.where(mask, _BIT, 0), axis=1).astype(np.int32)


@dataclass(frozen=True)
class Contacts:
    """Per-point contacts (:func:`fuzzy_avoid.core.free_path.point_contacts`) of a few clouds
    of the same robots, along one direction per robot: ``s[i]`` belongs to ``parts[i]``."""

    parts: tuple[Cloud, ...]
    s: tuple[FloatArray, ...]

    @classmethod
    def along(cls, parts: tuple[Cloud, ...], heading: FloatArray, radius: float,
              more: tuple[Cloud, ...] = ()) -> tuple[Contacts, Contacts | None]:
        """The contacts of ``parts``, and of ``more`` (None without), along ``heading``;
        for a few robots in one call (the points side by side: the same numbers)."""
        every = parts + more
        if every and every[0].n <= DENSE_ROBOTS:
            whole = point_contacts(np.concatenate([c.points for c in every], axis=1),
                                   heading, radius)
            cut = np.cumsum([c.points.shape[1] for c in every])[:-1]
            s = tuple(np.split(whole, cut, axis=1))
        else:
            s = tuple(point_contacts(c.points, heading, radius) for c in every)
        mine = cls(parts, s[:len(parts)])
        return mine, (cls(more, s[len(parts):]) if more else None)

    @classmethod
    def ahead(cls, parts: list[Cloud], radius: float) -> Contacts:
        """The contacts straight ahead (direction 0, no rotation needed)."""
        return cls(tuple(parts), tuple(point_contacts_ahead(c.points, radius) for c in parts))

    def nearest(self) -> FloatArray:
        """Per robot, the smallest contact (m), at least 0 (+inf: nothing in the way)."""
        return np.minimum.reduce([np.maximum(s.min(axis=1, initial=np.inf), 0.0)
                                  for s in self.s])

    def bits(self, rows: NDArray[np.intp] | None,
             test: Callable[[FloatArray], NDArray[np.bool_]]) -> NDArray[np.int32]:
        """Sonar bits of the points (of ``rows`` only, when given) whose contacts pass
        ``test`` (a mask of the same shape)."""
        out: NDArray[np.int32] | None = None
        for c, s in zip(self.parts, self.s, strict=True):
            sub, mine = (c, s) if rows is None else (c.take(rows), s[rows])
            found = sub.bits_where(test(mine))
            out = found if out is None else out | found
        return out if out is not None else np.zeros(0, dtype=np.int32)


class EchoMemory:
    """The echo arcs within ``near`` m of their sensor seen in the last ``steps`` scans, for N
    robots, carried with the robots' motion: the safety layer's near-field memory.

    ``move(motion)`` carries every kept point into the new robot frame, ``add(clean,
    usable)`` keeps the near arcs of a new scan in place of the oldest scan's, ``cloud()``
    gives them all.  The points live in one array of ``steps`` slots (a ring), each as
    wide as the widest scan kept needs, so a step moves and reads them without copying.
    """

    def __init__(self, n: int, steps: int, near: float) -> None:
        self.n = int(n)
        self.steps = int(steps)
        self.near = float(near)
        self._next = 0  # the slot the next scan goes into (the oldest)
        self._widths = [0] * self.steps  # points per robot each slot needs
        self._store(0, Cloud.empty(self.n))

    def _store(self, width: int, old: Cloud) -> None:
        """Lay the slots out ``width`` wide, keeping the points of ``old``."""
        points = np.full((self.n, self.steps * width), _NO_POINT)
        sonars = np.zeros((self.n, self.steps * width), dtype=np.int32)
        was = old.points.shape[1] // self.steps if self.steps and old.points.size else 0
        for slot in range(self.steps if was else 0):
            keep = min(was, width)
            points[:, slot * width:slot * width + keep] = \
                old.points[:, slot * was:slot * was + keep]
            sonars[:, slot * width:slot * width + keep] = \
                old.sonars[:, slot * was:slot * was + keep]
        self._width = width
        self._all = Cloud(points, sonars)

    def move(self, motion: FloatArray) -> None:
        """Carry the points by ``motion`` (N, 3) [dx, dy, dtheta] (NaN counts as 0)."""
        m = np.broadcast_to(np.asarray(motion, dtype=np.float64).reshape(-1, 3), (self.n, 3))
        m = np.where(np.isnan(m), 0.0, m)
        shift = m[:, 0] + 1j * m[:, 1]
        turn = np.exp(-1j * m[:, 2])
        self._all = Cloud((self._all.points - shift[:, None]) * turn[:, None],
                          self._all.sonars)

    def add(self, clean: FloatArray, usable: NDArray[np.bool_]) -> None:
        """Keep the arcs of ``clean`` (N, 24) that are usable and within ``near``; the
        oldest scan's are forgotten."""
        if not self.steps:
            return
        near = usable & (clean <= self.near)
        if self.n <= DENSE_ROBOTS:
            ring = _ring(echo_points(clean), _ARC_ROW)
            new = Cloud(np.where(np.repeat(near, ARC_SAMPLES, axis=1), ring.points, _NO_POINT),
                        ring.sonars)
        else:
            new = arcs(clean, near)
        wide = new.points.shape[1]
        self._widths[self._next] = wide
        need = max(self._widths)
        if need > self._width or need < self._width // 2:
            self._store(need, self._all)
        slot = slice(self._next * self._width, (self._next + 1) * self._width)
        self._all.points[:, slot] = _NO_POINT
        self._all.sonars[:, slot] = 0
        self._all.points[:, slot.start:slot.start + wide] = new.points
        self._all.sonars[:, slot.start:slot.start + wide] = new.sonars
        self._next = (self._next + 1) % self.steps

    def cloud(self, robots: NDArray[np.intp] | None = None) -> Cloud:
        """Every kept point (of ``robots`` only, when given): without ``robots`` the ring
        itself, which the next ``move`` replaces and the next ``add`` overwrites in part
        -- read it before either, and do not write to it."""
        return self._all if robots is None else self._all.take(robots)

    def reset(self, robots: ArrayLike | None = None) -> None:
        """Forget the points of ``robots`` (indices or a bool mask; all when None)."""
        idx = slice(None) if robots is None else robot_indices(robots, self.n)
        self._all.points[idx] = _NO_POINT
        self._all.sonars[idx] = 0

    def keep(self, robots: NDArray[np.intp]) -> None:
        """Keep only ``robots`` (indices), in that order."""
        self._all = self._all.take(robots)
        self.n = len(robots)


#: Candidate headings (rad, base_link) for choosing the freer side: 15deg .. 180deg.
_SIDE_STEPS = np.deg2rad(np.arange(15.0, 181.0, 15.0))


def free_side(points: ArrayLike, radius: float, need: float,
              prefer: ArrayLike | None = None) -> NDArray[np.int8]:
    """The freer side (N,) to turn to: +1 left (CCW), -1 right, for obstacle ``points``
    (N, P) complex in base_link (:func:`fuzzy_avoid.core.free_path.echo_points` of a scan)
    and a disc of ``radius``.

    Per side, the smallest turn (15deg steps up to 180deg) to a direction whose contact
    distance is at least ``need`` (the safety layer's stop + release distance); the side
    with the smaller such turn wins; if neither side has one, the side with the longer free
    distance.  Ties go to the sign of ``prefer`` (the requested steering), then to the left.
    """
    pts = np.asarray(points)
    n = pts.shape[0]
    k = len(_SIDE_STEPS)
    dirs = np.concatenate([_SIDE_STEPS, -_SIDE_STEPS])[None, :].repeat(n, axis=0)
    s = np.minimum(points_contact(pts, dirs, radius), 10.0 * L_MAX)
    left, right = s[:, :k], s[:, k:]
    big = k + 1

    def first_free(side: FloatArray) -> NDArray[np.intp]:
        ok = side >= need
        return np.where(ok.any(axis=1), ok.argmax(axis=1), big)

    fl, fr = first_free(left), first_free(right)
    score = np.where(fl != fr, np.sign(fr - fl), np.sign(left.max(axis=1) - right.max(axis=1)))
    pref = np.zeros(n) if prefer is None else np.sign(
        np.nan_to_num(np.asarray(prefer, dtype=np.float64).reshape(-1)))
    score = np.where(score == 0, pref, score)
    return np.where(score < 0, -1, 1).astype(np.int8)


__all__ = ["DENSE_ROBOTS", "Cloud", "Contacts", "EchoMemory", "arcs", "arcs_within", "bits_of",
           "bridges_within", "free_side", "join", "pack", "sonar_mask"]
