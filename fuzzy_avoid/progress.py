"""A small progress line for long commands (training, experiments, the demo).

On a terminal it redraws one line in place; otherwise (CI logs, pipes) it prints a line at
most every ``interval`` seconds, so logs stay short but show that work goes on.
Always writes to stderr, leaving stdout for results (``--json``).

The ETA is the work left at the rate of the recent past: the units done in a trailing
window (:data:`WINDOW` seconds, or a quarter of the time so far when that is longer) over
the window's length.  A rate taken over the whole run kept the start's speed (warm-up, a
costly first phase) long after the work had changed pace, and counted work done before a
resume (``start``), which made a resumed run say "eta 0s".  Until some work is done there is
no rate, and the line says ``eta ?`` rather than guess.
"""

from __future__ import annotations

import sys
import time
from collections import deque
from collections.abc import Callable
from typing import TextIO

#: Seconds of recent history the ETA's rate is taken over (at least).
WINDOW = 30.0
#: The window is at least this share of the time since the start.
WINDOW_SHARE = 0.25
#: Seconds between two rate samples.
SAMPLE_EVERY = 0.5


def format_duration(seconds: float) -> str:
    """``45s``, ``12m05s``, ``3h07m``: short, and exact to the unit shown."""
    s = max(0, round(seconds))
    if s < 60:
        return f"{s}s"
    if s < 3600:
        return f"{s // 60}m{s % 60:02d}s"
    return f"{s // 3600}h{(s % 3600) // 60:02d}m"


class Progress:
    """``Progress(total, "label")``; ``update(done, ESE=..., ...)``; ``close()``.

    ``start``: units already done before this run (a resumed training), counted in ``done``
    but not in the rate.  ``clock``: seconds, monotonic (a test's fake clock).
    """

    def __init__(self, total: int | None, label: str, *, stream: TextIO | None = None,
                 interval: float = 2.0, enabled: bool = True, start: int = 0,
                 clock: Callable[[], float] = time.monotonic) -> None:
        self.total = total
        self.label = label
        self.stream = stream if stream is not None else sys.stderr
        self.interval = interval
        self.enabled = enabled
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.clock = clock
        self.start = clock()
        self.start_done = start
        self._samples: deque[tuple[float, float]] = deque([(self.start, float(start))])
        self._last = 0.0
        self._line = ""

    def update(self, done: int, force: bool = False, **fields: object) -> None:
        """Report ``done`` units of work and any named figures (formatted compactly)."""
        if not self.enabled:
            return
        now = self.clock()
        self._sample(now, done)
        if not force and now - self._last < (0.1 if self.tty else self.interval):
            return
        self._last = now
        self._line = self._format(done, now, fields)
        if self.tty:
            self.stream.write("\r" + self._line[:200] + "\x1b[K")
        else:
            self.stream.write(self._line + "\n")
        self.stream.flush()

    def _sample(self, now: float, done: int) -> None:
        if now - self._samples[-1][0] >= SAMPLE_EVERY:
            self._samples.append((now, float(done)))
        else:  # keep the newest count at the newest time
            self._samples[-1] = (self._samples[-1][0], float(done))
        window = max(WINDOW, WINDOW_SHARE * (now - self.start))
        while len(self._samples) > 2 and self._samples[1][0] <= now - window:
            self._samples.popleft()

    def eta(self, done: int, now: float | None = None) -> float | None:
        """Seconds left at the recent rate; None without a total or before any work."""
        if not self.total:
            return None
        now = self.clock() if now is None else now
        if done >= self.total:
            return 0.0
        t0, d0 = self._samples[0]
        if done <= d0 or now <= t0:
            # nothing done in the window: the overall rate of this run, if any
            t0, d0 = self.start, float(self.start_done)
            if done <= d0 or now <= t0:
                return None
        rate = (done - d0) / (now - t0)
        return (self.total - done) / rate

    def _format(self, done: int, now: float, fields: dict[str, object]) -> str:
        elapsed = now - self.start
        if self.total:
            frac = min(1.0, max(0.0, done / self.total))
            bar = "#" * int(20 * frac) + "-" * (20 - int(20 * frac))
            head = f"{self.label} [{bar}] {done}/{self.total}"
            if frac < 1:
                left = self.eta(done, now)
                head += f" eta {format_duration(left) if left is not None else '?'}"
        else:
            head = f"{self.label} {done}"
        parts = [head, format_duration(elapsed)]
        for key, value in fields.items():
            parts.append(f"{key} {value:.4g}" if isinstance(value, float) else f"{key} {value}")
        return "  ".join(parts)

    def close(self, done: int | None = None, **fields: object) -> None:
        """Final line (always printed when enabled)."""
        if not self.enabled:
            return
        if done is not None or fields:
            self.update(done if done is not None else 0, force=True, **fields)
        if self.tty:
            self.stream.write("\n")
            self.stream.flush()
