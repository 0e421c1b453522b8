"""`fuzzy-avoid experiment table5` end to end on a tiny budget."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from fuzzy_avoid.cli.app import main


def test_table5_end_to_end(tmp_path: Path) -> None:
    out = tmp_path / "t5"
    code = main(["experiment", "table5", "-o", str(out), "--runs", "2", "--steps", "300",
                 "--init", "paper-initial", "--quiet"])
    assert code == 0
    data = json.loads((out / "table5.json").read_text())
    per_tau = data["per_tau"]
    assert [p["tau"] for p in per_tau] == [0.0, 0.2, 0.4, 0.6, 0.8, 1.0]
    assert [p["paper"]["collisions"] for p in per_tau] == [50, 42, 18, 13, 8, 5]
    for p in per_tau:
        assert len(p["collisions"]) == 2
        assert p["collisions_mean"] == pytest.approx(np.mean(p["collisions"]))
        assert p["se1_paper_units_mean"] == pytest.approx(100 * p["se1_si_mean"])
        assert p["se2_mean"] > 0  # the weights did move
    md = (out / "table5.md").read_text()
    assert "| collisions (paper) | 50 | 42 | 18 | 13 | 8 | 5 |" in md
    assert "2 runs per τ" in md and "`corridor`" in md
    for name in data["pngs"]:
        assert (out / name).stat().st_size > 5000
    assert data["provenance"]["parameters"]["runs"] == 2
    # both readings of eq. (14) and both trial-ending rules, the headline first
    readings = data["readings"]
    assert [(r["critic_update"], r["failure"]) for r in readings] == [
        ("printed", "contact"), ("gradient", "contact"), ("printed", "zone")]
    assert readings[0]["per_tau"] == per_tau
    for r in readings:
        assert r["rl_parameters"]["critic_update"] == r["critic_update"]
        for p in r["per_tau"]:
            assert p["eq9_failures_mean"] == pytest.approx(np.mean(p["eq9_failures"]))
        assert set(r["trend"]) == {"collisions", "eq9_failures", "se1", "se2"}
    zone = readings[2]["per_tau"]
    assert sum(sum(p["eq9_failures"]) for p in zone) > 0  # paper-initial enters the zone
    assert "## Headline: eq. 14 printed, trial ends at a contact" in md
    assert "## Beside it: eq. 14 gradient" in md and "collisions: eq. (9) failures" in md


def test_table5_flags_choose_the_reading(tmp_path: Path) -> None:
    out = tmp_path / "t5g"
    code = main(["experiment", "table5", "-o", str(out), "--runs", "1", "--steps", "50",
                 "--init", "paper-initial", "--critic", "gradient", "--beside", "none",
                 "--quiet"])
    assert code == 0
    data = json.loads((out / "table5.json").read_text())
    assert [(r["critic_update"], r["failure"]) for r in data["readings"]] == [
        ("gradient", "contact")]
    assert "## Headline: eq. 14 gradient" in (out / "table5.md").read_text()


def test_spearman_rank_correlation() -> None:
    from fuzzy_avoid.experiments._rl_common import spearman

    assert spearman([0, 1, 2, 3], [10, 20, 30, 40]) == pytest.approx(1.0)
    assert spearman([0, 1, 2, 3], [4, 3, 2, 1]) == pytest.approx(-1.0)
    assert spearman([0, 1, 2], [1, 1, 2]) == pytest.approx(np.sqrt(3) / 2)  # a tie
    assert np.isnan(spearman([0, 1, 2], [5, 5, 5]))


def test_table5_refuses_bad_sizes(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code = main(["experiment", "table5", "-o", str(tmp_path), "--runs", "0",
                 "--init", "paper-initial"])
    assert code == 2 and "--runs" in capsys.readouterr().err
