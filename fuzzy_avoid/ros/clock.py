"""The time a node judges sensor freshness by: sim time while a clock runs, steady time else.

Under ``use_sim_time`` the node's clock follows ``/clock``: a lockstep simulator that waits
for a command stops it, and nothing goes stale meanwhile.  Where no clock runs (no sim
time, or sim time before the first ``/clock`` message) freshness is measured on the
monotonic clock, which no NTP step can move.  Header stamps are compared with the node's
clock only when they are on its time base (within :data:`PLAUSIBLE_SKEW` of it): a driver
stamping with another clock cannot be judged by its stamps, only by when its readings
arrive.
"""

from __future__ import annotations

import time

from rclpy.clock import ClockType
from rclpy.node import Node

#: Stamps further than this from the node's clock (s) are taken as another time base.
PLAUSIBLE_SKEW = 60.0


class NodeTime:
    """Seconds for freshness checks (see the module docstring)."""

    def __init__(self, node: Node) -> None:
        self._clock = node.get_clock()
        #: "sim" or "steady": the time base of the last :meth:`now`.
        self.base = ""

    def _sim_seconds(self) -> float | None:
        clock = self._clock
        if clock.clock_type != ClockType.ROS_TIME or not getattr(clock, "ros_time_is_active",
                                                                 False):
            return None
        ns = clock.now().nanoseconds
        return ns * 1e-9 if ns > 0 else None

    def now(self) -> tuple[float, bool]:
        """(seconds, whether the time base changed since the previous call)."""
        sim = self._sim_seconds()
        base, t = ("sim", sim) if sim is not None else ("steady", time.monotonic())
        changed = bool(self.base) and base != self.base
        self.base = base
        return t, changed

    def stamp_age(self, stamp: float) -> float | None:
        """How old a header stamp is on the node's clock (s); None for a zero stamp or one on
        another time base."""
        if stamp == 0.0:
            return None
        age = self._clock.now().nanoseconds * 1e-9 - stamp
        return age if abs(age) <= PLAUSIBLE_SKEW else None


__all__ = ["PLAUSIBLE_SKEW", "NodeTime"]
