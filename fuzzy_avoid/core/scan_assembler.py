"""Collect 24 individual sonar readings into complete scans (ROS-free).

Every consumer of the sonar ring over ROS (the ``avoidance`` node, the ``trainer`` node)
receives 24 separate ``sensor_msgs/msg/Range`` messages per decision step and must decide
when it has "a scan".  The rule (docs/design.md): **a scan is complete when every sonar has a
reading newer than the previous decision.**

What "newer" means here, so that both the simulator and real drivers work:

* a reading counts for the next decision only if it arrived after the previous decision was
  taken (:meth:`ScanAssembler.take`), and
* it is not a *repeat*: a reading whose stamp is non-zero and equal to the stamp of the
  reading of the same sonar that the previous decision used.  The simulator in lockstep
  re-publishes the current scan with the same stamp while it waits for a command; those
  repeats must not trigger a second decision for the same stamp.  Stamps are compared for
  equality, not order, so a simulator reset that restarts its clock does not freeze us;
  a zero stamp (a driver that does not stamp) falls back to arrival order.

**Liveness** (what the watchdog checks) is when a sonar's stamp last *advanced*: a reading
whose non-zero stamp is not later than that sonar's previous one (a repeat, or a step
back) keeps nothing alive, so a driver that freezes its stamps (or one frozen sonar) goes
stale like a silent one; one flipping between two stamps steps back every other reading
and is contested (below).  A lockstep simulator
waiting for a command that was lost re-publishes the same stamp; it goes stale too, the
watchdog's zero command steps it, and the scans flow again.  A step back still counts as
a new reading for the scan, so a simulator that restarts its clock is followed.

**Two sources on one topic.**  A reading whose stamp steps back, whose stamp repeats with
another value, or whose publication sequence number (when the caller has it: the
middleware's per-publisher count) does not rise is a *conflict*: two publishers on one
sonar topic (a second driver, a replayed bag, a test tool), or a driver gone wrong.  One
conflict is a restart; a sonar with two within a time window is :meth:`ScanAssembler.contested`
-- its readings cannot be told apart, and the caller treats it as unusable.

**Stamp ages.**  :func:`stamp_faults` says which sonars of a scan are older than a timeout
or stamped ahead of the caller's clock by more than a tolerance, when the stamps are on
that clock's time base.

Readings are stored raw (REP 117 values, NaN, anything a driver sends); turning them into
distances is :mod:`fuzzy_avoid.core.sensing`'s job.  Times are whatever clock the caller uses
(the nodes use ``time.monotonic()`` for arrival and the header stamp in seconds).

Hot path: :meth:`add` does a few list operations and no numpy, since it runs 24 times per
step inside an rclpy callback.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from fuzzy_avoid.core.constants import SONAR_COUNT
from fuzzy_avoid.errors import InputError


@dataclass(frozen=True)
class Scan:
    """One complete scan as taken for a decision.

    ``ranges``: the 24 raw readings (index 0 = sonar 1); ``stamp``: the newest header stamp
    among them (seconds); ``first_arrival`` / ``last_arrival``: arrival times of the oldest
    and newest reading used, in the caller's clock; ``stamps``: each reading's own stamp.
    """

    ranges: tuple[float, ...]
    stamp: float
    first_arrival: float
    last_arrival: float
    stamps: tuple[float, ...] = ()


class ScanAssembler:
    """Per-sonar latest reading + freshness bookkeeping; see the module docstring.

    Usage: ``if asm.add(k, value, stamp, now): scan = asm.take()`` -- :meth:`add` returns
    True exactly when the reading just added completes a scan.
    """

    __slots__ = ("_advanced", "_arrival", "_conflicts", "_count", "_fresh", "_n_fresh",
                 "_sequence", "_stamp", "_used_stamp", "_value", "heard")

    def __init__(self, count: int = SONAR_COUNT) -> None:
        if count < 1:
            raise InputError(f"a scan needs at least one sonar, got {count}")
        self._count = count
        self._value: list[float] = [math.nan] * count
        self._stamp: list[float] = [0.0] * count
        self._used_stamp: list[float | None] = [None] * count
        self._arrival: list[float] = [-math.inf] * count
        self._advanced: list[float] = [-math.inf] * count
        self._fresh: list[bool] = [False] * count
        self._sequence: list[int | None] = [None] * count
        # when each sonar's last two conflicts came (the older first)
        self._conflicts: list[tuple[float, float]] = [(-math.inf, -math.inf)] * count
        self._n_fresh = 0
        #: True once any reading has arrived (the watchdog is armed from then on).
        self.heard = False

    @property
    def count(self) -> int:
        """Number of sonars in a scan."""
        return self._count

    def add(self, index: int, value: float, stamp: float, now: float,
            sequence: int | None = None) -> bool:
        """Store sonar ``index``'s (0-based) reading; True if the scan is now complete.

        A reading whose stamp did not advance (see module docstring) refreshes neither the
        scan nor the sonar's liveness; ``sequence``: the reading's publication sequence
        number, if the caller has it (two publishers show as a count that does not rise).
        """
        if not 0 <= index < self._count:
            raise IndexError(f"sonar index {index} outside 0..{self._count - 1}")
        if not self.heard:  # armed: a sonar never heard goes stale a timeout from now
            self.heard = True
            self._advanced = [now] * self._count
        self._arrival[index] = now
        last = self._stamp[index]
        conflict = False
        if sequence is not None:
            seen = self._sequence[index]
            conflict = seen is not None and sequence <= seen
            self._sequence[index] = sequence
        if stamp == 0.0 or stamp > last:
            self._advanced[index] = now
        elif stamp < last or not _same(value, self._value[index]):
            conflict = True  # a step back, or the same stamp with another value
        if conflict:
            self._conflicts[index] = (self._conflicts[index][1], now)
        if stamp != 0.0 and stamp == self._used_stamp[index]:
            return False
        self._value[index] = value
        self._stamp[index] = stamp
        if not self._fresh[index]:
            self._fresh[index] = True
            self._n_fresh += 1
        return self._n_fresh == self._count

    def complete(self) -> bool:
        """True when every sonar has a fresh reading."""
        return self._n_fresh == self._count

    def take(self) -> Scan:
        """The current readings as a :class:`Scan`; starts collecting the next one."""
        arrivals = self._arrival
        scan = Scan(
            ranges=tuple(self._value),
            stamp=max(self._stamp),
            first_arrival=min(arrivals),
            last_arrival=max(arrivals),
            stamps=tuple(self._stamp),
        )
        self._used_stamp = list(self._stamp)
        self._fresh = [False] * self._count
        self._n_fresh = 0
        return scan

    def missing(self) -> list[int]:
        """1-based numbers of the sonars without a fresh reading for the next scan."""
        return [i + 1 for i, fresh in enumerate(self._fresh) if not fresh]

    def stale(self, now: float, timeout: float) -> list[int]:
        """1-based numbers of the sonars whose stamp has not advanced for over ``timeout``."""
        limit = now - timeout
        return [i + 1 for i, t in enumerate(self._advanced) if t < limit]

    def contested(self, now: float, window: float) -> list[int]:
        """1-based numbers of the sonars with two conflicts (module docstring) within the
        last ``window`` seconds."""
        limit = now - window
        return [i + 1 for i, (older, _) in enumerate(self._conflicts) if older >= limit]

    def rebase(self, now: float) -> None:
        """The caller's clock changed (e.g. sim time started): every sonar's arrival and
        liveness times become ``now``, so no time of the old clock is compared with the new."""
        self._arrival = [now if t > -math.inf else t for t in self._arrival]
        self._advanced = [now if t > -math.inf else t for t in self._advanced]
        self._conflicts = [(-math.inf, -math.inf)] * self._count

    def restart(self, now: float) -> None:
        """The caller's clock jumped (back): forget every stamp, sequence number, conflict
        and the scan being collected; liveness counts from ``now`` (a sonar that stays
        silent goes stale a timeout from now)."""
        self.rebase(now)
        self._stamp = [0.0] * self._count
        self._used_stamp = [None] * self._count
        self._sequence = [None] * self._count
        self._fresh = [False] * self._count
        self._n_fresh = 0

    def oldest_advance(self) -> float:
        """When the sonar whose stamp advanced longest ago did so (-inf if one never did)."""
        return min(self._advanced)


def _same(a: float, b: float) -> bool:
    return a == b or (math.isnan(a) and math.isnan(b))


def stamp_faults(stamps: tuple[float, ...], now: float, timeout: float, tolerance: float,
                 skew: float) -> tuple[list[int], list[int]] | None:
    """Which sonars (1-based) of a scan have stamps older than ``timeout`` and which are
    stamped more than ``tolerance`` ahead of ``now`` (seconds, the caller's clock).

    Zero stamps (an unstamped driver) are not judged.  The stamps are judged only when
    they are on the clock's time base -- at least one within ``skew`` of ``now`` -- and
    then every one is; None when none is (another clock: only arrival can tell).
    """
    ages = [now - t if t != 0.0 else None for t in stamps]
    if not any(a is not None and abs(a) <= skew for a in ages):
        return None
    old = [i + 1 for i, a in enumerate(ages) if a is not None and a > timeout]
    ahead = [i + 1 for i, a in enumerate(ages) if a is not None and a < -tolerance]
    return old, ahead
