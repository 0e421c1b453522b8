"""The end-to-end demo (`make demo`, `fuzzy-avoid demo`): the whole pipeline over ROS.

Four stages, each with its nodes started as subprocesses that the demo reaps itself, all on
loopback (``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``) and on a ``ROS_DOMAIN_ID`` of the
demo's own (``domain_coordinator``):

1. **record** -- ``sim_node`` (world ``rooms``, lockstep) and ``teleop`` with the scripted
   demonstrator, recording a rosbag2/MCAP demonstration;
2. **train** -- ``sim_node`` (world ``rl_arena``, lockstep, backtrack on collision) and
   ``trainer``: supervised learning on that bag, then a short reinforcement phase over ROS;
3. **navigate** -- ``sim_node`` in an unseen obstacle course (lockstep) and ``avoidance``
   with the trained rule base; the demo sends the course's goal on ``goal_pose`` and
   follows ``odom``, ``bumper`` and ``goal_reached``;
4. **report** -- the trained rule base on every course on the batch simulator (beside the
   shipped default), then ``fuzzy-avoid report --budget tiny``.

It prints progress throughout and ends with a summary (collisions, path, time); the exit
code is 0 when every stage ran (whether the trained robot reached the goal without a
collision is reported, not turned into a failure).  Everything
goes to the output directory: ``demo.md`` (the summary), ``demo_navigation.png``, the bag,
the trained rule base, the nodes' logs (``logs/``) and ``report/report.md``.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import shutil
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TextIO

import numpy as np
import rclpy
from domain_coordinator import domain_id
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Range
from std_srvs.srv import Trigger

from fuzzy_avoid.bag.pairs import read_pairs
from fuzzy_avoid.core.interfaces import BUMPER, GOAL_POSE, ODOM, RESET_SERVICE
from fuzzy_avoid.core.navigator import GOAL_TOLERANCE
from fuzzy_avoid.errors import DemoError
from fuzzy_avoid.experiments.table6 import COURSES as ALL_COURSES
from fuzzy_avoid.experiments.visibility import Obstacles, shortest_path
from fuzzy_avoid.files.atomic import atomic_write_text
from fuzzy_avoid.plots import navigation as nvp
from fuzzy_avoid.ros.avoidance_node import GOAL_REACHED
from fuzzy_avoid.ros.convert import stamp_to_seconds
from fuzzy_avoid.ros.qos import POSE_QOS
from sim_node.world import load_world, world_names

#: Budgets of the stages: (demonstration steps, reinforcement steps).
BUDGETS = {"normal": (3000, 10000), "quick": (300, 300)}
RECORD_WORLD = "rooms"
TRAIN_WORLD = "rl_arena"
#: Unseen courses, the hardest first: the first that exists is used.
COURSES = ("course_9", "course_8", "course_7", "course_6", "course_5")
#: Simulated time limit of the navigation (s).
NAV_TIME_LIMIT = 300.0
#: The navigation also ends when the robot has not moved for this long (simulated s).
STUCK_TIME = 20.0


def _say(text: str, stream: TextIO | None = None) -> None:
    out = stream or sys.stdout
    out.write(f"[demo {time.strftime('%H:%M:%S')}] {text}\n")
    out.flush()


@dataclass
class Node:
    """A started node process with its log file."""

    name: str
    popen: subprocess.Popen[bytes]
    log: Path
    _read: int = 0

    def alive(self) -> bool:
        return self.popen.poll() is None

    def new_lines(self) -> list[str]:
        """Log lines written since the last call."""
        try:
            with self.log.open("rb") as f:
                f.seek(self._read)
                data = f.read()
        except OSError:
            return []
        cut = data.rfind(b"\n") + 1
        self._read += cut
        return data[:cut].decode(errors="replace").splitlines()

    def tail(self, n: int = 5) -> str:
        try:
            lines = self.log.read_text(errors="replace").splitlines()
        except OSError:
            return ""
        return "\n".join(lines[-n:])


@dataclass
class Launcher:
    """Starts node processes in their own process groups; :meth:`stop_all` reaps them."""

    env: dict[str, str]
    log_dir: Path
    nodes: list[Node] = field(default_factory=list)

    def start(self, name: str, module: str, params: dict[str, Any]) -> Node:
        argv = [sys.executable, "-m", module, "--ros-args"]
        for key, value in params.items():
            argv += ["-p", f"{key}:={_param_text(value)}"]
        log = self.log_dir / f"{len(self.nodes):02d}-{name}.log"
        with log.open("wb") as out:
            popen = subprocess.Popen(argv, env=self.env, stdout=out, stderr=subprocess.STDOUT,
                                     stdin=subprocess.DEVNULL, start_new_session=True)
        node = Node(name, popen, log)
        self.nodes.append(node)
        return node

    def stop(self, node: Node, timeout: float = 10.0) -> int:
        """SIGINT, then SIGTERM, then SIGKILL to the node's process group; reaps it."""
        for sig, wait in ((signal.SIGINT, timeout), (signal.SIGTERM, 3.0)):
            if node.popen.poll() is not None:
                break
            with contextlib.suppress(ProcessLookupError):
                os.killpg(node.popen.pid, sig)
            with contextlib.suppress(subprocess.TimeoutExpired):
                node.popen.wait(timeout=wait)
        if node.popen.poll() is None:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(node.popen.pid, signal.SIGKILL)
            node.popen.wait(timeout=10)
        return int(node.popen.returncode)

    def stop_all(self) -> None:
        for node in reversed(self.nodes):
            self.stop(node, timeout=5.0)


def _param_text(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(f"'{v}'" for v in value) + "]"
    return str(value)


def sim_params(world: str, *, lockstep: bool = True, policy: str = "stop",
               start: str | None = None) -> dict[str, Any]:
    """sim_node parameters for a stage."""
    params: dict[str, Any] = {"world": world, "lockstep": lockstep, "collision_policy": policy}
    if start:
        params["start"] = start
    return params


def _wait(what: str, done: Callable[[], bool], nodes: Sequence[Node], timeout: float,
          show: Callable[[], str | None] | None = None, every: float = 3.0,
          idle: Callable[[float], None] | None = None) -> None:
    """Wait for ``done()``; fail if a node dies or time runs out; show progress.

    ``idle(seconds)`` is called between checks instead of sleeping (to spin a node).
    """
    end = time.monotonic() + timeout
    last = 0.0
    while not done():
        for n in nodes:
            if not n.alive():
                raise DemoError(f"{what}: {n.name} exited with code {n.popen.returncode}; "
                                f"log {n.log}:\n{n.tail()}")
        now = time.monotonic()
        if now > end:
            raise DemoError(f"{what}: not done after {timeout:.0f} s (logs in "
                            f"{nodes[0].log.parent})")
        if show is not None and now - last >= every:
            last = now
            text = show()
            if text:
                _say(f"  {what}: {text}")
        if idle is not None:
            idle(0.2)
        else:
            time.sleep(0.2)


# ------------------------------------------------------------------------------- stages


def stage_record(launch: Launcher, out: Path, steps: int) -> Path:
    bag = out / "bags" / "demonstration"
    bag.parent.mkdir(parents=True, exist_ok=True)
    _say(f"1/4 record: the demonstrator drives {steps} steps in '{RECORD_WORLD}' "
         f"(sim_node in lockstep), teleop records to {bag}")
    sim = launch.start("sim_node-record", "sim_node", sim_params(RECORD_WORLD))
    teleop = launch.start("teleop", "teleop", {
        "source": "demonstrator", "world": RECORD_WORLD, "max_steps": steps,
        "record": str(bag), "screen": False,
    })
    t0 = time.monotonic()

    def size() -> str:
        total = sum(f.stat().st_size for f in bag.glob("*") if f.is_file()) if bag.exists() else 0
        return f"{time.monotonic() - t0:.0f} s, bag {total / 1024:.0f} KiB"

    _wait("record", lambda: not teleop.alive(), [sim], timeout=max(120.0, steps * 0.2),
          show=size)
    if teleop.popen.returncode != 0:
        raise DemoError(f"record: teleop exited with code {teleop.popen.returncode}; log "
                        f"{teleop.log}:\n{teleop.tail()}")
    launch.stop(sim)

    pairs = read_pairs([bag])
    _say(f"  record: done in {time.monotonic() - t0:.0f} s: {len(pairs.y2d)} training pairs")
    if len(pairs.y2d) < 50:
        raise DemoError(f"record: only {len(pairs.y2d)} training pairs in {bag}")
    return bag


def stage_train(launch: Launcher, out: Path, bag: Path, rl_steps: int) -> Path:
    rb_path = out / "trained_rulebase.json"
    _say(f"2/4 train: trainer -- supervised learning on the bag, then {rl_steps} "
         f"reinforcement steps against sim_node in '{TRAIN_WORLD}' (lockstep, backtrack)")
    sim = launch.start("sim_node-train", "sim_node", sim_params(TRAIN_WORLD, policy="backtrack"))
    trainer = launch.start("trainer", "fuzzy_avoid.ros.trainer_node", {
        "bags": [str(bag)], "init": "paper-initial", "rl_steps": rl_steps,
        "output": str(rb_path), "checkpoint_every": max(100, rl_steps // 5),
        "log_every": max(100, rl_steps // 10), "resume": False,
    })
    t0 = time.monotonic()

    def progress() -> str | None:
        lines = [ln for ln in trainer.new_lines() if "] [trainer]" in ln or "step" in ln]
        return lines[-1].split("]: ")[-1] if lines else f"{time.monotonic() - t0:.0f} s"

    _wait("train", lambda: not trainer.alive(), [sim], timeout=max(300.0, rl_steps * 0.2),
          show=progress)
    if trainer.popen.returncode != 0:
        raise DemoError(f"train: trainer exited with code {trainer.popen.returncode}; log "
                        f"{trainer.log}:\n{trainer.tail()}")
    launch.stop(sim)
    _say(f"  train: done in {time.monotonic() - t0:.0f} s: {rb_path}")
    return rb_path


@dataclass
class NavResult:
    """What the navigation stage observed over ROS (SI units)."""

    world: str
    arrived: bool
    collisions: int
    path_length: float
    sim_time: float
    wall_time: float
    shortest: float
    trajectory: list[tuple[float, float]]
    stuck: bool = False

    @property
    def relative_error(self) -> float:
        return (self.path_length - self.shortest) / self.shortest


def stage_navigate(launch: Launcher, out: Path, rule_base: Path) -> NavResult:
    names = set(world_names())
    course = next((c for c in COURSES if c in names), None)
    if course is None:
        raise DemoError(f"navigate: none of the courses {', '.join(COURSES)} is shipped")
    world = load_world(course)
    start = world.start("start")
    goal = world.goal("goal")
    sp = shortest_path(Obstacles.from_world(world), start[:2], goal)
    shortest = sp.length_to_region(GOAL_TOLERANCE)
    _say(f"3/4 navigate: avoidance (trained rule base + navigator) in the unseen course "
         f"'{course}' ({world.obstacle_count} obstacles), goal ({goal[0]:.2f}, {goal[1]:.2f}); "
         f"shortest path {shortest:.2f} m to the goal region")
    sim = launch.start("sim_node-navigate", "sim_node", sim_params(course, start="start"))
    avoid = launch.start("avoidance", "fuzzy_avoid.ros.avoidance_node", {
        "rule_base": str(rule_base), "goal_tolerance": GOAL_TOLERANCE,
    })
    with _ros_observer() as obs:
        t0 = time.monotonic()
        _wait("navigate (connecting)", obs.connected, [sim, avoid], timeout=60.0,
              idle=obs.spin_for)
        # The avoidance node drives as soon as it gets scans, before it has the goal: send
        # the goal, then put the robot back at the course's start and measure from there.
        obs.send_goal(goal)
        obs.spin_for(0.05)
        obs.restart_at(start[:2])
        _wait("navigate (reset to the start)", obs.measuring, [sim, avoid], timeout=30.0,
              idle=obs.spin_for)
        _wait("navigate",
              lambda: obs.reached or obs.sim_time() > NAV_TIME_LIMIT or obs.stuck(),
              [sim, avoid], timeout=600.0, idle=obs.spin_for,
              show=lambda: f"t {obs.sim_time():.0f} s (sim), path {obs.path:.2f} m, "
                           f"collisions {obs.collisions}")
        result = NavResult(
            world=course, arrived=obs.reached, collisions=obs.collisions,
            path_length=obs.path, sim_time=obs.sim_time(), stuck=obs.stuck(),
            wall_time=time.monotonic() - t0,
            shortest=shortest, trajectory=list(obs.xy),
        )
    launch.stop(avoid)
    launch.stop(sim)
    _plot_navigation(world, sp, result, out / "demo_navigation.png")
    return result


class _Observer:
    """The demo's own rclpy node: sends the goal, follows odom, bumper and arrival."""

    def __init__(self) -> None:

        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node("demo_observer", context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.PoseStamped, self.Trigger = PoseStamped, Trigger
        self.goal_pub = self.node.create_publisher(PoseStamped, GOAL_POSE, POSE_QOS)
        # Reliable and deep: the simulator in lockstep runs at ~100 steps/s and every odom
        # and bumper message counts (path length, collisions).
        every_message = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000,
                                   reliability=ReliabilityPolicy.RELIABLE)
        self.node.create_subscription(Odometry, ODOM, self._on_odom, every_message)
        self.node.create_subscription(Range, BUMPER, self._on_bumper, every_message)
        self.node.create_subscription(PoseStamped, GOAL_REACHED, self._on_reached, POSE_QOS)
        self.reset_client = self.node.create_client(Trigger, RESET_SERVICE)
        self._from: tuple[float, float] | None = None  # measure from the first odom here
        self.xy: list[tuple[float, float]] = []
        self.path = 0.0
        self.collisions = 0
        self.reached = False
        self._t0: float | None = None
        self._t = 0.0
        self._bump_stamps: set[tuple[int, int]] = set()
        self._goal_sent = False
        self._moved_at = 0.0

    def stuck(self) -> bool:
        """No movement for STUCK_TIME simulated seconds (e.g. pushing against an obstacle)."""
        return self._goal_sent and self._t - self._moved_at > STUCK_TIME

    def spin(self) -> None:
        self.executor.spin_once(timeout_sec=0.05)

    def spin_for(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.01)

    def connected(self) -> bool:
        self.spin()
        return self.goal_pub.get_subscription_count() > 0 and bool(self.xy)

    def sim_time(self) -> float:
        self.spin()
        return self._t

    def send_goal(self, goal: Sequence[float]) -> None:
        msg = self.PoseStamped()
        msg.header.frame_id = "map"
        msg.pose.position.x, msg.pose.position.y = float(goal[0]), float(goal[1])
        msg.pose.orientation.w = 1.0
        self.goal_pub.publish(msg)
        self._goal_sent = True

    def restart_at(self, start: Sequence[float]) -> None:
        """Call the simulator's ``reset`` (robot back to ``start``, its start pose) and
        measure path, time and collisions from the first odometry there."""
        if not self.reset_client.wait_for_service(timeout_sec=10.0):
            raise DemoError("navigate: the simulator's reset service did not appear")
        self._from = (float(start[0]), float(start[1]))
        self.reached = False
        self.path = 0.0
        self.xy = []
        self.collisions = 0
        self._t0 = None
        self._t = 0.0
        self._moved_at = 0.0
        future = self.reset_client.call_async(self.Trigger.Request())
        end = time.monotonic() + 10.0
        while not future.done():
            if time.monotonic() > end:
                raise DemoError("navigate: the simulator did not answer the reset call")
            self.executor.spin_once(timeout_sec=0.05)

    def measuring(self) -> bool:
        """The robot has been seen back at the start since :meth:`restart_at`."""
        self.spin()
        return self._from is None

    def _on_odom(self, msg: Any) -> None:
        x, y = msg.pose.pose.position.x, msg.pose.pose.position.y
        t = stamp_to_seconds(msg.header.stamp)
        if self._from is not None:
            if math.hypot(x - self._from[0], y - self._from[1]) > 1e-6:
                return  # still a message from before the reset
            self._from = None  # restart_at cleared the measurement; it starts here
        if self._goal_sent:
            if self._t0 is None:
                self._t0 = t
            self._t = t - self._t0
        if self.xy:
            px, py = self.xy[-1]
            if (x, y) == (px, py):
                return
            self.path += math.hypot(x - px, y - py)
        self.xy.append((x, y))
        self._moved_at = self._t

    def _on_bumper(self, msg: Any) -> None:
        key = (msg.header.stamp.sec, msg.header.stamp.nanosec)
        if (msg.range == -math.inf and key not in self._bump_stamps and self._goal_sent
                and self._from is None):
            self._bump_stamps.add(key)
            self.collisions += 1

    def _on_reached(self, _msg: Any) -> None:
        self.reached = True

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
        if self.context.ok():
            rclpy.shutdown(context=self.context)


@contextlib.contextmanager
def _ros_observer() -> Iterator[_Observer]:
    obs = _Observer()
    try:
        yield obs
    finally:
        obs.close()


def _plot_navigation(world: Any, sp: Any, result: NavResult, path: Path) -> None:

    plt = nvp.pyplot()
    fig, ax = plt.subplots(figsize=(8, 5.5))
    nvp.draw_world(ax, world)
    nvp.draw_task(ax, world.start("start"), world.goal("goal"), sp, GOAL_TOLERANCE)
    if result.trajectory:
        nvp.draw_trajectory(ax, np.asarray(result.trajectory), "tab:blue",
                            f"avoidance over ROS ({result.path_length:.2f} m)",
                            result.collisions > 0)
    ax.legend(fontsize=8)
    ax.set_title(f"demo: {result.world}, trained rule base")
    nvp.save(fig, path)


def stage_report(out: Path, rule_base: Path, quick: bool = False) -> tuple[list[str], int]:
    """The trained rule base on every course (batch simulator), then the tiny report.

    ``quick``: the trained rule base alone on the courses, and only Table VII in the report.
    """

    _say("4/4 report: the trained rule base on every course (batch simulator), then "
         "`fuzzy-avoid report --budget tiny`")
    have = set(world_names())
    courses = [c for c in ALL_COURSES if c in have]
    others = "" if quick else ",default,potential-field"
    code6 = _fuzzy_avoid("experiment", "table6", "-o", str(out / "courses"), "--quiet",
                         "--courses", ",".join(courses), "--controllers", f"{rule_base}{others}")
    lines: list[str] = []
    if code6 == 0:
        data = json.loads((out / "courses" / "table6.json").read_text())
        for name in data["provenance"]["parameters"]["controllers"]:
            res = [row["results"][name] for row in data["rows"]]
            arrived = [r for r in res if r["result"] == "arrived"]
            mean_er = (100 * sum(r["E_r"] for r in arrived) / len(arrived)) if arrived else None
            lines.append(
                f"{name}: {len(arrived)}/{len(res)} courses reached, "
                f"{sum(r['result'] == 'collision' for r in res)} collisions, mean E_r "
                + (f"{mean_er:.1f} %" if mean_er is not None else "—"))
            _say(f"  courses: {lines[-1]}")
    code = _fuzzy_avoid("report", "-o", str(out / "report"), "--budget", "tiny",
                        *(["--only", "table7"] if quick else []))
    return lines, (code6 or code)


def _fuzzy_avoid(*args: str) -> int:
    """Run one ``fuzzy-avoid`` command as a process of its own, as a user would."""
    return subprocess.run([sys.executable, "-m", "fuzzy_avoid", *args], check=False).returncode


# ------------------------------------------------------------------------------- main


#: Written into the output directory first: a directory holding it is a previous demo's
#: output, which the next demo may replace.
MARKER = ".fuzzy_avoid_demo"


def prepare_output(output: Path) -> None:
    """Make ``output`` an empty directory for this run.

    A previous demo's output (it holds :data:`MARKER`) is replaced, so ``make demo`` can be
    run again; any other non-empty directory is refused rather than touched.
    """

    if output.exists():
        if not output.is_dir():
            raise DemoError(f"demo output {output} exists and is not a directory")
        if (output / MARKER).is_file():
            shutil.rmtree(output)
        elif any(output.iterdir()):
            raise DemoError(f"demo output {output} exists and was not written by the demo; "
                           "give an empty or new directory with -o")
    output.mkdir(parents=True, exist_ok=True)
    (output / MARKER).write_text("fuzzy-avoid demo output: the next demo run replaces it\n")


def run_demo(output: Path, *, budget: str = "normal") -> int:
    """Run the demo into ``output`` (see :func:`prepare_output`); returns an exit code."""

    steps, rl_steps = BUDGETS[budget]
    prepare_output(output)
    logs = output / "logs"
    logs.mkdir(exist_ok=True)
    t_start = time.monotonic()
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    for var in ("ROS_LOCALHOST_ONLY", "ROS_STATIC_PEERS"):
        os.environ.pop(var, None)
    stages: list[tuple[str, float]] = []
    with domain_id() as dom:
        os.environ["ROS_DOMAIN_ID"] = str(dom)
        env = dict(os.environ)
        _say(f"fuzzy_avoid demo into {output} (ROS_DOMAIN_ID {dom}, DDS on loopback)")
        launch = Launcher(env, logs)
        try:
            t = time.monotonic()
            bag = stage_record(launch, output, steps)
            stages.append(("record", time.monotonic() - t))
            t = time.monotonic()
            rb = stage_train(launch, output, bag, rl_steps)
            stages.append(("train", time.monotonic() - t))
            t = time.monotonic()
            nav = stage_navigate(launch, output, rb)
            stages.append(("navigate", time.monotonic() - t))
        except DemoError as exc:
            _say(f"FAILED: {exc}", sys.stderr)
            return 1
        finally:
            launch.stop_all()
    t = time.monotonic()
    course_lines, code = stage_report(output, rb, quick=budget == "quick")
    stages.append(("report", time.monotonic() - t))
    total = time.monotonic() - t_start
    outcome = ("reached the goal" if nav.arrived else
               "did NOT reach the goal (stuck)" if nav.stuck else
               f"did NOT reach the goal within {NAV_TIME_LIMIT:.0f} s")
    summary = [
        f"navigation over ROS in {nav.world}: {outcome}"
        + f", {nav.collisions} collisions, path {nav.path_length:.2f} m (shortest "
        f"{nav.shortest:.2f} m, E_r {100 * nav.relative_error:.1f} %), "
        f"{nav.sim_time:.1f} s simulated ({nav.wall_time:.1f} s wall clock)",
    ]
    _write_summary(output, summary, course_lines, stages, total, bag, rb)
    _say("summary:")
    for line in summary + course_lines:
        _say(f"  {line}")
    _say(f"done in {total:.0f} s: {output / 'demo.md'}, {output / 'report' / 'report.md'}")
    # Exit code: did the pipeline run (every stage and the report)?  How well the trained
    # rule base navigated is the summary's business, not a failure of the demo.
    return 0 if code == 0 else 1


def _write_summary(out: Path, summary: list[str], courses: list[str],
                   stages: list[tuple[str, float]], total: float, bag: Path, rb: Path) -> None:

    lines = ["# fuzzy_avoid demo", "",
             f"Record a demonstration (`{bag}`), train (`{rb}`), navigate an unseen course "
             "over ROS, measure; " + f"{total:.0f} s in total.", ""]
    lines += [f"- {s}" for s in summary]
    lines += ["", "The trained rule base on every course (batch simulator, "
              "`courses/table6.md`):", ""]
    lines += [f"- {c}" for c in courses] or ["- (not measured)"]
    lines += ["", "| stage | time (s) |", "|---|---|"]
    lines += [f"| {name} | {sec:.0f} |" for name, sec in stages]
    lines += ["", "![navigation](demo_navigation.png)", "",
              "Full report: [report/report.md](report/report.md); node logs in `logs/`."]
    atomic_write_text(out / "demo.md", "\n".join(lines) + "\n")
