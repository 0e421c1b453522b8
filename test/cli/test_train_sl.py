"""`fuzzy-avoid train-sl` end to end on real bags written by rosbags' Writer."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from support.bags import messages_of, recording, recording_of, write_rosbag
from support.drive import drive

from fuzzy_avoid.cli.app import main
from fuzzy_avoid.core.rulebase import paper_initial
from fuzzy_avoid.files.rulebase_json import load_rulebase


@pytest.fixture(scope="module")
def drive_bag(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A recorded demonstration: 1500 steps of the demonstrator drive, MCAP storage."""
    ranges, _, _ = drive(1500, seed=2)
    bag = tmp_path_factory.mktemp("bags") / "drive"
    return write_rosbag(bag, messages_of(recording_of(ranges)))


def test_train_sl_writes_rule_base_png_and_json(
    drive_bag: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "learned.json"
    code = main(["train-sl", str(drive_bag), "-o", str(out), "--holdout", "0.2", "--seed", "1",
                 "--json", "--quiet"])
    assert code == 0
    summary = json.loads(capsys.readouterr().out)
    rb = load_rulebase(out)
    prov = rb.provenance
    assert prov["bags"] == [str(drive_bag)]
    assert prov["parameters"]["algorithm"] == "gdrfpa"
    assert prov["parameters"]["eta"] == 0.2 and prov["parameters"]["alpha"] == 0.2
    assert prov["final_ese"] == pytest.approx(summary["final_ese"])
    assert summary["pairs_read"] == 1500
    held = summary["held_out"]
    assert held["pairs"] == 300 and prov["pairs_trained"] == 1200
    # Training lowers the steering error on the held-out blocks.
    assert held["after_deg"] < 0.9 * held["before_deg"], held
    assert summary["learning_curve"]["pairs"][-1] == 1200
    png = out.with_suffix(".png")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # The speed centres are the initial ones; the breakpoints moved.
    np.testing.assert_array_equal(rb.speed, paper_initial().speed)
    assert not np.allclose(rb.breakpoints, paper_initial().breakpoints)
    # Rule coverage (issue 12): how many of the 243 rules the data taught, in both places.
    cov = prov["rule_coverage"]
    assert cov == summary["rule_coverage"] and cov["rules"] == 243
    assert 0 < cov["covered"] < 243 and cov["inputs"] == 1200
    assert sum(v["covered"] for v in cov["front"].values()) == cov["covered"]


def test_train_sl_options(drive_bag: Path, tmp_path: Path,
                          capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "dr.json"
    code = main(["train-sl", str(drive_bag), "-o", str(out), "--algorithm", "dr", "--eta", "0.5",
                 "--max-samples", "300", "--iterations", "5", "--png", "none", "--quiet"])
    assert code == 0
    line = capsys.readouterr().out
    assert line.startswith(f"wrote {out}: 300 pairs, dr")
    assert "\nrule coverage: " in line and "by the front input d3: VN " in line
    prov = load_rulebase(out).provenance
    assert prov["pairs_trained"] == 300 and prov["parameters"]["max_iterations"] == 5
    assert prov["parameters"]["eta"] == 0.5
    assert not out.with_suffix(".png").exists()
    assert ".png" not in line


def test_train_sl_says_where_its_picture_went(drive_bag: Path, tmp_path: Path,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "sl.json"
    assert main(["train-sl", str(drive_bag), "-o", str(out), "--max-samples", "200",
                 "--iterations", "3", "--quiet"]) == 0
    printed = capsys.readouterr().out
    assert out.with_suffix(".png").is_file()
    assert f"wrote {out.with_suffix('.png')}: the learning curve" in printed


def _fails(args: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str]:
    code = main(args)
    err = capsys.readouterr().err
    assert "Traceback" not in err and err.count("\n") == 1, err
    return code, err


def test_train_sl_errors(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = str(tmp_path / "x.json")
    code, err = _fails(["train-sl", str(tmp_path / "missing"), "-o", out], capsys)
    assert code == 1 and "missing: no such file or directory" in err
    bag = write_rosbag(tmp_path / "nosonar",
                       [m for m in messages_of(recording(3, seed=1)) if "sonar" not in m[0]])
    code, err = _fails(["train-sl", str(bag), "-o", out], capsys)
    assert code == 1 and "no sonar topics" in err and str(bag) in err
    good = write_rosbag(tmp_path / "good", messages_of(recording(3, seed=2)))
    code, err = _fails(["train-sl", str(good), "-o", out, "--init", str(tmp_path / "nope.json")],
                       capsys)
    assert code == 1 and "nope.json" in err
    code, err = _fails(["train-sl", str(good), "-o", out, "--holdout", "1.5"], capsys)
    assert code == 2 and "--holdout" in err
    code, err = _fails(["train-sl", str(good), "-o", out, "--eta", "3"], capsys)
    assert code == 2 and "eta" in err
    assert not Path(out).exists()


def test_train_sl_runs_as_a_program(drive_bag: Path, tmp_path: Path) -> None:
    out = tmp_path / "p.json"
    res = subprocess.run(
        [sys.executable, "-m", "fuzzy_avoid", "train-sl", str(drive_bag), "-o", str(out),
         "--max-samples", "200"],
        capture_output=True, text=True, timeout=120,
    )
    assert res.returncode == 0, res.stderr
    assert "train-sl [" in res.stderr and "ESE" in res.stderr and "error_deg" in res.stderr
    assert load_rulebase(out).provenance["pairs_trained"] == 200
