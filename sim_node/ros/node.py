"""`ros2 run fuzzy_avoid sim_node`: the simulator as a ROS node (a shell over `sim_node.sim`).

Topics, frames and conventions are those of :mod:`fuzzy_avoid.core.interfaces`:

* every step publishes one *scan*: ``/clock`` (on sim time, below), ``odom``, ``bumper``,
  the 24 ``sonar/sNN`` Range messages, ``scan`` (LaserScan, with ``scan:=true``) and the
  odom -> base_link transform, all with the same stamp; ``bumper`` is ``-inf`` when the
  step that led to the scan collided (the scan then shows the pose after the collision
  policy acted), ``+inf`` otherwise;
* ``world_markers`` (frame ``map``) for RViz and the teleop screen, at most 10 Hz of wall
  clock and only when something changed;
* ``cmd_vel`` in (linear.x = v, angular.z = y2 / ΔT) as Twist, or TwistStamped with
  ``stamped:=true`` (a publisher of the other type is named in a warning: DDS would
  silently never match it), ``initialpose`` in (moves the robot), service ``reset`` (back
  to the start pose);
* TF where ``tf2_msgs`` is importable (every ROS 2 install; not the PyPI wheels): static
  map -> odom (identity) and base_link -> sonar_NN at start-up, odom -> base_link with
  every scan
  (:mod:`sim_node.frames`); otherwise one line says that no TF goes out.  ``frame_prefix``
  (e.g. ``robot1/``) goes before every frame id the node publishes but the shared ``map``,
  so robots in several namespaces keep apart on one /tf.

Modes:

* **real time** (``lockstep:=false``): a wall-clock timer steps the robot every ΔT with the
  latest command, stamped with the node's clock; without a command for ``cmd_timeout``
  seconds the robot stops (warning) until the next command.
* **lockstep** (``lockstep:=true``): stamps are sim time (``/clock`` is published; sim time
  starts at ΔT, as ROS reads time 0 as "unset").  The node publishes a scan and waits; the
  next ``cmd_vel`` steps the robot once by ΔT and the next scan goes out.  While waiting it
  re-publishes the current scan (same stamp) every ``lockstep_timeout`` seconds, so a
  controller that starts late, or whose command was lost, gets it again.  A controller
  must answer each stamp at most once: every ``cmd_vel`` received is one step.

Time.  ``use_sim_time:=true`` makes sim_node the clock in real time too: its stamps are then
sim time, stepped by the wall clock, and it publishes ``/clock`` (an absolute name, so
``__ns:=/robot1`` does not move it), which is what the other nodes on ``use_sim_time`` need.
Without it a real-time sim_node stamps with wall time and publishes no clock.  The node's
own timers run on the steady clock in every mode: on sim time a timer would wait for a
clock that only the node itself advances.

A ``reset`` or an ``initialpose`` moves the robot without motion; in lockstep it counts as a
step of sim time (a new stamp), so a controller sees a new scan to answer.

Bad commands: NaN/inf in ``cmd_vel`` is ignored with a warning and the robot stops (in
lockstep the step is taken with zero speed and steering); commands beyond |v| <= 0.5 m/s or
|y2| <= 30 deg are clamped (warning, throttled).  Collisions are reported on ``bumper`` and
counted in the log.  A bad world or parameter ends the node at start-up with one line and
exit code 1.

Hot path (lockstep training runs hundreds of steps per second): the 26 messages of a scan
are built once and only their stamps and values change; markers are throttled.
"""

from __future__ import annotations

import array
import math
import time
from collections import deque
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import PoseWithCovarianceStamped, TransformStamped, Twist, TwistStamped
from nav_msgs.msg import Odometry
from rclpy.clock import Clock as RosClock
from rclpy.clock import ClockType
from rclpy.event_handler import PublisherEventCallbacks
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import LaserScan, Range
from std_srvs.srv import Trigger
from visualization_msgs.msg import MarkerArray

from fuzzy_avoid.core.angles import quaternion_of_yaw
from fuzzy_avoid.core.constants import L_MAX, L_MIN, SONAR_FOV
from fuzzy_avoid.core.interfaces import (
    BASE_FRAME,
    BUMPER,
    CLOCK,
    CMD_VEL,
    INITIAL_POSE,
    MAP_FRAME,
    ODOM,
    ODOM_FRAME,
    RESET_SERVICE,
    SCAN,
    SONAR_FRAMES,
    SONAR_TOPICS,
    WORLD_MARKERS,
)
from fuzzy_avoid.errors import InputError, ParameterError, StartupError, WorldError
from fuzzy_avoid.ros.convert import yaw_of
from fuzzy_avoid.ros.node_support import declare_parameters, run
from fuzzy_avoid.ros.qos import CMD_QOS, LATCHED_QOS, POSE_QOS, SENSOR_PUB_QOS
from fuzzy_avoid.ros.specs import SIM_NODE
from sim_node.artifacts import SonarArtifacts, parse_sonars
from sim_node.frames import Transform, odom_transform, static_transforms
from sim_node.lidar import beam_angles, laser_ranges
from sim_node.ros.markers import MarkerBuilder
from sim_node.sim import MAX_SPEED, MAX_STEER, Simulator
from sim_node.world import Pose, load_world

if TYPE_CHECKING:
    from rclpy.context import Context

    from sim_node.sim import Simulator
    from sim_node.world import Pose, World

#: Shortest wall-clock interval between two world_markers messages (s): <= 10 Hz.
MARKER_PERIOD = 0.1
#: Seconds between two repeats of the same warning.
WARN_PERIOD = 5.0
#: Height of obstacle and robot markers (m).
MARKER_HEIGHT = 0.3
#: Seconds between two looks for cmd_vel publishers of the wrong type.
TYPE_CHECK_PERIOD = 2.0
#: /tf as tf2_ros's broadcasters offer it; /tf_static latched.
TF_QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)


SPEC = SIM_NODE


def parse_start(text: str, world: World) -> Pose | str | None:
    """The ``start`` parameter: None (world default), a start name, or a pose 'x,y,theta'."""

    text = text.strip()
    if not text:
        return None
    if "," in text:
        parts = [p.strip() for p in text.split(",")]
        try:
            vals = [float(p) for p in parts]
        except ValueError:
            vals = []
        if len(vals) != 3 or not all(math.isfinite(v) for v in vals):
            raise ParameterError(
                f"parameter 'start' must be a start name of world '{world.name}' "
                f"({', '.join(world.starts)}) or 'x,y,theta' in m, m, rad (got {text!r})")
        return Pose(vals[0], vals[1], vals[2])
    if text not in world.starts:
        raise ParameterError(
            f"parameter 'start': world '{world.name}' has no start named {text!r} "
            f"(have: {', '.join(world.starts)}; or give 'x,y,theta')")
    return text


def artifacts_from_parameters(values: dict[str, Any], time_step: float) -> SonarArtifacts:
    """The ``artifacts.*`` parameters as :class:`SonarArtifacts` (the delay in seconds
    becomes whole steps of ``time_step``: one scan per step)."""
    try:
        return SonarArtifacts(
            specular_angle=values["artifacts.specular_angle"],
            dropout=values["artifacts.dropout"], crosstalk=values["artifacts.crosstalk"],
            delay=round(values["artifacts.delay"] / time_step),
            delayed=parse_sonars(values["artifacts.delayed_sonars"]))
    except InputError as exc:
        raise ParameterError(f"parameters 'artifacts.*': {exc}") from exc


class SimNode:
    """The node object :func:`fuzzy_avoid.ros.node_support.run` spins (see the module docstring).

    ``overrides`` sets parameters directly (in-process tests); normally they come from
    ``--ros-args -p``.
    """

    def __init__(self, context: Context, *,
                 overrides: dict[str, Any] | None = None) -> None:

        self.exit_code = 0
        params = [Parameter(k, value=v) for k, v in (overrides or {}).items()]
        self.node = Node(SPEC.node_name, context=context, parameter_overrides=params)
        self.log = self.node.get_logger()
        v = declare_parameters(self.node, SPEC)
        self.time_step: float = v["time_step"]
        self.lockstep: bool = v["lockstep"]
        self.cmd_timeout: float = v["cmd_timeout"]
        self.lockstep_timeout: float = v["lockstep_timeout"]
        self.stamped: bool = v["stamped"]
        #: Before every frame id published but map (frame_prefix, as robot_state_publisher).
        self.frame_prefix: str = v["frame_prefix"]
        self.odom_frame = self.frame_prefix + ODOM_FRAME
        self.base_frame = self.frame_prefix + BASE_FRAME
        #: Stamps are sim time and /clock goes out: lockstep, or the node on use_sim_time.
        self.sim_clock = self.lockstep or bool(self.node.get_parameter("use_sim_time").value)
        try:
            self.world = load_world(v["world"])
        except WorldError as exc:
            raise StartupError(f"parameter 'world': {exc}") from exc
        start = parse_start(v["start"], self.world)
        seed = None if v["seed"] < 0 else v["seed"]
        artifacts = artifacts_from_parameters(v, self.time_step)
        #: stamps of the last scans, for sonars delivered late (their real stamps)
        self._stamps: deque[Any] = deque(maxlen=artifacts.delay + 1)
        try:
            self.sim: Simulator = Simulator(
                self.world, time_step=self.time_step, noise=v["noise"], seed=seed,
                start=start, collision_policy=v["collision_policy"], artifacts=artifacts)
        except ValueError as exc:
            raise StartupError(f"parameter 'start': {exc}") from exc
        if v["scan"] and v["scan_range_min"] >= v["scan_range_max"]:
            raise ParameterError(
                f"parameter 'scan_range_min' ({v['scan_range_min']}) must be below "
                f"'scan_range_max' ({v['scan_range_max']})")

        # state
        self.ticks = 0  # steps + resets: the sim clock is (ticks + 1) * dT on sim time
        self.collided = False
        self._cmd = (0.0, 0.0)  # (speed m/s, steer rad per step) as applied next
        self._cmd_wall = -math.inf
        self._stopped_for_timeout = True
        self._applied = (0.0, 0.0)
        self._last_publish_wall = time.monotonic()
        self._logged_collision = -math.inf
        self._markers_dirty = True
        self._markers_wall = -math.inf
        self._wrong_types: set[tuple[str, str]] = set()

        # messages, built once
        self._ranges = []
        for frame in SONAR_FRAMES:
            msg = Range()
            msg.header.frame_id = self.frame_prefix + frame
            msg.radiation_type = Range.ULTRASOUND
            msg.field_of_view = float(SONAR_FOV)
            msg.min_range = float(L_MIN)
            msg.max_range = float(L_MAX)
            self._ranges.append(msg)
        self._bumper = Range()
        self._bumper.header.frame_id = self.base_frame
        self._bumper.radiation_type = Range.INFRARED
        self._bumper.field_of_view = 2.0 * math.pi
        self._bumper.min_range = 0.0
        self._bumper.max_range = 0.0
        self._odom = Odometry()
        self._odom.header.frame_id = self.odom_frame
        self._odom.child_frame_id = self.base_frame
        self._clock_msg = Clock()
        self._scan: LaserScan | None = None
        if v["scan"]:
            self._scan_beams: int = v["scan_beams"]
            self._scan_noise: float = v["scan_noise"]
            # its own generator, so that turning the scan on leaves the sonar noise as it was
            self._scan_rng = np.random.default_rng(None if seed is None else [seed, 1])
            self._scan = LaserScan()
            self._scan.header.frame_id = self.base_frame
            angle_min, increment = beam_angles(self._scan_beams)
            self._scan.angle_min = angle_min
            self._scan.angle_increment = increment
            self._scan.angle_max = angle_min + (self._scan_beams - 1) * increment
            self._scan.scan_time = self.time_step
            self._scan.range_min = float(v["scan_range_min"])
            self._scan.range_max = float(v["scan_range_max"])

        # No QoS-event handlers on the per-step publishers: each one would be another
        # entity in every executor wait (27 of them cost ~1 ms per step); an incompatible
        # subscriber still gets rclpy's warning on its own side.
        quiet = PublisherEventCallbacks(use_default_callbacks=False)
        self._range_pubs = [self.node.create_publisher(Range, t, SENSOR_PUB_QOS,
                                                       event_callbacks=quiet)
                            for t in SONAR_TOPICS]
        self._odom_pub = self.node.create_publisher(Odometry, ODOM, SENSOR_PUB_QOS,
                                                    event_callbacks=quiet)
        self._bumper_pub = self.node.create_publisher(Range, BUMPER, SENSOR_PUB_QOS,
                                                      event_callbacks=quiet)
        self._scan_pub = (self.node.create_publisher(LaserScan, SCAN, SENSOR_PUB_QOS,
                                                     event_callbacks=quiet)
                          if self._scan is not None else None)
        self._clock_pub = (self.node.create_publisher(Clock, CLOCK, 10, event_callbacks=quiet)
                           if self.sim_clock else None)
        self._tf_pub: Any = None
        self._tf_static: list[Transform] = []
        if v["publish_tf"]:
            self._start_tf(quiet)
        # Timers on the steady clock: on use_sim_time the node's clock is the /clock this
        # node publishes, which stands still while it waits.
        steady = RosClock(clock_type=ClockType.STEADY_TIME)
        self.markers_on: bool = v["markers"]
        if self.markers_on:
            self._markers = MarkerBuilder(self.world)
            self._marker_pub = self.node.create_publisher(MarkerArray, WORLD_MARKERS,
                                                          LATCHED_QOS)
            self._marker_timer = self.node.create_timer(MARKER_PERIOD, self._on_marker_timer,
                                                        clock=steady)
        self._cmd_sub = self.node.create_subscription(
            TwistStamped if self.stamped else Twist, CMD_VEL, self._on_cmd, CMD_QOS)
        self._type_timer = self.node.create_timer(TYPE_CHECK_PERIOD, self._check_cmd_types,
                                                  clock=steady)
        self._pose_sub = self.node.create_subscription(
            PoseWithCovarianceStamped, INITIAL_POSE, self._on_initial_pose, POSE_QOS)
        self._reset_srv = self.node.create_service(Trigger, RESET_SERVICE, self._on_reset)
        if self.lockstep:
            # checks 4x per lockstep_timeout: a waiting scan goes out again within 1.25x
            self._timer = self.node.create_timer(self.lockstep_timeout / 4.0,
                                                 self._on_wait_timer, clock=steady)
        else:
            self._timer = self.node.create_timer(self.time_step, self._on_tick, clock=steady)

        x, y, theta = self.sim.pose
        self.log.info(
            f"world '{self.world.name}' ({self.world.obstacle_count} obstacles, "
            f"{self.world.source}); start ({x:.3f}, {y:.3f}, {math.degrees(theta):.1f} deg); "
            f"{'lockstep' if self.lockstep else 'real time'}, dT {self.time_step} s, "
            f"{'sim time on /clock' if self.sim_clock else 'wall-clock stamps'}, "
            f"noise {self.sim.noise}, collision policy {self.sim.collision_policy}, "
            f"cmd_vel {'TwistStamped' if self.stamped else 'Twist'}"
            + (f", scan {self._scan_beams} beams" if self._scan is not None else "")
            + (f", frame_prefix '{self.frame_prefix}'" if self.frame_prefix else "")
            + (f"; sonar artifacts: {artifacts.describe()}" if artifacts.active else ""))
        self._publish_scan()

    def _start_tf(self, quiet: PublisherEventCallbacks) -> None:
        """TF publishers where tf2_msgs exists; else say once that there is no TF."""
        try:
            from tf2_msgs.msg import TFMessage  # not in the PyPI wheels of ROS 2
        except ImportError:
            self.log.info("no TF published (publish_tf): tf2_msgs is not installed here "
                          "(every ROS 2 install has it; the PyPI wheels do not)")
            return
        self._tf_msg_class = TFMessage
        self._tf_pub = self.node.create_publisher(TFMessage, "/tf", TF_QOS,
                                                  event_callbacks=quiet)
        self._tf_static_pub = self.node.create_publisher(TFMessage, "/tf_static", LATCHED_QOS)
        self._tf_static = static_transforms(prefix=self.frame_prefix)

    # ------------------------------------------------------------------ stepping

    def sim_time(self) -> float:
        """The stamp of the current scan on sim time: (ticks + 1) * dT seconds."""
        return (self.ticks + 1) * self.time_step

    def _step(self, speed: float, steer: float) -> None:
        res = self.sim.step(speed, steer)
        self.ticks += 1
        self.collided = res.collided
        self._applied = (res.speed, res.steer)
        if res.collided:
            self._report_collision(res.attempted)
        self._publish_scan()

    def _report_collision(self, attempted: Pose) -> None:
        now = time.monotonic()
        if now - self._logged_collision >= 1.0:
            self._logged_collision = now
            x, y, theta = self.sim.pose
            self.log.info(
                f"collision #{self.sim.collisions} at step {self.sim.steps} "
                f"(towards ({attempted.x:.2f}, {attempted.y:.2f})); {self.sim.collision_policy}"
                f": robot at ({x:.2f}, {y:.2f}, {math.degrees(theta):.1f} deg)")

    def _stamp(self) -> Any:
        if self.sim_clock:
            total = round(self.sim_time() * 1e9)
            return Time(sec=total // 1_000_000_000, nanosec=total % 1_000_000_000)
        return self.node.get_clock().now().to_msg()

    def _publish_scan(self) -> None:
        """/clock (sim time), odom, bumper, the 24 sonars, the LaserScan and TF, one stamp."""
        stamp = self._stamp()
        if self._clock_pub is not None:
            self._clock_msg.clock = stamp
            self._clock_pub.publish(self._clock_msg)
        x, y, theta = self.sim.pose
        odom = self._odom
        odom.header.stamp = stamp
        pose = odom.pose.pose
        pose.position.x = x
        pose.position.y = y
        pose.orientation.z, pose.orientation.w = quaternion_of_yaw(theta)
        speed, steer = self._applied
        odom.twist.twist.linear.x = 0.0 if self.collided else speed
        odom.twist.twist.angular.z = steer / self.time_step
        self._odom_pub.publish(odom)
        bumper = self._bumper
        bumper.header.stamp = stamp
        bumper.range = -math.inf if self.collided else math.inf
        self._bumper_pub.publish(bumper)
        readings = self.sim.scan().tolist()
        if self.sim.artifacts.delay:  # late readings keep the stamps of their scans
            self._stamps.append(stamp)
            stamps = [self._stamps[-1 - age] for age in self.sim.scan_age.tolist()]
        else:
            stamps = [stamp] * len(readings)
        for msg, pub, value, st in zip(self._ranges, self._range_pubs, readings, stamps,
                                       strict=True):
            msg.header.stamp = st
            msg.range = value
            pub.publish(msg)
        if self._scan is not None and self._scan_pub is not None:
            ranges = laser_ranges(self.world, self.sim.pose, self._scan_beams,
                                  self._scan.range_min, self._scan.range_max,
                                  self._scan_noise, self._scan_rng)
            self._scan.header.stamp = stamp
            self._scan.ranges = array.array("f", ranges.astype(np.float32).tobytes())
            self._scan_pub.publish(self._scan)
        if self._tf_pub is not None:
            self._publish_tf(stamp)
        self._last_readings = readings
        self._last_publish_wall = time.monotonic()
        self._markers_dirty = True

    def _transform_msg(self, t: Transform, stamp: Any) -> Any:
        msg = TransformStamped()
        msg.header.stamp = stamp
        msg.header.frame_id = t.parent
        msg.child_frame_id = t.child
        tr, rot = msg.transform.translation, msg.transform.rotation
        tr.x, tr.y, tr.z = t.x, t.y, t.z
        rot.x, rot.y, rot.z, rot.w = t.qx, t.qy, t.qz, t.qw
        return msg

    def _publish_tf(self, stamp: Any) -> None:
        """odom -> base_link now; the static sonar frames once, with the first stamp."""
        if self._tf_static:
            static = self._tf_msg_class()
            static.transforms = [self._transform_msg(t, stamp) for t in self._tf_static]
            self._tf_static_pub.publish(static)
            self._tf_static = []
        msg = self._tf_msg_class()
        msg.transforms = [self._transform_msg(
            odom_transform(self.sim.pose, prefix=self.frame_prefix), stamp)]
        self._tf_pub.publish(msg)

    def _republish(self) -> None:
        """The current scan again, same stamp (lockstep wait); TF is not repeated (a TF
        buffer refuses a transform it already has)."""
        if self._clock_pub is not None:
            self._clock_pub.publish(self._clock_msg)
        self._odom_pub.publish(self._odom)
        self._bumper_pub.publish(self._bumper)
        for msg, pub in zip(self._ranges, self._range_pubs, strict=True):
            pub.publish(msg)
        if self._scan is not None and self._scan_pub is not None:
            self._scan_pub.publish(self._scan)
        self._last_publish_wall = time.monotonic()

    # ------------------------------------------------------------------ callbacks

    def _on_cmd(self, msg: Any) -> None:
        try:
            twist = msg.twist if self.stamped else msg
            linear, angular = float(twist.linear.x), float(twist.angular.z)
        except Exception as exc:  # noqa: BLE001 -- never let a message kill the node
            self.log.warning(f"{CMD_VEL}: ignored a message: {exc}",
                             throttle_duration_sec=WARN_PERIOD)
            return
        if not (math.isfinite(linear) and math.isfinite(angular)):
            self.log.warning(f"{CMD_VEL}: ignored a command with NaN/inf "
                             f"(linear.x={linear}, angular.z={angular}): robot stops",
                             throttle_duration_sec=WARN_PERIOD)
            speed, steer = 0.0, 0.0
        else:
            speed, steer = linear, angular * self.time_step
            if abs(speed) > MAX_SPEED or abs(steer) > MAX_STEER:
                self.log.warning(f"{CMD_VEL}: clamped linear.x={linear:g} m/s, "
                                 f"angular.z={angular:g} rad/s to |v| <= {MAX_SPEED} m/s, "
                                 "|angular.z| <= "
                                 f"{MAX_STEER / self.time_step:.4g} rad/s",
                                 throttle_duration_sec=WARN_PERIOD)
        if self.lockstep:
            self._step(speed, steer)
        else:
            self._cmd = (speed, steer)
            self._cmd_wall = time.monotonic()
            if self._stopped_for_timeout:
                self._stopped_for_timeout = False

    def _check_cmd_types(self) -> None:
        """Warn once per publisher whose cmd_vel type is not the one subscribed: DDS never
        matches the two, so its commands would be lost without a word."""
        topic = self._cmd_sub.topic_name
        mine = "geometry_msgs/msg/" + ("TwistStamped" if self.stamped else "Twist")
        for info in self.node.get_publishers_info_by_topic(topic):
            key = (f"{info.node_namespace.rstrip('/')}/{info.node_name}", info.topic_type)
            if info.topic_type == mine or key in self._wrong_types:
                continue
            self._wrong_types.add(key)
            self.log.warning(
                f"{topic}: node {key[0]} publishes {info.topic_type}, but this sim_node "
                f"subscribes {mine} (stamped:={str(self.stamped).lower()}): its commands "
                f"never arrive; give both the same 'stamped'")

    def _on_tick(self) -> None:
        """Real time: one step with the latest command (zero once it is too old)."""
        if time.monotonic() - self._cmd_wall > self.cmd_timeout:
            if not self._stopped_for_timeout and self._cmd != (0.0, 0.0):
                self.log.warning(f"no {CMD_VEL} for {self.cmd_timeout} s: "
                                 "stopping the robot", throttle_duration_sec=WARN_PERIOD)
            self._stopped_for_timeout = True
            self._cmd = (0.0, 0.0)
        self._step(*self._cmd)

    def _on_wait_timer(self) -> None:
        if time.monotonic() - self._last_publish_wall >= self.lockstep_timeout:
            self._republish()

    def _move_to(self, pose: Pose | str | None, why: str) -> str:
        """Put the robot at ``pose`` (None: its start); the new scan follows."""
        target = self.sim.reset(pose)
        self.collided = False
        self._applied = (0.0, 0.0)
        self._cmd = (0.0, 0.0)
        if self.lockstep:
            self.ticks += 1
            self._publish_scan()
        text = (f"{why}: robot at ({target.x:.3f}, {target.y:.3f}, "
                f"{math.degrees(target.theta):.1f} deg)")
        self.log.info(text)
        return text

    def _on_reset(self, _request: Any, response: Any) -> Any:
        response.message = self._move_to(None, "reset")
        response.success = True
        return response

    def _on_initial_pose(self, msg: Any) -> None:
        try:
            frame = msg.header.frame_id
            p, q = msg.pose.pose.position, msg.pose.pose.orientation
            x, y = float(p.x), float(p.y)
            yaw = yaw_of(q)
        except Exception as exc:  # noqa: BLE001
            self.log.warning(f"{INITIAL_POSE}: ignored a message: {exc}")
            return
        if frame not in ("", MAP_FRAME, self.odom_frame):
            self.log.warning(f"{INITIAL_POSE}: ignored a pose in frame '{frame}' (give it in "
                             f"'{MAP_FRAME}' or '{self.odom_frame}', which coincide here)")
            return
        if not all(math.isfinite(val) for val in (x, y, yaw)):
            self.log.warning(f"{INITIAL_POSE}: ignored a pose with NaN/inf")
            return

        try:
            self._move_to(Pose(x, y, yaw), INITIAL_POSE)
        except ValueError as exc:
            self.log.warning(f"{INITIAL_POSE}: ignored: {exc}")

    def _on_marker_timer(self) -> None:
        if not self._markers_dirty:
            return
        now = time.monotonic()
        if now - self._markers_wall < MARKER_PERIOD * 0.99:
            return
        self._markers_wall = now
        self._markers_dirty = False
        stamp = self._odom.header.stamp  # the current scan's (a sonar's may be late)
        self._marker_pub.publish(self._markers.build(self.sim.pose, self._last_readings, stamp))


    # ------------------------------------------------------------------ lifecycle

    def done(self) -> bool:
        return False

    def close(self) -> None:
        self.log.info(f"stopping after {self.sim.steps} steps, {self.sim.collisions} "
                      f"collisions, sim time {self.sim.time:.1f} s")


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``ros2 run fuzzy_avoid sim_node`` and ``python -m sim_node``."""
    return run(SPEC, SimNode, argv)


if __name__ == "__main__":
    raise SystemExit(main())
