"""`fuzzy-avoid experiment table7` end to end on a small lab file with few runs."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from fuzzy_avoid.cli.app import main

LAB = """
name: lab_small
bounds: [0, 0, 7, 5]
walls: [[3.0, 0.0, 3.0, 2.2]]
circles: [[1.6, 3.2, 0.35], [5.0, 2.0, 0.4]]
starts: {s1: {x: 0.8, y: 1.0, theta_deg: 90}}
goals: {g1: [6.2, 4.2]}
"""


def test_table7_writes_tables_and_figures(tmp_path: Path,
                                          capsys: pytest.CaptureFixture[str]) -> None:
    lab = tmp_path / "lab.yaml"
    lab.write_text(LAB)
    out = tmp_path / "out"
    code = main(["experiment", "table7", "-o", str(out), "--quiet", "--world", str(lab),
                 "--runs", "12", "--noise", "0,0.3", "--controllers",
                 "potential-field,paper-initial"])
    assert code == 0
    data = json.loads((out / "table7.json").read_text())
    assert data["provenance"]["parameters"]["runs"] == 12
    res = data["results"]
    assert list(res) == ["potential-field", "paper-initial"]
    for rows in res.values():
        assert [r["noise"] for r in rows] == [0.0, 0.3]
        for r in rows:
            assert r["runs"] == 12
            assert r["arrived"] + r["collisions"] + r["timeouts"] == 12
            assert r["SI"] == pytest.approx((r["arrived"]) / 12)
            assert r["SSI_rad"] >= 0 and r["VSI_cm_per_s"] == pytest.approx(
                100 * r["VSI_m_per_s"])
    noiseless = res["potential-field"][0]
    assert noiseless["SI"] in (0.0, 1.0)  # without noise all runs are the same run
    # The paper-faithful runs (no guard) are measured beside: same shape.  Only there does
    # paper-initial keep its constant 0.15 m/s -- the safety layer slows it near obstacles.
    plain = data["results_no_safety"]
    assert list(plain) == list(res)
    assert all(r["guard"].startswith("off") for rows in plain.values() for r in rows)
    assert all(r["guard"].startswith("sonar filter") for rows in res.values() for r in rows)
    assert plain["paper-initial"][0]["VSI_m_per_s"] == pytest.approx(0.0, abs=1e-12)
    md = (out / "table7.md").read_text()
    assert "paper SSI" in md and "0.0297" in md and "Targets for `potential-field`" in md
    assert "Fig. 11" in md
    assert data["fig11"]["controller"] == "potential-field"
    for name in ("table7_fig11.png", "table7_fig12.png"):
        assert (out / name).stat().st_size > 10_000
    capsys.readouterr()


def test_table7_inputs_noise_model(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    lab = tmp_path / "lab.yaml"
    lab.write_text(LAB)
    out = tmp_path / "out"
    code = main(["experiment", "table7", "-o", str(out), "--quiet", "--world", str(lab),
                 "--runs", "10", "--noise", "0,0.4", "--noise-model", "inputs",
                 "--controllers", "potential-field,paper-initial"])
    assert code == 0
    assert "potential-field" in capsys.readouterr().err  # skipped: no d_i inputs
    data = json.loads((out / "table7.json").read_text())
    assert data["provenance"]["parameters"]["noise_model"] == "inputs"
    assert list(data["results"]) == ["paper-initial"]
    assert "potential-field" in data["missing"]
    rows = data["results"]["paper-initial"]
    assert [r["noise"] for r in rows] == [0.0, 0.4]
    assert all(r["noise_model"] == "inputs" for r in rows)
    # Noise on the inputs changes what the rule base does.
    assert rows[0]["SSI_rad"] != rows[1]["SSI_rad"]
    assert "noise model `inputs`" in (out / "table7.md").read_text()


def test_table7_bad_arguments(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    lab = tmp_path / "lab.yaml"
    lab.write_text(LAB)
    base = ["experiment", "table7", "-o", str(tmp_path / "o"), "--world", str(lab)]
    assert main([*base, "--runs", "0"]) == 2
    assert main([*base, "--noise", "a,b"]) == 2
    assert main([*base, "--goal", "g9", "--controllers", "potential-field"]) == 1
    err = capsys.readouterr().err
    assert "--noise" in err and "g9" in err and "Traceback" not in err
