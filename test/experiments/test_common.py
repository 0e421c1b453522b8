"""Provenance: the date follows SOURCE_DATE_EPOCH when set, so re-made files are identical."""

from __future__ import annotations

from pathlib import Path

import pytest

from fuzzy_avoid.experiments.common import build_date, provenance


def test_source_date_epoch_fixes_the_provenance_date(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("SOURCE_DATE_EPOCH", "1765843200")
    assert build_date() == "2025-12-16T00:00:00+00:00"
    assert provenance()["date"] == "2025-12-16T00:00:00+00:00"
    monkeypatch.delenv("SOURCE_DATE_EPOCH")
    assert build_date() != "2025-12-16T00:00:00+00:00"


def test_the_recorded_command_can_be_pasted_back(monkeypatch: pytest.MonkeyPatch) -> None:
    import shlex
    import sys

    why = "critic as printed (eq. 14): it steers `smoothly`; 99.2 % it's fine"
    argv = ["fuzzy-avoid", "train-rl", "--why", why, "-o", "out dir/rb.json"]
    monkeypatch.setattr(sys, "argv", argv)
    command = provenance()["command"]
    assert shlex.split(command) == argv


def test_a_command_records_its_own_arguments_and_cost(tmp_path: Path) -> None:
    """`report` runs experiments in-process: each JSON names the experiment's command (not
    the report's) with what that command cost, and the outer command's mark comes back."""
    import json

    from fuzzy_avoid.cli.app import main
    from fuzzy_avoid.experiments import common

    outer = common.mark_start(["report", "--budget", "tiny"])
    try:
        argv = ["experiment", "table3", "-o", str(tmp_path), "--max-samples", "200"]
        assert main(argv) == 0
        prov = json.loads((tmp_path / "table3.json").read_text())["provenance"]
        assert prov["command"] == "fuzzy-avoid experiment table3 -o " + str(tmp_path) + \
            " --max-samples 200"
        cost = prov["cost"]
        assert set(cost) == {"wall_s", "cpu_s", "load"}
        assert cost["cpu_s"] > 0 and cost["wall_s"] > 0
        assert "numpy_disabled_cpu_features" in prov
        assert provenance()["command"] == "fuzzy-avoid report --budget tiny"
    finally:
        common.restore_start(outer)
