"""Deadlines that scale with the machine (no test functions here).

A test that waits on DDS or on a process states the seconds its condition needs on an idle
machine; :func:`scaled` stretches them by :func:`slowdown`, how many times slower this
machine runs right now.  The harness's waits (``RosHarness.spin_until``, ``Proc.wait``)
apply it, so a suite run beside heavy work keeps its meaning instead of failing at a fixed
wall-clock deadline.

The slowdown is measured, not guessed: a fixed single-threaded reference operation is timed
in wall-clock and in this thread's CPU time.  On an idle machine the two agree; when other
work holds the cores, the wall time grows by the share the thread spent waiting for one.  It
is taken at session start and again whenever the last measure is older than
:data:`REMEASURE_AFTER` seconds (the load of a shared machine changes during a run), never
below 1 and never above :data:`MAX_SLOWDOWN`.  ``FUZZY_AVOID_TEST_SLOWDOWN`` fixes it
(e.g. for a machine that is slow for reasons the measure cannot see).
"""

from __future__ import annotations

import os
import statistics
import time

#: Seconds after which the slowdown is measured again.
REMEASURE_AFTER = 20.0
#: The largest factor a deadline is stretched by.
MAX_SLOWDOWN = 8.0
#: Thread CPU seconds one sample of the reference operation takes.
SAMPLE_CPU = 0.02
#: Environment variable that fixes the slowdown.
OVERRIDE = "FUZZY_AVOID_TEST_SLOWDOWN"

_measured: tuple[float, float] | None = None  # (monotonic time of the measure, factor)


def _sample() -> float:
    """Wall seconds per CPU second of this thread over a short CPU-bound loop."""
    wall0, cpu0 = time.perf_counter(), time.thread_time()
    total = 0
    while time.thread_time() - cpu0 < SAMPLE_CPU:
        total += sum(i * i for i in range(2000))
    wall, cpu = time.perf_counter() - wall0, time.thread_time() - cpu0
    return wall / cpu if cpu > 0 and total else 1.0


def measure() -> float:
    """The slowdown now: the median of a few samples, clipped to [1, MAX_SLOWDOWN]."""
    factor = statistics.median(_sample() for _ in range(5))
    return min(MAX_SLOWDOWN, max(1.0, factor))


def slowdown() -> float:
    """How many times slower than an idle machine this one runs (see the module docstring)."""
    global _measured
    fixed = os.environ.get(OVERRIDE)
    if fixed:
        try:
            return max(1.0, float(fixed))
        except ValueError:
            raise ValueError(f"{OVERRIDE} must be a number, got {fixed!r}") from None
    now = time.monotonic()
    if _measured is None or now - _measured[0] > REMEASURE_AFTER:
        _measured = (now, measure())
    return _measured[1]


def scaled(seconds: float) -> float:
    """``seconds`` (what a wait needs on an idle machine) stretched by the slowdown."""
    return seconds * slowdown()


__all__ = ["measure", "scaled", "slowdown"]
