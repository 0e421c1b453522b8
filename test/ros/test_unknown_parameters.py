"""A misspelt parameter is named, with the closest real one, by every executable (issue
13.6): `-p nosie:=0.1` would otherwise run with noise 0 in silence."""

from __future__ import annotations

import time

import pytest

from conftest import ProcessLauncher, exe

pytestmark = pytest.mark.ros

#: (executable, misspelt parameter, the parameter it should suggest, extra parameters)
CASES = [
    ("sim_node", "nosie", "noise", []),
    ("avoidance", "sensor_timout", "sensor_timeout", []),
    ("teleop", "max_step", "max_steps", ["source:=demonstrator", "max_steps:=1"]),
    ("trainer", "rl_step", "rl_steps", ["output:=/dev/null/never.json"]),
]


@pytest.mark.parametrize(("executable", "wrong", "right", "extra"), CASES)
def test_a_misspelt_parameter_is_named_with_the_closest_one(
        ros_domain: int, procs: ProcessLauncher, executable: str, wrong: str, right: str,
        extra: list[str]) -> None:
    args = [a for p in [f"{wrong}:=1", *extra] for a in ("-p", p)]
    proc = procs.start([*exe(executable), "--ros-args", *args], name=executable)
    needle = f"unknown parameter '{wrong}' (did you mean '{right}'?)"
    end = time.monotonic() + 60
    while needle not in proc.output()[1]:
        if proc.popen.poll() is not None:  # a node may refuse another parameter and exit
            break
        assert time.monotonic() < end, proc.output()[1]
        time.sleep(0.2)
    assert needle in proc.output()[1]
    proc.stop()
