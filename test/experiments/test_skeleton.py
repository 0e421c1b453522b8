"""The skeleton every experiment shares: option parsing, controllers, guards, output."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import pytest

from fuzzy_avoid.core.safety import GUARD_OFF, GUARD_ON
from fuzzy_avoid.errors import CliError
from fuzzy_avoid.experiments import shipped
from fuzzy_avoid.experiments import skeleton as sk


def test_noise_lists_parse_and_refuse_bad_values() -> None:
    assert sk.parse_noise("0, 0.3,0.6") == [0.0, 0.3, 0.6]
    with pytest.raises(CliError, match="not a list of numbers"):
        sk.parse_noise("0,x")
    with pytest.raises(CliError, match=r"e\.g\. 0,0\.1"):
        sk.parse_noise("-1", "0,0.1")
    with pytest.raises(CliError, match="ratios >= 0"):
        sk.parse_noise(" , ")


def test_controllers_missing_are_named_and_none_is_an_error(
        capsys: pytest.CaptureFixture[str]) -> None:
    controllers, missing = sk.load_controllers("default,potential-field", "x")
    assert [c.name for c in controllers] == ["default", "potential-field"] and not missing
    kept, missing = sk.load_controllers("default,potential-field", "x",
                                        keep=lambda c: c.name == "default", why_not="no")
    assert [c.name for c in kept] == ["default"] and missing == {"potential-field": "no"}
    assert "x: skipping potential-field: no" in capsys.readouterr().err
    with pytest.raises(CliError, match="no controller to measure"):
        sk.load_controllers("default", "x", keep=lambda c: False, why_not="never")


def test_guards_put_the_shipped_guard_first() -> None:
    assert sk.guards(False) == {"safe": GUARD_ON, "paper": GUARD_OFF}
    assert sk.guards(True) == {"paper": GUARD_OFF}


def test_an_experiment_subcommand_writes_json_and_markdown(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    parser = argparse.ArgumentParser()
    sub = parser.add_subparsers()

    def run(args: argparse.Namespace) -> int:
        sk.finish(sk.output_dir(args), "demo", {"value": args.seed}, "# Demo", {"seed": 3})
        return 0

    p = sk.add_experiment(sub, "demo", help="h", description="d", run=run)
    sk.add_seed(p)
    args = parser.parse_args(["demo", "-o", str(tmp_path / "out"), "--seed", "3"])
    assert args.func(args) == 0
    data = json.loads((tmp_path / "out" / "demo.json").read_text())
    assert data["value"] == 3 and data["provenance"]["parameters"] == {"seed": 3}
    assert str(tmp_path / "out" / "demo.md") in capsys.readouterr().out


def test_shipped_bags_are_rosbag2_directories_or_mcap_files(tmp_path: Path) -> None:
    (tmp_path / "with_meta").mkdir()
    (tmp_path / "with_meta" / "metadata.yaml").write_text("x")
    (tmp_path / "with_mcap").mkdir()
    (tmp_path / "with_mcap" / "a.mcap").write_bytes(b"")
    (tmp_path / "bare.mcap").write_bytes(b"")
    (tmp_path / "empty").mkdir()
    (tmp_path / "README.md").write_text("x")
    assert sorted(p.name for p in tmp_path.iterdir() if shipped.is_bag(p)) == [
        "bare.mcap", "with_mcap", "with_meta"]
    found = shipped.shipped_bags()  # the checkout's bags/
    assert found and found == sorted(found) and all(shipped.is_bag(p) for p in found)
