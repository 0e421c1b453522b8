"""The `trainer` node as a process: supervised phase from a bag, RL over DDS in lockstep
against a small simulator run in the test (the library Simulator behind the topics of
fuzzy_avoid.core.interfaces), checkpoints, SIGINT, resume, simulator loss, bad inputs."""

from __future__ import annotations

import math
import re
import shlex
import signal
import subprocess
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from support.deadlines import scaled

from conftest import ProcessLauncher, RosHarness, exe
from fuzzy_avoid.core.constants import TIME_STEP

WORLD = """
name: node_box
bounds: [0, 0, 3.0, 3.0]
circles: [[1.5, 1.5, 0.35]]
starts:
  s1: {x: 0.6, y: 0.6, theta_deg: 20}
"""


class LockstepSim:
    """Publishes a scan (24 sonars + bumper, one stamp), waits for cmd_vel, steps once.

    While waiting it re-publishes the current scan every 0.25 s (same stamp), like
    sim_node in lockstep.  ``commands`` records every command it stepped with.
    """

    def __init__(self, ros: RosHarness, world_path: Path, stamped: bool = False) -> None:
        from geometry_msgs.msg import Twist, TwistStamped
        from sensor_msgs.msg import Range

        from fuzzy_avoid.core.interfaces import BUMPER, CMD_VEL, SONAR_FRAMES, SONAR_TOPICS
        from fuzzy_avoid.ros.qos import CMD_QOS, SENSOR_PUB_QOS
        from sim_node.sim import Simulator
        from sim_node.world import load_world

        self.world = load_world(world_path)
        self.sim = Simulator(self.world, start=tuple(self.world.default_start),
                             collision_policy="backtrack")
        self.node = ros.node("lockstep_sim")
        self._Range = Range
        self._frames = SONAR_FRAMES
        self.pubs = [self.node.create_publisher(Range, t, SENSOR_PUB_QOS) for t in SONAR_TOPICS]
        self.bumper = self.node.create_publisher(Range, BUMPER, SENSOR_PUB_QOS)
        self.frames: list[str] = []  # frame_id of each TwistStamped command

        def on_stamped(msg: Any) -> None:
            self.frames.append(msg.header.frame_id)
            self._on_cmd(msg.twist)

        if stamped:
            self.node.create_subscription(TwistStamped, CMD_VEL, on_stamped, CMD_QOS)
        else:
            self.node.create_subscription(Twist, CMD_VEL, self._on_cmd, CMD_QOS)
        self.commands: list[tuple[float, float]] = []
        self.collisions = 0
        self.collided = False
        self.frozen = False  # stop answering (the simulator "disappears")
        self.step_index = 0
        self.node.create_timer(0.25, self._republish)

    def stamp(self) -> Any:
        from builtin_interfaces.msg import Time

        ns = round((1 + self.step_index) * TIME_STEP * 1e9)
        return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)

    def publish_scan(self) -> None:
        if self.frozen:
            return
        ranges = self.sim.scan()
        stamp = self.stamp()
        for k, pub in enumerate(self.pubs):
            msg = self._Range(radiation_type=0, field_of_view=0.2618, min_range=0.1,
                              max_range=2.1, range=float(ranges[k]))
            msg.header.stamp = stamp
            msg.header.frame_id = self._frames[k]
            pub.publish(msg)
        b = self._Range(radiation_type=1, min_range=0.0, max_range=0.0,
                        range=-math.inf if self.collided else math.inf)
        b.header.stamp = stamp
        b.header.frame_id = "base_link"
        self.bumper.publish(b)

    def _republish(self) -> None:
        self.publish_scan()

    def _on_cmd(self, msg: Any) -> None:
        if self.frozen:
            return
        cmd = (float(msg.linear.x), float(msg.angular.z) * TIME_STEP)
        if cmd == (0.0, 0.0) and self.commands:
            self.commands.append(cmd)  # the final stop: not a learning step
            return
        self.commands.append(cmd)
        res = self.sim.step(*cmd)
        self.collided = res.collided
        self.collisions += int(res.collided)
        self.step_index += 1
        self.publish_scan()


@pytest.fixture
def world_path(tmp_path: Path) -> Path:
    p = tmp_path / "node_box.yaml"
    p.write_text(WORLD)
    return p


@pytest.fixture
def bag(tmp_path: Path) -> Path:
    from support.bags import messages_of, recording, write_rosbag

    return write_rosbag(tmp_path / "demo_bag", messages_of(recording(200, seed=3)))


def _trainer(procs: ProcessLauncher, *params: str, name: str = "trainer",
             env: dict[str, str] | None = None) -> Any:
    argv = [*exe("trainer"), "--ros-args"]
    for p in params:
        argv += ["-p", p]
    return procs.start(argv, name=name, env=env)


def _wait_exit(ros: RosHarness, proc: Any, timeout: float) -> int:
    end = time.monotonic() + timeout
    while proc.popen.poll() is None:
        if time.monotonic() > end:
            pytest.fail(f"trainer did not finish in {timeout} s: {proc.output()[1][-2000:]}")
        ros.executor.spin_once(timeout_sec=0.02)
    return proc.popen.returncode


def test_help_lists_parameters_without_ros() -> None:
    out = subprocess.run([*exe("trainer"), "--help"], capture_output=True, text=True,
                         check=True).stdout
    for name in ("bags", "rl_steps", "output", "checkpoint", "resume", "tau", "sim_timeout"):
        assert name in out
    assert "bumper" in out and "cmd_vel" in out


def test_the_resume_command_pins_the_checkpoint_and_keeps_the_rest() -> None:
    from fuzzy_avoid.ros.trainer_node import _resume_command

    args = ["--ros-args", "-p", "output:=/a/rb.json", "-p", "rl_steps:=500", "--param",
            "resume:=false", "--params-file", "/a/p.yaml", "-r", "__ns:=/r1", "--"]
    cmd = shlex.split(_resume_command(Path("/b/rb.ckpt.json"), Path("/a/rb.json"), args))
    assert cmd == ["ros2", "run", "fuzzy_avoid", "trainer", "--ros-args", "-p",
                   "rl_steps:=500", "--params-file", "/a/p.yaml", "-r", "__ns:=/r1", "-p",
                   "checkpoint:=/b/rb.ckpt.json", "-p", "output:=/a/rb.json", "--"]
    assert shlex.split(_resume_command(Path("/c k.json"), Path("/o.json"), []))[4:] == [
        "--ros-args", "-p", "checkpoint:=/c k.json", "-p", "output:=/o.json"]


@pytest.mark.ros
def test_missing_output_is_a_parameter_error(ros_domain: int, procs: ProcessLauncher) -> None:
    proc = _trainer(procs, "rl_steps:=5")
    assert proc.wait(60) == 1
    err = proc.output()[1]
    assert "parameter 'output'" in err and "Traceback" not in err


@pytest.mark.ros
def test_bad_bag_fails_before_training(ros_domain: int, procs: ProcessLauncher,
                                       tmp_path: Path, bag: Path) -> None:
    bad = tmp_path / "not_a_bag"
    bad.mkdir()
    out = tmp_path / "rb.json"
    proc = _trainer(procs, f"bags:=['{bag}', '{bad}']", f"output:={out}", "rl_steps:=5")
    assert proc.wait(60) == 1
    err = proc.output()[1]
    assert "parameter 'bags'" in err and "not_a_bag" in err
    assert not out.exists() and not (tmp_path / "rb.ckpt.json").exists()


def test_an_output_that_is_a_directory_is_named_not_a_temporary_file(
        ros_domain: int, procs: ProcessLauncher, tmp_path: Path) -> None:
    proc = _trainer(procs, f"output:={tmp_path}", "rl_steps:=5")
    assert proc.wait(60) == 1
    err = proc.output()[1]
    lines = [ln for ln in err.splitlines() if "error" in ln]
    assert lines and str(tmp_path) in lines[-1] and "is a directory" in lines[-1], err
    assert ".tmp" not in err and "Traceback" not in err
    # refused before anything was written: no stray DIR.ckpt.json (issue 13.13)
    assert not list(tmp_path.parent.glob(f"{tmp_path.name}.ckpt*"))


@pytest.mark.ros
def test_supervised_then_lockstep_rl_then_resume(ros: RosHarness, procs: ProcessLauncher,
                                                 tmp_path: Path, world_path: Path,
                                                 bag: Path) -> None:
    from fuzzy_avoid.files.rulebase_json import load_rulebase

    sim = LockstepSim(ros, world_path)
    out = tmp_path / "trained.json"
    params = (f"bags:=['{bag}']", f"output:={out}", "rl_steps:=150", "checkpoint_every:=50",
              "log_every:=50", "seed:=3")
    proc = _trainer(procs, *params)
    ros.spin_until(lambda: out.exists(), timeout=90, what="the supervised rule base")
    sim.publish_scan()
    assert _wait_exit(ros, proc, 120) == 0, proc.output()[1][-3000:]
    err = proc.output()[1]
    assert "supervised phase done" in err and "150 reinforcement steps done" in err
    steps = [c for c in sim.commands if c != (0.0, 0.0)]
    assert len(steps) == 150  # every scan answered exactly once
    assert sim.commands[-1] == (0.0, 0.0)  # and the robot stopped at the end
    rb = load_rulebase(out)
    prov = rb.provenance
    assert prov["stage"] == "reinforcement" and prov["rl_steps"] == 150
    assert prov["supervised"]["pairs"] == 200 and prov["bags"] == [str(bag)]
    assert prov["command"].startswith("ros2 run fuzzy_avoid trainer --ros-args")
    collisions_seen = sim.collisions - int(sim.collided)  # the last one is not yet reported
    assert prov["rl_collisions"] == collisions_seen
    ck = tmp_path / "trained.ckpt.json"
    assert ck.exists()

    # a second start with more steps resumes from the checkpoint (bags not re-read)
    proc2 = _trainer(procs, *params[:2], "rl_steps:=200", "seed:=3", name="trainer2")
    ros.spin_until(lambda: "resuming from" in proc2.output()[1], timeout=60,
                   what="the trainer to resume")
    sim.publish_scan()
    assert _wait_exit(ros, proc2, 120) == 0, proc2.output()[1][-3000:]
    assert "at step 150" in proc2.output()[1]
    assert "supervised phase" not in proc2.output()[1]
    assert load_rulebase(out).provenance["rl_steps"] == 200
    assert len([c for c in sim.commands if c != (0.0, 0.0)]) == 200


def _block(directory: Path) -> None:
    """Replace ``directory`` by a regular file: nothing can be written under it any more
    (unlike a read-only directory, also not by root)."""
    for p in directory.iterdir():
        p.unlink()
    directory.rmdir()
    directory.write_text("")


def _recovery(line: str, ends: str) -> list[str]:
    """The trainer's argv of the ``ros2 run fuzzy_avoid trainer ...`` command in ``line``."""
    found = re.search(r"(ros2 run fuzzy_avoid trainer .+?)" + ends, line)
    assert found, line
    words = shlex.split(found.group(1))
    assert words[:4] == ["ros2", "run", "fuzzy_avoid", "trainer"]
    return [*exe("trainer"), *words[4:]]


@pytest.mark.ros
def test_an_output_that_cannot_be_written_keeps_training_and_says_how_to_recover(
        ros: RosHarness, procs: ProcessLauncher, tmp_path: Path, world_path: Path) -> None:
    """Issue 13.7: a failed save killed the trainer.  Now each failed save is one warning
    (file, reason, the checkpoint kept, the resume command), learning goes on to the end,
    the final rule base goes to a temporary directory, the exit code is 1, and the command
    the trainer gives writes the rule base where it belongs once that is possible."""
    from fuzzy_avoid.files.checkpoint import load_checkpoint
    from fuzzy_avoid.files.rulebase_json import load_rulebase

    sim = LockstepSim(ros, world_path)
    out_dir, ck = tmp_path / "out", tmp_path / "ck" / "rb.ckpt.json"
    out = out_dir / "rb.json"
    spare = tmp_path / "tmp"
    spare.mkdir()
    proc = _trainer(procs, f"output:={out}", f"checkpoint:={ck}", "rl_steps:=60",
                    "checkpoint_every:=20", "log_every:=20", "init:=paper-initial",
                    env={"TMPDIR": str(spare)})
    ros.spin_until(lambda: out.exists() and ck.exists(), timeout=60, what="the initial save")
    _block(out_dir)
    sim.publish_scan()
    assert _wait_exit(ros, proc, 120) == 1, proc.output()[1][-3000:]
    err = proc.output()[1]
    assert "Traceback" not in err and "-> None" not in err and ".tmp" not in err, err
    assert len([c for c in sim.commands if c != (0.0, 0.0)]) == 60  # it trained to the end
    warnings = [ln for ln in err.splitlines() if "cannot save the rule base" in ln]
    assert len(warnings) == 2, err  # one line per failed save, at steps 20 and 40
    for ln, step in zip(warnings, (20, 40), strict=True):
        assert "[WARN]" in ln and f"at step {step}:" in ln, ln
    reason = f"Not a directory ({out_dir} is a regular file)"
    for ln in warnings:
        assert str(out) in ln and reason in ln and f"kept the checkpoint {ck}" in ln, ln
        assert "training goes on" in ln, ln
    assert "the next save (step 40) tries again" in warnings[0]
    assert "the final save (step 60) tries again" in warnings[1]
    final = [ln for ln in err.splitlines() if "could not write the final rule base" in ln]
    assert len(final) == 1 and "[ERROR]" in final[0] and str(out) in final[0], err
    assert reason in final[0] and "60 reinforcement steps done" in final[0]
    rescued = re.search(r"saved it as (\S+) instead", final[0])
    assert rescued and Path(rescued.group(1)).parent.parent == spare, final[0]
    assert load_rulebase(rescued.group(1)).provenance["rl_steps"] == 60
    assert load_checkpoint(ck)[0].t == 60  # the checkpoint holds the whole run

    # the command it gives: once the output can be written it writes the rule base there
    command = _recovery(final[0], f" once {re.escape(str(out))} can be written")
    assert f"checkpoint:={ck}" in command and f"output:={out}" in command
    out_dir.unlink()
    again = procs.start(command, name="recovery")
    assert _wait_exit(ros, again, 60) == 0, again.output()[1][-3000:]
    assert load_rulebase(out).provenance["rl_steps"] == 60


@pytest.mark.ros
def test_no_file_that_can_be_written_still_keeps_the_run(
        ros: RosHarness, procs: ProcessLauncher, tmp_path: Path, world_path: Path) -> None:
    """Neither checkpoint nor rule base can be written (the checkpoint beside the output):
    each failed save says so and learning goes on; the final save rescues both into a
    temporary directory and gives the command that resumes from the rescued checkpoint."""
    from fuzzy_avoid.files.rulebase_json import load_rulebase

    sim = LockstepSim(ros, world_path)
    out_dir = tmp_path / "out"
    out = out_dir / "rb.json"
    spare = tmp_path / "tmp"
    spare.mkdir()
    proc = _trainer(procs, f"output:={out}", "rl_steps:=40", "checkpoint_every:=20",
                    "init:=paper-initial", env={"TMPDIR": str(spare)})
    ros.spin_until(lambda: out.exists(), timeout=60, what="the initial save")
    _block(out_dir)
    sim.publish_scan()
    assert _wait_exit(ros, proc, 120) == 1, proc.output()[1][-3000:]
    err = proc.output()[1]
    assert "Traceback" not in err and "-> None" not in err, err
    assert len([c for c in sim.commands if c != (0.0, 0.0)]) == 40
    reason = f"Not a directory ({out_dir} is a regular file)"
    ck = out_dir / "rb.ckpt.json"
    warnings = [ln for ln in err.splitlines() if "cannot save the checkpoint" in ln]
    assert len(warnings) == 1 and "at step 20" in warnings[0], err
    assert f"{ck} ({reason}) nor the rule base {out} ({reason})" in warnings[0]
    assert "no checkpoint is on disk" in warnings[0] and "training goes on" in warnings[0]
    final = [ln for ln in err.splitlines() if "could not write the final rule base" in ln]
    assert len(final) == 1 and f"could not write the checkpoint {ck}: {reason}" in final[0]
    saved = re.findall(r"saved it as (\S+) instead", final[0])
    assert [Path(p).name for p in saved] == ["rb.json", "rb.ckpt.json"], final[0]
    assert load_rulebase(saved[0]).provenance["rl_steps"] == 40

    command = _recovery(final[0], f" once {re.escape(str(out))} can be written")
    assert f"checkpoint:={saved[1]}" in command
    out_dir.unlink()
    again = procs.start(command, name="recovery")
    assert _wait_exit(ros, again, 60) == 0, again.output()[1][-3000:]
    assert "resuming from" in again.output()[1]
    assert load_rulebase(out).provenance["rl_steps"] == 40


@pytest.mark.ros
def test_stamped_commands_drive_a_stamped_simulator(ros: RosHarness, procs: ProcessLauncher,
                                                    tmp_path: Path, world_path: Path) -> None:
    sim = LockstepSim(ros, world_path, stamped=True)
    out = tmp_path / "stamped.json"
    proc = _trainer(procs, f"output:={out}", "rl_steps:=30", "stamped:=true",
                    "frame_id:=robot1/base_link")
    ros.spin_until(lambda: sim.node.count_publishers("cmd_vel") > 0, timeout=60,
                   what="the trainer's cmd_vel publisher")
    sim.publish_scan()
    assert _wait_exit(ros, proc, 120) == 0, proc.output()[1][-3000:]
    assert len([c for c in sim.commands if c != (0.0, 0.0)]) == 30
    assert set(sim.frames) == {"robot1/base_link"} and len(sim.frames) == len(sim.commands)


@pytest.mark.ros
def test_sigint_saves_and_simulator_loss_stops(ros: RosHarness, procs: ProcessLauncher,
                                               tmp_path: Path, world_path: Path) -> None:
    from fuzzy_avoid.files.rulebase_json import load_rulebase

    sim = LockstepSim(ros, world_path)
    out = tmp_path / "rl.json"
    proc = _trainer(procs, f"output:={out}", "rl_steps:=100000", "checkpoint_every:=0",
                    "init:=paper-initial")
    ros.spin_until(lambda: out.exists(), timeout=60, what="the initial save")
    sim.publish_scan()
    ros.spin_until(lambda: len(sim.commands) >= 60, timeout=60, what="60 learning steps")
    proc.signal(signal.SIGINT)
    assert _wait_exit(ros, proc, 30) == 0
    done = load_rulebase(out).provenance["rl_steps"]
    assert done >= 60 and "shutting down" in proc.output()[1]
    assert sim.commands[-1] == (0.0, 0.0)

    # restart; then the simulator goes silent: stop, save, say so, exit 1
    proc2 = _trainer(procs, f"output:={out}", "rl_steps:=100000", "sim_timeout:=1.5",
                     name="trainer2")
    ros.spin_until(lambda: "resuming from" in proc2.output()[1], timeout=60,
                   what="the trainer to resume")
    sim.publish_scan()
    ros.spin_until(lambda: len([c for c in sim.commands if c != (0.0, 0.0)]) >= done + 30,
                   timeout=60, what="30 more steps")
    sim.frozen = True
    assert _wait_exit(ros, proc2, 30) == 1
    err = proc2.output()[1]
    assert "simulator gone" in err and "stopping the robot" in err
    saved = load_rulebase(out).provenance
    assert saved["rl_steps"] >= done + 30
    assert "stopped at step" in saved["stage"]


@pytest.mark.ros
def test_learning_over_ros_matches_in_process(ros: RosHarness, procs: ProcessLauncher,
                                              tmp_path: Path, world_path: Path) -> None:
    """Same seed, same world: the learner over DDS makes the in-process learner's decisions
    (up to float32 ranges in Range messages and angular.z = y2/ΔT round trips)."""
    from fuzzy_avoid.core.rl_params import recipe_params
    from fuzzy_avoid.core.rulebase import paper_initial
    from fuzzy_avoid.files.rulebase_json import load_rulebase
    from fuzzy_avoid.training.online import OnlineTrainer
    from sim_node.sim import Simulator

    sim = LockstepSim(ros, world_path)
    out = tmp_path / "ros.json"
    # This simulator runs in the test process, which a loaded machine can hold up for
    # seconds: the trainer must take it for slow, not lost.  A command re-sent after
    # resend_after of repeats of an answered scan would step it twice (the decisions would
    # no longer be the in-process ones), and sim_timeout of silence would end the run.
    # Loopback DDS is reliable, so nothing here is lost and both can wait long.
    proc = _trainer(procs, f"output:={out}", "rl_steps:=120", "seed:=11",
                    "init:=paper-initial", "resend_after:=60.0",
                    f"sim_timeout:={min(600.0, scaled(30.0)):.1f}")
    ros.spin_until(lambda: out.exists(), timeout=60, what="the initial save")
    sim.publish_scan()
    assert _wait_exit(ros, proc, scaled(90)) == 0
    ref = OnlineTrainer.start(paper_initial(), output=tmp_path / "ref.json",
                              checkpoint=tmp_path / "ref.ckpt.json", seed=11,
                              params=recipe_params("shared"))  # the node's default recipe
    local = Simulator(sim.world, start=tuple(sim.world.default_start),
                      collision_policy="backtrack")
    collided = False
    cmds = []
    for _ in range(120):
        ranges = local.scan().astype(np.float32).astype(np.float64)  # as Range carries them
        speed, steer = ref.decide(ranges.tolist(), collided)
        steer = (steer / TIME_STEP) * TIME_STEP
        cmds.append((speed, steer))
        collided = local.step(speed, steer).collided
    got = np.array([c for c in sim.commands if c != (0.0, 0.0)])
    np.testing.assert_allclose(got, np.array(cmds), rtol=0, atol=1e-6)
    np.testing.assert_allclose(load_rulebase(out).steer, ref.rulebase("x").steer, atol=1e-6)


@pytest.mark.ros
def test_trainer_against_sim_node_in_lockstep(ros_domain: int, procs: ProcessLauncher,
                                              tmp_path: Path, world_path: Path) -> None:
    from fuzzy_avoid.files.rulebase_json import load_rulebase

    procs.start([*exe("sim_node"), "--ros-args", "-p", f"world:={world_path}", "-p",
                 "lockstep:=true", "-p", "collision_policy:=backtrack", "-p", "markers:=false"],
                name="sim_node")
    out = tmp_path / "vs_sim.json"
    proc = _trainer(procs, f"output:={out}", "rl_steps:=200", "init:=paper-initial",
                    "log_every:=100")
    assert proc.wait(120) == 0, proc.output()[1][-3000:]
    err = proc.output()[1]
    assert "200 reinforcement steps done" in err and "learning steps/s" in err
    prov = load_rulebase(out).provenance
    assert prov["rl_steps"] == 200 and prov["stage"] == "reinforcement"


@pytest.mark.ros
def test_trainer_learns_from_a_lidar_against_sim_node_on_sim_time(
        ros_domain: int, procs: ProcessLauncher, tmp_path: Path, world_path: Path) -> None:
    """input:=scan reads sim_node's LaserScan (binned into the sonar cones) with its bumper;
    on use_sim_time the trainer's timers still run (they are on the steady clock)."""
    procs.start([*exe("sim_node"), "--ros-args", "-p", f"world:={world_path}", "-p",
                 "lockstep:=true", "-p", "collision_policy:=backtrack", "-p", "markers:=false",
                 "-p", "scan:=true", "-p", "use_sim_time:=true"], name="sim_node")
    out = tmp_path / "lidar.json"
    proc = _trainer(procs, f"output:={out}", "rl_steps:=100", "init:=paper-initial",
                    "input:=scan", "use_sim_time:=true", "log_every:=50")
    assert proc.wait(120) == 0, proc.output()[1][-3000:]
    err = proc.output()[1]
    assert "LaserScan on /scan" in err and "100 reinforcement steps done" in err
