"""The rate of an event (the avoidance node's decisions) as ``/diagnostics`` reports it.

Counting the events between two 1-Hz diagnostics ticks quantises the rate to whole numbers
per tick: a node deciding every 0.3 s reported 3.0 and 4.0 per second in turn, never its
3.3.  :class:`EventRate` keeps the times of the recent events instead and reports events per
second between the first and the last of them in a sliding window, which is exact for a
steady rate and follows a change within the window.
"""

from __future__ import annotations

from collections import deque

#: Seconds of history the rate is taken over.
WINDOW = 10.0


class EventRate:
    """``tick(t)`` at each event (monotonic seconds); ``per_second(now)`` the recent rate."""

    def __init__(self, window: float = WINDOW) -> None:
        self.window = window
        self._times: deque[float] = deque()

    def tick(self, t: float) -> None:
        self._times.append(t)
        self._forget(t)

    def _forget(self, now: float) -> None:
        while self._times and self._times[0] < now - self.window:
            self._times.popleft()

    def per_second(self, now: float) -> float:
        """Events per second over the window; 0 when fewer than two events are in it (a
        node that stopped deciding reports 0 once its last decisions leave the window)."""
        self._forget(now)
        if len(self._times) < 2:
            return 0.0
        span = self._times[-1] - self._times[0]
        # the time since the last event counts once it exceeds the usual interval: a rate
        # that fell shows at once, not only when the old events have left the window
        interval = span / (len(self._times) - 1)
        span = max(span, now - self._times[0] - interval) if interval > 0 else span
        return (len(self._times) - 1) / span if span > 0 else 0.0
