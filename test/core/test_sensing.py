"""Sonar ring geometry, eq. (1) grouping and REP 117 handling."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fuzzy_avoid.core.constants import D_MIN, L_MAX, L_MIN, ROBOT_RADIUS
from fuzzy_avoid.core.interfaces import SONAR_TOPICS, sonar_index_of_topic
from fuzzy_avoid.core.sensing import GROUP_SONARS, SONAR_ANGLES, clean_ranges, group_distances


def test_sonar_bearings_follow_design() -> None:
    deg = np.rad2deg(SONAR_ANGLES)
    assert deg[7] == pytest.approx(0.0)  # s8 straight ahead
    assert deg[0] == pytest.approx(105.0)  # s1 on the left
    assert deg[14] == pytest.approx(-105.0)  # s15 on the right
    assert deg[19] == pytest.approx(180.0)  # s20 straight back
    steps = np.diff(np.unwrap(SONAR_ANGLES))
    assert np.allclose(steps, -math.radians(15.0))


def test_groups_are_consecutive_triples_from_the_left() -> None:
    assert GROUP_SONARS.tolist()[0] == [0, 1, 2]
    assert GROUP_SONARS.tolist()[4] == [12, 13, 14]
    # group 3 (index 2) is centred on s8, straight ahead
    assert np.rad2deg(SONAR_ANGLES[GROUP_SONARS[2]]).tolist() == pytest.approx([15, 0, -15])


def test_eq1_min_of_group_plus_radius() -> None:
    ranges = np.full(24, 2.0)
    ranges[4] = 0.5  # s5 in group 2
    ranges[13] = 1.0  # s14 in group 5
    d, ok = group_distances(ranges)
    assert ok.all()
    assert d.tolist() == pytest.approx(
        [2.0 + ROBOT_RADIUS, 0.5 + ROBOT_RADIUS, 2.2, 2.2, 1.0 + ROBOT_RADIUS]
    )


def test_rep117_special_values() -> None:
    ranges = np.full(24, np.inf)
    ranges[0] = -np.inf  # too close -> l_min
    ranges[3:6] = np.nan  # whole group 2 invalid
    ranges[6] = 5.0  # finite beyond max range -> clipped
    cleaned, usable = clean_ranges(ranges)
    assert cleaned[0] == L_MIN and cleaned[1] == L_MAX and cleaned[6] == L_MAX
    assert not usable[3:6].any() and usable[[0, 1, 2, 6]].all()
    d_safe, ok = group_distances(ranges, unusable="very_near")
    assert d_safe[0] == pytest.approx(ROBOT_RADIUS + L_MIN)
    assert d_safe[1] == D_MIN and not ok[1]
    d_nan, _ = group_distances(ranges, unusable="nan")
    assert math.isnan(d_nan[1])
    assert d_nan[2] == pytest.approx(ROBOT_RADIUS + L_MAX)


def test_nan_in_part_of_a_group_uses_the_other_readings() -> None:
    ranges = np.full(24, 1.5)
    ranges[0] = np.nan
    ranges[1] = 0.7
    d, ok = group_distances(ranges)
    assert ok.all() and d[0] == pytest.approx(0.7 + ROBOT_RADIUS)


def test_batch_shapes() -> None:
    d, ok = group_distances(np.full((4, 3, 24), 1.0))
    assert d.shape == (4, 3, 5) and ok.shape == (4, 3, 5)
    with pytest.raises(ValueError, match="24 sonar readings"):
        group_distances(np.ones(23))


def test_topic_names() -> None:
    assert SONAR_TOPICS[0] == "sonar/s01" and SONAR_TOPICS[-1] == "sonar/s24"
    assert sonar_index_of_topic("/robot1/sonar/s07") == 7
    assert sonar_index_of_topic("sonar/s24") == 24
    assert sonar_index_of_topic("sonar/s25") is None
    assert sonar_index_of_topic("/xsonar/s01") is None
    assert sonar_index_of_topic("cmd_vel") is None
