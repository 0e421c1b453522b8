"""Per-sonar filtering over recent scans: a lower median with REP 117 handled explicitly.

A sonar ring's driver does not act on one reading: a single spurious echo (multipath,
crosstalk, a noisy reading below the minimum range) would otherwise stop or swerve the
robot.  :class:`SonarFilter` keeps the last ``window`` scans of every sonar and answers the
*lower median* of each sonar's usable readings, so an isolated wrong reading -- near or
far -- never reaches the controller.  The same filtered scan feeds the rule base, the
navigator's free-path checks and the safety layer (:mod:`fuzzy_avoid.core.safety`), so all
three see the same world.

REP 117 values, each with its own meaning in the median:

* ``+inf`` -- no echo within range: ranks above every finite reading;
* ``-inf`` -- an echo closer than the minimum range: ranks below every finite reading
  (finite readings below l_min, zero or negative, are invalid and mean the same: they are
  read as ``-inf``);
* ``NaN`` -- unusable: left out of the median; a sonar with no usable reading in the window
  answers ``NaN`` (the callers then treat it as very near / blocked).

The output is a REP 117 scan again (finite readings, ``+inf``, ``-inf``, ``NaN``), so every
consumer of raw scans takes it unchanged.  Two views of the same votes are formed:

* the *majority median* (:func:`majority_median`), whose delay on a newly appearing echo
  is stated exactly (:attr:`FilterParams.delay`) -- what the safety layer reads;
* the *near* view (:attr:`SonarFilter.near`): the nearest of the newest
  ``clear_scans`` votes -- danger needs no confirmation, only free space does.  A near echo
  shows in it from the scan it is first read in, and a sonar (a place, carried with the
  motion like every vote) that read near in any of those scans stays near until it has
  read clear ``clear_scans`` times; a reading that flaps between near and clear at least
  that often never opens it.  The safety layer limits the speed by it (it may stop the
  robot, never steer it);
* the *smoothed* view (:func:`central_mean`, :attr:`SonarFilter.smoothed`): the mean of
  the middle half of the votes where they are finite, the majority median elsewhere --
  as robust to a few wrong readings, less noisy for a real echo (a median throws away
  more of the information in the votes); what the rule base and the navigator read.

Why the *lower* median (the element at index (k - 1) // 2 of the k usable readings sorted):
with an odd k it is the median; with an even k (a window not yet full, or a NaN in it) it
takes the nearer of the two middle readings -- on the safe side.  A real obstacle appearing
(a step down in range) passes after ``(window - 1) // 2 + 1`` scans, and a reading falling
steadily (approach) lags by ``(window - 1) // 2`` scans: that delay,
:attr:`FilterParams.delay`, is what the safety layer adds to its time-to-contact rule.

Motion.  Between two scans the robot moves (eq. 19: it turns by y2, then drives v dT), so
what sonar k saw a scan ago is now seen elsewhere -- by another sonar after a turn, nearer
or farther after a move.  A per-sonar median of raw histories would lag behind every
obstacle that sweeps across the cones (a corner passing beside the robot, a wall while it
turns).  So the filter keeps each past reading as an *echo point* (the sensor position
plus the range along the sonar's axis; -inf at the sensor itself, the worst case; +inf far
out along the axis) and moves the points with the robot: given the motion since the
previous scan, every kept point is carried into the new robot frame and counted, at its
distance from that sensor, for the sonar whose 15deg sector (seen from the robot centre)
now holds it; a sector no kept point falls in has no vote from that scan.  The median
then compares readings of the same place.  Without a motion (None) the points stay put.
What the filter still lags on is what *newly* appears (out of range, from behind an
occlusion): that takes :attr:`FilterParams.delay`, counted by the safety layer.

Vectorised over N robots (arrays with a leading axis N); the avoidance node uses N = 1.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fuzzy_avoid.core.constants import L_MAX, L_MIN, ROBOT_RADIUS, SONAR_COUNT, TIME_STEP
from fuzzy_avoid.core.robots import robot_indices
from fuzzy_avoid.core.sensing import SONAR_ANGLES
from fuzzy_avoid.errors import InputError

FloatArray = NDArray[np.float64]

#: Angular spacing of the sonars (rad): sonar k's axis is at (8 - k) * spacing.
SONAR_SPACING = 2.0 * math.pi / SONAR_COUNT


@dataclass(frozen=True)
class FilterParams:
    """Parameters of :class:`SonarFilter`.

    ``window``: scans per sonar in the median (1 = no filtering; odd values give a true
    median once the window is full; the default 9 suppresses any wrong reading that shows
    in fewer than five of nine consecutive scans); ``time_step`` (s): the scan period
    dT, for :attr:`delay`; ``compensate_motion``: carry the kept echo points with the
    robot's motion between scans (module docstring); ``smooth``: also form the smoothed
    view (:func:`central_mean`) for the controller and the navigator; ``clear_scans``:
    the votes of the near view -- how many scans in a row a place must read clear before
    the near view opens it (at most ``window``: the votes kept).
    """

    window: int = 9
    time_step: float = TIME_STEP
    compensate_motion: bool = True
    smooth: bool = True
    clear_scans: int = 3

    def __post_init__(self) -> None:
        for name in ("window", "clear_scans"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise InputError(f"{name} must be an integer >= 1, got {v!r}")
        if not (math.isfinite(self.time_step) and self.time_step > 0):
            raise InputError(f"time_step must be > 0 s, got {self.time_step}")

    @property
    def delay_scans(self) -> int:
        """Scans by which a falling reading (an approaching obstacle) lags: (window-1)//2."""
        return (self.window - 1) // 2

    @property
    def delay(self) -> float:
        """That lag in seconds: how much older than the newest scan the filtered view is."""
        return self.delay_scans * self.time_step

    @property
    def near_votes(self) -> int:
        """Votes in the near view: ``clear_scans``, at most the ``window`` kept."""
        return min(self.clear_scans, self.window)


def rep117_ordered(ranges: ArrayLike) -> FloatArray:
    """Readings (..., 24) with invalid finite readings below l_min (0, negative) as -inf.

    +inf, -inf and NaN are kept; finite readings above l_max are kept as they are (the
    consumers clip them to l_max).  The result orders correctly for a median.
    """
    raw = np.asarray(ranges, dtype=np.float64)
    return np.where(raw < L_MIN, -np.inf, raw)


def _median_of_sorted(ordered: FloatArray, k: NDArray[np.intp]) -> FloatArray:
    idx = np.minimum(k // 2, ordered.shape[-1] - 1)
    med = np.take_along_axis(ordered, idx[..., None], axis=-1)[..., 0]
    return np.where(k > 0, med, np.nan)


def _central_of_sorted(ordered: FloatArray, k: NDArray[np.intp], med: FloatArray
                       ) -> FloatArray:
    # (numpy sums along a strided axis through a buffer, pairwise: ``ordered`` keeps the
    # votes vote-major in memory, so the sums are the same to the last bit as before)
    cut = k // 4
    pos = np.arange(ordered.shape[-1])
    middle = (pos >= cut[..., None]) & (pos < (k - cut)[..., None])
    mid_vals = np.where(middle, ordered, 0.0)
    finite = np.isfinite(mid_vals)
    mean = np.where(finite, mid_vals, 0.0).sum(axis=-1) / np.maximum(k - 2 * cut, 1)
    return np.where((k >= 5) & finite.all(axis=-1), mean, med)


def _sorting_network(n: int) -> tuple[tuple[int, int], ...]:
    """Batcher's odd-even merge sort for ``n`` inputs: compare-exchange pairs (i < j)."""
    size = 1
    while size < n:
        size *= 2
    pairs = []
    p = 1
    while p < size:
        k = p
        while k >= 1:
            for j in range(k % p, size - k, 2 * k):
                for i in range(min(k, size - j - k)):
                    a, b = i + j, i + j + k
                    if (a // (2 * p)) == (b // (2 * p)) and b < n:
                        pairs.append((a, b))
            k //= 2
        p *= 2
    return tuple(pairs)


_NETWORKS: dict[int, tuple[tuple[int, int], ...]] = {}
#: Votes per vote rank (robots x 24) from which the network sorts (below: numpy's sort).
_NETWORK_FROM = 2048


def _sort_votes(votes: FloatArray) -> FloatArray:
    """``votes`` (w, ...) sorted along the first axis in place, NaN read as +inf.

    The median and the central mean only read the first k (usable) of the sorted votes,
    and +inf sorts where NaN does, so they are what they are on NaN-last sorted votes;
    a sorting network of whole-array minima and maxima is several times quicker than
    sorting each sonar's few votes on its own.
    """
    np.copyto(votes, np.inf, where=np.isnan(votes))
    if votes[0].size < _NETWORK_FROM:  # a few robots: one sort call beats the network's many
        votes.sort(axis=0)
        return votes
    if len(votes) not in _NETWORKS:
        _NETWORKS[len(votes)] = _sorting_network(len(votes))
    for a, b in _NETWORKS[len(votes)]:
        lo = np.minimum(votes[a], votes[b])
        np.maximum(votes[a], votes[b], out=votes[b])
        votes[a] = lo
    return votes


def _sorted_votes(history: ArrayLike, axis: int) -> tuple[FloatArray, NDArray[np.intp]]:
    h = np.moveaxis(np.asarray(history, dtype=np.float64), axis, -1)
    return np.sort(h, axis=-1), (~np.isnan(h)).sum(axis=-1)


def majority_median(history: ArrayLike, axis: int = 0) -> FloatArray:
    """The median of the usable (non-NaN) values along ``axis``; NaN where none is.

    With k usable values the answer is the element at index k // 2 of them sorted (NaN
    sorts last): the median for odd k, the upper of the two middle values for even k --
    so a value (a spurious -inf, say) decides only when it holds a strict majority of
    the votes.  ``history`` holds REP 117 readings ordered as by :func:`rep117_ordered`.
    """
    ordered, k = _sorted_votes(history, axis)
    return _median_of_sorted(ordered, k)


def central_mean(history: ArrayLike, axis: int = 0) -> FloatArray:
    """The mean of the middle half of the usable values along ``axis`` where that middle
    half is finite and there are at least 5 usable values; :func:`majority_median`
    elsewhere.

    With k usable values sorted, the k // 4 lowest and highest are dropped and the rest
    averaged: as robust to a few wrong readings as the median (a value needs more than a
    quarter of the votes to reach the middle half) but less noisy for a real echo.  Where
    +inf or -inf reach the middle half, the majority decides, as for the median.
    """
    ordered, k = _sorted_votes(history, axis)
    return _central_of_sorted(ordered, k, _median_of_sorted(ordered, k))


def motion_from_command(speed: ArrayLike, steer: ArrayLike,
                        time_step: float = TIME_STEP) -> FloatArray:
    """The motion (N, 3) [dx, dy, dtheta] in the old robot frame of a command (eq. 19).

    The robot turns by ``steer`` first, then moves ``speed * time_step`` along its new
    heading: dx + i dy = v dT e^(i y2), dtheta = y2.
    """
    v = np.asarray(speed, dtype=np.float64).reshape(-1)
    y2 = np.asarray(steer, dtype=np.float64).reshape(-1)
    v, y2 = np.broadcast_arrays(v, y2)
    step = v * time_step
    return np.stack([step * np.cos(y2), step * np.sin(y2), y2], axis=-1)


#: Sensor positions on the rim (complex, base_link), the sonar axes, shape (24,).
_AXES = np.exp(1j * SONAR_ANGLES)
_SENSORS = ROBOT_RADIUS * _AXES
#: How far out a "no echo" (+inf) reading is kept as a point along its axis (m).
_FAR = 100.0


def echo_points(ranges: ArrayLike) -> NDArray[np.complex128]:
    """Readings (..., 24) as echo points in base_link (complex x + iy; NaN: none).

    A finite reading l at its sensor + l along the axis (clipped to l_max); -inf (and a
    finite reading below l_min) half-way between the sensor and l_min, the middle of
    where it can be (the point only decides where the reading votes after a move; a
    filtered -inf is still read at the worst case by the safety layer); +inf far out
    along the axis.
    """
    raw = rep117_ordered(ranges)
    dist = np.where(raw == -np.inf, 0.5 * L_MIN,
                    np.where(raw == np.inf, _FAR, np.minimum(raw, L_MAX)))
    pts = _SENSORS + dist * _AXES
    return np.where(np.isnan(raw), np.nan + 0j, pts)


def sector_of(points: ArrayLike) -> NDArray[np.intp]:
    """0-based sonar index whose 15deg sector (bearing seen from the centre) holds each point."""
    b = np.angle(np.asarray(points))
    return np.mod(7 - np.rint(b / SONAR_SPACING).astype(np.intp), SONAR_COUNT)


def reading_at(points: ArrayLike, sonar: ArrayLike) -> FloatArray:
    """The REP 117 reading sonar ``sonar`` (0-based) gives of an echo point.

    Its distance from that sensor; -inf when the point is within l_min of the sensor or
    inside the robot's disc; +inf beyond l_max; NaN for a NaN point.
    """
    q = np.asarray(points)
    k = np.asarray(sonar)
    # A point farther than l_max + R_v from the centre along x or y is beyond l_max from
    # every sensor: +inf without a distance (most kept points are the far ones of "no
    # echo").  NaN points fall through to the exact test.
    out = np.full(q.shape, np.inf)
    far = np.maximum(np.abs(q.real), np.abs(q.imag)) > L_MAX + ROBOT_RADIUS + 1e-9
    near = ~far
    qn = q[near]
    r = np.abs(qn - _SENSORS[k[near]])
    out[near] = np.where((np.abs(qn) <= ROBOT_RADIUS) | (r < L_MIN), -np.inf,
                         np.where(r > L_MAX, np.inf, r))
    return np.where(np.isnan(q.real), np.nan, out)


class SonarFilter:
    """Stateful lower-median filter of the last ``params.window`` scans for N robots.

    ``update(ranges, motion)`` adds one scan (N, 24) -- or (24,) for one robot -- and
    returns the filtered scan of the same shape; ``reset`` forgets the history (all robots,
    or some); ``keep`` keeps only some robots (a batch that drops finished runs).  Until a
    robot's window has filled, its median is over the scans it has.
    """

    def __init__(self, n: int = 1, params: FilterParams | None = None) -> None:
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
            raise InputError(f"n must be a positive integer, got {n!r}")
        self.params = params or FilterParams()
        self.n = int(n)
        # Echo points of the previous window - 1 scans, in the current robot frame,
        # newest first; NaN = no point.
        self._pts = np.full((self.params.window - 1, self.n, SONAR_COUNT), np.nan + 0j)
        #: The smoothed view of the last scan given to :meth:`update` (module docstring).
        self.smoothed: FloatArray = np.full((self.n, SONAR_COUNT), np.nan)
        #: The near view of the last scan: the nearest of the newest ``clear_scans`` votes.
        self.near: FloatArray = np.full((self.n, SONAR_COUNT), np.nan)
        self._slot_cache: NDArray[np.intp] | None = None

    @property
    def delay(self) -> float:
        """The filter's lag (s) on what newly appears: :attr:`FilterParams.delay`."""
        return self.params.delay

    def reset(self, robots: ArrayLike | None = None) -> None:
        """Forget the history of ``robots`` (indices or a bool mask; all when None)."""
        if robots is None:
            self._pts[:] = np.nan
            return
        self._pts[:, robot_indices(robots, self.n)] = np.nan

    def keep(self, robots: ArrayLike) -> None:
        """Keep only ``robots`` (indices or a bool mask), in that order."""
        idx = robot_indices(robots, self.n)
        if len(idx) == 0:
            raise InputError("keep: at least one robot must remain")
        self._pts = self._pts[:, idx].copy()
        self.n = len(idx)

    def update(self, ranges: ArrayLike, motion: ArrayLike | None = None) -> FloatArray:
        """Add a scan and return the filtered scan (same shape as ``ranges``): the majority
        median, whose delay :attr:`delay` states; :attr:`smoothed` and :attr:`near` then
        hold the smoothed and the near view of the same votes.

        ``motion``: how each robot moved since the previous scan, (N, 3) or (3,)
        [dx, dy, dtheta] in the previous robot frame (:func:`motion_from_command`);
        None: not at all.  Ignored with ``compensate_motion=False``.
        """
        raw = np.asarray(ranges, dtype=np.float64)
        single = raw.ndim == 1
        if raw.shape[-1:] != (SONAR_COUNT,) or raw.reshape(-1, SONAR_COUNT).shape[0] != self.n:
            raise InputError(f"expected ({self.n}, {SONAR_COUNT}) readings, got {raw.shape}")
        scan = rep117_ordered(raw.reshape(-1, SONAR_COUNT))
        w = self.params.window
        if w == 1:
            self.smoothed = self.near = scan[0] if single else scan
            return self.smoothed
        if motion is not None and self.params.compensate_motion:
            self._move(np.asarray(motion, dtype=np.float64))
        # votes[j, robot, sonar]: the reading of scan j ago (0: this one), NaN for no vote
        votes = np.full((w, self.n, SONAR_COUNT), np.nan)
        votes[0] = scan
        pts = self._pts
        ok = ~np.isnan(pts.real)
        if ok.any():
            # where each kept point votes: its scan and robot, and the sector it is in now
            if ok.all():  # the usual case: no NaN reading in the window
                q = pts.reshape(-1)
                slot = self._slots()
            else:
                j, r, _ = np.nonzero(ok)
                q = pts[ok]
                slot = ((j + 1) * self.n + r) * SONAR_COUNT
            k = sector_of(q)
            # the nearest of the points in a sector is its vote (fmin: NaN is "none yet")
            np.fmin.at(votes.reshape(-1), slot + k, reading_at(q, k))
        # (fmin: a missing vote is no vote; NaN only where all of them are missing)
        near = np.fmin.reduce(votes[:self.params.near_votes], axis=0)
        count = (~np.isnan(votes)).sum(axis=0)
        ordered = np.moveaxis(_sort_votes(votes), 0, -1)
        out = _median_of_sorted(ordered, count)
        smooth = _central_of_sorted(ordered, count, out) if self.params.smooth else out
        self.smoothed = smooth[0] if single else smooth
        self.near = near[0] if single else near
        # Age the kept points by one scan; the new scan's points go in front.
        self._pts = np.concatenate([echo_points(scan)[None], pts[:-1]], axis=0)
        return out[0] if single else out

    def _slots(self) -> NDArray[np.intp]:
        """The vote index (flat, in (window, N, 24), sector 0) of every kept point's scan
        and robot, in the order of the kept points (window - 1, N, 24)."""
        w = self.params.window
        shape = (w - 1, self.n, SONAR_COUNT)
        if self._slot_cache is None or self._slot_cache.size != np.prod(shape):
            j, r, _ = np.indices(shape)
            self._slot_cache = (((j + 1) * self.n + r) * SONAR_COUNT).reshape(-1)
        return self._slot_cache

    def _move(self, motion: FloatArray) -> None:
        m = np.broadcast_to(motion.reshape(-1, 3), (self.n, 3))
        m = np.nan_to_num(m)
        shift = m[:, 0] + 1j * m[:, 1]
        turn = np.exp(-1j * m[:, 2])
        self._pts = (self._pts - shift[None, :, None]) * turn[None, :, None]


class PersistentBlocks:
    """Rule 5's raw history for N robots: which sonars read blocked (-inf, finite below
    l_min) or unusable (NaN) in at least ``scans`` of the last ``window`` raw scans
    (``window`` at least ``scans``; ``scans`` 0: the rule is off), and how many scans each
    robot has been given since its last reset (:attr:`seen`)."""

    def __init__(self, n: int, scans: int, window: int | None = None) -> None:
        self.n = int(n)
        self.scans = int(scans)
        self.window = max(self.scans, int(window if window is not None else self.scans))
        self._bad = np.zeros((self.window, self.n, SONAR_COUNT), dtype=bool)  # a ring
        self._next = 0
        #: Scans given to :meth:`update` since each robot's last reset (N,).
        self.seen = np.zeros(self.n, dtype=np.int64)

    def update(self, ranges: ArrayLike) -> None:
        """Count one raw scan (N, 24)."""
        self.seen += 1
        if self.scans:
            raw = np.asarray(ranges, dtype=np.float64).reshape(-1, SONAR_COUNT)
            self._bad[self._next] = ~(raw >= L_MIN)  # -inf, below l_min, NaN
            self._next = (self._next + 1) % self.window

    def marked(self) -> NDArray[np.bool_] | None:
        """The sonars (N, 24) rule 5 reads as blocked; None when the rule is off."""
        if not self.scans:
            return None
        if self.window == self.scans:
            return self._bad.all(axis=0) & (self.seen >= self.scans)[:, None]
        return self._bad.sum(axis=0, dtype=np.int16) >= self.scans

    def reset(self, robots: ArrayLike | None = None) -> None:
        """Forget the history of ``robots`` (indices or a bool mask; all when None)."""
        idx = slice(None) if robots is None else robot_indices(robots, self.n)
        self._bad[:, idx] = False
        self.seen[idx] = 0

    def keep(self, robots: NDArray[np.intp]) -> None:
        """Keep only ``robots`` (indices), in that order."""
        self._bad = self._bad[:, robots].copy()
        self.seen = self.seen[robots].copy()
        self.n = len(robots)

__all__ = [
    "SONAR_SPACING",
    "FilterParams",
    "PersistentBlocks",
    "SonarFilter",
    "central_mean",
    "echo_points",
    "majority_median",
    "motion_from_command",
    "reading_at",
    "rep117_ordered",
    "sector_of",
]
