"""teleop.keys, teleop.screen and teleop.terminal without ROS."""

from __future__ import annotations

import math
import os
import pty
import termios
from types import SimpleNamespace

import numpy as np
import pytest

from fuzzy_avoid.core.constants import TIME_STEP, Y2_MAX
from fuzzy_avoid.errors import TerminalError
from teleop.keys import MAX_SPEED, MAX_TURN, KeyCommand, decode_keys
from teleop.screen import COL_M, ROW_M, ViewState, WorldView, render, world_from_markers
from teleop.terminal import Terminal


def test_bindings_are_teleop_twist_keyboards() -> None:
    cmd = KeyCommand(speed=0.2, turn=1.0, key_timeout=0.5)
    expect = {"i": (0.2, 0.0), "u": (0.2, 1.0), "o": (0.2, -1.0), "j": (0.0, 1.0),
              "l": (0.0, -1.0), ",": (-0.2, 0.0), "m": (-0.2, -1.0), ".": (-0.2, 1.0)}
    for key, twist in expect.items():
        assert cmd.press(key, 0.0)
        assert cmd.twist() == pytest.approx(twist), key
    for stop in ("k", " "):
        cmd.press("i", 0.0)
        cmd.press(stop, 0.0)
        assert not cmd.moving and cmd.twist() == (0.0, 0.0)
    assert not cmd.press("y", 0.0)  # not a binding: ignored


def test_scale_keys_and_limits() -> None:
    cmd = KeyCommand(speed=0.2, turn=1.0, key_timeout=0.5)
    cmd.press("q", 0.0)
    assert (cmd.speed, cmd.turn) == pytest.approx((0.22, 1.1))
    cmd.press("x", 0.0)
    assert (cmd.speed, cmd.turn) == pytest.approx((0.198, 1.1))
    cmd.press("c", 0.0)
    assert cmd.turn == pytest.approx(0.99)
    for _ in range(100):
        cmd.press("q", 0.0)
    assert cmd.speed == MAX_SPEED and cmd.turn == pytest.approx(MAX_TURN)
    assert pytest.approx(Y2_MAX) == MAX_TURN * TIME_STEP  # 30 deg per decision step


def test_key_timeout_holds_then_stops() -> None:
    cmd = KeyCommand(speed=0.15, turn=1.0, key_timeout=0.5)
    cmd.press("i", 10.0)
    cmd.update(10.4)
    assert cmd.moving
    cmd.press("i", 10.4)  # auto-repeat keeps it going
    cmd.update(10.8)
    assert cmd.moving
    cmd.update(10.95)
    assert not cmd.moving and cmd.twist() == (0.0, 0.0)


def test_decode_keys_drops_escape_sequences() -> None:
    assert decode_keys(b"ii\x1b[A,\x1bOPk \x1b") == ["i", "i", ",", "k", " "]
    assert decode_keys(b"\x1b[1;5Cj") == ["j"]


def _marker(ns: str, mtype: int, mid: int = 0, points: list[tuple[float, float]] = (),
            pos: tuple[float, float] = (0.0, 0.0), diameter: float = 0.0,
            action: int = 0) -> SimpleNamespace:
    return SimpleNamespace(
        ns=ns, type=mtype, id=mid, action=action,
        points=[SimpleNamespace(x=x, y=y, z=0.0) for x, y in points],
        pose=SimpleNamespace(position=SimpleNamespace(x=pos[0], y=pos[1], z=0.0)),
        scale=SimpleNamespace(x=diameter, y=diameter, z=0.5),
    )


def test_world_from_markers_reads_segments_and_circles() -> None:
    markers = [
        _marker("world_segments", 5, points=[(0, 0), (4, 0), (4, 0), (4, 3)]),
        _marker("world_circles", 3, 1, pos=(2.0, 1.0), diameter=0.6),
        _marker("robot", 3, 0, pos=(9.0, 9.0), diameter=0.4),  # not part of the world
    ]
    world = world_from_markers(markers)
    assert world.segments.tolist() == [[0, 0, 4, 0], [4, 0, 4, 3]]
    assert world.circles.tolist() == [[2.0, 1.0, 0.3]]
    # a later array without world namespaces keeps the world
    world2 = world_from_markers([_marker("robot", 3, 0, pos=(1.0, 1.0), diameter=0.4)], world)
    assert world2.segments.tolist() == world.segments.tolist()
    assert world2.circles.tolist() == world.circles.tolist()
    cleared = world_from_markers([_marker("", 0, action=3)], world)
    assert cleared.empty


def _find(lines: list[str], ch: str) -> list[tuple[int, int]]:
    return [(r, c) for r, line in enumerate(lines) for c, x in enumerate(line[:60]) if x == ch]


def test_render_fits_80x24_and_places_things_robot_up() -> None:
    ranges = np.full(24, np.inf)
    ranges[7] = 1.0  # s08: straight ahead, 1.0 m from the sensor -> 1.2 m from the centre
    world = WorldView(np.array([[1.2, -3.0, 1.2, 3.0]]), np.zeros((0, 3)))  # wall ahead
    lines = render(ViewState(ranges, (0.0, 0.0, 0.0), world, ["status one", "status two"]))
    assert len(lines) == 24 and all(len(line) <= 80 for line in lines)
    assert lines[-2:] == ["status one", "status two"]
    robot = _find(lines, "@")
    assert robot, "the robot is drawn"
    r_robot = round(np.mean([r for r, _ in robot]))
    c_robot = round(np.mean([c for _, c in robot]))
    heading = _find(lines, "^")
    assert heading and heading[0][0] < r_robot and heading[0][1] == c_robot  # forward is up
    echo = _find(lines, "*")
    assert len(echo) == 1
    assert echo[0][1] == c_robot and r_robot - echo[0][0] == round(1.2 / ROW_M)
    wall_rows = {r for r, _ in _find(lines, "#")}
    assert wall_rows == {r_robot - round(1.2 / ROW_M)}  # the wall, 1.2 m ahead, one row
    assert "world+sonar" in lines[0]
    assert "s08 1.00" in "\n".join(lines)


def test_render_turns_the_world_with_the_robot() -> None:
    """Heading +90 deg (facing +y): a wall at y = 1.2 is ahead, one at x = 1.2 is right."""
    world = WorldView(np.array([[-3.0, 1.2, 3.0, 1.2], [1.2, -0.5, 1.2, 0.5]]), np.zeros((0, 3)))
    lines = render(ViewState(None, (0.0, 0.0, math.pi / 2), world, []))
    robot = _find(lines, "@")
    r_robot = round(np.mean([r for r, _ in robot]))
    c_robot = round(np.mean([c for _, c in robot]))
    walls = _find(lines, "#")
    ahead = [p for p in walls if p[0] == r_robot - round(1.2 / ROW_M)]
    right = [p for p in walls if p[1] == c_robot + round(1.2 / COL_M)]
    assert len(ahead) > 20 and len(right) >= 3


def test_render_falls_back_to_sonar_only() -> None:
    ranges = np.full(24, 0.8)
    ranges[3] = -np.inf
    ranges[4] = np.nan
    lines = render(ViewState(ranges, None, None, []))
    assert "sonar only" in lines[0]
    assert not _find(lines, "#")
    assert len(_find(lines, "*")) == 22 and len(_find(lines, "!")) == 1
    text = "\n".join(lines)
    assert "s04 <min" in text and "s05  n/a" in text


def test_render_says_when_no_sonar_was_heard_and_which_groups_have_no_reading() -> None:
    text = "\n".join(render(ViewState(None, None, None, [])))
    assert "no sonar data yet" in text and "waiting for sonar/s01..s24" in text
    assert "nan" not in text
    ranges = np.full(24, 0.8)
    ranges[6:9] = np.nan  # group 3 (ahead): no usable reading
    text = "\n".join(render(ViewState(ranges, None, None, [])))
    assert "s07  n/a" in text
    lines = text.splitlines()
    row = lines[next(i for i, ln in enumerate(lines) if "d1..d5 (m, ? = no reading)" in ln) + 1]
    assert row.split()[-5:] == ["1.00", "1.00", "?", "1.00", "1.00"]  # not d_min


def test_terminal_cbreak_and_restore_on_a_pty() -> None:
    master, slave = pty.openpty()
    try:
        before = termios.tcgetattr(slave)
        out = os.fdopen(os.dup(slave), "w")
        term = Terminal(slave, out)
        term.enter()
        mode = termios.tcgetattr(slave)
        assert not mode[3] & termios.ICANON and not mode[3] & termios.ECHO
        assert mode[3] & termios.ISIG  # Ctrl-C still raises SIGINT
        os.write(master, b"ij")
        got = b""
        for _ in range(50):
            got += term.read()
            if len(got) >= 2:
                break
        assert got == b"ij"
        assert term.read() == b""  # nothing waiting: returns at once
        term.restore()
        term.restore()  # idempotent
        assert termios.tcgetattr(slave) == before
        out.close()
    finally:
        os.close(master)
        os.close(slave)


def test_terminal_refuses_a_non_tty() -> None:
    r, w = os.pipe()
    try:
        assert not Terminal.available(r)
        with pytest.raises(TerminalError):
            Terminal(r).enter()
    finally:
        os.close(r)
        os.close(w)
