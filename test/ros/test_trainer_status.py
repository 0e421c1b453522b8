"""The trainer's /diagnostics as a message (no DDS): the phase, its level and its figures."""

from __future__ import annotations

import math
from typing import Any

from diagnostic_msgs.msg import DiagnosticStatus

from fuzzy_avoid.ros.trainer_status import diagnostics


def _figures(**changes: Any) -> dict[str, Any]:
    base: dict[str, Any] = {
        "phase": "rl", "target": "robot", "paused": False, "finished": False, "steps": 1500,
        "rl_steps": 10000, "scans": 1530, "collisions": 0, "failures": 7,
        "failures_per_1000": 4.0, "interventions": 9, "interventions_per_1000": 5.0,
        "recovery": 30, "coverage": 61, "pairs": 0, "commands": 0, "rate": 3.3,
        "causes": {"contact": 0, "zone": 3, "guard": 4}, "rules": {"pass": 1491,
                                                                   "turn_in_place": 9},
        "stale": [], "heard": True, "sensor_timeout": 0.9, "oldest": 0.12,
        "watchdog_stops": 2, "recording": None, "skipped": {}, "guard": "sonar filter",
    }
    base.update(changes)
    return base


def _status(figures: dict[str, Any], which: str) -> Any:
    msg = diagnostics("trainer", figures)
    return next(s for s in msg.status if s.name == f"trainer: {which}")


def test_reinforcement_on_a_robot() -> None:
    learning = _status(_figures(), "learning")
    values = {kv.key: kv.value for kv in learning.values}
    assert learning.level == DiagnosticStatus.OK
    assert learning.message == "reinforcement learning: step 1500 of 10000"
    assert values["failures per 1000 steps"] == "4.0" and values["failures: guard"] == "4"
    assert values["guard interventions"] == "9" and values["rule coverage"] == "61/243"
    assert values["recovery decisions"] == "30" and values["scans received"] == "1530"
    guard = _status(_figures(), "guard")
    assert guard.message == "on: every exploratory command"
    assert {kv.key: kv.value for kv in guard.values}["rule turn_in_place"] == "9"
    sonars = _status(_figures(), "sonars")
    assert sonars.level == DiagnosticStatus.OK and sonars.message == "fresh"


def test_stale_paused_live_and_finished() -> None:
    stale = _figures(stale=[3, 7])
    assert _status(stale, "sonars").message == "stale: s03, s07"
    assert _status(stale, "sonars").level == DiagnosticStatus.ERROR
    assert _status(stale, "learning").level == DiagnosticStatus.ERROR
    paused = _status(_figures(paused=True), "learning")
    assert paused.level == DiagnosticStatus.WARN
    assert paused.message == "paused (reinforcement learning)"
    live = _figures(phase="live", pairs=120, commands=130, skipped={"stopped": 10},
                    recording="/data/demos/live_001")
    status = _status(live, "learning")
    values = {kv.key: kv.value for kv in status.values}
    assert status.message == "live demonstrations: 120 pairs from 130 commands"
    assert values["live skipped: stopped"] == "10"
    assert values["recording"] == "/data/demos/live_001"
    assert _status(_figures(finished=True), "learning").message == "finished"
    never = _figures(heard=False, oldest=math.inf)
    assert _status(never, "sonars").message == "no reading yet"
    assert {kv.key: kv.value for kv in _status(never, "sonars").values}[
        "oldest reading age (s)"] == "never"
    assert _status(_figures(target="sim"), "guard").message == "off (target sim)"
