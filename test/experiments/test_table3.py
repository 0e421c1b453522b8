"""`fuzzy-avoid experiment table3` on a real demonstration bag."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from support.bags import messages_of, recording_of, write_rosbag
from support.drive import drive

from fuzzy_avoid.cli.app import main
from fuzzy_avoid.experiments import shipped
from fuzzy_avoid.files.rulebase_json import load_rulebase


def test_table3_on_a_bag(tmp_path: Path) -> None:
    ranges, _, _ = drive(1000, seed=3)
    bag = write_rosbag(tmp_path / "demo", messages_of(recording_of(ranges)))
    out = tmp_path / "t3"
    code = main(["experiment", "table3", str(bag), "-o", str(out), "--max-samples", "600",
                 "--quiet"])
    assert code == 0
    data = json.loads((out / "table3.json").read_text())
    assert data["pairs_read"] == 1000 and data["pairs_trained"] == 600
    assert data["held_out"]["pairs"] == 200
    x = np.array(data["breakpoints_cm"])
    assert x.shape == (5, 7)
    assert (np.diff(x, axis=1) >= -1e-9).all() and x.min() >= 30 - 1e-9 and x.max() <= 220 + 1e-9
    rb = load_rulebase(out / "table3_rulebase.json")
    np.testing.assert_allclose(100 * rb.breakpoints.T, x, atol=0.006)
    assert data["final_ese"] == pytest.approx(data["learning_curve"]["ese"][-1])
    assert data["paper_ese"] == 0.002335
    md = (out / "table3.md").read_text()
    assert "| d1 | 44.6 | 50.0 | 80.5 |" in md and "0.002335" in md
    assert f"{data['final_ese']:.6f}" in md
    assert (out / "table3.png").read_bytes()[:4] == b"\x89PNG"


def test_table3_without_bags(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                             capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.setattr(shipped, "shipped_bags", lambda: [])
    assert main(["experiment", "table3", "-o", str(tmp_path)]) == 1
    assert "no shipped demonstration bags" in capsys.readouterr().err
