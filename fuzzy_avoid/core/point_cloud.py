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

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fuzzy_avoid.core.constants import SONAR_COUNT
from fuzzy_avoid.core.free_path import (
    ARC_SAMPLES,
    BRIDGE_SAMPLES,
    arc_distances,
    arc_samples,
    bridge_ends,
    bridge_points,
    bridge_samples,
    echo_points,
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


__all__ = ["DENSE_ROBOTS", "Cloud", "EchoMemory", "arcs", "arcs_within", "bridges_within", "join",
           "pack", "sonar_mask"]
