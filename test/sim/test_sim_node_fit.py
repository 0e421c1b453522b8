"""sim_node in a robot's ROS system, over real DDS: TwistStamped, /clock under a namespace,
use_sim_time in both modes, the LaserScan, read-only start-up parameters, TF.

Each sim_node is the real executable in the test's own ROS domain; the test talks to it
from an in-process rclpy context and waits on conditions, never on fixed sleeps.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np
import pytest

from conftest import ProcessLauncher, RosHarness, exe
from fuzzy_avoid.core.constants import TIME_STEP
from fuzzy_avoid.core.interfaces import SONAR_TOPICS
from fuzzy_avoid.core.laserscan import scan_to_sonar
from sim_node.frames import odom_transform, static_transforms
from sim_node.lidar import laser_ranges
from sim_node.sim import Simulator
from sim_node.world import load_world

pytestmark = pytest.mark.ros


def sim_argv(*extra: str, **params: Any) -> list[str]:
    args = [*exe("sim_node"), "--ros-args", *extra]
    for key, value in params.items():
        text = str(value).lower() if isinstance(value, bool) else str(value)
        args += ["-p", f"{key}:={text}"]
    return args


def seconds(stamp: Any) -> float:
    return stamp.sec + 1e-9 * stamp.nanosec


class Listener:
    """Sonar s08, odom, /clock and scan of one sim_node, by stamp (ns: its namespace)."""

    def __init__(self, ros: RosHarness, ns: str = "") -> None:
        from nav_msgs.msg import Odometry
        from rosgraph_msgs.msg import Clock
        from sensor_msgs.msg import LaserScan, Range

        from fuzzy_avoid.ros.qos import SENSOR_SUB_QOS

        self.ros = ros
        self.node = ros.node("fit_probe")
        self.sonar: dict[float, list[Any]] = {}
        self.odom: dict[float, Any] = {}
        self.clock: list[float] = []
        self.scan: dict[float, Any] = {}
        self.ranges: dict[float, dict[int, float]] = {}
        for k, topic in enumerate(SONAR_TOPICS):
            self.node.create_subscription(Range, f"{ns}{topic}",
                                          lambda m, k=k: self._range(k, m), SENSOR_SUB_QOS)
        self.node.create_subscription(Odometry, f"{ns}odom",
                                      lambda m: self.odom.__setitem__(seconds(m.header.stamp),
                                                                      m), SENSOR_SUB_QOS)
        self.node.create_subscription(LaserScan, f"{ns}scan",
                                      lambda m: self.scan.__setitem__(seconds(m.header.stamp),
                                                                      m), SENSOR_SUB_QOS)
        self.node.create_subscription(Clock, "/clock",
                                      lambda m: self.clock.append(seconds(m.clock)), 10)

    def _range(self, k: int, msg: Any) -> None:
        s = seconds(msg.header.stamp)
        self.ranges.setdefault(s, {})[k] = msg.range
        if k == 7:
            self.sonar.setdefault(s, []).append(msg)

    def complete(self) -> list[float]:
        return sorted(s for s, got in self.ranges.items() if len(got) == 24 and s in self.odom)

    def wait_scans(self, n: int, timeout: float = 60.0) -> list[float]:
        self.ros.spin_until(lambda: len(self.complete()) >= n, timeout=timeout,
                            what=f"{n} complete scans from sim_node")
        return self.complete()

    def readings(self, stamp: float) -> np.ndarray:
        return np.array([self.ranges[stamp][k] for k in range(24)])

    def pose(self, stamp: float) -> tuple[float, float]:
        p = self.odom[stamp].pose.pose.position
        return p.x, p.y


def output_has(proc: Any, text: str) -> bool:
    out, err = proc.output()
    return text in out or text in err


def test_stamped_cmd_vel_steps_the_robot_and_a_twist_publisher_is_named(
        ros: RosHarness, procs: ProcessLauncher) -> None:
    from geometry_msgs.msg import Twist, TwistStamped

    from fuzzy_avoid.ros.qos import CMD_QOS

    proc = procs.start(sim_argv(world="lab_l4", lockstep=True, stamped=True), name="sim_node")
    probe = Listener(ros)
    first = probe.wait_scans(1)[0]
    ros.spin_until(lambda: bool(probe.node.get_subscriptions_info_by_topic("/cmd_vel")),
                   what="sim_node's cmd_vel subscription")
    subs = probe.node.get_subscriptions_info_by_topic("/cmd_vel")
    assert [s.topic_type for s in subs] == ["geometry_msgs/msg/TwistStamped"]

    pub = probe.node.create_publisher(TwistStamped, "cmd_vel", CMD_QOS)
    ros.spin_until(lambda: pub.get_subscription_count() > 0, what="a matched subscriber")
    msg = TwistStamped()
    msg.header.frame_id = "base_link"
    msg.twist.linear.x, msg.twist.angular.z = 0.3, 0.5
    pub.publish(msg)
    stamps = probe.wait_scans(2)
    ref = Simulator(load_world("lab_l4"))
    res = ref.step(0.3, 0.5 * TIME_STEP)
    assert stamps[1] - first == pytest.approx(TIME_STEP)
    assert probe.pose(stamps[1]) == pytest.approx((res.pose.x, res.pose.y), abs=1e-9)

    # a Twist publisher on the same topic never matches: sim_node says so, naming it (from
    # a context of its own: one DDS participant refuses two types on one topic)
    other = RosHarness(ros.domain)
    try:
        other.node("twist_driver").create_publisher(Twist, "cmd_vel", CMD_QOS)
        ros.spin_until(lambda: output_has(proc, "node /twist_driver publishes "
                                          "geometry_msgs/msg/Twist, but this sim_node "
                                          "subscribes geometry_msgs/msg/TwistStamped"),
                       what="the wrong-type warning")
    finally:
        other.close()


def test_a_namespaced_sim_node_publishes_the_absolute_clock(
        ros: RosHarness, procs: ProcessLauncher) -> None:
    procs.start(sim_argv("-r", "__ns:=/robot1", world="lab_l4", lockstep=True,
                         lockstep_timeout=0.3), name="sim_node")
    probe = Listener(ros, ns="/robot1/")
    first = probe.wait_scans(1)[0]
    assert first == pytest.approx(TIME_STEP)
    ros.spin_until(lambda: any(abs(c - first) < 1e-9 for c in probe.clock),
                   what="the scan's stamp on /clock")
    graph = dict(probe.node.get_topic_names_and_types())
    assert "/clock" in graph and "/robot1/clock" not in graph
    assert "/robot1/sonar/s01" in graph and "/sonar/s01" not in graph


def test_real_time_on_use_sim_time_is_the_clock(ros: RosHarness,
                                                 procs: ProcessLauncher) -> None:
    # real time with use_sim_time: sim_node steps on the wall clock, stamps with sim time
    # (dT per step, from dT) and publishes /clock for the nodes that follow it
    procs.start(sim_argv(world="lab_l4", use_sim_time=True), name="sim_node")
    probe = Listener(ros)
    stamps = probe.wait_scans(4)
    steps = np.array(stamps) / TIME_STEP  # the first scans may go out before discovery
    np.testing.assert_allclose(steps, np.round(steps), atol=1e-6)
    assert steps.min() >= 1.0 - 1e-6 and stamps[-1] < 1000.0
    np.testing.assert_allclose(np.diff(stamps[-3:]), TIME_STEP, atol=1e-9)
    ros.spin_until(lambda: any(abs(c - stamps[3]) < 1e-9 for c in probe.clock),
                   what="/clock carrying the stamps")


def test_lockstep_on_use_sim_time_still_repeats_the_waiting_scan(
        ros: RosHarness, procs: ProcessLauncher) -> None:
    # the re-publish timer must not run on the node's (sim) clock, which stands still
    # while sim_node waits for a command
    procs.start(sim_argv(world="lab_l4", lockstep=True, use_sim_time=True,
                         lockstep_timeout=0.2), name="sim_node")
    probe = Listener(ros)
    first = probe.wait_scans(1)[0]
    ros.spin_until(lambda: len(probe.sonar.get(first, [])) >= 3, what="the scan repeated")
    assert probe.complete() == [first]


def test_real_time_default_wall_stamps_no_clock_read_only_world_and_tf(
        ros: RosHarness, procs: ProcessLauncher) -> None:
    from rcl_interfaces.srv import GetParameters, SetParameters
    from rclpy.parameter import Parameter

    proc = procs.start(sim_argv(world="lab_l4"), name="sim_node")
    probe = Listener(ros)
    stamps = probe.wait_scans(2)
    assert abs(stamps[-1] - time.time()) < 60.0  # wall time, not sim time
    assert probe.node.count_publishers("/clock") == 0

    # `ros2 param set /sim_node world corridor`: refused with the reason, value kept
    client = probe.node.create_client(SetParameters, "/sim_node/set_parameters")
    assert client.wait_for_service(timeout_sec=30.0)
    request = SetParameters.Request()
    request.parameters = [Parameter("world", value="corridor").to_parameter_msg()]
    future = client.call_async(request)
    ros.spin_until(future.done, what="set_parameters")
    (result,) = future.result().results
    assert not result.successful
    assert "read-only" in result.reason and "world" in result.reason
    getter = probe.node.create_client(GetParameters, "/sim_node/get_parameters")
    assert getter.wait_for_service(timeout_sec=30.0)
    future = getter.call_async(GetParameters.Request(names=["world"]))
    ros.spin_until(future.done, what="get_parameters")
    assert future.result().values[0].string_value == "lab_l4"

    try:
        from tf2_msgs.msg import TFMessage
    except ImportError:
        # here (PyPI wheels) there is no tf2_msgs: sim_node says so, once
        ros.spin_until(lambda: output_has(proc, "no TF published"), what="the no-TF line")
        probe.wait_scans(len(probe.complete()) + 2)
        out, err = proc.output()
        assert (out + err).count("no TF published") == 1
        return
    from fuzzy_avoid.ros.qos import LATCHED_QOS  # pragma: no cover - a real ROS install

    static: list[Any] = []
    dynamic: list[Any] = []
    probe.node.create_subscription(TFMessage, "/tf_static", static.append, LATCHED_QOS)
    probe.node.create_subscription(TFMessage, "/tf", dynamic.append, 10)
    ros.spin_until(lambda: bool(static) and bool(dynamic), what="/tf_static and /tf")
    got = {t.child_frame_id: t for t in static[0].transforms}
    for expected in static_transforms():
        t = got[expected.child]
        assert t.header.frame_id == expected.parent
        assert (t.transform.translation.x, t.transform.translation.y) == pytest.approx(
            (expected.x, expected.y))
        assert t.transform.rotation.z == pytest.approx(expected.qz)
    (tf,) = dynamic[-1].transforms
    assert (tf.header.frame_id, tf.child_frame_id) == ("odom", "base_link")


def test_the_laser_scan_is_the_simulators_lidar(ros: RosHarness,
                                                 procs: ProcessLauncher) -> None:
    world = load_world("lab_l4")
    procs.start(sim_argv(world="lab_l4", lockstep=True, scan=True, scan_beams=720,
                         scan_range_max=6.0, scan_range_min=0.1), name="sim_node")
    probe = Listener(ros)
    first = probe.wait_scans(1)[0]
    ros.spin_until(lambda: first in probe.scan, what="the LaserScan with the sonars' stamp")
    msg = probe.scan[first]
    assert msg.header.frame_id == "base_link"
    assert len(msg.ranges) == 720
    assert msg.angle_min == pytest.approx(-math.pi, abs=1e-6)
    assert msg.angle_increment == pytest.approx(2 * math.pi / 720, abs=1e-7)
    assert msg.angle_max == pytest.approx(math.pi - 2 * math.pi / 720, abs=1e-6)
    assert (msg.range_min, msg.range_max) == pytest.approx((0.1, 6.0))
    assert msg.scan_time == pytest.approx(TIME_STEP)
    expected = laser_ranges(world, world.default_start, 720, 0.1, 6.0).astype(np.float32)
    got = np.asarray(msg.ranges, dtype=np.float32)
    assert np.array_equal(np.isinf(got), np.isinf(expected))
    np.testing.assert_allclose(got[np.isfinite(got)], expected[np.isfinite(expected)],
                               rtol=1e-6)
    # binned into the sonar cones, it never reads nearer than the sonars of the same stamp
    binned = scan_to_sonar(np.asarray(msg.ranges), msg.angle_min, msg.angle_increment,
                           msg.range_min, msg.range_max)
    sonars = probe.readings(first)
    both = np.isfinite(binned) & np.isfinite(sonars)
    assert both.sum() >= 3
    assert (binned[both] >= sonars[both] - 1e-5).all()


def test_the_tf_messages_carry_the_frames_numbers(ros: RosHarness) -> None:
    # tf2_msgs is not importable here: the TF path of the node shell runs with its
    # publishers captured (the transforms are geometry_msgs, which exist)
    from sim_node.ros.node import SimNode

    node = SimNode(ros.context, overrides={"world": "lab_l4", "lockstep": True})
    ros.add(node.node)

    class Capture(list):  # type: ignore[type-arg]
        def publish(self, msg: Any) -> None:
            self.append(msg)

    class FakeTFMessage:
        def __init__(self) -> None:
            self.transforms: list[Any] = []

    node._tf_msg_class = FakeTFMessage
    node._tf_pub, node._tf_static_pub = Capture(), Capture()
    node._tf_static = static_transforms()
    node._step(0.3, 0.2)
    node._step(0.3, 0.0)
    assert len(node._tf_static_pub) == 1 and len(node._tf_pub) == 2
    sent = node._tf_static_pub[0].transforms
    assert [t.child_frame_id for t in sent] == [t.child for t in static_transforms()]
    assert sent[0].header.frame_id == "map" and sent[0].child_frame_id == "odom"
    for msg, t in zip(sent, static_transforms(), strict=True):
        assert msg.header.frame_id == t.parent
        tr, q = msg.transform.translation, msg.transform.rotation
        assert (tr.x, tr.y, tr.z, q.x, q.y, q.z, q.w) == (t.x, t.y, t.z, t.qx, t.qy, t.qz,
                                                         t.qw)
    (odom,) = node._tf_pub[-1].transforms
    expected = odom_transform(node.sim.pose)
    assert (odom.header.frame_id, odom.child_frame_id) == ("odom", "base_link")
    assert (odom.transform.translation.x, odom.transform.translation.y) == (expected.x,
                                                                          expected.y)
    assert (odom.transform.rotation.z, odom.transform.rotation.w) == (expected.qz,
                                                                      expected.qw)
    assert seconds(odom.header.stamp) == pytest.approx(3 * TIME_STEP)  # the scan's stamp
    assert seconds(node._odom.header.stamp) == seconds(odom.header.stamp)


def test_scan_limits_in_the_wrong_order_end_the_start_up(procs: ProcessLauncher) -> None:
    proc = procs.start(sim_argv(scan=True, scan_range_min=0.9, scan_range_max=0.5),
                       name="sim_node")
    assert proc.wait(timeout=120) == 1
    _, err = proc.output()
    assert "parameter 'scan_range_min' (0.9) must be below 'scan_range_max' (0.5)" in err
    assert "Traceback" not in err
