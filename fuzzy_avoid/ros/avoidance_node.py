"""`ros2 run fuzzy_avoid avoidance`: a learned rule base as a drop-in obstacle-avoidance node.

Sonars in, ``cmd_vel`` out, once per complete scan (:mod:`fuzzy_avoid.core.scan_assembler`:
every sonar has a reading newer than the previous decision).  The readings come from 24
Range topics, or with ``input:=scan`` from a LaserScan binned into the 24 sonar cones
(:mod:`fuzzy_avoid.ros.readings`).  Per scan the node runs the decision step of
:mod:`fuzzy_avoid.core.decision` for one robot -- the same step the batch evaluation runs:

1. the guard's sonar filter (``safety``, on by default; parameters ``safety.*``) gives the
   view of the recent scans the rest decides on (``safety:=false``: the raw scan);
2. REP 117 and eq. (1) (+inf = free, -inf = blocked, NaN = unusable; a group with no
   usable reading counts as very near -- the safe reading) and the rule base give
   (speed v, steering per step y2);
3. with a goal (``goal_pose``) and odometry (``odom``), :mod:`fuzzy_avoid.core.goal_tracker`
   says where the robot is and goes, the navigator fuses goal seeking in, the robot stops
   within ``goal_tolerance`` of the goal and arrival is reported on ``goal_reached`` (and
   in the log); a goal without a recent pose holds the robot;
4. the robot's limits and the safety layer (:mod:`fuzzy_avoid.core.safety`): the command's
   time to contact with any echo in the cones across the robot's path stays above
   ``safety.time_to_contact`` (plus the filter's delay); a blocked front turns the robot
   in place toward the freer side, all 24 sonars unusable stop it.  ``safety:=false``
   serves the paper's method as published (raw readings, no limit).  The step's
   decision names the rule that decided the command (``pass``, ``time_to_contact``,
   ``turn_in_place``, ``blind_front``, ``no_data``, ...): the node publishes it on
   ``~/guard`` (``diagnostic_msgs/DiagnosticStatus``, reliable and transient local, so a
   late subscriber gets the current state) whenever the rule or its sonars change, and
   counts the rules in ``/diagnostics``;
5. ``cmd_vel`` = (linear.x = v, angular.z = y2 / time_step, within ``max_angular``), as a
   Twist or, with ``stamped``, a TwistStamped in ``frame_id``.

Safety: a watchdog stops the robot (zero command, repeated while it lasts, a warning that
names the sonars, and ``~/guard`` says so too) as soon as any sonar's stamp has not
advanced for ``sensor_timeout`` (armed from the first reading on) -- a silent sonar and a
frozen stamp alike -- and the node resumes when every sonar is fresh again.  Freshness is
judged on the node's clock: sim time under ``use_sim_time`` while ``/clock`` runs, steady
time otherwise (:mod:`fuzzy_avoid.ros.clock`).  No Range content can make it raise: values
are cleaned by REP 117 rules, and any unexpected error in a decision publishes a zero
command and logs.
Until the first reading it says, every few seconds, what it is waiting for.

The rule base can be changed while the node runs: ``reload`` (std_srvs/Trigger) re-reads
the ``rule_base`` parameter's file, and setting the parameter loads the new file (the set
is refused, with the reason, when the file is bad; the running rule base is kept).  The
watchdog runs on a thread of its own, so a file read that blocks the executor (a hung
file system) holds up decisions but never the stop: the sonars go stale and the robot is
stopped.  ``/diagnostics`` reports sonar freshness, the rule base served, the decision
rate and the guard's decisions by rule once a second.

Lean on purpose (it sits in a robot's control loop): no matplotlib, no bag libraries; the hot
path is 24 small callbacks and one decision step for one robot (the rule base's scalar
kernel); the objects start-up leaves are frozen out of the garbage collector's walks.
"""

from __future__ import annotations

import gc
import math
import threading
import time
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import SetParametersResult
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.parameter import Parameter
from std_srvs.srv import Trigger

from fuzzy_avoid.core.decision import DecisionStep, FuzzyController
from fuzzy_avoid.core.goal_tracker import GoalTracker
from fuzzy_avoid.core.interfaces import (
    DIAGNOSTICS,
    GOAL_POSE,
    GOAL_REACHED,
    ODOM,
    RELOAD_SERVICE,
)
from fuzzy_avoid.core.navigator import NavigatorParams
from fuzzy_avoid.core.safety import (
    GUARD_OFF,
    INTERVENTIONS,
    RULES,
    GuardConfig,
    RobotDecision,
    Rule,
    SafetyParams,
)
from fuzzy_avoid.core.scan_assembler import ScanAssembler
from fuzzy_avoid.core.sonar_filter import FilterParams
from fuzzy_avoid.errors import FuzzyAvoidError, InputError, ParameterError, StartupError, one_line
from fuzzy_avoid.files.rulebase_json import load_rulebase
from fuzzy_avoid.ros.clock import NodeTime
from fuzzy_avoid.ros.cmd_vel import CmdVelPublisher
from fuzzy_avoid.ros.convert import yaw_of
from fuzzy_avoid.ros.node_support import WARN_PERIOD, declare_parameters, run, waiting_for
from fuzzy_avoid.ros.qos import LATCHED_QOS, POSE_QOS, SENSOR_SUB_QOS
from fuzzy_avoid.ros.rate import EventRate
from fuzzy_avoid.ros.readings import ReadingInput
from fuzzy_avoid.ros.sonar_health import SonarHealth, reasons
from fuzzy_avoid.ros.specs import AVOIDANCE, SAFETY_PARAMS

if TYPE_CHECKING:
    from rclpy.context import Context

    from fuzzy_avoid.core.rulebase import RuleBase

#: How often the watchdog looks (s, steady clock): a stop comes within this of the timeout.
WATCHDOG_PERIOD = 0.02
#: How often /diagnostics is published (s, steady clock).
DIAGNOSTICS_PERIOD = 1.0
#: The node's own topic for the guard's decisions (private: /NAMESPACE/avoidance/guard).
GUARD_TOPIC = "~/guard"
#: The rule ~/guard names while the watchdog holds the robot (stale sonars: the node's own
#: stop, before any decision).
WATCHDOG_RULE = "stale_data"
#: Parameters that were renamed, and their new names: a start with the old one fails.
RENAMED = {"time_to_contact": "safety.time_to_contact",
           "filter_window": "safety.filter_window"}

SPEC = AVOIDANCE


def _describe(rb: RuleBase, source: str) -> str:
    made_by = rb.provenance.get("made_by") or rb.provenance.get("method") or "unknown"
    return f"'{source}' (made by {made_by})"


class AvoidanceNode:
    """The node object :func:`fuzzy_avoid.ros.node_support.run` spins (see module docstring).

    ``overrides`` sets parameters directly (in-process tests); normally they come from
    ``--ros-args -p``.
    """

    def __init__(self, context: Context, *, overrides: dict[str, Any] | None = None) -> None:
        self.exit_code = 0
        params = [Parameter(k, value=v) for k, v in (overrides or {}).items()]
        self.node = Node(SPEC.node_name, context=context, parameter_overrides=params)
        self.log = self.node.get_logger()
        refuse_renamed(getattr(self.node, "_parameter_overrides", {}) or {})
        values = declare_parameters(self.node, SPEC)
        self.time_step: float = values["time_step"]
        self.sensor_timeout: float = values["sensor_timeout"]
        #: Stamps this far ahead of the node's clock are still believed (s): never less
        #: than a step (a lockstep simulator's scan may come before its step's /clock).
        self.future_tolerance: float = max(values["future_tolerance"], self.time_step)
        try:
            self.nav_params = NavigatorParams(goal_tolerance=values["goal_tolerance"],
                                              time_step=self.time_step)
        except InputError as exc:
            raise ParameterError(str(exc)) from exc
        self.source: str = values["rule_base"]
        try:
            self.rule_base = load_rulebase(self.source)
        except (FuzzyAvoidError, OSError) as exc:
            raise StartupError(f"parameter 'rule_base': cannot load '{self.source}': "
                               f"{one_line(exc)}") from exc

        self.max_angular: float = values["max_angular"]
        self.guard_config = guard_config(values)
        self.step = DecisionStep(self._controller(self.rule_base), 1, guard=self.guard_config,
                                 navigator=self.nav_params)
        self.interventions = 0  # decisions the guard changed (Rule INTERVENTIONS)
        self.turns = 0  # decisions that turned in place (blocked front)
        self.rule_counts = dict.fromkeys(RULES, 0)
        self._blocked = False
        self._guard_state: tuple[str, tuple[int, ...]] | None = None
        self._guard_lock = threading.Lock()
        self.assembler = ScanAssembler()
        self.clock = NodeTime(self.node, on_jump=self._on_clock_jump)
        self.tracker = GoalTracker(self.nav_params, pose_timeout=self.sensor_timeout)
        self.decisions = 0
        self.stops = 0  # zero commands from the watchdog
        self._stale = False
        self._reset_pending = False  # the watchdog thread asks the executor's to reset
        #: The sonars the last scan could not use, with why (1-based number -> reason).
        self.unusable: dict[int, str] = {}
        self._waiting_since, self._waiting_said = time.monotonic(), -math.inf
        self._rate = EventRate()  # the decision rate in /diagnostics
        self._goal_clock = self.node.get_clock().now()

        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.cmd_pub = CmdVelPublisher(self.node, stamped=values["stamped"],
                                       frame_id=values["frame_id"])
        self.reached_pub = self.node.create_publisher(PoseStamped, GOAL_REACHED, POSE_QOS)
        self.diag_pub = self.node.create_publisher(DiagnosticArray, DIAGNOSTICS, 10)
        self.guard_pub = self.node.create_publisher(DiagnosticStatus, GUARD_TOPIC, LATCHED_QOS)
        self._publish_guard("waiting", (), DiagnosticStatus.WARN, "no decision yet", {})
        # odom before the sonars: when a pose and the scan it belongs to are ready in the
        # same wait, the executor runs callbacks in creation order, so the decision uses the
        # pose of its own scan and not the one before (a one-step lag makes goal seeking
        # overshoot and zigzag).
        self._odom_sub = self.node.create_subscription(
            Odometry, ODOM, self._on_odom, SENSOR_SUB_QOS)
        self.input = ReadingInput(self.node, self._on_reading, kind=values["input"],
                                  sonar_prefix=values["sonar_prefix"],
                                  scan_origin=(values["scan_x"], values["scan_y"],
                                               values["scan_yaw"]), sequence=True)
        self.topics = self.input.topics
        self.health = SonarHealth(self.assembler, self.clock, self.log, self.topics,
                                  timeout=self.sensor_timeout,
                                  tolerance=self.future_tolerance)
        self._goal_sub = self.node.create_subscription(
            PoseStamped, GOAL_POSE, self._on_goal, POSE_QOS)
        self._reload_srv = self.node.create_service(Trigger, RELOAD_SERVICE, self._on_reload)
        self.node.add_on_set_parameters_callback(self._on_set_parameters)
        self._diag_timer = self.node.create_timer(DIAGNOSTICS_PERIOD, self._on_diagnostics,
                                                  clock=steady)
        self._closing = threading.Event()
        self._watchdog = threading.Thread(target=self._watch, name="avoidance-watchdog",
                                          daemon=True)
        self._watchdog.start()
        self.log.info(f"serving rule base {_describe(self.rule_base, self.source)}; "
                      f"dT {self.time_step} s, sensor_timeout {self.sensor_timeout} s, "
                      f"{self.input.describe()}; guard: {self.guard_config.describe()}")

    # ------------------------------------------------------------------ sonar path

    def _on_reading(self, index: int, value: float, stamp: float,
                    sequence: int | None = None) -> None:
        try:
            now, rebased = self.clock.now()
            if rebased:
                self.assembler.rebase(now)
            if self.assembler.add(index, value, stamp, now, sequence):
                self._decide(now)
        except Exception as exc:  # noqa: BLE001 -- never let a message kill the node
            self.log.warning(f"{self.topics[min(index, len(self.topics) - 1)]}: ignored a "
                             f"reading: {exc}", throttle_duration_sec=WARN_PERIOD)

    def _decide(self, now: float) -> None:
        scan = self.assembler.take()
        if self._reset_pending:  # the watchdog stopped the robot: the history is old
            self._reset_pending = False
            self.step.reset()
        if now - scan.first_arrival > self.sensor_timeout:
            self._stop_stale(now)
            return
        problem = self.clock.problem(self.sensor_timeout)
        if problem:
            self._stop_stale(now, problem)
            return
        self.unusable = self.health.judge(scan, now)
        if len(self.unusable) == self.assembler.count:
            self.rule_counts[Rule.STALE_DATA] += 1
            self._stop_stale(now, reasons(self.unusable))
            return
        try:
            speed, steer = self._command(scan.ranges, self.unusable)
        except Exception as exc:  # noqa: BLE001 -- stop safely, keep serving
            self.log.warning(f"decision failed, stopping: {type(exc).__name__}: {exc}",
                             throttle_duration_sec=WARN_PERIOD)
            speed, steer = 0.0, 0.0
        if self._stale:
            self._stale = False
            self.log.info(f"{'all sonars' if self.input.kind == 'sonar' else 'the scan'} "
                          "fresh again: resuming")
        self.decisions += 1
        self._rate.tick(time.monotonic())
        angular = max(-self.max_angular, min(self.max_angular, steer / self.time_step))
        self.cmd_pub.publish(speed, angular)

    def _command(self, ranges: Sequence[float], unusable: dict[int, str] | None = None
                 ) -> tuple[float, float]:
        """(speed m/s, steering per step rad) for one raw scan: the decision step."""
        target = self.tracker.pursuit(time.monotonic())
        if target.problem:
            self.log.warning(f"{target.problem}: stopping", throttle_duration_sec=WARN_PERIOD)
        poses = goals = None
        if target.pose is not None and target.goal is not None:
            poses, goals = [target.pose], [target.goal]
        mask = None
        if unusable:
            mask = [[k + 1 in unusable for k in range(self.assembler.count)]]
        result = self.step.decide([ranges], poses, goals, hold=[True] if target.hold else None,
                                  unusable=mask)
        if goals is not None and bool(result.arrived[0]):
            self.tracker.reached()
            self._report_arrival()
        decision = result.decision[0]
        self._note(decision)
        return decision.speed, decision.steer

    def _note(self, d: RobotDecision) -> None:
        """Count the decision; say when a blocked front begins and ends; publish a change."""
        self.rule_counts[d.rule] += 1
        if d.rule in INTERVENTIONS:
            self.interventions += 1
        if d.turning:
            self.turns += 1
        if d.turning and not self._blocked:
            side = "left" if d.steer > 0 else "right"
            self.log.info(f"safety: path ahead blocked (asked for {d.requested_speed:+.3f} "
                          f"m/s): turning in place to the {side}",
                          throttle_duration_sec=WARN_PERIOD)
        elif self._blocked and not d.turning:
            self.log.info("safety: path ahead free again", throttle_duration_sec=WARN_PERIOD)
        self._blocked = d.turning
        if self._guard_state != (d.rule.value, d.sonars):
            self._publish_guard(d.rule.value, d.sonars, _LEVELS.get(d.rule, DiagnosticStatus.OK),
                                d.describe(), decision_values(d))

    def _publish_guard(self, rule: str, sonars: tuple[int, ...], level: bytes, message: str,
                       values: dict[str, str]) -> None:
        """Publish the guard's state on ~/guard (from either thread)."""
        status = DiagnosticStatus(
            level=level, name=f"{self.node.get_name()}: guard",
            hardware_id=self.node.get_name(),
            message=message if self.step.guard.enabled or rule == "waiting"
            else f"guard off (safety:=false): {message}",
            values=[KeyValue(key="rule", value=rule),
                    KeyValue(key="sonars", value=" ".join(f"s{k:02d}" for k in sonars)),
                    *(KeyValue(key=k, value=v) for k, v in values.items())])
        with self._guard_lock:
            self._guard_state = (rule, sonars)
            self.guard_pub.publish(status)

    # ------------------------------------------------------------------ watchdog

    def _watch(self) -> None:
        """The watchdog thread: a look every WATCHDOG_PERIOD until the node closes."""
        while not self._closing.wait(WATCHDOG_PERIOD) and self.node.context.ok():
            try:
                self._on_watchdog()
            except Exception as exc:  # noqa: BLE001 -- the watchdog must not die
                self.cmd_pub.stop()
                self.log.error(f"watchdog: {type(exc).__name__}: {exc}; stopped the robot",
                               throttle_duration_sec=WARN_PERIOD)

    def _on_watchdog(self) -> None:
        now, rebased = self.clock.now()
        if rebased:
            self.assembler.rebase(now)
        if not self.assembler.heard:
            self._say_waiting()
            return
        problem = self.clock.problem(self.sensor_timeout)
        if problem:
            self._stop_stale(now, problem, watchdog=True)
        elif self.assembler.stale(now, self.sensor_timeout):
            self._stop_stale(now, watchdog=True)

    def _on_clock_jump(self, why: str) -> None:
        """The node's clock jumped back (or changed kind): stop at once, forget the history
        and the stamps of the old time line (called where the clock moved: the executor)."""
        now, _ = self.clock.now()
        self.assembler.restart(now)
        self.health.restart()
        self._stale = False  # (re-entered just below: the reset happens here and now)
        self._stop_stale(now, why)
        self.clock.clear_jump()

    def _stop_stale(self, now: float, why: str = "", *, watchdog: bool = False) -> None:
        stale = self.assembler.stale(now, self.sensor_timeout)
        if not self._stale:
            # the filter's history is old now; the robot has stopped.  The watchdog's
            # thread leaves the reset to the executor's, which runs the step.
            if watchdog:
                self._reset_pending = True
            else:
                self.step.reset()
        self._stale = True
        self.stops += 1
        self.cmd_pub.stop()
        if not stale and not why:
            stale = list(range(1, self.assembler.count + 1))
        names = (", ".join(f"s{k:02d}" for k in stale) or "none") \
            if self.input.kind == "sonar" else self.topics[0]
        reason = why or "no new stamp"
        data = "sonar data" if self.input.kind == "sonar" else "scan data"
        if self._guard_state is None or self._guard_state[0] != WATCHDOG_RULE:
            self._publish_guard(WATCHDOG_RULE, tuple(stale), DiagnosticStatus.ERROR,
                                f"stopped: no usable {data} ({reason}; older than "
                                f"sensor_timeout: {names})",
                                {"why": reason})
        self.log.warning(f"{data} older than sensor_timeout {self.sensor_timeout} s or unusable "
                         f"(stale: {names}; {reason}): publishing zero cmd_vel",
                         throttle_duration_sec=WARN_PERIOD)

    def _say_waiting(self) -> None:
        now = time.monotonic()
        if now - self._waiting_said < WARN_PERIOD:
            return
        self._waiting_said = now
        self.log.info(f"{waiting_for(self.node, self.topics)}, "
                      f"{now - self._waiting_since:.0f} s; the robot is not driven")

    def _on_diagnostics(self) -> None:
        now, _ = self.clock.now()
        n, rate = self.decisions, self._rate.per_second(time.monotonic())
        stale = self.assembler.stale(now, self.sensor_timeout)
        oldest = now - self.assembler.oldest_advance()
        problem = self.clock.problem(self.sensor_timeout)
        unusable = dict(self.unusable)
        sonars = DiagnosticStatus(name=f"{self.node.get_name()}: sonars",
                                  hardware_id=self.node.get_name())
        if not self.assembler.heard:
            sonars.level, sonars.message = DiagnosticStatus.WARN, "no reading yet"
        elif stale or unusable or problem:
            sonars.level = DiagnosticStatus.ERROR
            parts = (["stale: " + ", ".join(f"s{k:02d}" for k in stale)] if stale else []) + \
                (["unusable: " + reasons(unusable)] if unusable else []) + \
                ([f"clock: {problem}"] if problem else [])
            sonars.message = "; ".join(parts)
        else:
            sonars.level, sonars.message = DiagnosticStatus.OK, "fresh"
        sonars.values = [KeyValue(key="oldest reading age (s)",
                                  value=f"{oldest:.3f}" if math.isfinite(oldest) else "never"),
                         KeyValue(key="sensor_timeout (s)", value=f"{self.sensor_timeout:g}"),
                         KeyValue(key="watchdog stops", value=str(self.stops)),
                         KeyValue(key="unusable",
                                  value=" ".join(f"s{k:02d}" for k in sorted(unusable)))]
        made_by = self.rule_base.provenance.get("made_by", "unknown")
        rules = DiagnosticStatus(name=f"{self.node.get_name()}: rule base",
                                 hardware_id=self.node.get_name(), level=DiagnosticStatus.OK,
                                 message=self.source,
                                 values=[KeyValue(key="made by", value=str(made_by))])
        decisions = DiagnosticStatus(
            name=f"{self.node.get_name()}: decisions", hardware_id=self.node.get_name(),
            level=DiagnosticStatus.OK, message=f"{rate:.1f} per second",
            values=[KeyValue(key="decisions per second", value=f"{rate:.2f}"),
                    KeyValue(key="decisions", value=str(n))])
        safety = DiagnosticStatus(
            name=f"{self.node.get_name()}: safety", hardware_id=self.node.get_name(),
            level=DiagnosticStatus.OK,
            message=("off (safety:=false)" if not self.step.guard.enabled else
                     "turning in place: path ahead blocked" if self._blocked else "on"),
            values=[KeyValue(key="guard", value=self.guard_config.describe()),
                    KeyValue(key="safety interventions", value=str(self.interventions)),
                    KeyValue(key="turns in place", value=str(self.turns)),
                    *(KeyValue(key=f"rule {r.value}", value=str(c))
                      for r, c in self.rule_counts.items())])
        msg = DiagnosticArray(status=[sonars, rules, decisions, safety])
        msg.header.stamp = self.node.get_clock().now().to_msg()
        self.diag_pub.publish(msg)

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
            self.log.warning(f"{GOAL_POSE}: ignored a message: {exc}",
                             throttle_duration_sec=WARN_PERIOD)
            return
        now = time.monotonic()
        problem = self.tracker.set_goal(x, y, frame, now)
        if problem:
            self.log.warning(f"{GOAL_POSE}: ignored {problem}", throttle_duration_sec=WARN_PERIOD)
            return
        self._goal_clock = self.node.get_clock().now()  # "reached in": the node's own time
        skipped = self.tracker.goal_log_due(now)  # goals may come at any rate
        if skipped is not None:
            more = f" ({skipped} goals since the last one logged)" if skipped else ""
            self.log.info(f"navigating to goal ({x:.3f}, {y:.3f}) in frame "
                          f"'{frame or 'odom'}'{more}")

    def _report_arrival(self) -> None:
        t = self.tracker
        assert t.goal is not None
        msg, now = PoseStamped(), self.node.get_clock().now()
        msg.header.frame_id, msg.header.stamp = t.goal_frame, now.to_msg()
        msg.pose.position.x, msg.pose.position.y = t.goal
        msg.pose.orientation.w = 1.0
        self.reached_pub.publish(msg)
        took = (now - self._goal_clock).nanoseconds / 1e9
        self.log.info(f"goal ({t.goal[0]:.3f}, {t.goal[1]:.3f}) reached: path {t.path:.2f} m "
                      f"in {took:.1f} s" + (" of sim time" if self.clock.base == "sim" else ""))

    # ------------------------------------------------------------------ rule base changes

    def _load(self, source: Any) -> tuple[RuleBase | None, str]:
        """Load ``source`` (in the executor: a file read that blocks holds up decisions, never
        the watchdog); (rule base, message) or (None, why not)."""
        if not isinstance(source, str) or not source.strip():
            return None, (f"refused: parameter 'rule_base' must be a file or a built-in name, "
                          f"got {source!r}; keeping {_describe(self.rule_base, self.source)}")
        try:
            rb = load_rulebase(source)
        except (FuzzyAvoidError, OSError) as exc:
            return None, (f"refused '{source}': {one_line(exc)}; keeping "
                          f"{_describe(self.rule_base, self.source)}")
        return rb, f"loaded rule base {_describe(rb, source)}"

    def _on_reload(self, _request: Any, response: Any) -> Any:
        source = self.node.get_parameter("rule_base").value
        rb, text = self._load(source)
        if rb is not None:
            self._serve(rb, source)
            self.log.info(text)
        else:
            self.log.warning(text)
        response.success, response.message = rb is not None, text
        return response

    def _on_set_parameters(self, params: list[Any]) -> Any:
        for p in params:
            if p.name == "rule_base":
                rb, text = self._load(p.value)
                if rb is None:
                    self.log.warning(text)
                    return SetParametersResult(successful=False, reason=text)
                self._serve(rb, p.value)
                self.log.info(text)
        return SetParametersResult(successful=True)

    @staticmethod
    def _controller(rb: RuleBase) -> FuzzyController:
        return FuzzyController(rb, "rule base", single=True)

    def _serve(self, rb: RuleBase, source: str) -> None:
        """Serve ``rb`` from the next decision on (the guard's state is kept)."""
        self.rule_base, self.source = rb, source
        self.step.controller = self._controller(rb)

    # ------------------------------------------------------------------ lifecycle

    def done(self) -> bool:
        return False

    def close(self) -> None:
        """Stop the watchdog thread and leave the robot stopped."""
        self._closing.set()
        self._watchdog.join(timeout=1.0)
        self.cmd_pub.stop()


def guard_config(values: dict[str, Any]) -> GuardConfig:
    """The guard the node's parameters ask for (``safety`` and ``safety.*``)."""
    if not values["safety"]:
        return GUARD_OFF
    step = float(values["time_step"])
    given = {p.name.removeprefix("safety."): values[p.name] for p in SAFETY_PARAMS}
    try:
        return GuardConfig(
            filter=FilterParams(window=given.pop("filter_window"),
                                compensate_motion=given.pop("filter_compensate_motion"),
                                smooth=given.pop("filter_smooth"),
                                clear_scans=given.pop("filter_clear_scans"), time_step=step),
            safety=SafetyParams(**given, time_step=step))
    except FuzzyAvoidError as exc:
        raise ParameterError(f"parameters safety.*: {exc}") from exc


def refuse_renamed(overrides: dict[str, Any]) -> None:
    """A parameter given by its old name (:data:`RENAMED`) is an error, not ignored: a
    safety setting that silently fell back to its default would be worse than none."""
    old = sorted(name for name in overrides if name in RENAMED)
    if old:
        raise ParameterError("; ".join(f"parameter '{name}' is now '{RENAMED[name]}'"
                                       for name in old))


def decision_values(d: RobotDecision) -> dict[str, str]:
    """The key/value pairs ~/guard carries for one decision besides its rule and sonars."""
    return {"speed (m/s)": f"{d.speed:.4f}", "steer (rad/step)": f"{d.steer:.4f}",
            "requested speed (m/s)": f"{d.requested_speed:.4f}",
            "requested steer (rad/step)": f"{d.requested_steer:.4f}",
            "limit (m/s)": "none" if math.isinf(d.limit) else f"{d.limit:.4f}",
            "turning in place": str(d.turning).lower()}


#: The ~/guard level of each rule: OK while the command goes through (or the navigation
#: stops it), WARN while the guard changes it, ERROR with nothing to see.
_LEVELS = {**{r: DiagnosticStatus.WARN for r in INTERVENTIONS},
           Rule.SPEED_CLIP: DiagnosticStatus.OK, Rule.TURN_CLIP: DiagnosticStatus.OK,
           Rule.NO_DATA: DiagnosticStatus.ERROR}


def _started(context: Context) -> AvoidanceNode:
    """The node, with everything start-up made moved out of the garbage collector's way:
    the thousands of objects rclpy, numpy and the rule base leave behind would otherwise be
    walked by every full collection, a pause of tens of milliseconds in the control loop."""
    node = AvoidanceNode(context)
    gc.collect()
    gc.freeze()
    return node


def main(argv: Sequence[str] | None = None) -> int:
    return run(SPEC, _started, argv)


if __name__ == "__main__":
    raise SystemExit(main())
