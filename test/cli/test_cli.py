"""The `fuzzy-avoid` command line: help, version, usage errors without tracebacks."""

from __future__ import annotations

import subprocess
import sys

import pytest

from fuzzy_avoid import __version__
from fuzzy_avoid.cli.app import main


def run_cli(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "fuzzy_avoid", *args], capture_output=True, text=True, timeout=60
    )


def test_version_in_process(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0
    assert capsys.readouterr().out.strip() == f"fuzzy-avoid {__version__}"


def test_help_lists_purpose() -> None:
    res = run_cli("--help")
    assert res.returncode == 0
    assert "usage: fuzzy-avoid" in res.stdout
    assert "obstacle avoidance" in res.stdout


def test_console_script_matches_module() -> None:
    script = subprocess.run(
        [str(__import__("pathlib").Path(sys.executable).parent / "fuzzy-avoid"), "--version"],
        capture_output=True, text=True, timeout=60,
    )
    assert script.returncode == 0, script.stderr
    assert script.stdout.strip() == f"fuzzy-avoid {__version__}"


@pytest.mark.parametrize("args", [["--no-such-option"], ["no-such-command"]])
def test_unknown_arguments_are_usage_errors(args: list[str]) -> None:
    res = run_cli(*args)
    assert res.returncode == 2
    assert "usage:" in res.stderr
    assert "Traceback" not in res.stderr
    assert res.stdout == ""


def test_no_command_prints_help_and_fails(capsys: pytest.CaptureFixture[str]) -> None:
    assert main([]) == 2
    assert "usage: fuzzy-avoid" in capsys.readouterr().err
