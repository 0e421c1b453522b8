"""The `trainer` on a robot (target:=robot), over DDS: sim_node standing in for the robot in
real time (no lockstep, collision_policy stop, its bumper not bridged to the trainer), and a
robot played from the test for what sim_node cannot do on demand (a sonar that never
speaks, sonars that fall silent, an operator who drives, the hand-over services)."""

from __future__ import annotations

import json
import math
import re
import sys
import time
from pathlib import Path
from typing import Any

import pytest

from conftest import ProcessLauncher, RosHarness, exe

pytestmark = pytest.mark.ros

BOX = """
name: robot_node_box
bounds: [0, 0, 2.6, 2.6]
circles: [[1.3, 1.3, 0.35]]
starts:
  s1: {x: 0.55, y: 0.55, theta_deg: 40}
"""

#: Topics sim_node publishes that only a simulator has (the trainer on a robot must not
#: depend on them); the test remaps sim_node's bumper away so the trainer never hears it.
SIMULATOR_ONLY = {"/bumper", "/sim_only/bumper", "/odom", "/clock", "/world_markers", "/tf",
                  "/tf_static", "/scan"}


#: A node NAME that publishes a message of type MODULE.CLASS on cmd_vel until it is stopped.
STRAY = """
import importlib, sys
import rclpy
name, module, cls = sys.argv[1:4]
kind = getattr(importlib.import_module(module), cls)
rclpy.init()
node = rclpy.create_node(name)
pub = node.create_publisher(kind, "cmd_vel", 10)
node.create_timer(0.2, lambda: pub.publish(kind()))
try:
    rclpy.spin(node)
except BaseException:
    pass
"""


def _trainer(procs: ProcessLauncher, *params: str, name: str = "trainer") -> Any:
    argv = [*exe("trainer"), "--ros-args"]
    for p in params:
        argv += ["-p", p]
    return procs.start(argv, name=name)


class Diagnostics:
    """The trainer's latest /diagnostics statuses, by name, with their values."""

    def __init__(self, ros: RosHarness) -> None:
        from diagnostic_msgs.msg import DiagnosticArray

        self.node = ros.node("diag_listener")
        self.latest: dict[str, dict[str, str]] = {}
        self.messages: dict[str, str] = {}
        self.node.create_subscription(DiagnosticArray, "/diagnostics", self._on, 10)

    def _on(self, msg: Any) -> None:
        for s in msg.status:
            if s.name.startswith("trainer: "):
                self.latest[s.name] = {kv.key: kv.value for kv in s.values}
                self.messages[s.name] = s.message

    def value(self, status: str, key: str, default: str = "") -> str:
        return self.latest.get(f"trainer: {status}", {}).get(key, default)

    def number(self, status: str, key: str) -> int:
        return int(self.value(status, key, "-1"))


class PlayedRobot:
    """24 sonars at ``rate`` Hz with advancing stamps (``silent``: sonars not published;
    ``running`` False: none), cmd_vel recorded as (wall time, linear, angular)."""

    def __init__(self, ros: RosHarness, rate: float = 10.0) -> None:
        from geometry_msgs.msg import Twist
        from sensor_msgs.msg import Range

        from fuzzy_avoid.core.interfaces import SONAR_TOPICS
        from fuzzy_avoid.ros.qos import CMD_QOS, SENSOR_PUB_QOS

        self.node = ros.node("played_robot")
        self._Range = Range
        self.pubs = [self.node.create_publisher(Range, t, SENSOR_PUB_QOS) for t in SONAR_TOPICS]
        self.ranges = [1.2 + 0.02 * k for k in range(24)]
        self.silent: set[int] = set()
        self.running = True
        self.scans = 0
        self.commands: list[tuple[float, float, float]] = []
        self.node.create_subscription(Twist, "cmd_vel", self._on_cmd, CMD_QOS)
        self.node.create_timer(1.0 / rate, self._scan)

    def _on_cmd(self, msg: Any) -> None:
        self.commands.append((time.monotonic(), float(msg.linear.x), float(msg.angular.z)))

    def _scan(self) -> None:
        if not self.running:
            return
        self.scans += 1
        stamp = self.node.get_clock().now().to_msg()
        for k, pub in enumerate(self.pubs):
            if k + 1 in self.silent:
                continue
            msg = self._Range(radiation_type=0, field_of_view=0.2618, min_range=0.1,
                              max_range=2.1, range=float(self.ranges[k]))
            msg.header.stamp = stamp
            msg.header.frame_id = f"sonar_{k + 1:02d}"
            pub.publish(msg)

    def since(self, t: float) -> list[tuple[float, float, float]]:
        return [c for c in self.commands if c[0] >= t]


def _call(ros: RosHarness, node: Any, srv_type: Any, name: str, request: Any,
          timeout: float = 30.0) -> Any:
    client = node.create_client(srv_type, name)
    ros.spin_until(lambda: client.service_is_ready(), timeout=timeout, what=f"service {name}")
    future = client.call_async(request)
    ros.spin_until(future.done, timeout=timeout, what=f"the answer of {name}")
    node.destroy_client(client)
    return future.result()


def _wait_exit(ros: RosHarness, proc: Any, timeout: float) -> int:
    end = time.monotonic() + timeout
    while proc.popen.poll() is None:
        if time.monotonic() > end:
            pytest.fail(f"trainer did not finish in {timeout} s: {proc.output()[1][-2000:]}")
        ros.executor.spin_once(timeout_sec=0.02)
    return int(proc.popen.returncode)


def test_guarded_rl_against_sim_node_in_real_time_without_simulator_topics(
        ros: RosHarness, procs: ProcessLauncher, tmp_path: Path) -> None:
    """paper-initial on a robot: 45 real-time learning steps, every command through the
    guard (sim_node counts no contact), the trainer subscribed to nothing only a simulator
    publishes, its figures on /diagnostics and in the saved rule base."""
    from fuzzy_avoid.files.rulebase_json import load_rulebase

    world = tmp_path / "box.yaml"
    world.write_text(BOX)
    sim = procs.start([*exe("sim_node"), "--ros-args", "-p", f"world:={world}", "-p",
                       "lockstep:=false", "-p", "collision_policy:=stop", "-p", "markers:=false",
                       "-r", "bumper:=sim_only/bumper"], name="sim_node")
    diag = Diagnostics(ros)
    out = tmp_path / "robot.json"
    proc = _trainer(procs, "target:=robot", f"output:={out}", "rl_steps:=45",
                    "init:=paper-initial", "log_every:=15", "checkpoint_every:=15")
    watcher = ros.node("graph_watcher")
    subscribed: set[str] = set()

    def trainer_topics() -> bool:
        try:
            names = watcher.get_subscriber_names_and_types_by_node("trainer", "/")
        except Exception:  # noqa: BLE001 -- not discovered yet
            return False
        subscribed.update(n for n, _ in names)
        # discovery of one node's endpoints arrives piecemeal: wait for all it should have
        return {"/bumper", *(f"/sonar/s{k:02d}" for k in range(1, 25))} <= subscribed

    ros.spin_until(trainer_topics, timeout=60, what="the trainer's subscriptions (24 sonars "
                   "and bumper)")
    ros.spin_until(lambda: diag.number("learning", "steps") >= 15, timeout=90,
                   what="15 learning steps on /diagnostics")
    assert diag.value("learning", "target") == "robot"
    assert diag.messages["trainer: guard"] == "on: every exploratory command"
    assert diag.messages["trainer: sonars"] == "fresh"
    assert int(diag.value("learning", "scans received")) >= 15
    assert diag.value("learning", "rule coverage").endswith("/243")
    assert _wait_exit(ros, proc, 120) == 0, proc.output()[1][-3000:]
    err = proc.output()[1]
    assert "target robot, guard: sonar filter" in err and "45 reinforcement steps done" in err
    assert re.search(r"step 15/45: .*guard interventions [\d.]+ per 1000 steps", err), err
    # the trainer listens to the sonars (and a bumper, were there one), not to the simulator
    published = {n for n, _ in watcher.get_publisher_names_and_types_by_node("sim_node", "/")}
    shared = (subscribed & published) - {f"/sonar/s{k:02d}" for k in range(1, 25)}
    assert not shared, shared
    assert "/bumper" in subscribed and "/bumper" not in published
    assert not subscribed & SIMULATOR_ONLY - {"/bumper"}
    prov = load_rulebase(out).provenance
    assert prov["stage"] == "reinforcement" and prov["rl_steps"] == 45
    assert prov["target"] == "robot" and prov["phase"] == "rl"
    training = prov["training"]
    assert training["rl_steps"] == 45 and training["rule_coverage"] > 0
    assert training["failure_causes"]["contact"] == 0  # no bumper heard
    ck = json.loads((tmp_path / "robot.ckpt.json").read_text())["extra"]["session"]["stats"]
    assert [h["step"] for h in ck["history"]] == [15, 30, 45]
    assert sum(h["interventions"] for h in ck["history"]) == training["guard_interventions"]
    assert sim.stop() == 0
    sim_log = sim.output()[1]
    assert re.search(r"stopping after \d+ steps, 0 collisions", sim_log), sim_log[-2000:]


def test_a_silent_sonar_and_stale_data_stop_the_robot_and_pause_learning(
        ros: RosHarness, procs: ProcessLauncher, tmp_path: Path) -> None:
    robot = PlayedRobot(ros)
    robot.silent = {7}
    diag = Diagnostics(ros)
    out = tmp_path / "stale.json"
    proc = _trainer(procs, "target:=robot", f"output:={out}", "rl_steps:=100000",
                    "init:=default", "sensor_timeout:=0.5", "checkpoint_every:=0")
    ros.spin_until(lambda: "stale: s07" in proc.output()[1], timeout=60,
                   what="the warning naming s07")
    line = next(ln for ln in proc.output()[1].splitlines() if "stale: s07" in ln)
    assert "publishing zero cmd_vel, learning paused" in line, line
    ros.spin_until(lambda: len(robot.commands) >= 5, timeout=30, what="zero commands")
    assert all(c[1:] == (0.0, 0.0) for c in robot.commands)
    ros.spin_until(lambda: diag.messages.get("trainer: sonars", "").startswith("stale"),
                   timeout=30, what="stale sonars on /diagnostics")
    assert diag.messages["trainer: sonars"] == "stale: s07"
    assert diag.number("learning", "steps") == 0

    robot.silent = set()  # s07 speaks: learning begins
    ros.spin_until(lambda: diag.number("learning", "steps") >= 10, timeout=60,
                   what="10 learning steps")
    assert any(c[1] > 0 for c in robot.commands)  # it drives
    robot.running = False  # every sonar falls silent
    stopped = time.monotonic()
    ros.spin_until(lambda: len(robot.since(stopped + 0.7)) >= 3, timeout=30,
                   what="the watchdog's zero commands")
    held = robot.since(stopped + 0.7)
    assert held and all(c[1:] == (0.0, 0.0) for c in held)
    first_zero = next(c[0] for c in robot.since(stopped) if c[1:] == (0.0, 0.0))
    assert first_zero - stopped < 0.5 + 0.4  # sensor_timeout, the watchdog and DDS
    steps = diag.number("learning", "steps")
    ros.spin_for(1.5)
    assert diag.number("learning", "steps") == steps  # learning paused
    robot.running = True
    ros.spin_until(lambda: diag.number("learning", "steps") >= steps + 5, timeout=60,
                   what="learning to go on")
    assert "all sonars fresh again: learning goes on" in proc.output()[1]
    proc.stop()
    assert json.loads(out.read_text())["provenance"]["training"]["rl_steps"] >= steps + 5


def test_live_demonstrations_hand_over_pause_and_come_back(
        ros: RosHarness, procs: ProcessLauncher, tmp_path: Path) -> None:
    """An operator drives (Twist), a stray String publisher on cmd_vel is named and
    ignored; ~/reinforce hands over, ~/pause and the parameter pause and resume, ~/demonstrate
    comes back (a second bag), ~/save saves; each bag holds what was learned from it."""
    from geometry_msgs.msg import Twist
    from rcl_interfaces.msg import Parameter as ParameterMsg
    from rcl_interfaces.msg import ParameterType, ParameterValue
    from rcl_interfaces.srv import SetParameters
    from std_srvs.srv import SetBool, Trigger

    from fuzzy_avoid.bag.pairs import read_pairs
    from fuzzy_avoid.files.rulebase_json import load_rulebase

    robot = PlayedRobot(ros)
    diag = Diagnostics(ros)
    operator = ros.node("operator")
    drive = operator.create_publisher(Twist, "cmd_vel", 10)
    # a stray publisher of another type on cmd_vel (a process of its own: one DDS
    # participant cannot have two types on one topic)
    procs.start([sys.executable, "-c", STRAY, "stray", "std_msgs.msg", "String"], name="stray")
    procs.start([sys.executable, "-c", STRAY, "stamped_joystick", "geometry_msgs.msg",
                 "TwistStamped"], name="stamped")
    driving = {"on": True, "n": 0}

    def demonstrate() -> None:
        if driving["on"]:
            driving["n"] += 1
            msg = Twist()
            msg.linear.x, msg.angular.z = 0.1, 0.4 * math.sin(driving["n"] / 5.0)
            drive.publish(msg)

    operator.create_timer(0.1, demonstrate)
    out = tmp_path / "live.json"
    record = tmp_path / "demos"
    proc = _trainer(procs, "target:=robot", "demonstrations:=live", f"output:={out}",
                    f"record:={record}", "init:=default", "rl_steps:=100000",
                    "checkpoint_every:=0", "log_every:=20")
    ros.spin_until(lambda: diag.number("learning", "live pairs") >= 30, timeout=90,
                   what="30 live pairs")
    err = proc.output()[1]
    assert "learning from geometry_msgs/msg/Twist on /cmd_vel (operator)" in err, err
    stray_lines = [ln for ln in err.splitlines() if "std_msgs/msg/String" in ln]
    assert len(stray_lines) == 1 and "/stray publishes std_msgs/msg/String" in \
        stray_lines[0] and "ignored" in stray_lines[0], err
    stamped = [ln for ln in err.splitlines() if "/stamped_joystick publishes" in ln]
    assert len(stamped) == 1 and "geometry_msgs/msg/TwistStamped, but this trainer's cmd_vel" \
        " is geometry_msgs/msg/Twist (stamped:=false)" in stamped[0], err
    assert diag.value("learning", "phase") == "live demonstrations"

    # hand over to reinforcement learning
    driving["on"] = False
    ros.spin_for(0.5)
    answer = _call(ros, operator, Trigger, "/trainer/reinforce", Trigger.Request())
    assert answer.success and "reinforcement learning from step 0" in answer.message
    pairs = load_rulebase(out).provenance["live_demonstrations"]["pairs"]
    assert pairs >= 30 and load_rulebase(out).provenance["stage"] == \
        "switched to reinforcement learning"
    switched = time.monotonic()
    ros.spin_until(lambda: diag.number("learning", "steps") >= 10, timeout=60,
                   what="10 reinforcement steps")
    assert len(robot.since(switched)) >= 10  # the trainer drives now

    # pause by the service: one zero command, then silence; steps stand still
    answer = _call(ros, operator, SetBool, "/trainer/pause", SetBool.Request(data=True))
    assert answer.success and answer.message.startswith("paused"), answer.message
    paused = time.monotonic()
    ros.spin_for(1.5)
    after = robot.since(paused - 0.3)
    assert after and after[-1][1:] == (0.0, 0.0)
    steps = diag.number("learning", "steps")
    assert diag.messages["trainer: learning"] == "paused (reinforcement learning)"
    ros.spin_for(1.0)
    assert diag.number("learning", "steps") == steps and not robot.since(paused + 0.5)
    # and go on by the parameter
    request = SetParameters.Request(parameters=[ParameterMsg(
        name="paused", value=ParameterValue(type=ParameterType.PARAMETER_BOOL,
                                            bool_value=False))])
    result = _call(ros, operator, SetParameters, "/trainer/set_parameters", request)
    assert result.results[0].successful
    ros.spin_until(lambda: diag.number("learning", "steps") >= steps + 5, timeout=60,
                   what="learning to go on")

    # back to demonstrations: a second bag; then save by the service
    answer = _call(ros, operator, Trigger, "/trainer/demonstrate", Trigger.Request())
    assert answer.success and str(record / "live_002") in answer.message, answer.message
    driving["on"] = True
    ros.spin_until(lambda: diag.number("learning", "live pairs") >= pairs + 20, timeout=60,
                   what="20 more live pairs")
    answer = _call(ros, operator, Trigger, "/trainer/save", Trigger.Request())
    assert answer.success and str(out) in answer.message
    driving["on"] = False
    ros.spin_for(0.5)
    assert proc.stop() == 0
    prov = load_rulebase(out).provenance
    assert prov["phase"] == "live"
    total = prov["live_demonstrations"]["pairs"]
    # what the bags hold pairs into what the trainer learned from
    got = [len(read_pairs(record / name)) for name in ("live_001", "live_002")]
    assert got[0] == pairs and sum(got) == total, (got, pairs, total)
