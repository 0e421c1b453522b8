"""`ros2 run fuzzy_avoid teleop`: keyboard teleop / scripted demonstrator + bag recording.

The rclpy shell around the ROS-free parts of :mod:`teleop`:

* ``source:=keyboard`` (default): :mod:`teleop.keys` (teleop_twist_keyboard's bindings) read
  from the terminal (:mod:`teleop.terminal`); while a motion key is held (repeated within
  ``key_timeout``) the command is published on ``cmd_vel`` at ``rate`` Hz, then one zero
  Twist; ``k``/space stop at once.  The screen (:mod:`teleop.screen`) shows the robot, its
  sonars and the world around at the same rate.
* ``source:=demonstrator``: :class:`teleop.demonstrator.Demonstrator` answers every
  complete scan once (lockstep or real time), at 0.15 m/s, through the same ``cmd_vel``.
  It plans travel goals on the ``world`` file and follows them with ``odom``; obstacle
  avoidance comes from the sonars only.  ``max_steps`` ends the run (the bag is closed,
  then the robot is stopped).
* ``record:=DIR``: a rosbag2 MCAP bag (:mod:`fuzzy_avoid.bag.writer`) of ``topics``, subscribed
  *raw* (the CDR bytes as received, no decode/re-encode) as soon as each topic has a
  publisher, with a QoS adapted to the offers (as ``ros2 bag record`` does) and the offered
  QoS stored per topic.  Timestamps are the middleware's reception times.

Shutdown (Ctrl-C, SIGTERM, end of the demonstration, an error): the robot gets a zero
Twist, the bag is closed (summary + metadata.yaml), the terminal is restored.  A recording
error (full disk, unwritable file) stops the robot and ends the node with exit code 1; the
messages written before are kept.
"""

from __future__ import annotations

import math
import os
import signal
import sys
import time
from collections.abc import Callable, Sequence
from functools import partial
from typing import TYPE_CHECKING, Any

import numpy as np
from geometry_msgs.msg import PoseWithCovarianceStamped
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.parameter import Parameter

from fuzzy_avoid.bag.recording import TopicTable
from fuzzy_avoid.bag.writer import BagRecorder, default_custom_data
from fuzzy_avoid.core.interfaces import (
    BUMPER,
    CLOCK,
    CMD_VEL,
    INITIAL_POSE,
    MAP_FRAME,
    MARKER_ARRAY_TYPE,
    ODOM,
    ODOM_TYPE,
    RANGE_TYPE,
    SONAR_TOPICS,
    WORLD_MARKERS,
)
from fuzzy_avoid.core.scan_assembler import ScanAssembler
from fuzzy_avoid.errors import RecorderError, StartupError
from fuzzy_avoid.progress import Progress
from fuzzy_avoid.ros.cmd_vel import CmdVelPublisher
from fuzzy_avoid.ros.convert import stamp_to_seconds, yaw_of
from fuzzy_avoid.ros.node_support import WARN_PERIOD, declare_parameters, run, waiting_for
from fuzzy_avoid.ros.qos import POSE_QOS
from fuzzy_avoid.ros.specs import TELEOP
from teleop.demonstrator import Demonstrator
from teleop.keys import KeyCommand, decode_keys
from teleop.ros.tap import TopicTap
from teleop.screen import ViewState, WorldView, render, world_from_markers
from teleop.terminal import Terminal

if TYPE_CHECKING:
    from rclpy.context import Context

#: How often the graph is polled for the publishers of topics still to subscribe (s).
DISCOVERY_PERIOD = 0.5
#: How often the recorder is ticked (its reorder window drained, its chunk flushed) (s).
TICK_PERIOD = 0.1
#: How often the terminal is read for keys (s).
KEY_PERIOD = 0.02
#: How long the demonstrator waits for the scan after an initialpose before it gives up (s).
TELEPORT_TIMEOUT = 2.5
#: How long close() keeps spinning so messages already on the wire reach the bag (s).
CLOSE_DRAIN = 0.3


SPEC = TELEOP


class TeleopNode:
    """The node object :func:`fuzzy_avoid.ros.node_support.run` spins (see the module docstring).

    ``overrides`` sets parameters directly (in-process tests); ``stdin_fd``/``stdout`` pick
    the terminal (default: the process's own).
    """

    def __init__(self, context: Context, *,
                 overrides: dict[str, Any] | None = None, stdin_fd: int | None = None,
                 stdout: Any = None) -> None:

        self.exit_code = 0
        self.context = context
        params = [Parameter(k, value=v) for k, v in (overrides or {}).items()]
        self.node = Node(SPEC.node_name, context=context, parameter_overrides=params)
        self.log = self.node.get_logger()
        v = declare_parameters(self.node, SPEC)
        self.values = v
        self.source: str = v["source"]
        self.time_step: float = v["time_step"]
        self.rate: float = v["rate"]
        self.max_steps: int = v["max_steps"]
        self.wait_topics: float = v["wait_topics"]
        self.started = time.monotonic()
        self.closed = False
        self.finished = False  # the demonstrator ran its max_steps
        self.failure: str | None = None
        self.notice = ""  # last message shown on the screen's status line

        # Who drives.
        self.command = KeyCommand(v["speed"], v["turn"], v["key_timeout"])
        self.demonstrator = None
        self.world_name = ""
        if self.source == "demonstrator":
            self.demonstrator = self._make_demonstrator(v["world"], v["seed"], v["wander"],
                                                        v["episode_steps"])
        self.terminal = None
        self.stdout = stdout if stdout is not None else sys.stdout
        self._stdin_fd = stdin_fd
        if self.source == "keyboard" and not Terminal.available(stdin_fd):
            raise StartupError("source 'keyboard' needs a terminal on stdin "
                               "(run it in a terminal, or use -p source:=demonstrator)")

        # What it sees (screen, demonstrator).
        self.assembler = ScanAssembler()
        self.ranges: list[float] = [math.nan] * len(SONAR_TOPICS)
        self.heard_sonar = False  # until then the screen says "no sonar data", not nan
        self._sonar_names = [self.node.resolve_topic_name(n) for n in SONAR_TOPICS]
        self._waiting_said = -math.inf
        self.pose: tuple[float, float, float] | None = None
        self.pose_stamp = -1.0
        self.world_view = WorldView()
        self.pending_scan: Any = None
        self.pending_since = 0.0
        self.pending_teleport: Any = None  # (scan left unanswered, monotonic time)
        self.teleports = 0
        self.steps = 0
        self.collisions = 0
        self.last_cmd = (0.0, 0.0)
        self._sent_stop = True
        self._ready = False
        self._wait_warned = False

        self.cmd_pub = CmdVelPublisher(self.node, stamped=v["stamped"], frame_id=v["frame_id"])
        self.pose_pub = None
        if self.demonstrator is not None and self.demonstrator.wander == "episodes":

            self.pose_pub = self.node.create_publisher(PoseWithCovarianceStamped,
                                                       INITIAL_POSE, POSE_QOS)

        # Topics: recorded ones (raw) and those decoded for the screen / demonstrator.
        self.table = TopicTable()
        self.tap = TopicTap(self.node, self.table, say=self._say, fail=self._fail)
        record_path: str = v["record"]
        self.table.record(self.node.resolve_topic_name(n)
                          for n in (v["topics"] if record_path else []))
        for k, name in enumerate(SONAR_TOPICS):
            self._listen(name, RANGE_TYPE, partial(self._on_range, k))
        self._listen(ODOM, ODOM_TYPE, self._on_odom)
        self._listen(WORLD_MARKERS, MARKER_ARRAY_TYPE, self._on_markers)
        self._listen(BUMPER, RANGE_TYPE, self._on_bumper)

        # The recorder (created last but one: a failure here leaves nothing behind).
        self.recorder: BagRecorder | None = None
        if record_path:
            self.recorder = BagRecorder(
                record_path, compression=v["compression"],
                custom_data=self._custom_data(),
            )
            try:
                self.recorder.open()
            except RecorderError as exc:
                raise StartupError(str(exc)) from None

        # Timers on the steady clock: under use_sim_time, with a lockstep simulator that
        # waits for our command, a timer on the node clock would wait forever.
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.tap.recorder = self.recorder
        self.tap.discover()
        self.node.create_timer(DISCOVERY_PERIOD, self.tap.discover, clock=self._steady)
        self.node.create_timer(TICK_PERIOD, self._on_tick, clock=self._steady)
        self.node.create_timer(1.0, self._on_waiting, clock=self._steady)
        self.node.create_timer(1.0 / self.rate, self._on_control, clock=self._steady)
        self.progress = None
        if self.source == "keyboard":
            self.node.create_timer(KEY_PERIOD, self._on_keys, clock=self._steady)
            self.terminal = Terminal(stdin_fd, self.stdout, full_screen=v["screen"])
            self.terminal.enter()  # last: nothing after this can fail and skip close()
        else:
            self.progress = Progress(self.max_steps or None, "teleop demonstrator",
                                     interval=5.0)
            self.node.create_timer(0.1, self._on_pending, clock=self._steady)
        # The view is drawn for the keyboard operator; the demonstrator prints progress.
        self.screen_on = self.terminal is not None and bool(v["screen"]) and \
            self._stdout_is_tty()
        # A closed terminal (SIGHUP) ends the node like SIGTERM: robot stopped, bag closed.
        self._previous_hup = signal.signal(
            signal.SIGHUP, lambda _s, _f: os.kill(os.getpid(), signal.SIGTERM))
        what = f"recording to {record_path}" if record_path else "not recording"
        self._say(f"teleop ({self.source}) started, {what}")

    # ------------------------------------------------------------------ set-up helpers

    def _make_demonstrator(self, world: str, seed: int, wander: str, episode_steps: int) -> Any:
        world_obj = None
        if world.strip():
            try:
                from sim_node.world import load_world

                world_obj = load_world(world)
            except ImportError as exc:
                raise StartupError(f"parameter 'world': the simulator library is not "
                                   f"available ({exc})") from None
            except (ValueError, OSError) as exc:  # WorldError names the file and field
                raise StartupError(f"parameter 'world': {' '.join(str(exc).split())}") \
                    from None
            self.world_name = getattr(world_obj, "name", world)
        return Demonstrator(world_obj, seed=seed, wander=wander, episode_steps=episode_steps)

    def _custom_data(self) -> dict[str, str]:
        keys: tuple[str, ...] = ("source", "speed", "turn", "rate", "key_timeout", "time_step")
        if self.source == "demonstrator":
            keys += ("world", "wander", "episode_steps", "seed", "max_steps")
        text = " ".join(f"{k}={self.values[k]}" for k in keys)
        return default_custom_data({"teleop_parameters": text,
                                    "source": self.source})

    def _listen(self, name: str, msgtype: str, handler: Callable[[Any, int], None]) -> None:
        self.table.decode(self.node.resolve_topic_name(name), msgtype, handler)

    def _stdout_is_tty(self) -> bool:
        try:
            return bool(self.stdout.isatty())
        except (AttributeError, ValueError):
            return False

    # ------------------------------------------------------------------ sensing

    def _on_range(self, index: int, msg: Any, _received: int) -> None:
        value = float(msg.range)
        self.ranges[index] = value
        if not self.heard_sonar:
            self.heard_sonar = True
            if self.notice.startswith("waiting for"):
                self._say("sonar data arriving")
        if self.demonstrator is None or self.finished or self.failure:
            return
        if not self._drive_ready():
            return  # collect scans only from now on: the first one answered must be fresh
        stamp = stamp_to_seconds(msg.header.stamp)
        if self.assembler.add(index, value, stamp, time.monotonic()):
            scan = self.assembler.take()
            self.pending_teleport = None  # a new stamp: the simulator acted on it
            if self._needs_pose() and abs(self.pose_stamp - scan.stamp) > 1e-9:
                self.pending_scan, self.pending_since = scan, time.monotonic()
            else:
                self._decide(scan)

    def _needs_pose(self) -> bool:
        return self.demonstrator is not None and bool(self.demonstrator.uses_pose)

    def _on_odom(self, msg: Any, _received: int) -> None:
        q = msg.pose.pose.orientation
        theta = yaw_of(q)
        p = msg.pose.pose.position
        self.pose = (float(p.x), float(p.y), theta)
        self.pose_stamp = stamp_to_seconds(msg.header.stamp)
        scan = self.pending_scan
        if scan is not None and abs(self.pose_stamp - scan.stamp) <= 1e-9:
            self.pending_scan = None
            self._decide(scan)

    def _on_pending(self) -> None:
        """A scan waiting for its odometry too long: decide with the latest pose.  A teleport
        nobody acted on: answer the scan it left unanswered, and stop teleporting."""
        waiting = self.pending_teleport
        if waiting is not None and time.monotonic() - waiting[1] > TELEPORT_TIMEOUT:
            self.pending_teleport = None
            self._no_teleports(f"no new scan {TELEPORT_TIMEOUT:g} s after an initialpose")
            self._decide(waiting[0])
        scan = self.pending_scan
        if scan is not None and time.monotonic() - self.pending_since > 2 * TICK_PERIOD:
            self.pending_scan = None
            self._decide(scan)
        if self.progress is not None:
            self.progress.update(self.steps, messages=self._written(),
                                 episodes=self.teleports + 1, collisions=self.collisions)

    def _on_markers(self, msg: Any, _received: int) -> None:
        self.world_view = world_from_markers(msg.markers, self.world_view)

    def _on_bumper(self, msg: Any, _received: int) -> None:
        if float(msg.range) == -math.inf:
            self.collisions += 1

    # ------------------------------------------------------------------ driving

    def _drive_ready(self) -> bool:
        """Demonstrator: only start once the bag hears every topic and cmd_vel has a
        listener besides our own recorder (else the first command could go unanswered)."""
        if self._ready:
            return True
        waited = time.monotonic() - self.started
        # /clock only when one runs (a real-time simulator or robot has none): messages
        # recorded before the tap hears the clock would count from 0, not on sim time
        missing = [name for name in self.table.missing_recorded(
            lambda t: self.tap.publisher_count(t.name) > 0)
            if name != CLOCK or self.node.count_publishers(CLOCK) > 0]
        if CLOCK not in missing and self.node.count_publishers(CLOCK) > 0 \
                and not self.tap.log_clock.heard:
            missing.append(CLOCK)
        listeners = self.cmd_pub.get_subscription_count() - self._own_cmd_listeners()
        if listeners < 1:
            return False  # nobody would act on the command: keep waiting, always
        if missing and waited < self.wait_topics:
            return False
        if missing and not self._wait_warned:
            self._wait_warned = True
            self._say(f"recording without {', '.join(missing)} (no publisher after "
                      f"{self.wait_topics:g} s)", warn=True)
        self._ready = True
        return True

    def _decide(self, scan: Any) -> None:
        assert self.demonstrator is not None
        if self.finished or self.failure or self.closed:
            return  # closing: nothing may move the robot after its final zero Twist
        decision = self.demonstrator.decide(scan.ranges, self.pose)
        if decision.teleport is not None:
            if self.pose_pub is not None and self.pose_pub.get_subscription_count() > 0:
                self._teleport(decision.teleport)
                self.pending_teleport = (scan, time.monotonic())
                return  # the simulator answers with a new scan from the new pose
            self._no_teleports("nobody subscribes to initialpose")
            decision = self.demonstrator.decide(scan.ranges, self.pose)
        self._publish(decision.speed, decision.y2 / self.time_step)
        self.steps += 1
        if self.max_steps and self.steps >= self.max_steps:
            self.finished = True

    def _teleport(self, pose: tuple[float, float, float]) -> None:
        """Start a new episode: the robot to ``pose`` (map frame), as RViz's 2D Pose
        Estimate would put it."""
        assert self.pose_pub is not None
        msg = PoseWithCovarianceStamped()
        msg.header.frame_id = MAP_FRAME
        msg.header.stamp = self.node.get_clock().now().to_msg()
        msg.pose.pose.position.x, msg.pose.pose.position.y = float(pose[0]), float(pose[1])
        msg.pose.pose.orientation.z = math.sin(pose[2] / 2.0)
        msg.pose.pose.orientation.w = math.cos(pose[2] / 2.0)
        self.pose_pub.publish(msg)
        self.teleports += 1

    def _no_teleports(self, why: str) -> None:
        assert self.demonstrator is not None
        self.demonstrator.stop_teleporting()
        self._say(f"demonstrator: no episodes ({why}); driving on with f(d) alone", warn=True)

    def _publish(self, linear: float, angular: float) -> None:
        self.cmd_pub.publish(linear, angular)
        self.last_cmd = self.cmd_pub.last

    def _on_keys(self) -> None:
        if self.terminal is None or self.failure or self.closed:
            return
        now = time.monotonic()
        for key in decode_keys(self.terminal.read()):
            if self.command.press(key, now) and not self.command.moving:
                self._publish(0.0, 0.0)  # a stop key acts at once
                self._sent_stop = True

    def _on_control(self) -> None:
        if self.failure or self.closed:
            return
        if self.source == "keyboard":
            self.command.update(time.monotonic())
            if self.command.moving:
                self._publish(*self.command.twist())
                self._sent_stop = False
            elif not self._sent_stop:
                self._publish(0.0, 0.0)
                self._sent_stop = True
        self._draw()

    def _on_waiting(self) -> None:
        """Say what the node is waiting for -- at once, then every few seconds: a simulator
        (someone to act on cmd_vel, for the demonstrator) and sonar readings."""
        if self.failure or self.closed:
            return
        now = time.monotonic()
        if now - self._waiting_said < WARN_PERIOD:
            return
        waits: list[str] = []
        if self.demonstrator is not None and not self._ready and \
                self.cmd_pub.get_subscription_count() - self._own_cmd_listeners() < 1:
            waits.append(f"waiting for a simulator or robot: nothing subscribes to "
                         f"{self.node.resolve_topic_name(CMD_VEL)}")
        if not self.heard_sonar:
            waiting = waiting_for(self.node, self._sonar_names)
            waits.append(waiting + ("; driving blind" if self.source == "keyboard" else
                                    "; the demonstrator waits"))
        if waits:
            self._waiting_said = now
            self._say(f"{'; '.join(waits)} ({now - self.started:.0f} s)", warn=True)

    def _own_cmd_listeners(self) -> int:
        """Our recorder's own cmd_vel subscription (it is not a robot)."""
        return 1 if any(t.record and t.subscribed and t.name.endswith("/" + CMD_VEL)
                        for t in self.table.topics.values()) else 0

    def _on_tick(self) -> None:
        if self.recorder is not None and self.recorder.is_open:
            try:
                self.recorder.tick()
            except RecorderError as exc:
                self._fail(str(exc))

    # ------------------------------------------------------------------ display

    def _written(self) -> int:
        return 0 if self.recorder is None else self.recorder.message_count

    def status_lines(self) -> list[str]:
        """The two status lines: driving state, then recording state and elapsed time."""
        elapsed = int(time.monotonic() - self.started)
        clock = f"{elapsed // 3600:02d}:{elapsed % 3600 // 60:02d}:{elapsed % 60:02d}"
        v, w = self.last_cmd
        if self.source == "keyboard":
            line1 = (f"speed {self.command.speed:.2f} m/s  turn {self.command.turn:.2f} rad/s"
                     f"  | cmd v {v:+.2f} w {w:+.2f}")
        else:
            goal = self.demonstrator.goal if self.demonstrator is not None else None
            where = f" goal ({goal[0]:.1f},{goal[1]:.1f})" if goal else ""
            line1 = (f"demonstrator: {self.steps} steps, {self.teleports} new episodes{where}"
                     f"  | cmd v {v:+.2f} w {w:+.2f}  collisions {self.collisions}")
        if self.recorder is None:
            rec = "not recording"
        elif self.failure:
            rec = "REC FAILED"
        else:
            rec = f"REC {self.recorder.path}  {self._written()} msgs"
        line2 = f"{rec}  | {clock}"
        if self.notice:
            line2 += f"  | {self.notice}"
        return [line1, line2]

    def _draw(self) -> None:
        if not self.screen_on:
            return

        size = os.get_terminal_size(self.stdout.fileno()) if hasattr(
            self.stdout, "fileno") else os.terminal_size((80, 24))
        state = ViewState(
            ranges=np.asarray(self.ranges, dtype=np.float64) if self.heard_sonar else None,
            pose=self.pose,
            world=self.world_view,
            status=self.status_lines(),
            title="teleop",
        )
        lines = render(state, width=size.columns, height=size.lines)
        if self.terminal is not None:
            self.terminal.draw(lines)

    def _say(self, text: str, warn: bool = False) -> None:
        """Log a message -- on the status line while the screen is drawn."""
        self.notice = text
        if self.terminal is not None and getattr(self, "screen_on", False):
            return  # logging would scribble over the view
        if warn:
            self.log.warning(text)
        else:
            self.log.info(text)

    # ------------------------------------------------------------------ life cycle

    def _fail(self, message: str) -> None:
        """Recording failed: stop the robot now and end with exit code 1."""
        if self.failure is None:
            self.failure = message
            self.exit_code = 1
            self._publish(0.0, 0.0)
            self.command.stop()

    def done(self) -> bool:
        return self.finished or self.failure is not None

    def close(self) -> None:
        """Zero Twist, close the bag, restore the terminal (idempotent)."""
        if self.closed:
            return
        self.closed = True
        rec = self.recorder
        error = None
        try:
            if self.finished and rec is not None:
                # The demonstration is over: let its last command reach the bag, close the
                # bag, and only then stop the robot, so that no (scan, stop) pair that
                # nobody demonstrated ends up in it.
                if rec.is_open:
                    self._spin(CLOSE_DRAIN)
                error = self._close_recorder()
                self._publish(0.0, 0.0)
                self._spin(0.05)
            else:
                self._publish(0.0, 0.0)
                if rec is not None and rec.is_open:
                    self._spin(CLOSE_DRAIN)
                error = self._close_recorder()
        finally:
            if self.terminal is not None:
                self.terminal.restore()
            signal.signal(signal.SIGHUP, self._previous_hup)
            if self.progress is not None:
                self.progress.close(self.steps, messages=self._written(),
                                    collisions=self.collisions)
        if self.failure:
            sys.stderr.write(f"teleop: error: {self.failure}\n")
        elif error:
            sys.stderr.write(f"teleop: error: {error}\n")
            self.exit_code = 1
        elif rec is not None:
            sys.stderr.write(f"teleop: bag {rec.path} closed: {rec.message_count} messages, "
                             f"{((rec.end_ns or 0) - (rec.start_ns or 0)) / 1e9:.1f} s\n")
        if self.demonstrator is not None:
            sys.stderr.write(f"teleop: demonstrator: {self.steps} commands, "
                             f"{self.teleports} new episodes, {self.collisions} collisions\n")

    def _close_recorder(self) -> str | None:
        rec = self.recorder
        if rec is None:
            return None
        try:
            rec.close()
        except RecorderError as exc:
            return str(exc)
        return None

    def _spin(self, seconds: float) -> None:
        """Keep handling callbacks for ``seconds`` (messages in flight reach the bag)."""
        if not self.context.ok():
            return
        executor = self.node.executor
        if executor is None:
            return
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            try:
                executor.spin_once(timeout_sec=0.02)
            except Exception:  # noqa: BLE001 -- shutting down: never fail the close
                return


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``ros2 run fuzzy_avoid teleop`` and ``python -m teleop``."""
    return run(SPEC, TeleopNode, argv)


if __name__ == "__main__":
    raise SystemExit(main())
