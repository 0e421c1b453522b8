"""sim_node over real DDS: topics, frames and fields, lockstep, reset, collisions, bad input.

The node runs as its own process (the real executable) in the test's ROS domain; the test
talks to it from an in-process rclpy context.
"""

from __future__ import annotations

import math
import subprocess
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from support.deadlines import scaled

from conftest import ProcessLauncher, RosHarness, exe
from fuzzy_avoid.core.constants import L_MAX, L_MIN, SONAR_FOV
from fuzzy_avoid.core.interfaces import SIM_RESET, SONAR_FRAMES, SONAR_TOPICS
from sim_node.sim import Simulator
from sim_node.world import load_world

pytestmark = pytest.mark.ros


def sim_argv(**params: Any) -> list[str]:
    args = [*exe("sim_node"), "--ros-args"]
    for key, value in params.items():
        text = str(value).lower() if isinstance(value, bool) else str(value)
        args += ["-p", f"{key}:={text}"]
    return args


def stamp_of(msg: Any) -> float:
    return msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec


def yaw_of(msg: Any) -> float:
    q = msg.pose.pose.orientation
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


class Probe:
    """Subscribes to everything sim_node publishes; groups messages into scans by stamp."""

    def __init__(self, ros: RosHarness) -> None:
        from geometry_msgs.msg import PoseWithCovarianceStamped, Twist
        from nav_msgs.msg import Odometry
        from rosgraph_msgs.msg import Clock
        from sensor_msgs.msg import Range
        from std_srvs.srv import Trigger
        from visualization_msgs.msg import MarkerArray

        from fuzzy_avoid.ros.qos import CMD_QOS, LATCHED_QOS, POSE_QOS, SENSOR_SUB_QOS

        self.ros = ros
        self.node = ros.node("sim_probe")
        self.ranges: dict[float, dict[int, Any]] = {}
        self.arrivals: list[tuple[float, int]] = []  # (stamp, sonar index) in arrival order
        self.odom: dict[float, Any] = {}
        self.bumper: dict[float, Any] = {}
        self.clock: list[float] = []
        self.markers: list[Any] = []
        for k, topic in enumerate(SONAR_TOPICS):
            self.node.create_subscription(Range, topic, lambda m, k=k: self._range(k, m),
                                          SENSOR_SUB_QOS)
        self.node.create_subscription(Odometry, "odom",
                                      lambda m: self.odom.__setitem__(stamp_of(m), m),
                                      SENSOR_SUB_QOS)
        self.node.create_subscription(Range, "bumper",
                                      lambda m: self.bumper.__setitem__(stamp_of(m), m),
                                      SENSOR_SUB_QOS)
        self.node.create_subscription(Clock, "clock",
                                      lambda m: self.clock.append(
                                          m.clock.sec + 1e-9 * m.clock.nanosec), 10)
        self.node.create_subscription(MarkerArray, "world_markers", self.markers.append,
                                      LATCHED_QOS)
        self.cmd = self.node.create_publisher(Twist, "cmd_vel", CMD_QOS)
        self.pose_pub = self.node.create_publisher(PoseWithCovarianceStamped, "initialpose",
                                                   POSE_QOS)
        self.reset_client = self.node.create_client(Trigger, SIM_RESET)
        self._Twist = Twist
        self._Pose = PoseWithCovarianceStamped
        self._Trigger = Trigger

    def _range(self, k: int, msg: Any) -> None:
        s = stamp_of(msg)
        self.ranges.setdefault(s, {})[k] = msg
        self.arrivals.append((s, k))

    def complete(self) -> list[float]:
        """Stamps with all 24 sonars, odom and bumper, in order."""
        return sorted(s for s, got in self.ranges.items()
                      if len(got) == 24 and s in self.odom and s in self.bumper)

    def wait_scans(self, n: int, timeout: float = 30.0) -> list[float]:
        self.ros.spin_until(lambda: len(self.complete()) >= n, timeout=timeout,
                            what=f"{n} complete scans from sim_node")
        return self.complete()

    def send(self, linear: float, angular: float) -> None:
        msg = self._Twist()
        msg.linear.x = linear
        msg.angular.z = angular
        self.cmd.publish(msg)

    def step(self, linear: float, angular: float) -> float:
        """Send one command and wait for the scan it produces; returns its stamp."""
        before = len(self.complete())
        self.send(linear, angular)
        return self.wait_scans(before + 1)[-1]

    def readings(self, stamp: float) -> np.ndarray:
        return np.array([self.ranges[stamp][k].range for k in range(24)])

    def pose(self, stamp: float) -> tuple[float, float, float]:
        m = self.odom[stamp]
        return m.pose.pose.position.x, m.pose.pose.position.y, yaw_of(m)

    def call_reset(self) -> Any:
        assert self.reset_client.wait_for_service(timeout_sec=20.0)
        future = self.reset_client.call_async(self._Trigger.Request())
        self.ros.spin_until(future.done, timeout=20.0, what="the reset service")
        return future.result()

    def set_pose(self, x: float, y: float, yaw: float, frame: str = "map") -> None:
        msg = self._Pose()
        msg.header.frame_id = frame
        msg.pose.pose.position.x, msg.pose.pose.position.y = x, y
        msg.pose.pose.orientation.z = math.sin(yaw / 2)
        msg.pose.pose.orientation.w = math.cos(yaw / 2)
        self.pose_pub.publish(msg)


def test_lockstep_topics_fields_stepping_reset_and_bad_commands(
        ros: RosHarness, procs: ProcessLauncher) -> None:
    world = load_world("lab_l4")
    node = procs.start(sim_argv(world="lab_l4", lockstep=True, lockstep_timeout=0.3),
                       name="sim_node")
    probe = Probe(ros)
    first = probe.wait_scans(1, timeout=60)[0]

    # -- one scan: 24 Range + odom + bumper + clock with one stamp, fields per docs/design.md
    assert first == pytest.approx(0.3)  # sim time starts at dT (0 means "unset" to ROS)
    for k in range(24):
        m = probe.ranges[first][k]
        assert m.header.frame_id == SONAR_FRAMES[k]
        assert m.radiation_type == m.ULTRASOUND
        assert m.field_of_view == pytest.approx(SONAR_FOV)
        assert (m.min_range, m.max_range) == pytest.approx((L_MIN, L_MAX))
    expected = Simulator(world).scan()
    got = probe.readings(first)
    assert np.array_equal(np.isinf(got), np.isinf(expected))
    np.testing.assert_allclose(got[np.isfinite(got)], expected[np.isfinite(got)], atol=1e-6)
    odom = probe.odom[first]
    assert (odom.header.frame_id, odom.child_frame_id) == ("odom", "base_link")
    assert probe.pose(first) == pytest.approx(tuple(world.starts["s1"]))
    bump = probe.bumper[first]
    assert bump.header.frame_id == "base_link" and bump.min_range == bump.max_range == 0.0
    assert bump.range == math.inf
    ros.spin_until(lambda: first in [round(c, 9) for c in probe.clock] or
                   any(abs(c - first) < 1e-9 for c in probe.clock), what="clock")

    # -- markers: the namespaces the teleop screen parses, exactly
    ros.spin_until(lambda: bool(probe.markers), what="world_markers")
    by_ns: dict[str, list[Any]] = {}
    for m in probe.markers[-1].markers:
        assert m.header.frame_id == "map"
        by_ns.setdefault(m.ns, []).append(m)
    (segs,) = by_ns["world_segments"]
    assert segs.type == segs.LINE_LIST
    pts = np.array([[p.x, p.y] for p in segs.points]).reshape(-1, 4)
    np.testing.assert_allclose(pts, world.segments)
    circles = sorted(by_ns["world_circles"], key=lambda m: m.id)
    assert [m.type for m in circles] == [circles[0].CYLINDER] * len(world.circles)
    for m, (cx, cy, r) in zip(circles, world.circles, strict=True):
        assert (m.pose.position.x, m.pose.position.y) == pytest.approx((cx, cy))
        assert m.scale.x == pytest.approx(2 * r) and m.scale.y == pytest.approx(2 * r)
    assert sorted(m.type for m in by_ns["robot"]) == sorted([segs.CYLINDER, segs.ARROW])
    (cones,) = by_ns["sonar_cones"]
    assert cones.type == cones.TRIANGLE_LIST and len(cones.points) == 72

    # -- no command: the same scan comes again (same stamp), nothing moves
    ros.spin_until(lambda: sum(1 for s, k in probe.arrivals if s == first and k == 7) >= 3,
                   timeout=20, what="re-published waiting scan")
    assert probe.complete() == [first]

    # -- lockstep: each command is one step of dT, eq. (19), same as the library
    ref = Simulator(world)
    stamps = [first]
    for linear, angular in [(0.3, 0.5), (0.4, -0.2), (0.2, 0.0)]:
        stamps.append(probe.step(linear, angular))
        res = ref.step(linear, angular * 0.3)
        assert probe.pose(stamps[-1]) == pytest.approx(tuple(res.pose), abs=1e-9)
        assert probe.bumper[stamps[-1]].range == math.inf
        odom = probe.odom[stamps[-1]]
        assert odom.twist.twist.linear.x == pytest.approx(linear)
        assert odom.twist.twist.angular.z == pytest.approx(angular)
    assert np.diff(stamps) == pytest.approx([0.3] * 3)

    # -- out of range: clamped; NaN: ignored with a warning, the robot stops
    before = probe.pose(stamps[-1])
    stamps.append(probe.step(5.0, 0.0))
    res = ref.step(5.0, 0.0)
    assert probe.pose(stamps[-1]) == pytest.approx(tuple(res.pose), abs=1e-9)
    assert math.dist(before[:2], probe.pose(stamps[-1])[:2]) == pytest.approx(0.5 * 0.3)
    held = probe.pose(stamps[-1])
    stamps.append(probe.step(math.nan, 0.1))
    assert probe.pose(stamps[-1]) == pytest.approx(held)
    stamps.append(probe.step(0.1, math.inf))
    assert probe.pose(stamps[-1]) == pytest.approx(held)

    # -- initialpose moves the robot (new stamp); a pose inside an obstacle is refused
    probe.set_pose(2.0, 1.0, 0.5)
    ros.spin_until(lambda: len(probe.complete()) > len(stamps), what="scan after initialpose")
    stamps = probe.complete()
    assert probe.pose(stamps[-1]) == pytest.approx((2.0, 1.0, 0.5))
    probe.set_pose(3.0, 2.5, 0.0)  # inside the pillar at (3.0, 2.5)
    probe.set_pose(2.0, 1.0, 0.5, frame="base_link")  # wrong frame
    ros.spin_for(0.5)
    assert probe.complete() == stamps

    # -- reset: back to the start pose with a new stamp
    reply = probe.call_reset()
    assert reply.success and "reset" in reply.message
    services = {name for name, _ in probe.node.get_service_names_and_types()}
    assert "/sim_node/reset" in services and "/reset" not in services  # private: ~/reset
    ros.spin_until(lambda: len(probe.complete()) > len(stamps), what="scan after reset")
    after = probe.complete()[-1]
    assert after > stamps[-1]
    assert probe.pose(after) == pytest.approx(tuple(world.starts["s1"]))

    assert node.popen.poll() is None
    assert node.stop() == 0
    out, err = node.output()
    log = out + err
    assert "NaN/inf" in log and "clamped" in log
    assert "initialpose: ignored" in log and "touches an obstacle" in log
    assert "Traceback" not in log


def test_collision_goes_to_the_bumper_and_the_log(ros: RosHarness,
                                                  procs: ProcessLauncher) -> None:
    # facing the south wall of lab_l4, rim 0.2 m from it: the 2nd step of 0.15 m collides
    start = f"1.5,0.4,{-math.pi / 2!r}"
    node = procs.start(sim_argv(world="lab_l4", lockstep=True, start=start,
                                collision_policy="stop"), name="sim_node")
    probe = Probe(ros)
    probe.wait_scans(1, timeout=60)
    s1 = probe.step(0.5, 0.0)
    s2 = probe.step(0.5, 0.0)
    assert probe.bumper[s1].range == math.inf
    assert probe.bumper[s2].range == -math.inf  # same stamp as the scan after the collision
    assert probe.pose(s2) == pytest.approx(probe.pose(s1))  # stop: stays where it was
    s3 = probe.step(0.0, 0.5)  # turning on the spot is free
    assert probe.bumper[s3].range == math.inf
    node.stop()
    out, err = node.output()
    assert "collision #1" in out + err


def test_real_time_steps_on_the_wall_clock_and_stops_without_commands(
        ros: RosHarness, procs: ProcessLauncher) -> None:
    procs.start(sim_argv(world="corridor", start="cw", time_step=0.1, cmd_timeout=0.4),
                name="sim_node")
    probe = Probe(ros)
    probe.wait_scans(3, timeout=60)
    assert not probe.clock  # no clock in real time
    still = probe.complete()
    assert probe.pose(still[-1]) == pytest.approx(probe.pose(still[0]))  # no command yet
    # drive: the robot moves up the corridor.  Judged on odom alone, the newest message: a
    # loaded machine drops sonar messages on the way to this probe (best effort), so
    # complete scans become rare while the robot drives on.
    y0 = probe.pose(still[-1])[1]

    def newest() -> float:
        return max(probe.odom)

    deadline = time.monotonic() + scaled(30)
    while probe.pose(newest())[1] < y0 + 0.1:
        assert time.monotonic() < deadline, "robot did not move"
        probe.send(0.3, 0.0)
        ros.spin_for(0.05)
    assert abs(newest() - time.time()) < scaled(30)  # stamped with the wall clock, not sim time
    # stop sending: after cmd_timeout the robot stops
    ros.spin_until(lambda: probe.odom[newest()].twist.twist.linear.x == 0.0,
                   timeout=20, what="stop after cmd_timeout")
    stopped = newest()
    ros.spin_until(lambda: newest() > stopped, what="the next odom")
    assert probe.pose(newest()) == pytest.approx(probe.pose(stopped))


@pytest.mark.parametrize(
    ("params", "message"),
    [
        ({"world": "nowhere"}, "parameter 'world': unknown world 'nowhere'"),
        ({"time_step": -0.3}, "parameter 'time_step' must be in [0.05, 2], got -0.3"),
        ({"collision_policy": "bounce"}, "parameter 'collision_policy' must be one of"),
        ({"start": "s9", "world": "lab_l4"}, "world 'lab_l4' has no start named 's9'"),
        ({"start": "1,2", "world": "lab_l4"}, "parameter 'start' must be a start name"),
        ({"start": "3.0,2.5,0", "world": "lab_l4"}, "touches an obstacle"),
        ({"noise": -1.0}, "parameter 'noise' must be in [0, 1], got -1.0"),
        ({"noise": 1e308}, "parameter 'noise' must be in [0, 1], got 1e+308"),
        ({"lockstep": "maybe"}, "parameter 'lockstep' must be true or false"),
    ],
)
def test_bad_parameters_exit_1_with_one_line(params: dict[str, Any], message: str,
                                             ros_domain: int, tmp_path: Path) -> None:
    res = subprocess.run(sim_argv(**params), capture_output=True, text=True, timeout=60)
    assert res.returncode == 1, res
    assert "Traceback" not in res.stderr
    lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("sim_node: error: "), res.stderr
    assert message in lines[0]


def test_bad_world_file_names_the_file_and_field(ros_domain: int, tmp_path: Path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("bounds: [0, 0, 3, 3]\ncircles: [[1, 1, 0]]\n"
                   "starts: {s: {x: 2.5, y: 2.5, theta: 0}}\n")
    res = subprocess.run(sim_argv(world=str(bad)), capture_output=True, text=True, timeout=60)
    assert res.returncode == 1
    assert f"{bad}: circles[0].r: must be > 0" in res.stderr and "Traceback" not in res.stderr
