"""The four `ros2 run` executables answer --help and refuse stray arguments."""

from __future__ import annotations

import subprocess

import pytest

from conftest import exe

EXECUTABLES = ["sim_node", "teleop", "trainer", "avoidance"]


@pytest.mark.parametrize("name", EXECUTABLES)
def test_help_says_what_it_does(name: str) -> None:
    res = subprocess.run([*exe(name), "--help"], capture_output=True, text=True, timeout=60)
    assert res.returncode == 0, res.stderr
    first = res.stdout.splitlines()[0]
    assert first.startswith(f"{name} -- ") and len(first) > len(name) + 10
    assert f"ros2 run fuzzy_avoid {name}" in res.stdout


@pytest.mark.parametrize("name", EXECUTABLES)
def test_stray_argument_is_a_usage_error(name: str) -> None:
    res = subprocess.run([*exe(name), "--bogus"], capture_output=True, text=True, timeout=60)
    assert res.returncode == 2, res.stderr
    assert "Traceback" not in res.stderr
    assert res.stderr.startswith(f"usage: ros2 run fuzzy_avoid {name}")
    assert "--bogus" in res.stderr
