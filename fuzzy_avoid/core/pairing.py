"""The paper's training pairs (d, y2d) from a recorded drive (§IV), without any file format.

§IV: "the five sensor reading and the steering angle of the robot at each sampling step are
composed into a data pair (d, y2d)".  Our reading of "at each sampling step", for recordings
in which every sonar and every command is a separate timestamped message:

* a pair is made at every command (``cmd_vel``), in time order;
* its d is eq. (1) on the latest reading of each sonar taken at most
  :data:`MAX_AGE_STEPS` · ΔT before the command (REP 117 applied by
  :func:`fuzzy_avoid.core.sensing.group_distances` with ``unusable="nan"``: a group whose
  three sonars all read NaN has no distance);
* its y2d = angular.z · ΔT, clipped to [y2_min, y2_max];
* a command gives no pair, counted under a reason of :data:`SKIP_REASONS`, when a group
  sonar has no reading that recent (``stale_sonar``), when that latest reading could not
  be decoded (``undecodable_sonar``), when a group has no usable reading
  (``no_usable_reading``), when angular.z is not finite (``invalid_command``), or when the
  command is a zero Twist (``stopped``: a robot standing still shows no steering decision,
  and a keyboard recording's idle time would otherwise teach "straight ahead").

Decoding messages and choosing topics is :mod:`fuzzy_avoid.bag.pairs`' job; this module
takes plain arrays, so the rule can be tested on its own.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from fuzzy_avoid.core.constants import GROUP_COUNT, SONAR_COUNT, Y2_MAX, Y2_MIN
from fuzzy_avoid.core.sensing import group_distances

FloatArray = NDArray[np.float64]

#: A sonar reading may be at most this many time steps older than the command it pairs with.
MAX_AGE_STEPS = 1.5
#: Sonars that feed the five groups of eq. (1): s01 .. s15.
FRONT_SONARS = tuple(range(1, 3 * GROUP_COUNT + 1))

#: Why a command gave no training pair.
SKIP_REASONS: dict[str, str] = {
    "stale_sonar": "a group sonar (s01..s15) had no reading within 1.5·ΔT before the command",
    "undecodable_sonar": "the latest reading of a group sonar could not be deserialised",
    "no_usable_reading": "all three sonars of a group read NaN (REP 117: invalid)",
    "invalid_command": "angular.z of the command is NaN or infinite",
    "stopped": "the command was a zero Twist (the operator stopped the robot: key released, "
    "stop key, Ctrl-C): no steering decision to learn from",
    "undecodable": "the cmd_vel message could not be deserialised",
}


@dataclass(frozen=True)
class SonarReadings:
    """One sonar's readings: times (ns), values (m, REP 117), whether each was decodable."""

    times: NDArray[np.int64]
    values: FloatArray
    decoded: NDArray[np.bool_]


@dataclass(frozen=True)
class Commands:
    """The commands of a drive: times (ns), angular.z (rad/s), and which were zero Twists."""

    times: NDArray[np.int64]
    angular_z: FloatArray
    stopped: NDArray[np.bool_]


@dataclass(frozen=True)
class Pairs:
    """The pairs of one drive: d (N, 5) m, y2d (N,) rad per step, times (N,) ns of their
    commands, the skip counts by reason (every key of :data:`SKIP_REASONS` but
    ``undecodable``, which the decoder counts) and how many y2d were clipped."""

    d: FloatArray
    y2d: FloatArray
    times: NDArray[np.int64]
    skipped: dict[str, int]
    clipped: int


def pair_commands(sonars: Mapping[int, SonarReadings], commands: Commands,
                  time_step: float) -> Pairs:
    """Apply the pair rule (module docstring) to one drive.

    ``sonars`` maps sonar numbers 1..24 to their readings (sonars not in it have none).
    """
    order = np.argsort(commands.times, kind="stable")
    cmd_t = np.asarray(commands.times, dtype=np.int64)[order]
    cmd_z = np.asarray(commands.angular_z, dtype=np.float64)[order]
    cmd_stop = np.asarray(commands.stopped, dtype=bool)[order]
    n = len(cmd_t)
    max_age = round(MAX_AGE_STEPS * time_step * 1e9)
    ranges = np.full((n, SONAR_COUNT), np.nan)
    stale = np.zeros(n, dtype=bool)
    garbled = np.zeros(n, dtype=bool)
    for k in range(1, SONAR_COUNT + 1):
        fresh = np.zeros(n, dtype=bool)
        ok = np.zeros(n, dtype=bool)
        readings = sonars.get(k)
        if readings is not None and len(readings.times):
            o = np.argsort(readings.times, kind="stable")
            times = np.asarray(readings.times, dtype=np.int64)[o]
            values = np.asarray(readings.values, dtype=np.float64)[o]
            decoded = np.asarray(readings.decoded, dtype=bool)[o]
            idx = np.searchsorted(times, cmd_t, side="right") - 1
            last = np.maximum(idx, 0)
            fresh = (idx >= 0) & (cmd_t - times[last] <= max_age)
            ok = fresh & decoded[last]
            ranges[ok, k - 1] = values[idx[ok]]
        if k in FRONT_SONARS:
            stale |= ~fresh
            garbled |= fresh & ~ok
    garbled &= ~stale
    d, _ = group_distances(ranges, unusable="nan")
    bad = stale | garbled
    no_reading = np.isnan(d).any(axis=1) & ~bad
    invalid = ~np.isfinite(cmd_z) & ~bad & ~no_reading
    stop = cmd_stop & ~bad & ~no_reading & ~invalid
    keep = ~(bad | no_reading | invalid | stop)
    y = cmd_z[keep] * time_step
    return Pairs(
        d=d[keep].reshape(-1, GROUP_COUNT),
        y2d=np.clip(y, Y2_MIN, Y2_MAX),
        times=cmd_t[keep],
        skipped={"stale_sonar": int(stale.sum()), "undecodable_sonar": int(garbled.sum()),
                 "no_usable_reading": int(no_reading.sum()), "invalid_command": int(invalid.sum()),
                 "stopped": int(stop.sum())},
        clipped=int(((y < Y2_MIN) | (y > Y2_MAX)).sum()),
    )


__all__ = ["FRONT_SONARS", "MAX_AGE_STEPS", "SKIP_REASONS", "Commands", "Pairs", "SonarReadings",
           "pair_commands"]
