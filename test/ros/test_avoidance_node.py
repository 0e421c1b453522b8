"""The `avoidance` node over real DDS: scans in, cmd_vel out, watchdog, reload, navigation.

Most tests run the node in the test process (its own rclpy context, messages still go
through DDS); the ones about start-up errors, the watchdog's warning and a clean exit run
it as a separate process.  Expected commands are computed independently with
``group_distances`` + ``RuleBase.infer`` and compared exactly (float64 crosses CDR intact),
so the node runs with ``safety:=false`` here (the paper's method as published); the guarded
path the node ships is tested in test_avoidance_safety.py.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from support.avoidance_probe import Probe, expected_command

from conftest import ProcessLauncher, RosHarness, exe
from fuzzy_avoid.core.constants import TIME_STEP
from fuzzy_avoid.core.sensing import group_distances

pytestmark = pytest.mark.ros


@pytest.fixture
def rulebase_io() -> Any:
    from fuzzy_avoid.files import rulebase_json as rulebase_io

    return rulebase_io


@pytest.fixture
def start_node(avoidance_nodes: Callable[..., Any]) -> Callable[..., Any]:
    """An in-process avoidance node with this module's defaults; overrides win."""
    return partial(avoidance_nodes, rule_base="paper-initial", sensor_timeout=10.0,
                   safety=False)


def _scan_values(rng: np.random.Generator) -> list[float]:
    return rng.uniform(0.05, 2.5, 24).tolist()


def test_one_cmd_vel_per_complete_scan(ros: RosHarness, start_node: Any,
                                       rulebase_io: Any) -> None:
    node = start_node()
    probe = Probe(ros)
    probe.wait_connected()
    rb = rulebase_io.load_rulebase("paper-initial")
    rng = np.random.default_rng(1)
    for i in range(5):
        values = _scan_values(rng)
        probe.scan(values, stamp=1.0 + i * TIME_STEP)
        probe.wait_cmds(i + 1)
        lin, ang = expected_command(rb, values)
        assert probe.cmds[i].linear.x == pytest.approx(lin, abs=1e-12)
        assert probe.cmds[i].angular.z == pytest.approx(ang, abs=1e-12)
        assert probe.cmds[i].linear.y == probe.cmds[i].angular.x == 0.0
    # The lockstep simulator re-publishes a waiting scan with its stamp: no second answer.
    probe.scan(values, stamp=1.0 + 4 * TIME_STEP)
    ros.spin_for(0.5)
    assert len(probe.cmds) == 5
    # Half a scan is no scan.
    probe.scan(values, stamp=9.0, skip=range(13, 25))
    ros.spin_for(0.5)
    assert len(probe.cmds) == 5
    probe.scan(values, stamp=9.0, skip=range(1, 13))
    probe.wait_cmds(6)
    assert node.decisions == 6


def test_rep117_values_and_unusable_groups(ros: RosHarness, start_node: Any,
                                           rulebase_io: Any) -> None:
    start_node()
    probe = Probe(ros)
    probe.wait_connected()
    rb = rulebase_io.load_rulebase("paper-initial")
    cases = [
        [math.inf] * 24,  # nothing in range anywhere
        [-math.inf] * 3 + [math.inf] * 21,  # group 1 blocked
        [math.nan] * 3 + [1.0] * 21,  # group 1 unusable -> very near
        [math.nan, 2.0, math.nan] + [math.inf] * 21,  # one usable reading suffices
        [math.nan] * 24,  # all unusable: every group very near
    ]
    for i, values in enumerate(cases):
        probe.scan(values, stamp=10.0 + i)
        probe.wait_cmds(i + 1)
        lin, ang = expected_command(rb, values)
        assert (probe.cmds[i].linear.x, probe.cmds[i].angular.z) == pytest.approx((lin, ang))
    d_all_nan, _ = group_distances(np.full(24, np.nan), unusable="very_near")
    assert np.allclose(d_all_nan, 0.30)
    # the NaN group reads as very near, i.e. the same as a blocked group
    assert probe.cmds[2].angular.z == pytest.approx(
        expected_command(rb, [-math.inf] * 3 + [1.0] * 21)[1])


def test_fuzzed_range_content_never_breaks_the_node(ros: RosHarness, start_node: Any,
                                                    rulebase_io: Any) -> None:
    node = start_node()
    probe = Probe(ros)
    probe.wait_connected()
    rb = rulebase_io.load_rulebase("paper-initial")
    rng = np.random.default_rng(12345)
    f32max = float(np.finfo(np.float32).max)
    pool = [math.nan, math.inf, -math.inf, 0.0, -0.0, -1.0, -f32max, f32max, 1e-38, 1e-45,
            0.1, 0.0999, 2.1, 2.1001, 1e6, -1e-6]
    frames = ["", "base_link", "sonar_99", "ñ" * 50, "x" * 300]
    n = 60
    stamp = 100.0
    for i in range(n):
        kind = rng.integers(3)
        if kind == 0:
            values = [pool[j] for j in rng.integers(len(pool), size=24)]
        elif kind == 1:
            values = rng.uniform(-3.0, 5.0, 24).tolist()
        else:
            values = (rng.standard_normal(24) * 10.0 ** rng.integers(-5, 30)).tolist()
        values = [float(np.float32(v)) for v in values]  # what a Range can carry
        bad_frames = [frames[j] for j in rng.integers(len(frames), size=24)] if i % 3 else None
        # stamps that advance, now and then by a great leap (stamps that step back or
        # repeat with other values are two publishers: test_avoidance_faults.py)
        stamp += float(rng.integers(1, 2**20)) + 0.5 if i % 7 == 0 else TIME_STEP
        probe.scan(values, stamp=stamp, frames=bad_frames)
        probe.wait_cmds(i + 1)
        lin, ang = expected_command(rb, values)
        got = probe.cmds[i]
        assert math.isfinite(got.linear.x) and math.isfinite(got.angular.z)
        assert (got.linear.x, got.angular.z) == pytest.approx((lin, ang), abs=1e-12)
    assert node.decisions == n
    # stamps anywhere (forward, back, on the node's clock or not): still no exception, and
    # every command either the rule base's or a stop
    for i in range(12):
        values = [float(np.float32(v)) for v in rng.uniform(-3.0, 5.0, 24)]
        probe.scan(values, stamp=float(rng.integers(0, 2**31 - 1)) + 0.25)
        probe.wait_cmds(n + i + 1)
        got = probe.cmds[n + i]
        lin, ang = expected_command(rb, values)
        assert (got.linear.x, got.angular.z) in ((0.0, 0.0), pytest.approx((lin, ang)))


def test_reload_good_and_bad_files(ros: RosHarness, start_node: Any, rulebase_io: Any,
                                   tmp_path: Path) -> None:
    base = rulebase_io.load_rulebase("paper-initial")
    path = tmp_path / "rb.json"
    rulebase_io.save_rulebase(base, path)
    start_node(rule_base=str(path))
    probe = Probe(ros)
    probe.wait_connected()
    values = [1.0] * 24
    probe.scan(values, stamp=1.0)
    probe.wait_cmds(1)
    assert probe.cmds[0].angular.z == pytest.approx(expected_command(base, values)[1])

    turned = base.replace(steer=np.full(243, 0.2), speed=np.full(243, 0.1))
    rulebase_io.save_rulebase(turned, path)
    res = probe.call_reload()
    assert res.success, res.message
    services = {name for name, _ in probe.node.get_service_names_and_types()}
    assert "/avoidance/reload" in services and "/reload" not in services  # private: ~/reload
    probe.scan(values, stamp=2.0)
    probe.wait_cmds(2)
    assert (probe.cmds[1].linear.x, probe.cmds[1].angular.z) == pytest.approx(
        (0.1, 0.2 / TIME_STEP))

    path.write_text('{"format": "fuzzy_avoid.rulebase", "breakpoints": [1, 2')  # truncated
    res = probe.call_reload()
    assert not res.success
    assert str(path) in res.message and "keeping" in res.message
    probe.scan(values, stamp=3.0)
    probe.wait_cmds(3)
    assert (probe.cmds[2].linear.x, probe.cmds[2].angular.z) == pytest.approx(
        (0.1, 0.2 / TIME_STEP))  # the running rule base was kept


def navigating(ros: RosHarness, start_node: Any, goal_xy: tuple[float, float]) -> tuple[Any, Probe]:
    """An avoidance node with goal ``goal_xy`` (frame map) and the robot at the origin
    facing +y, both received; and the probe that plays the robot."""
    node = start_node(goal_tolerance=0.2)
    probe = Probe(ros)
    probe.wait_connected()
    ros.spin_until(lambda: probe.goal_pub.get_subscription_count() > 0, what="goal sub")
    probe.odom(0.0, 0.0, math.pi / 2)
    goal = probe.PoseStamped()
    goal.header.frame_id = "map"
    goal.pose.position.x, goal.pose.position.y = goal_xy
    probe.goal_pub.publish(goal)
    ros.spin_until(lambda: node.tracker.goal is not None and node.tracker.pose is not None,
                   what="goal+odom")
    return node, probe


def test_navigation_to_a_goal_and_arrival(ros: RosHarness, start_node: Any,
                                          rulebase_io: Any) -> None:
    node, probe = navigating(ros, start_node, (2.0, 0.2))  # facing +y, the goal to the right
    free = [math.inf] * 24
    probe.scan(free, stamp=1.0)
    probe.wait_cmds(1)
    # Goal direction free all the way: pure goal seeking, turning right at the 30° limit.
    assert probe.cmds[0].angular.z == pytest.approx(-math.radians(30) / TIME_STEP)
    assert probe.cmds[0].linear.x == pytest.approx(0.15)
    probe.odom(1.9, 0.1, 0.0)
    ros.spin_until(lambda: node.tracker.pose is not None and node.tracker.pose[0] > 1.0,
                   what="new odom")
    probe.scan(free, stamp=2.0)
    probe.wait_cmds(2)
    assert probe.cmds[1].linear.x == 0.0 and probe.cmds[1].angular.z == 0.0
    ros.spin_until(lambda: bool(probe.reached), what="goal_reached")
    assert (probe.reached[0].pose.position.x, probe.reached[0].pose.position.y) == (2.0, 0.2)
    # It stays stopped at the goal until a new goal comes.
    probe.scan(free, stamp=3.0)
    probe.wait_cmds(3)
    assert probe.cmds[2].linear.x == 0.0


def test_a_scan_is_decided_with_the_pose_published_with_it(ros: RosHarness,
                                                            start_node: Any) -> None:
    # A simulator publishes odom and then the 24 sonars of one stamp.  When they are all
    # waiting at once, the decision must use that odom, not the previous pose: a one-step
    # lag makes goal seeking overshoot and zigzag.
    _node, probe = navigating(ros, start_node, (3.0, 0.0))  # facing +y, the goal to the right
    # Now facing the goal, and the scan taken there: all sent before the node spins.
    probe.odom(0.0, 0.0, 0.0)
    probe.scan([math.inf] * 24, stamp=1.0)
    time.sleep(0.5)
    probe.wait_cmds(1)
    assert probe.cmds[0].angular.z == pytest.approx(0.0, abs=1e-9)  # not the -30° of +y


def test_goal_in_unknown_frame_is_ignored(ros: RosHarness, start_node: Any) -> None:
    node = start_node()
    probe = Probe(ros)
    probe.wait_connected()
    ros.spin_until(lambda: probe.goal_pub.get_subscription_count() > 0, what="goal sub")
    goal = probe.PoseStamped()
    goal.header.frame_id = "camera"
    goal.pose.position.x = 1.0
    probe.goal_pub.publish(goal)
    ros.spin_for(0.5)
    assert node.tracker.goal is None


# ---------------------------------------------------------------- as a separate process


def _run_avoidance(*params: str, timeout: float = 60.0) -> Any:
    import subprocess

    args = [a for p in params for a in ("-p", p)]
    return subprocess.run([*exe("avoidance"), "--ros-args", *args],
                          capture_output=True, text=True, timeout=timeout)


@pytest.mark.parametrize(
    ("param", "needle"),
    [
        ("sensor_timeout:=-1.0", "sensor_timeout"),
        ("time_step:=0.0", "time_step"),
        ("goal_tolerance:=nan", "goal_tolerance"),
        ("sensor_timeout:=fast", "sensor_timeout"),
        ("time_step:=0.001", "parameter 'time_step' must be in [0.05, 2], got 0.001"),
        ("sensor_timeout:=1e308", "parameter 'sensor_timeout' must be in [0.05, 10]"),
        ("rule_base:=/nonexistent/rb.json", "/nonexistent/rb.json"),
    ],
)
def test_bad_parameters_exit_1_with_one_line(ros_domain: int, param: str, needle: str) -> None:
    res = _run_avoidance(param)
    assert res.returncode == 1, (res.stdout, res.stderr)
    lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and needle in lines[0] and lines[0].startswith("avoidance: error:")
    assert "Traceback" not in res.stderr


def test_process_watchdog_stops_warns_and_resumes(ros: RosHarness,
                                                  procs: ProcessLauncher) -> None:
    proc = procs.start([*exe("avoidance"), "--ros-args", "-p", "rule_base:=paper-initial",
                        "-p", "sensor_timeout:=0.6"], name="avoidance")
    probe = Probe(ros)
    probe.wait_connected(timeout=30.0)
    values = [1.2] * 24
    t = 1.0

    def feed_until(condition: Callable[[], bool], what: str, skip: Sequence[int] = (),
                   timeout: float = 60.0) -> None:
        """Publish a scan every 0.1 s (sonars in ``skip`` silent) until ``condition``."""
        nonlocal t
        end = time.monotonic() + timeout
        while not condition():
            assert time.monotonic() < end, f"timed out after {timeout} s waiting for {what}"
            probe.scan(values, stamp=t, skip=skip)
            t += TIME_STEP
            ros.spin_for(0.1)

    # free space is confirmed first (safety.filter_clear_scans scans without motion)
    feed_until(lambda: sum(c.linear.x > 0 for c in probe.cmds) >= 3, "three decisions")
    moving = next(i for i, c in enumerate(probe.cmds) if c.linear.x > 0)
    assert moving <= 2 and all(c.linear.x > 0 for c in probe.cmds[moving:])
    # Sonar 5 goes silent: no scan is complete, so after any late answer to the scans
    # before, only the watchdog's zero Twists may follow -- repeated while it lasts.
    fresh = len(probe.cmds)

    def zeros_after(start: int) -> list[int]:
        return [i for i in range(start, len(probe.cmds))
                if probe.cmds[i].linear.x == 0.0 and probe.cmds[i].angular.z == 0.0]

    feed_until(lambda: len(zeros_after(fresh)) >= 2, "the watchdog's zero Twists", skip=[5])
    first_zero = zeros_after(fresh)[0]
    assert all(c.linear.x > 0 for c in probe.cmds[fresh:first_zero])  # late answers
    assert zeros_after(first_zero) == list(range(first_zero, len(probe.cmds)))
    stopped = len(probe.cmds)
    feed_until(lambda: any(c.linear.x > 0 for c in probe.cmds[stopped:]), "the robot resuming")
    assert proc.stop() == 0
    _, err = proc.output()
    assert "s05" in err and "sensor_timeout" in err and "resuming" in err
    assert "Traceback" not in err
