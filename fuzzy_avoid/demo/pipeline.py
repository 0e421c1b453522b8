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
code is 0 when every stage ran and the trained robot reached the goal without a collision,
else 1 with the reason.  It runs on the exported ``ROS_DOMAIN_ID`` when there is one, else
on a free one it picks.  Everything
goes to the output directory: ``demo.md`` (the summary), ``demo_navigation.png``, the bag,
the trained rule base, the nodes' logs (``logs/``) and ``report/report.md``.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from domain_coordinator import domain_id

from fuzzy_avoid.bag.pairs import read_pairs
from fuzzy_avoid.core.navigator import GOAL_TOLERANCE
from fuzzy_avoid.demo.launcher import Launcher, say, sim_params, wait_for
from fuzzy_avoid.demo.observer import ros_observer
from fuzzy_avoid.errors import DemoError
from fuzzy_avoid.experiments.table6 import COURSES as ALL_COURSES
from fuzzy_avoid.experiments.visibility import Obstacles, shortest_path
from fuzzy_avoid.files.atomic import atomic_write_text
from fuzzy_avoid.plots import navigation as nvp
from sim_node.world import load_world, world_names

#: The largest ROS_DOMAIN_ID (rmw's limit with the default port layout).
MAX_DOMAIN_ID = 232
#: Budgets of the stages: (demonstration steps, reinforcement steps).
BUDGETS = {"normal": (3000, 10000), "quick": (300, 300)}
RECORD_WORLD = "rooms"
TRAIN_WORLD = "rl_arena"
#: Unseen courses, the hardest first: the first that exists is used.
COURSES = ("course_9", "course_8", "course_7", "course_6", "course_5")
#: Simulated time limit of the navigation (s).
NAV_TIME_LIMIT = 300.0


# ------------------------------------------------------------------------------- stages


def stage_record(launch: Launcher, out: Path, steps: int) -> Path:
    bag = out / "bags" / "demonstration"
    bag.parent.mkdir(parents=True, exist_ok=True)
    say(f"1/4 record: the demonstrator drives {steps} steps in '{RECORD_WORLD}' "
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

    wait_for("record", lambda: not teleop.alive(), [sim], timeout=max(120.0, steps * 0.2),
          show=size)
    if teleop.popen.returncode != 0:
        raise DemoError(f"record: teleop exited with code {teleop.popen.returncode}; log "
                        f"{teleop.log}:\n{teleop.tail()}")
    launch.stop(sim)

    pairs = read_pairs([bag])
    say(f"  record: done in {time.monotonic() - t0:.0f} s: {len(pairs.y2d)} training pairs")
    if len(pairs.y2d) < 50:
        raise DemoError(f"record: only {len(pairs.y2d)} training pairs in {bag}")
    return bag


def stage_train(launch: Launcher, out: Path, bag: Path, rl_steps: int) -> Path:
    rb_path = out / "trained_rulebase.json"
    say(f"2/4 train: trainer -- supervised learning on the bag, then {rl_steps} "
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

    wait_for("train", lambda: not trainer.alive(), [sim], timeout=max(300.0, rl_steps * 0.2),
          show=progress)
    if trainer.popen.returncode != 0:
        raise DemoError(f"train: trainer exited with code {trainer.popen.returncode}; log "
                        f"{trainer.log}:\n{trainer.tail()}")
    launch.stop(sim)
    say(f"  train: done in {time.monotonic() - t0:.0f} s: {rb_path}")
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
    def relative_error(self) -> float | None:
        """E_r = (p_a - p_e) / p_e of a run that arrived; a run that did not has none."""
        if not self.arrived:
            return None
        return (self.path_length - self.shortest) / self.shortest

    def failure(self) -> str | None:
        """Why the navigation failed (no arrival, or a collision), or None."""
        problems = []
        if not self.arrived:
            problems.append("the robot did not reach the goal " + (
                "(stuck)" if self.stuck else f"within {NAV_TIME_LIMIT:.0f} s"))
        if self.collisions:
            problems.append(f"{self.collisions} collision{'s' * (self.collisions > 1)}")
        return "; ".join(problems) or None

    def summary(self) -> str:
        outcome = ("reached the goal" if self.arrived else
                   "did NOT reach the goal (stuck)" if self.stuck else
                   f"did NOT reach the goal within {NAV_TIME_LIMIT:.0f} s")
        e_r = self.relative_error
        return (f"navigation over ROS in {self.world}: {outcome}, {self.collisions} "
                f"collisions, path {self.path_length:.2f} m (shortest to the goal region "
                f"{self.shortest:.2f} m, E_r "
                + (f"{100 * e_r:.1f} %" if e_r is not None else "n/a: not arrived")
                + f"), {self.sim_time:.1f} s simulated ({self.wall_time:.1f} s wall clock)")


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
    say(f"3/4 navigate: avoidance (trained rule base + navigator) in the unseen course "
         f"'{course}' ({world.obstacle_count} obstacles), goal ({goal[0]:.2f}, {goal[1]:.2f}); "
         f"shortest path {shortest:.2f} m to the goal region")
    sim = launch.start("sim_node-navigate", "sim_node", sim_params(course, start="start"))
    avoid = launch.start("avoidance", "fuzzy_avoid.ros.avoidance_node", {
        "rule_base": str(rule_base), "goal_tolerance": GOAL_TOLERANCE,
    })
    with ros_observer() as obs:
        t0 = time.monotonic()
        wait_for("navigate (connecting)", obs.connected, [sim, avoid], timeout=60.0,
              idle=obs.spin_for)
        # The avoidance node drives as soon as it gets scans, before it has the goal: send
        # the goal, then put the robot back at the course's start and measure from there.
        obs.send_goal(goal)
        obs.spin_for(0.05)
        obs.restart_at(start[:2])
        wait_for("navigate (reset to the start)", obs.measuring, [sim, avoid], timeout=30.0,
              idle=obs.spin_for)
        wait_for("navigate",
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
    nvp.plot_demo_navigation(world, sp, result.trajectory, GOAL_TOLERANCE,
                             f"avoidance over ROS ({result.path_length:.2f} m)",
                             result.collisions > 0, f"demo: {result.world}, trained rule base",
                             out / "demo_navigation.png")
    return result


def stage_report(out: Path, rule_base: Path, quick: bool = False) -> tuple[list[str], int]:
    """The trained rule base on every course (batch simulator), then the tiny report.

    ``quick``: the trained rule base alone on the courses, and only Table VII in the report.
    """

    say("4/4 report: the trained rule base on every course (batch simulator), then "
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
            say(f"  courses: {lines[-1]}")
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
    with _domain() as dom:
        os.environ["ROS_DOMAIN_ID"] = str(dom)
        env = dict(os.environ)
        say(f"fuzzy_avoid demo into {output} (ROS_DOMAIN_ID {dom}, DDS on loopback)")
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
            say(f"FAILED: {exc}", sys.stderr)
            return 1
        finally:
            launch.stop_all()
    t = time.monotonic()
    course_lines, code = stage_report(output, rb, quick=budget == "quick")
    stages.append(("report", time.monotonic() - t))
    total = time.monotonic() - t_start
    summary = [nav.summary()]
    _write_summary(output, summary, course_lines, stages, total, bag, rb)
    say("summary:")
    for line in summary + course_lines:
        say(f"  {line}")
    say(f"done in {total:.0f} s: {output / 'demo.md'}, {output / 'report' / 'report.md'}")
    failure = nav.failure()
    if failure:
        say(f"FAILED: navigation: {failure}", sys.stderr)
        return 1
    if code != 0:
        say("FAILED: the report stage (see its output above)", sys.stderr)
        return 1
    return 0


def _domain() -> contextlib.AbstractContextManager[int]:
    """The exported ``ROS_DOMAIN_ID`` if there is one, else a free one of our own."""
    preset = os.environ.get("ROS_DOMAIN_ID", "").strip()
    if not preset:
        return domain_id()
    if not preset.isdigit() or not 0 <= int(preset) <= MAX_DOMAIN_ID:
        raise DemoError(f"ROS_DOMAIN_ID={preset!r} is not a domain id (0..{MAX_DOMAIN_ID})")
    return contextlib.nullcontext(int(preset))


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
