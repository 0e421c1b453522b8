"""The time a node judges sensor freshness by: sim time while a clock runs, steady time else.

Under ``use_sim_time`` the node's clock follows ``/clock``.  Where no clock runs (no sim
time, or sim time before the first ``/clock`` message) freshness is measured on the
monotonic clock, which no NTP step can move.  Header stamps are compared with the node's
clock when they are on its time base (:data:`PLAUSIBLE_SKEW`); a driver stamping with
another clock cannot be judged by its stamps, only by when its readings arrive.

Time that jumps.  Once sim time has run, three things mean the node's clock can no longer
be trusted, and :meth:`NodeTime.problem` says which: the clock jumped back (rclpy's jump
callbacks; also a switch between system and sim time), ``/clock`` went to 0, or
``/clock`` stopped -- it has not advanced for longer than the caller's timeout on the
steady clock (sim time that stands still stops every staleness check that runs on it, so
only the wall can tell).  A lockstep simulator advances ``/clock`` with every step it
takes, and it steps on every command, so a clock that stands for a timeout means the
simulator (or its clock bridge) is gone or hung -- or waits for a command that was lost,
which the stop then gives it.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable

from rclpy.clock import ClockChange, ClockType, JumpThreshold, TimeJump
from rclpy.duration import Duration
from rclpy.node import Node

#: Stamps further than this from the node's clock (s) are taken as another time base.
PLAUSIBLE_SKEW = 60.0


class NodeTime:
    """Seconds for freshness checks (see the module docstring).

    ``on_jump(why)`` (optional) is called (from the thread that moved the clock) when the
    node's clock jumps back or changes its kind.
    """

    def __init__(self, node: Node, on_jump: Callable[[str], None] | None = None) -> None:
        self._clock = node.get_clock()
        #: "sim" or "steady": the time base of the last :meth:`now`.
        self.base = ""
        self._on_jump = on_jump
        self._lock = threading.Lock()
        self._ran = False  # sim time has been above 0
        self._last_sim = -math.inf  # the last sim time seen, and on the steady clock when
        self._last_advance = time.monotonic()  # it last advanced
        self._jump: str | None = None
        self._handle = None
        if self._clock.clock_type == ClockType.ROS_TIME:
            self._handle = self._clock.create_jump_callback(
                JumpThreshold(min_forward=None, min_backward=Duration(nanoseconds=-1),
                              on_clock_change=True),
                post_callback=self._jumped)

    def _jumped(self, jump: TimeJump) -> None:
        if jump.clock_change in (ClockChange.ROS_TIME_ACTIVATED,
                                 ClockChange.ROS_TIME_DEACTIVATED):
            why = ("the node's clock switched to sim time" if jump.clock_change
                   == ClockChange.ROS_TIME_ACTIVATED else "the node's clock left sim time")
        else:
            why = f"the node's clock jumped back {-jump.delta.nanoseconds * 1e-9:.3f} s"
        with self._lock:
            self._jump = why
            self._last_advance = time.monotonic()
        if self._on_jump is not None:
            self._on_jump(why)

    def _sim_seconds(self) -> float | None:
        clock = self._clock
        if clock.clock_type != ClockType.ROS_TIME or not getattr(clock, "ros_time_is_active",
                                                                 False):
            return None
        ns = clock.now().nanoseconds
        return ns * 1e-9 if ns > 0 else None

    def sim_active(self) -> bool:
        """Whether the node's clock is on sim time (``use_sim_time``)."""
        return bool(self._clock.clock_type == ClockType.ROS_TIME
                    and getattr(self._clock, "ros_time_is_active", False))

    def now(self) -> tuple[float, bool]:
        """(seconds, whether the time base changed since the previous call)."""
        sim = self._sim_seconds()
        wall = time.monotonic()
        with self._lock:
            if sim is not None:
                self._ran = True
                if sim > self._last_sim:
                    self._last_advance = wall
                self._last_sim = sim
        base, t = ("sim", sim) if sim is not None else ("steady", wall)
        changed = bool(self.base) and base != self.base
        self.base = base
        return t, changed

    def ros_seconds(self) -> float:
        """The node's clock (sim time or system time) in seconds: what header stamps are
        compared with."""
        return float(self._clock.now().nanoseconds * 1e-9)

    def problem(self, timeout: float) -> str | None:
        """Why the node's clock cannot be trusted now, or None (module docstring): a jump
        not yet taken up by :meth:`clear_jump`, ``/clock`` at 0 after it ran, or a
        ``/clock`` that has not advanced for ``timeout`` s of steady time."""
        with self._lock:
            if self._jump is not None:
                return self._jump
            if not self._ran or not self.sim_active():
                return None
            if self._clock.now().nanoseconds <= 0:
                return "/clock went to 0"
            stood = time.monotonic() - self._last_advance
            if stood > timeout:
                return f"/clock has not advanced for {stood:.2f} s"
        return None

    def clear_jump(self) -> None:
        """The caller has stopped the robot and reset what the jump made old."""
        with self._lock:
            self._jump = None
            self._last_advance = time.monotonic()

    def stamp_age(self, stamp: float) -> float | None:
        """How old a header stamp is on the node's clock (s); None for a zero stamp or one on
        another time base."""
        if stamp == 0.0:
            return None
        age = self.ros_seconds() - stamp
        return age if abs(age) <= PLAUSIBLE_SKEW else None


__all__ = ["PLAUSIBLE_SKEW", "NodeTime"]
