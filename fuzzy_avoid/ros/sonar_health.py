"""Which sonars of a scan the avoidance node must not use, and why (issue 20).

Every sonar is judged on its own, against the node's clock
(:class:`fuzzy_avoid.ros.clock.NodeTime`): one stamped older than ``sensor_timeout``,
stamped further ahead of the clock than the tolerance, or fed by two publishers (the
assembler sees their conflicting stamps, values or sequence numbers:
:meth:`fuzzy_avoid.core.scan_assembler.ScanAssembler.contested`) is unusable -- the
decision step reads it as blocked, and with none usable the node stops the robot.  Stamps
on another time base (a simulator's sim time without ``use_sim_time``) cannot be judged by
age; the node then judges freshness by arrival alone and says so once.  Once a scan's
stamps were on the node's clock they are always judged by it, so a clock that jumps far
back cannot turn them into "another time base" (:meth:`SonarHealth.restart` forgets that
after a jump).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from fuzzy_avoid.core.scan_assembler import Scan, ScanAssembler, stamp_faults
from fuzzy_avoid.ros.clock import PLAUSIBLE_SKEW, NodeTime
from fuzzy_avoid.ros.node_support import WARN_PERIOD


class SonarHealth:
    """The avoidance node's judge of each scan's sonars (module docstring); ``log`` is the
    node's logger, ``topics`` the reading topics (what the log names)."""

    def __init__(self, assembler: ScanAssembler, clock: NodeTime, log: Any,
                 topics: Sequence[str], *, timeout: float, tolerance: float) -> None:
        self.assembler = assembler
        self.clock = clock
        self.log = log
        self.topics = tuple(topics)
        self.timeout = timeout
        self.tolerance = tolerance
        self._foreign_stamps = False
        self._stamps_on_clock = False
        self._said_contested: set[int] = set()

    def restart(self) -> None:
        """The node's clock jumped: the stamps seen are of an old time line."""
        self._stamps_on_clock = False

    def judge(self, scan: Scan, now: float) -> dict[int, str]:
        """The sonars (1-based) of ``scan`` that must not be used, and why; ``now`` is the
        assembler's time (the node's freshness clock)."""
        bad: dict[int, str] = {}
        clock = self.clock.ros_seconds()
        faults = stamp_faults(scan.stamps, clock, self.timeout, self.tolerance,
                              math.inf if self._stamps_on_clock else PLAUSIBLE_SKEW)
        if faults is None:
            if scan.stamp != 0.0 and not self._foreign_stamps:
                self._foreign_stamps = True
                self.log.info("sonar stamps are not on this node's clock (a simulator's sim "
                              "time without use_sim_time?): freshness is judged by arrival")
        else:
            self._stamps_on_clock = True
            old, ahead = faults
            for k in old:
                bad[k] = f"stamp {clock - scan.stamps[k - 1]:.2f} s old"
            for k in ahead:
                bad[k] = f"stamped {scan.stamps[k - 1] - clock:.2f} s ahead of the clock"
        contested = self.assembler.contested(now, self.timeout)
        for k in contested:
            bad[k] = "two publishers (stamps, values or sequence numbers conflict)"
            if k not in self._said_contested:
                self._said_contested.add(k)
                self.log.warning(f"{self._topic(k)}: readings from two publishers (their "
                                 "stamps, values or sequence numbers conflict): the sonar "
                                 "is unusable while it lasts")
        for k in sorted(self._said_contested - set(contested)):
            self._said_contested.discard(k)
            self.log.info(f"{self._topic(k)}: one publisher again")
        if bad and len(bad) < self.assembler.count:
            self.log.warning(f"sonars unusable, read as blocked: {reasons(bad)}",
                             throttle_duration_sec=WARN_PERIOD)
        return bad

    def _topic(self, sonar: int) -> str:
        return self.topics[min(sonar - 1, len(self.topics) - 1)]


def reasons(bad: dict[int, str]) -> str:
    """The unusable sonars grouped by kind of reason, each group with its first sonar's
    reason: 's05 s06 (stamp 4.01 s old); s07 (stamped 30.00 s ahead of the clock)'."""
    groups: dict[str, list[int]] = {}
    for k in sorted(bad):
        groups.setdefault(bad[k].split(" ")[0], []).append(k)
    return "; ".join(" ".join(f"s{k:02d}" for k in ks) + f" ({bad[ks[0]]})"
                     for ks in groups.values())


__all__ = ["SonarHealth", "reasons"]
