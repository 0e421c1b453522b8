"""Rule-by-rule differences between two rule bases and their directions (rule_diff)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fuzzy_avoid.core.inference import rule_index
from fuzzy_avoid.core.rule_diff import rule_diff, rule_sides
from fuzzy_avoid.core.rulebase import paper_initial

# labels (d1..d5): left very near, the rest far -> the right is farther: side -1
LEFT_NEAR = rule_index(("VN", "FR", "FR", "FR", "FR"))
RIGHT_NEAR = rule_index(("FR", "FR", "FR", "NR", "VN"))
FRONT_NEAR = rule_index(("FR", "FR", "VN", "FR", "FR"))


def test_sides_follow_which_side_is_nearer() -> None:
    sides = rule_sides()
    assert sides[LEFT_NEAR] == -1 and sides[RIGHT_NEAR] == 1 and sides[FRONT_NEAR] == 0


def test_a_diff_names_moved_rules_their_direction_and_weights_them_by_use() -> None:
    a = paper_initial()
    speed, steer = np.array(a.speed), np.array(a.steer)
    steer[LEFT_NEAR] -= math.radians(10)  # turns right harder: away from the near left
    steer[RIGHT_NEAR] -= math.radians(4)  # turns right: toward the near right
    speed[FRONT_NEAR] -= 0.1  # slower with a very near front
    b = a.replace(speed=speed, steer=steer)
    usage = np.zeros(243)
    usage[[LEFT_NEAR, RIGHT_NEAR, FRONT_NEAR]] = [0.1, 0.6, 0.3]
    d = rule_diff(a, b, usage)
    assert d.moved().sum() == 3 and d.breakpoint_shift == 0.0
    s = d.summary()
    assert s["speed_moved"] == 1 and s["steer_moved"] == 2
    assert s["by_front"]["VN"]["mean_d_speed"] == pytest.approx(-0.1 / 81)
    u = s["usage_weighted"]
    assert u["mean_away_deg"] == pytest.approx(0.1 * 10 - 0.6 * 4)
    assert u["share_of_use_in_moved_rules"] == pytest.approx(1.0)
    ranked = d.ranked(2)
    assert [r["rule"] for r in ranked] == [RIGHT_NEAR, FRONT_NEAR]  # most used first
    assert ranked[0]["away_deg"] == pytest.approx(-4.0)
    with pytest.raises(ValueError, match="243"):
        rule_diff(a, b, np.zeros(5))
