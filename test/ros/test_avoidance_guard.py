"""The avoidance node's guard as data over real DDS (issue 22): ~/guard names the rule that
decided each command when it changes, /diagnostics counts the rules, and every guard
parameter is a node parameter ``safety.*`` checked at start-up."""

from __future__ import annotations

import math
from collections.abc import Callable
from functools import partial
from itertools import pairwise
from typing import Any

import pytest
from support.avoidance_probe import Probe

from conftest import RosHarness
from fuzzy_avoid.core.constants import TIME_STEP
from fuzzy_avoid.errors import ParameterError

pytestmark = pytest.mark.ros

FREE = 2.3
BLOCKED_FRONT = [FREE] * 6 + [-math.inf] * 3 + [FREE] * 15  # s07..s09 blocked


@pytest.fixture
def start_node(avoidance_nodes: Callable[..., Any]) -> Callable[..., Any]:
    return partial(avoidance_nodes, sensor_timeout=10.0)


def _guard_listener(ros: RosHarness, name: str) -> list[Any]:
    from diagnostic_msgs.msg import DiagnosticStatus

    from fuzzy_avoid.ros.qos import LATCHED_QOS

    seen: list[Any] = []
    ros.node(name).create_subscription(DiagnosticStatus, "/avoidance/guard", seen.append,
                                       LATCHED_QOS)
    return seen


def _values(status: Any) -> dict[str, str]:
    return {kv.key: kv.value for kv in status.values}


def test_the_guard_topic_says_each_change_and_a_late_subscriber_gets_the_state(
        ros: RosHarness, start_node: Any) -> None:
    from diagnostic_msgs.msg import DiagnosticStatus

    start_node()
    early = _guard_listener(ros, "early_listener")
    probe = Probe(ros)
    probe.wait_connected()
    ros.spin_until(lambda: any(_values(s)["rule"] == "waiting" for s in early), timeout=30,
                   what="the state before any decision")
    for i in range(6):  # a blocked front: turn in place, then rule 5 names the sensors
        probe.scan(BLOCKED_FRONT, stamp=1.0 + i * TIME_STEP)
        probe.wait_cmds(i + 1)
    ros.spin_until(lambda: any(_values(s)["rule"] == "blind_front" for s in early),
                   timeout=30, what="blind_front on ~/guard")
    turn = next(s for s in early if _values(s)["rule"] == "turn_in_place")
    assert turn.level == DiagnosticStatus.WARN and turn.name == "avoidance: guard"
    assert set(_values(turn)["sonars"].split()) >= {"s07", "s08", "s09"}
    assert _values(turn)["turning in place"] == "true" and "turning in place" in turn.message
    states = [(_values(s)["rule"], _values(s)["sonars"]) for s in early]
    assert all(a != b for a, b in pairwise(states)), states  # changes only
    assert len(states) < 6  # six decisions, fewer changes
    late = _guard_listener(ros, "late_listener")
    ros.spin_until(lambda: bool(late), timeout=30, what="the latched state")
    assert _values(late[-1])["rule"] == "blind_front"
    n = len(probe.cmds)
    for i in range(40):  # the front opens: the turn ends, the command passes again
        probe.scan([FREE] * 24, stamp=10.0 + i * TIME_STEP)
        probe.wait_cmds(n + i + 1)
        if _values(early[-1])["rule"] == "pass":
            break
    ros.spin_until(lambda: _values(early[-1])["rule"] == "pass", timeout=30, what="pass")
    assert early[-1].level == DiagnosticStatus.OK and _values(early[-1])["limit (m/s)"] == "none"


def test_diagnostics_count_the_decisions_by_rule(ros: RosHarness, start_node: Any) -> None:
    from diagnostic_msgs.msg import DiagnosticArray

    node = start_node()
    seen: list[Any] = []
    ros.node("diag_listener").create_subscription(DiagnosticArray, "/diagnostics",
                                                  seen.append, 10)
    probe = Probe(ros)
    probe.wait_connected()
    for i in range(4):
        probe.scan([FREE] * 24, stamp=1.0 + i * TIME_STEP)
        probe.wait_cmds(i + 1)
    for i in range(6):  # every sonar blocked: the filter, then rule 5, stops the robot
        probe.scan([-math.inf] * 24, stamp=5.0 + i * TIME_STEP)
        probe.wait_cmds(5 + i)

    def counts() -> dict[str, str]:
        for msg in reversed(seen):
            for status in msg.status:
                if status.name == "avoidance: safety":
                    return _values(status)
        return {}

    ros.spin_until(lambda: sum(int(v) for k, v in counts().items() if k.startswith("rule "))
                   == 10, timeout=30, what="/diagnostics counting all ten decisions")
    c = counts()
    assert node.decisions == 10
    assert int(c["rule pass"]) >= 1 and int(c["rule no_data"]) >= 3, c
    assert {f"rule {r.value}": str(n) for r, n in node.rule_counts.items()} == {
        k: v for k, v in c.items() if k.startswith("rule ")}


def test_every_safety_parameter_reaches_the_guard(start_node: Any) -> None:
    node = start_node(**{"safety.time_to_contact": 2.5, "safety.memory_steps": 0,
                         "safety.turn_step": 0.3, "safety.filter_window": 5,
                         "safety.filter_smooth": False, "time_step": 0.2})
    guard = node.step.guard
    assert guard.safety is not None and guard.filter is not None
    p = guard.safety.params
    assert (p.time_to_contact, p.memory_steps, p.turn_step, p.time_step) == (2.5, 0, 0.3, 0.2)
    assert (guard.filter.params.window, guard.filter.params.smooth) == (5, False)
    assert guard.filter.params.time_step == 0.2


@pytest.mark.parametrize(("overrides", "needle"), [
    ({"safety.turn_step": 0.5, "safety.max_steer": 0.3}, "turn_step"),
    ({"safety.stop_distance": 0.9}, "'safety.stop_distance' must be in [0, 0.5]"),
    ({"time_to_contact": 2.0}, "'time_to_contact' is now 'safety.time_to_contact'"),
    ({"filter_window": 5}, "'filter_window' is now 'safety.filter_window'"),
])
def test_bad_or_renamed_safety_parameters_refuse_to_start(
        start_node: Any, overrides: dict[str, Any], needle: str) -> None:
    with pytest.raises(ParameterError, match=None) as err:
        start_node(**overrides)
    assert needle in str(err.value)


def test_the_watchdog_says_its_stop_on_the_guard_topic(ros: RosHarness,
                                                       avoidance_nodes: Any) -> None:
    avoidance_nodes(sensor_timeout=0.3)
    seen = _guard_listener(ros, "watch_listener")
    probe = Probe(ros)
    probe.wait_connected()
    probe.scan_until([FREE] * 24, lambda: len(probe.cmds) >= 1, "a first command")
    ros.spin_until(lambda: any(_values(s)["rule"] == "stale_data" for s in seen), timeout=30,
                   what="stale_data on ~/guard")
    stale = next(s for s in seen if _values(s)["rule"] == "stale_data")
    assert "older than sensor_timeout" in stale.message
