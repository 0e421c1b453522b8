"""`fuzzy-avoid experiment generalize` end to end with a small budget."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from fuzzy_avoid.cli import main
from fuzzy_avoid.experiments.generalize import REPORT_BASE, TUNE_BASE, world_seeds


def test_splits_are_disjoint() -> None:
    tune, report = set(world_seeds("tune", 1000)), set(world_seeds("report", 1000))
    assert not tune & report
    assert min(tune) == TUNE_BASE and min(report) == REPORT_BASE


def test_generalize_writes_both_guards(tmp_path: Path, capsys: pytest.CaptureFixture[str]
                                       ) -> None:
    out = tmp_path / "out"
    code = main(["experiment", "generalize", "-o", str(out), "--quiet", "--worlds", "2",
                 "--starts", "3", "--steps", "40", "--noise", "0,0.3",
                 "--controllers", "paper-initial,potential-field", "--split", "tune"])
    assert code == 0
    data = json.loads((out / "generalize.json").read_text())
    assert data["provenance"]["parameters"]["world_seeds"] == [0, 1]
    assert list(data["results"]) == ["safe", "paper"]
    for guard, by_ctrl in data["results"].items():
        assert list(by_ctrl) == ["paper-initial", "potential-field"]
        for rows in by_ctrl.values():
            assert [r["noise"] for r in rows] == [0.0, 0.3]
            for r in rows:
                assert r["runs"] == 6
                assert r["collision_free"] == pytest.approx(1 - r["collisions"] / 6)
                assert r["mean_distance_m"] <= 40 * 0.3 * 0.5 + 1e-9
                assert (r["turning_share"] is None) == (guard == "paper")
    # the same starts for every controller and guard: the first-guard runs are recorded
    assert len(data["worst_runs"]) == 8
    assert all(len(w["trajectory"]) >= 1 for w in data["worst_runs"])
    md = (out / "generalize.md").read_text()
    assert "Guard `safe`" in md and "Guard `paper`" in md and "Targets for `paper-initial`" in md
    assert (out / "generalize_worst.png").stat().st_size > 10_000
    capsys.readouterr()


def test_generalize_no_safety_and_bad_arguments(tmp_path: Path,
                                                capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "o"
    assert main(["experiment", "generalize", "-o", str(out), "--quiet", "--worlds", "1",
                 "--starts", "2", "--steps", "10", "--noise", "0", "--no-safety",
                 "--controllers", "potential-field"]) == 0
    data = json.loads((out / "generalize.json").read_text())
    assert list(data["results"]) == ["paper"]
    assert data["provenance"]["parameters"]["world_seeds"] == [REPORT_BASE]
    assert main(["experiment", "generalize", "-o", str(out), "--worlds", "0"]) == 2
    assert main(["experiment", "generalize", "-o", str(out), "--noise", "x"]) == 2
    assert "Traceback" not in capsys.readouterr().err


def test_generalize_with_sonar_artifacts_names_them(tmp_path: Path,
                                                    capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "a"
    assert main(["experiment", "generalize", "-o", str(out), "--quiet", "--worlds", "1",
                 "--starts", "2", "--steps", "20", "--noise", "0", "--artifacts",
                 "--controllers", "potential-field"]) == 0
    data = json.loads((out / "generalize.json").read_text())
    arts = data["provenance"]["parameters"]["artifacts"]
    assert (arts["specular_angle"], arts["dropout"], arts["crosstalk"]) == (60.0, 0.05, 0.05)
    md = (out / "generalize.md").read_text()
    assert "Sonar artifacts on" in md and "specular misses beyond 60 deg" in md
    capsys.readouterr()
