"""Issue 20, the sonar rows of its table, over real DDS: the guard holds under the faults
real sonar rings and the systems around them have.

Each test is one row, tried as an attacker would: sim_node counts the contacts where a
simulator is needed, a relay between it and the node delays or rewrites readings, a second
publisher writes on sonar topics, a probe stamps readings on the node's clock.  The node
runs at its defaults (the ``default`` rule base, the guard on) unless said.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from support.avoidance_probe import Probe
from support.fault_rig import Intruder, Relay, Watch, start_sim

from conftest import ProcessLauncher, RosHarness
from fuzzy_avoid.core.constants import TIME_STEP
from fuzzy_avoid.files.rulebase_json import load_rulebase, save_rulebase

pytestmark = pytest.mark.ros

FREE = 2.3
TIMEOUT = round(3 * TIME_STEP, 6)  # sensor_timeout at its default


def _full_speed_ahead(tmp_path: Path) -> str:
    """A rule base that says full speed straight ahead whatever it sees."""
    rb = load_rulebase("paper-initial").replace(speed=np.full(243, 0.5), steer=np.zeros(243))
    path = tmp_path / "full_speed_ahead.json"
    save_rulebase(rb, path)
    return str(path)


def _diagnostic(seen: list[Any], name: str) -> Any:
    for msg in reversed(seen):
        for status in msg.status:
            if status.name == name:
                return status
    return None


def _listen_diagnostics(ros: RosHarness) -> list[Any]:
    from diagnostic_msgs.msg import DiagnosticArray

    seen: list[Any] = []
    ros.node("diag_listener").create_subscription(DiagnosticArray, "/diagnostics",
                                                  seen.append, 10)
    return seen


# -- row 1: 15 front sonars delivered 4 s late with their real stamps ------------------------


def test_front_sonars_delivered_late_never_drive_the_robot(
        ros: RosHarness, procs: ProcessLauncher, avoidance_nodes: Callable[..., Any]) -> None:
    """A relay holds s01-s15 back 4 s, stamps untouched (sim_node in real time stamps with
    the wall clock, the node's clock).  It used to drive on the old front: 7 collisions in
    60 s.  Now the late sonars are unusable and a blind front is a blocked front."""
    late = {"on": False}
    relay = Relay(ros, delay=lambda k: 4.0 if late["on"] and k < 15 else 0.0)
    watch = Watch(ros)
    node = avoidance_nodes(sonar_prefix="relay")
    start_sim(procs, "rooms", lockstep=False)
    ros.spin_until(lambda: len(watch.forward_since(0.0)) >= 5, timeout=90,
                   what="the robot driving on fresh readings")
    late["on"] = True
    began = time.monotonic()
    ros.spin_until(lambda: time.monotonic() > began + 10.0, timeout=60, what="10 s late")
    assert relay.pubs  # (the relay ran)
    # within sensor_timeout the late front has stopped every forward command (first by
    # the silence, then by the old stamps); the robot turns in place or stands
    assert watch.forward_since(began + TIMEOUT + 0.3) == []
    assert watch.collisions == 0
    assert any(k <= 15 for k in node.unusable), node.unusable  # said by its stamps


# -- row 2: stamps old, flipping, 23 stale, in the future ------------------------------------


def _stamp_case(case: str, k: int, now: float, start: float) -> float:
    """Sonar k's (1-based) stamp at wall time ``now`` in each case; the rest are fresh."""
    if case == "old" and k == 8:
        return now - 5.0  # 5 s old, but advancing
    if case == "flip" and k == 8:
        return start if int((now - start) / TIME_STEP) % 2 == 0 else start + TIME_STEP
    if case == "23_stale" and k != 20:
        return now - 5.0
    if case == "future" and k == 8:
        return now + 30.0
    return now


@pytest.mark.parametrize("case", ["old", "flip", "23_stale", "future"])
def test_a_sonar_whose_stamps_are_wrong_is_unusable_and_named(
        ros: RosHarness, avoidance_nodes: Callable[..., Any], case: str,
        capfd: pytest.CaptureFixture[str]) -> None:
    """Stamps on the node's clock (system time here): one sonar's 5 s old but advancing,
    one flipping between two frozen stamps, 23 of 24 stale, one 30 s in the future.  It
    used to keep driving at 0.15 m/s without a word (only the newest stamp's age was
    checked).  Now that sonar is unusable -- s08 looks ahead: no forward command -- and
    the log and /diagnostics name it."""
    node = avoidance_nodes()
    seen = _listen_diagnostics(ros)
    probe = Probe(ros)
    probe.wait_connected()
    start = time.time()
    end = time.monotonic() + 4.0
    while time.monotonic() < end:
        now = time.time()
        for k in range(1, 25):
            probe.scan([FREE] * 24, stamp=_stamp_case(case, k, now, start),
                       skip=[j for j in range(1, 25) if j != k])
        ros.spin_for(0.1)
    ros.spin_until(lambda: bool(probe.cmds), timeout=30, what="decisions")
    late = [c.linear.x for c in probe.cmds[int(len(probe.cmds) * 0.4):]]
    assert late and all(v <= 0.0 for v in late), late
    named = {"old": "s08", "flip": "s08", "23_stale": "s07", "future": "s08"}[case]
    ros.spin_until(lambda: (s := _diagnostic(seen, "avoidance: sonars")) is not None
                   and named in s.message, timeout=30, what=f"/diagnostics naming {named}")
    status = _diagnostic(seen, "avoidance: sonars")
    assert "unusable" in status.message or "stale" in status.message, status.message
    err = capfd.readouterr().err
    assert named in err and ("unusable" in err or "sensor_timeout" in err)
    if case == "future":
        assert "ahead of the clock" in err
    if case == "23_stale":
        assert set(node.unusable) == set(range(1, 25)) - {20}, node.unusable


# -- row 3: the front flaps between -inf and +inf --------------------------------------------


@pytest.mark.parametrize("world", ["rooms", "corridor"])
def test_a_flapping_front_never_lets_a_full_speed_rule_base_forward(
        ros: RosHarness, procs: ProcessLauncher, avoidance_nodes: Callable[..., Any],
        tmp_path: Path, world: str) -> None:
    """s05-s11 alternate -inf / +inf every scan (a relay rewrites them by stamp), behind a
    rule base that says full speed ahead; sim_node in lockstep.  It used to go forward on
    every +inf scan and never turned: 48-174 collisions.  Danger needs no confirmation,
    only free space does: never forward, 0 collisions, and it turns."""

    def flap(k: int, msg: Any) -> Any:
        if 4 <= k <= 10:
            step = round((msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9) / TIME_STEP)
            msg.range = -math.inf if step % 2 == 0 else math.inf
        return msg

    Relay(ros, rewrite=flap)
    watch = Watch(ros)
    avoidance_nodes(rule_base=_full_speed_ahead(tmp_path), sonar_prefix="relay")
    start_sim(procs, world, lockstep=True)
    watch.run_steps(200)
    assert watch.collisions == 0
    assert watch.forward_since(0.0) == []
    assert sum(abs(c.angular.z) * TIME_STEP for _, c in watch.cmds) > math.pi  # it turned


# -- row 4: a second publisher on s05-s11 -----------------------------------------------------


def test_a_second_publisher_on_front_sonars_is_said_once_and_not_believed(
        ros: RosHarness, procs: ProcessLauncher, avoidance_nodes: Callable[..., Any],
        tmp_path: Path, capfd: pytest.CaptureFixture[str]) -> None:
    """Another node answers every reading of s05-s11 with +inf under the same stamp, behind
    the full-speed rule base.  It used to be believed half the time: 48-90 collisions, no
    warning.  Now the conflict is detected, said once per sonar, and the sonar unusable."""
    watch = Watch(ros)
    intruder = Intruder(ros, range(5, 12), math.inf)
    seen = _listen_diagnostics(ros)
    avoidance_nodes(rule_base=_full_speed_ahead(tmp_path))
    start_sim(procs, "rooms", lockstep=True)
    watch.run_steps(200)
    assert intruder.sent > 100
    assert watch.collisions == 0
    late = [c.linear.x for _, c in watch.cmds[20:]]
    assert late and max(late) <= 0.0
    ros.spin_until(lambda: (s := _diagnostic(seen, "avoidance: sonars")) is not None
                   and "two publishers" in s.message, timeout=30,
                   what="/diagnostics naming the contested sonars")
    err = capfd.readouterr().err
    for k in range(5, 12):
        assert err.count(f"/sonar/s{k:02d}: readings from two publishers") == 1, k


# -- row 6: an obstacle appears 5 cm ahead, LaserScan input ------------------------------------


def test_an_obstacle_appearing_close_ahead_of_a_lidar_stops_the_next_command(
        ros: RosHarness, avoidance_nodes: Callable[..., Any]) -> None:
    """input:=scan; after free scans an obstacle appears 5 cm ahead of the rim for 8
    scans.  It used to go on at 0.132 m/s for two more scans (8 cm) before the stop: the
    fast view needed two scans of three.  Now the very next command does not go forward."""
    from geometry_msgs.msg import Twist
    from sensor_msgs.msg import LaserScan

    from fuzzy_avoid.ros.qos import CMD_QOS, SENSOR_PUB_QOS

    avoidance_nodes(input="scan", sensor_timeout=10.0)
    side = ros.node("lidar")
    pub = side.create_publisher(LaserScan, "scan", SENSOR_PUB_QOS)
    cmds: list[Any] = []
    side.create_subscription(Twist, "cmd_vel", cmds.append, CMD_QOS)
    ros.spin_until(lambda: pub.get_subscription_count() > 0, timeout=60,
                   what="the node's scan subscription")
    beams = 360
    a = -math.pi + 2 * math.pi / beams * np.arange(beams)

    def publish(ranges: np.ndarray) -> None:
        msg = LaserScan(angle_min=-math.pi, angle_max=float(a[-1]),
                        angle_increment=2 * math.pi / beams, range_min=0.05, range_max=8.0)
        msg.header.stamp = side.get_clock().now().to_msg()
        msg.header.frame_id = "base_link"
        msg.ranges = [float(r) for r in ranges]
        pub.publish(msg)

    free = np.full(beams, 3.0)
    end = time.monotonic() + 60
    while sum(c.linear.x > 0.1 for c in cmds) < 3:
        assert time.monotonic() < end, "no forward command on free scans"
        publish(free)
        ros.spin_for(0.1)
    # a box face 0.25 m ahead of the centre: 5 cm from the rim
    close = np.where(np.abs(a) < math.radians(40), 0.25 / np.maximum(np.cos(a), 0.5), free)
    for i in range(8):
        n = len(cmds)
        publish(close)
        ros.spin_until(lambda n=n: len(cmds) > n, timeout=30, what="the answer to the scan")
        assert cmds[-1].linear.x <= 0.0, (i, cmds[-1].linear.x)
