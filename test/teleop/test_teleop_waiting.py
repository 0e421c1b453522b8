"""teleop says what it waits for (issue 13.5): keyboard teleop with no sonar publisher shows
"no sonar data" and the waiting topics instead of nan readings; the demonstrator with no
simulator says that nothing subscribes to cmd_vel, at once and again every few seconds."""

from __future__ import annotations

from pathlib import Path

import pytest
from support.fake_robot import FakeScanner
from support.pty_process import pty_process

from conftest import ProcessLauncher, RosHarness, exe

pytestmark = pytest.mark.ros


def test_keyboard_teleop_without_sonars_says_so_on_its_screen(
        ros: RosHarness, tmp_path: Path) -> None:
    argv = [*exe("teleop"), "--ros-args", "-p", "rate:=10.0"]
    with pty_process(argv, tmp_path / "teleop.err") as proc:
        ros.spin_until(lambda: "no sonar data yet" in proc.text(), timeout=60,
                       what="the screen saying there is no sonar data")
        ros.spin_until(lambda: "waiting for /sonar/s01..s24 (no publisher yet)"
                       in proc.text(), timeout=30, what="the waiting notice")
        assert " nan" not in proc.text()
        FakeScanner(ros, rate=10.0)
        ros.spin_until(lambda: "s01 0.60" in proc.text() and "sonar data arriving"
                       in proc.text(), timeout=60, what="the screen showing the sonars")


def test_demonstrator_without_a_simulator_says_what_it_waits_for(
        ros_domain: int, procs: ProcessLauncher) -> None:
    proc = procs.start([*exe("teleop"), "--ros-args", "-p", "source:=demonstrator",
                        "-p", "world:=''"], name="teleop-alone")
    needle = ("waiting for a simulator or robot: nothing subscribes to /cmd_vel; "
              "waiting for /sonar/s01..s24 (no publisher yet); the demonstrator waits")
    import time

    deadline = time.monotonic() + 60
    while proc.output()[1].count(needle) < 2:  # once, then again a few seconds later
        assert proc.popen.poll() is None, proc.output()[1]
        assert time.monotonic() < deadline, proc.output()[1]
        time.sleep(0.2)
    assert proc.stop() == 0
