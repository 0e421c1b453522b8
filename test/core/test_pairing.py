"""The §IV pair rule on plain arrays (core.pairing), without a bag in sight."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fuzzy_avoid.core.constants import ROBOT_RADIUS, TIME_STEP, Y2_MAX
from fuzzy_avoid.core.pairing import Commands, SonarReadings, pair_commands

MS = 1_000_000


def _sonars(times_ms: list[int], value: float = 1.0, garbled: tuple[int, ...] = ()
            ) -> dict[int, SonarReadings]:
    """Every sonar reads ``value`` at each of ``times_ms``; sonar 2 is garbled at the
    indices in ``garbled``."""
    out = {}
    for k in range(1, 25):
        ok = np.ones(len(times_ms), dtype=bool)
        if k == 2:
            ok[list(garbled)] = False
        out[k] = SonarReadings(np.array(times_ms, dtype=np.int64) * MS,
                               np.full(len(times_ms), value), ok)
    return out


def _commands(times_ms: list[int], z: list[float], stopped: list[bool] | None = None
              ) -> Commands:
    return Commands(np.array(times_ms, dtype=np.int64) * MS, np.array(z, dtype=float),
                    np.array(stopped or [False] * len(z)))


def test_each_command_pairs_with_the_latest_fresh_readings() -> None:
    pairs = pair_commands(_sonars([0, 300, 600]), _commands([310, 10, 610], [0.3, 0.1, 0.2]),
                          TIME_STEP)
    np.testing.assert_array_equal(pairs.times, np.array([10, 310, 610]) * MS)  # time order
    np.testing.assert_allclose(pairs.y2d, np.array([0.1, 0.3, 0.2]) * TIME_STEP)
    np.testing.assert_allclose(pairs.d, ROBOT_RADIUS + 1.0)
    assert not any(pairs.skipped.values()) and pairs.clipped == 0


def test_readings_older_than_one_and_a_half_steps_are_stale() -> None:
    limit = round(1.5 * TIME_STEP * 1000)  # 450 ms
    pairs = pair_commands(_sonars([0]), _commands([limit, limit + 1], [0.1, 0.1]), TIME_STEP)
    assert len(pairs.y2d) == 1 and pairs.skipped["stale_sonar"] == 1


def test_a_command_before_any_reading_is_stale() -> None:
    pairs = pair_commands(_sonars([100]), _commands([50], [0.1]), TIME_STEP)
    assert len(pairs.y2d) == 0 and pairs.skipped["stale_sonar"] == 1


def test_an_undecodable_latest_reading_skips_the_pair_as_undecodable() -> None:
    pairs = pair_commands(_sonars([0, 300], garbled=(1,)), _commands([10, 310], [0.1, 0.1]),
                          TIME_STEP)
    assert len(pairs.y2d) == 1
    assert pairs.skipped["undecodable_sonar"] == 1 and pairs.skipped["stale_sonar"] == 0


def test_no_usable_reading_invalid_command_and_stop_are_counted_apart() -> None:
    sonars = _sonars([0, 300, 600, 900])
    for k in (1, 2, 3):  # group 1 reads NaN at the second scan
        sonars[k].values[1] = math.nan
    cmds = _commands([10, 310, 610, 910], [0.1, 0.1, math.inf, 0.0],
                     stopped=[False, False, False, True])
    pairs = pair_commands(sonars, cmds, TIME_STEP)
    assert len(pairs.y2d) == 1
    assert pairs.skipped == {"stale_sonar": 0, "undecodable_sonar": 0, "no_usable_reading": 1,
                             "invalid_command": 1, "stopped": 1}


def test_steering_beyond_30_degrees_is_clipped_and_counted() -> None:
    pairs = pair_commands(_sonars([0]), _commands([10], [5.0]), TIME_STEP)
    assert pairs.clipped == 1 and pairs.y2d[0] == pytest.approx(Y2_MAX)


def test_rear_sonars_are_not_needed() -> None:
    sonars = {k: v for k, v in _sonars([0]).items() if k <= 15}
    pairs = pair_commands(sonars, _commands([10], [0.1]), TIME_STEP)
    assert len(pairs.y2d) == 1
