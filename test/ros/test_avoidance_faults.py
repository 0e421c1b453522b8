"""The avoidance node when its inputs go wrong, and how it fits a ROS system (real DDS).

Frozen stamps, waiting for sonars that never come, a rule base that is a FIFO, a rule base
changed by setting the parameter, TwistStamped commands, /diagnostics.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import pytest
from support.avoidance_probe import Probe

from conftest import ProcessLauncher, RosHarness, exe
from fuzzy_avoid.core.constants import TIME_STEP
from fuzzy_avoid.ros.avoidance_node import WATCHDOG_PERIOD

pytestmark = pytest.mark.ros


def _start(procs: ProcessLauncher, *params: str) -> Any:
    args = [a for p in params for a in ("-p", p)]
    return procs.start([*exe("avoidance"), "--ros-args", "-p", "rule_base:=paper-initial",
                        *args], name="avoidance")


def _zero(cmd: Any) -> bool:
    return cmd.linear.x == 0.0 and cmd.angular.z == 0.0


def test_the_watchdog_looks_often_enough_to_stop_within_50_ms_of_the_timeout() -> None:
    # The stop comes at the first watchdog tick after the timeout (steady clock).
    assert WATCHDOG_PERIOD <= 0.025


@pytest.mark.parametrize("frozen", ["all", "s07"])
def test_a_frozen_stamp_stops_the_robot_and_names_the_sonar(
        ros: RosHarness, procs: ProcessLauncher, frozen: str) -> None:
    proc = _start(procs, "sensor_timeout:=0.6")
    probe = Probe(ros)
    probe.wait_connected(timeout=60.0)
    values = [1.2] * 24
    # (the first scans confirm free space: no motion until safety.filter_clear_scans)
    t = probe.scan_until(values, lambda: any(c.linear.x > 0 for c in probe.cmds),
                         "a first decision that drives", stamp=5.0)
    frozen_stamp = t
    # keep publishing: every sonar (or only s07) with the same stamp again and again
    end_cmds = len(probe.cmds)

    def published_zeros() -> int:
        return sum(1 for c in probe.cmds[end_cmds:] if _zero(c))

    deadline_spins = 0
    while published_zeros() < 2:
        t += TIME_STEP
        if frozen == "all":
            probe.scan(values, stamp=frozen_stamp)
        else:
            probe.scan(values, stamp=t, skip=[7])
            probe.scan(values, stamp=frozen_stamp, skip=[k for k in range(1, 25) if k != 7])
        ros.spin_for(0.1)
        deadline_spins += 1
        assert deadline_spins < 600, "no zero command after frozen stamps"
    first_zero = next(i for i in range(end_cmds, len(probe.cmds)) if _zero(probe.cmds[i]))
    assert all(_zero(c) for c in probe.cmds[first_zero:])
    assert proc.stop() == 0
    _, err = proc.output()
    assert "no new stamp" in err and "sensor_timeout" in err
    assert ("s07" in err) if frozen == "s07" else ("s01" in err and "s24" in err)


def test_waiting_for_sonars_is_said_once_then_every_few_seconds(
        ros_domain: int, procs: ProcessLauncher) -> None:
    import time

    proc = _start(procs)
    end = time.monotonic() + 60
    needle = "waiting for /sonar/s01..s24 (no publisher yet"
    while needle not in proc.output()[1]:
        assert proc.popen.poll() is None and time.monotonic() < end, proc.output()[1]
        time.sleep(0.2)
    assert proc.stop() == 0
    assert "the robot is not driven" in proc.output()[1]


def test_a_rule_base_that_is_a_fifo_is_refused_and_the_node_keeps_driving(
        ros: RosHarness, procs: ProcessLauncher, tmp_path: Path) -> None:
    fifo = tmp_path / "rb.json"
    os.mkfifo(fifo)
    proc = _start(procs, "sensor_timeout:=10.0")
    probe = Probe(ros)
    probe.wait_connected(timeout=60.0)
    res = probe.set_rule_base(str(fifo))
    assert not res.successful and "is a FIFO" in res.reason and "keeping" in res.reason
    probe.scan_until([1.2] * 24, lambda: any(c.linear.x > 0 for c in probe.cmds),
                     "a decision that drives")  # still driving with the running rule base
    assert proc.popen.poll() is None


def test_setting_rule_base_loads_it_and_changes_the_commands(
        ros: RosHarness, procs: ProcessLauncher, tmp_path: Path) -> None:
    import numpy as np

    from fuzzy_avoid.files.rulebase_json import load_rulebase, save_rulebase

    turned = load_rulebase("paper-initial").replace(steer=np.full(243, 0.2),
                                                    speed=np.full(243, 0.1))
    path = tmp_path / "turned.json"
    save_rulebase(turned, path)
    _start(procs, "sensor_timeout:=10.0")
    probe = Probe(ros)
    probe.wait_connected(timeout=60.0)
    t = probe.scan_until([1.2] * 24, lambda: bool(probe.cmds), "a decision")
    assert probe.cmds[0].angular.z != pytest.approx(0.2 / TIME_STEP)
    res = probe.set_rule_base(str(path))
    assert res.successful, res.reason
    n = len(probe.cmds)
    probe.scan_until([1.2] * 24, lambda: len(probe.cmds) > n + 1, "decisions", stamp=t + 1)
    assert (probe.cmds[-1].linear.x, probe.cmds[-1].angular.z) == pytest.approx(
        (0.1, 0.2 / TIME_STEP))
    bad = probe.set_rule_base(str(tmp_path / "missing.json"))
    assert not bad.successful and "missing.json" in bad.reason


def test_start_up_parameters_are_read_only(ros: RosHarness, procs: ProcessLauncher) -> None:
    _start(procs)
    probe = Probe(ros)
    probe.wait_connected(timeout=60.0)
    res = probe.set_parameter("sensor_timeout", 0.5)
    assert not res.successful and "read-only" in res.reason


def test_stamped_commands_carry_their_frame(ros: RosHarness, procs: ProcessLauncher) -> None:
    _start(procs, "stamped:=true", "frame_id:=robot1/base_link", "sensor_timeout:=10.0")
    probe = Probe(ros, stamped=True)
    probe.wait_connected(timeout=60.0)
    probe.scan_until([1.2] * 24, lambda: any(c.twist.linear.x > 0 for c in probe.stamped_cmds),
                     "a stamped command that drives")
    cmd = probe.stamped_cmds[-1]
    assert cmd.header.frame_id == "robot1/base_link" and cmd.twist.linear.x > 0
    assert cmd.header.stamp.sec > 0


def test_diagnostics_report_sonars_rule_base_and_decisions(
        ros: RosHarness, procs: ProcessLauncher) -> None:
    from diagnostic_msgs.msg import DiagnosticArray

    _start(procs, "sensor_timeout:=0.6")
    seen: list[Any] = []
    ros.node("diag_listener").create_subscription(DiagnosticArray, "/diagnostics",
                                                  seen.append, 10)
    probe = Probe(ros)
    probe.wait_connected(timeout=60.0)
    ros.spin_until(lambda: bool(seen), timeout=30, what="a /diagnostics message")
    before = {s.name: s for s in seen[-1].status}
    assert before["avoidance: sonars"].message == "no reading yet"
    assert before["avoidance: rule base"].message == "paper-initial"
    t = 1.0
    n0 = len(seen)
    while len(seen) < n0 + 3:
        probe.scan([1.2] * 24, stamp=t)
        t += TIME_STEP
        ros.spin_for(0.1)
    status = {s.name: s for s in seen[-1].status}
    assert status["avoidance: sonars"].message == "fresh"
    rate = dict((kv.key, kv.value) for kv in status["avoidance: decisions"].values)
    assert float(rate["decisions per second"]) > 0
    # the sonars stop: the sonar status turns to an error that names them
    n1 = len(seen)
    ros.spin_until(lambda: len(seen) > n1 + 1, timeout=30, what="more diagnostics")
    assert seen[-1].status[0].message.startswith("stale: s01")
