"""Rule coverage (fuzzy_avoid.core.coverage): which rules training inputs fire."""

from __future__ import annotations

import numpy as np
import pytest

from fuzzy_avoid.core.constants import RULE_COUNT
from fuzzy_avoid.core.coverage import rule_coverage, unchanged_steering
from fuzzy_avoid.core.rulebase import RULE_LABELS, paper_initial, rule_index


def test_one_input_at_set_centres_covers_exactly_its_rule() -> None:
    rb = paper_initial()  # VN below 0.4 m, NR peaks at 1.2 m, FR from 2.0 m
    d = np.array([[0.3, 1.2, 2.2, 1.2, 0.3]])
    cov = rule_coverage(rb, d)
    assert cov.count == 1
    assert np.flatnonzero(cov.covered).tolist() == [rule_index(["VN", "NR", "FR", "NR", "VN"])]
    assert cov.total_strength.sum() == pytest.approx(1.0)
    assert cov.by_label(2)["FR"] == (1, 81) and cov.by_label(2)["VN"] == (0, 81)


def test_coverage_counts_thresholds_and_skips_unusable_rows() -> None:
    rb = paper_initial()
    rng = np.random.default_rng(0)
    d = rng.uniform(0.3, 2.3, size=(4000, 5))
    cov = rule_coverage(rb, np.vstack([d, [[np.nan, 1, 1, 1, 1]]]))
    assert cov.inputs == 4000
    assert 150 < cov.count <= RULE_COUNT
    strict = rule_coverage(rb, d, threshold=0.9)
    assert strict.count < cov.count
    many = rule_coverage(rb, d, min_pairs=20)
    assert many.count < cov.count
    # far-only data never covers the very-near-front rules
    far = rule_coverage(rb, rng.uniform(1.6, 2.3, size=(500, 5)))
    assert far.by_label(2)["VN"][0] == 0
    assert "rule coverage:" in cov.text() and "d3" in cov.text()
    s = cov.summary()
    assert s["covered"] == cov.count and len(s["uncovered_rules"]) == RULE_COUNT - cov.count
    with pytest.raises(ValueError):
        rule_coverage(rb, d, threshold=0.0)


def test_unchanged_steering() -> None:
    rb = paper_initial()
    steer = np.asarray(rb.steer).copy()
    front_vn = RULE_LABELS[:, 2] == 0
    steer[front_vn] += 0.1
    moved = rb.replace(steer=steer)
    same = unchanged_steering(moved, rb)
    assert same.sum() == RULE_COUNT - 81 and not same[front_vn].any()
