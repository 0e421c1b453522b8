"""Provenance: the date follows SOURCE_DATE_EPOCH when set, so re-made files are identical."""

from __future__ import annotations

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
