"""`ros2 run fuzzy_avoid avoidance`: a learned rule base as a drop-in obstacle-avoidance node.

Sonars in, ``cmd_vel`` out, once per complete scan (:mod:`fuzzy_avoid.core.scan_assembler`:
every sonar has a reading newer than the previous decision).  Per scan:

1. REP 117 and eq. (1) via :func:`fuzzy_avoid.core.sensing.group_distances` with
   ``unusable="very_near"``: +inf = free (l_max), -inf = blocked (l_min), NaN = unusable,
   and a group with no usable reading counts as very near (d_min) -- the safe reading;
2. the rule base gives (speed v, steering per step y2);
3. with a goal (``goal_pose``) and odometry (``odom``), :mod:`fuzzy_avoid.core.navigator` fuses
   goal seeking with that avoidance command, stops within ``goal_tolerance`` of the goal and
   reports arrival on ``goal_reached`` (and in the log);
4. ``cmd_vel`` = (linear.x = v, angular.z = y2 / time_step).

Safety: a watchdog stops the robot (zero Twist, repeated while it lasts, throttled warning)
when any sonar has been silent for more than ``sensor_timeout`` (armed from the first reading
on), and the node resumes when every sonar is fresh again.  No Range content can make it
raise: values are cleaned by REP 117 rules, and any unexpected error in a decision publishes
a zero Twist and logs.  ``reload`` (std_srvs/Trigger) re-reads the ``rule_base`` parameter's
file; a bad file is refused and the running rule base kept.

Lean on purpose (it sits in a robot's control loop): no matplotlib, no bag libraries; the hot
path is 24 small callbacks and one scalar inference.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from functools import partial
from typing import TYPE_CHECKING, Any

from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import SetParametersResult
from rclpy.node import Node
from rclpy.parameter import Parameter
from sensor_msgs.msg import Range
from std_srvs.srv import Trigger

from fuzzy_avoid.core.goal_tracker import GoalTracker
from fuzzy_avoid.core.interfaces import (
    GOAL_POSE,
    ODOM,
    RELOAD_SERVICE,
    SONAR_FRAMES,
    SONAR_TOPICS,
)
from fuzzy_avoid.core.navigator import NavigatorParams
from fuzzy_avoid.core.scan_assembler import ScanAssembler
from fuzzy_avoid.core.sensing import group_distances
from fuzzy_avoid.errors import ParameterError, StartupError
from fuzzy_avoid.files.rulebase_json import load_rulebase
from fuzzy_avoid.ros.cmd_vel import CmdVelPublisher
from fuzzy_avoid.ros.convert import stamp_to_seconds, yaw_of
from fuzzy_avoid.ros.node_support import declare_parameters, run
from fuzzy_avoid.ros.qos import POSE_QOS, SENSOR_SUB_QOS
from fuzzy_avoid.ros.specs import AVOIDANCE

if TYPE_CHECKING:
    from rclpy.context import Context

    from fuzzy_avoid.core.rulebase import RuleBase

#: Topic on which arrival at a goal is reported (the goal reached, as a PoseStamped).
GOAL_REACHED = "goal_reached"
#: Seconds between two repeats of the same warning.
WARN_PERIOD = 5.0


SPEC = AVOIDANCE


def load_rule_base(source: str) -> RuleBase:
    """Load a rule base by path or built-in name; errors name the source (one line)."""

    return load_rulebase(source)


def _describe(rb: RuleBase, source: str) -> str:
    made_by = rb.provenance.get("made_by") or rb.provenance.get("method") or "unknown"
    return f"'{source}' (made by {made_by})"


class AvoidanceNode:
    """The node object :func:`fuzzy_avoid.ros.node_support.run` spins (see module docstring).

    ``overrides`` sets parameters directly (in-process tests); normally they come from
    ``--ros-args -p``.
    """

    def __init__(self, context: Context, *,
                 overrides: dict[str, Any] | None = None) -> None:
        self.exit_code = 0
        params = [Parameter(k, value=v) for k, v in (overrides or {}).items()]
        self.node = Node(SPEC.node_name, context=context, parameter_overrides=params)
        self.log = self.node.get_logger()
        values = declare_parameters(self.node, SPEC)
        self.time_step: float = values["time_step"]
        self.sensor_timeout: float = values["sensor_timeout"]
        try:
            self.nav_params = NavigatorParams(goal_tolerance=values["goal_tolerance"],
                                              time_step=self.time_step)
        except ValueError as exc:
            raise ParameterError(str(exc)) from exc
        self.source: str = values["rule_base"]
        try:
            self.rule_base = load_rule_base(self.source)
        except Exception as exc:
            raise StartupError(f"parameter 'rule_base': cannot load '{self.source}': "
                               f"{' '.join(str(exc).split())}") from exc

        self.assembler = ScanAssembler()
        self.decisions = 0
        self._stale = False
        self._bad_frames: set[int] = set()
        self.tracker = GoalTracker(self.nav_params, pose_timeout=self.sensor_timeout)

        self.cmd_pub = CmdVelPublisher(self.node)
        self.reached_pub = self.node.create_publisher(PoseStamped, GOAL_REACHED, POSE_QOS)
        # odom before the sonars: when a pose and the scan it belongs to are ready in the
        # same wait, the executor runs callbacks in creation order, so the decision uses the
        # pose of its own scan and not the one before (a one-step lag makes goal seeking
        # overshoot and zigzag).
        self._odom_sub = self.node.create_subscription(Odometry, ODOM, self._on_odom,
                                                       SENSOR_SUB_QOS)
        self._subs = [
            self.node.create_subscription(Range, topic, partial(self._on_range, k),
                                          SENSOR_SUB_QOS)
            for k, topic in enumerate(SONAR_TOPICS)
        ]
        self._goal_sub = self.node.create_subscription(PoseStamped, GOAL_POSE, self._on_goal,
                                                       POSE_QOS)
        self._reload_srv = self.node.create_service(Trigger, RELOAD_SERVICE, self._on_reload)
        self.node.add_on_set_parameters_callback(self._on_set_parameters)
        period = min(self.time_step, self.sensor_timeout / 2.0)
        self._watchdog = self.node.create_timer(period, self._on_watchdog)
        self.log.info(f"serving rule base {_describe(self.rule_base, self.source)}; "
                      f"dT {self.time_step} s, sensor_timeout {self.sensor_timeout} s")

    # ------------------------------------------------------------------ sonar path

    def _on_range(self, index: int, msg: Any) -> None:
        now = time.monotonic()
        try:
            stamp = msg.header.stamp
            value = float(msg.range)
            t = stamp_to_seconds(stamp)
            if msg.header.frame_id != SONAR_FRAMES[index] and index not in self._bad_frames:
                self._bad_frames.add(index)
                self.log.warning(
                    f"{SONAR_TOPICS[index]}: frame_id '{msg.header.frame_id}' (expected "
                    f"'{SONAR_FRAMES[index]}'); using the reading by its topic"
                )
            if self.assembler.add(index, value, t, now):
                self._decide(now)
        except Exception as exc:  # noqa: BLE001 -- never let a message kill the node
            self.log.warning(f"{SONAR_TOPICS[index]}: ignored a reading: {exc}",
                             throttle_duration_sec=WARN_PERIOD)

    def _decide(self, now: float) -> None:
        scan = self.assembler.take()
        if now - scan.first_arrival > self.sensor_timeout:
            self._stop_stale(now)
            return
        try:
            speed, steer = self._command(scan.ranges)
        except Exception as exc:  # noqa: BLE001 -- stop safely, keep serving
            self.log.warning(f"decision failed, stopping: {type(exc).__name__}: {exc}",
                             throttle_duration_sec=WARN_PERIOD)
            speed, steer = 0.0, 0.0
        if self._stale:
            self._stale = False
            self.log.info("all sonars fresh again: resuming")
        self.decisions += 1
        self._publish(speed, steer / self.time_step)

    def _command(self, ranges: Sequence[float]) -> tuple[float, float]:
        """(speed m/s, steering per step rad) for one raw scan."""
        d, _ = group_distances(ranges, unusable="very_near")
        y = self.rule_base.infer(d)
        decision = self.tracker.decide(ranges, float(y[0]), float(y[1]), time.monotonic())
        if decision.problem:
            self.log.warning(f"{decision.problem}: stopping", throttle_duration_sec=WARN_PERIOD)
        if decision.arrived:
            self._report_arrival()
        return decision.speed, decision.steer

    def _publish(self, linear: float, angular: float) -> None:
        self.cmd_pub.publish(linear, angular)

    # ------------------------------------------------------------------ watchdog

    def _on_watchdog(self) -> None:
        if not self.assembler.heard:
            return
        now = time.monotonic()
        if self.assembler.stale(now, self.sensor_timeout):
            self._stop_stale(now)

    def _stop_stale(self, now: float) -> None:
        stale = self.assembler.stale(now, self.sensor_timeout)
        self._stale = True
        self._publish(0.0, 0.0)
        names = ", ".join(f"s{k:02d}" for k in stale) or "none"
        self.log.warning(f"sonar data older than sensor_timeout {self.sensor_timeout} s "
                         f"(silent: {names}): publishing zero cmd_vel",
                         throttle_duration_sec=WARN_PERIOD)


    # ------------------------------------------------------------------ navigation

    def _on_odom(self, msg: Any) -> None:
        try:
            p = msg.pose.pose.position
            ok = self.tracker.set_pose(float(p.x), float(p.y), yaw_of(msg.pose.pose.orientation),
                                       msg.header.frame_id, time.monotonic())
        except Exception as exc:  # noqa: BLE001 -- never let a message kill the node
            self.log.warning(f"odom: ignored a message: {exc}", throttle_duration_sec=WARN_PERIOD)
            return
        if not ok:
            self.log.warning("odom: ignored a non-finite pose", throttle_duration_sec=WARN_PERIOD)

    def _on_goal(self, msg: Any) -> None:
        try:
            x, y = float(msg.pose.position.x), float(msg.pose.position.y)
            frame = msg.header.frame_id
        except Exception as exc:  # noqa: BLE001 -- never let a message kill the node
            self.log.warning(f"{GOAL_POSE}: ignored a message: {exc}")
            return
        problem = self.tracker.set_goal(x, y, frame, time.monotonic())
        if problem:
            self.log.warning(f"{GOAL_POSE}: ignored {problem}")
            return
        self.log.info(f"navigating to goal ({x:.3f}, {y:.3f}) in frame '{frame or 'odom'}'")

    def _report_arrival(self) -> None:
        t = self.tracker
        assert t.goal is not None
        msg = PoseStamped()
        msg.header.frame_id = t.goal_frame
        msg.header.stamp = self.node.get_clock().now().to_msg()
        msg.pose.position.x, msg.pose.position.y = t.goal
        msg.pose.orientation.w = 1.0
        self.reached_pub.publish(msg)
        self.log.info(f"goal ({t.goal[0]:.3f}, {t.goal[1]:.3f}) reached: path {t.path:.2f} m "
                      f"in {time.monotonic() - t.started:.1f} s")

    # ------------------------------------------------------------------ reload, params

    def _on_reload(self, _request: Any, response: Any) -> Any:
        source = self.node.get_parameter("rule_base").value
        if not isinstance(source, str) or not source.strip():
            response.success = False
            response.message = (f"refused: parameter 'rule_base' must be a string, got "
                                f"{source!r}; keeping {_describe(self.rule_base, self.source)}")
            return response
        try:
            rb = load_rule_base(source)
        except Exception as exc:  # noqa: BLE001 -- report, keep the running rule base
            response.success = False
            response.message = (f"refused '{source}': {' '.join(str(exc).split())}; keeping "
                                f"{_describe(self.rule_base, self.source)}")
            self.log.warning(response.message)
            return response
        self.rule_base, self.source = rb, source
        response.success = True
        response.message = f"loaded rule base {_describe(rb, source)}"
        self.log.info(response.message)
        return response

    def _on_set_parameters(self, params: list[Any]) -> Any:
        for p in params:
            if p.name == "rule_base" and (not isinstance(p.value, str) or not p.value.strip()):
                return SetParametersResult(
                    successful=False, reason="rule_base must be a non-empty string")
        return SetParametersResult(successful=True)

    # ------------------------------------------------------------------ lifecycle

    def done(self) -> bool:
        return False

    def close(self) -> None:
        """Leave the robot stopped."""
        self._publish(0.0, 0.0)


def main(argv: Sequence[str] | None = None) -> int:
    return run(SPEC, AvoidanceNode, argv)


if __name__ == "__main__":
    raise SystemExit(main())
