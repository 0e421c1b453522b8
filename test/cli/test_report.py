"""`fuzzy-avoid report`: experiments into one report.md with their pictures."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from fuzzy_avoid.cli.app import main
from fuzzy_avoid.cli.report import budget_args, experiment_names


def test_experiment_names_in_paper_order() -> None:
    names = experiment_names()
    assert {"table6", "table7"} <= set(names)
    assert names.index("table6") < names.index("table7")
    assert "common" not in names and not any(n.startswith("_") for n in names)


def test_budget_arguments_only_use_accepted_options() -> None:
    assert budget_args("table7", "small", {"--runs", "-o"}) == ["--runs", "100"]
    assert budget_args("table7", "small", {"-o"}) == []
    assert budget_args("table7", "full", {"--runs"}) == []


# experiments that are small at their defaults
_SMALL_BY_DEFAULT = {"table6"}


@pytest.mark.parametrize("name", experiment_names())
def test_every_experiment_has_a_tiny_and_a_small_budget(name: str) -> None:
    """The demo runs `report --budget tiny`: an experiment without a budget would run its
    full default there (minutes, e.g. the held-out worlds)."""
    from fuzzy_avoid.cli.report import _accepted_options

    if name in _SMALL_BY_DEFAULT:
        return
    accepted = _accepted_options(name)
    for budget in ("tiny", "small"):
        assert budget_args(name, budget, accepted), (name, budget)


def test_report_runs_experiments_and_embeds_pictures(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "rep"
    code = main(["report", "-o", str(out), "--budget", "tiny", "--only", "table7"])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    md = (out / "report.md").read_text()
    assert re.search(r"\| table7 \| --runs 20 .*\| ok \|", md)
    assert "## Table VII" in md  # the experiment's heading, one level down
    for pic in re.findall(r"!\[[^\]]*\]\(([^)]+)\)", md):
        assert (out / pic).is_file()
    assert "table7/table7_fig12.png" in md
    assert "report: [1/1] table7" in captured.err


def test_help_names_every_experiment_as_the_cli_spells_it(
        capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        main(["report", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    for name in ("fig8", "table3", "table5", "compare", "rl-variants", "learning-curve",
                 "table6", "table7", "generalize"):
        assert name in text, name


@pytest.mark.parametrize("name", experiment_names())
def test_every_experiment_runs_under_its_cli_name(name: str) -> None:
    """The report calls `experiment NAME` with what the parser knows (learning-curve, not
    the module's learning_curve: that was refused as an invalid choice)."""
    from fuzzy_avoid.cli.report import _accepted_options

    assert "-o" in _accepted_options(name), name


def test_report_bad_only(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["report", "-o", str(tmp_path), "--only", "nope"]) == 2
    assert "no experiment named nope" in capsys.readouterr().err
