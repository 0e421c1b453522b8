"""The launch files run through the real `ros2 launch` (ros2launch's command line), where a
ROS 2 install has launch, launch_ros and ros2launch; skipped with the reason otherwise (they
are not on PyPI, so CI has the static checks of test/package/ instead).

Each run gets an install prefix holding this tree's launch and config files (not the
possibly older copies an editable install made) and the executables, in the test's own ROS
domain; the launch runs in a process group of its own, and after it every process of that
group must be gone (a dead node once left sim_node running alone).
"""

from __future__ import annotations

import importlib.util
import math
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pytest
from support.deadlines import scaled

from conftest import REPO, Proc, ProcessLauncher, RosHarness

HAVE_ROS2_LAUNCH = all(importlib.util.find_spec(m) is not None
                       for m in ("launch", "launch_ros", "ros2launch", "ros2cli"))
pytestmark = [
    pytest.mark.ros,
    pytest.mark.slow,
    pytest.mark.skipif(not HAVE_ROS2_LAUNCH, reason="ros2 launch is not here (launch, "
                       "launch_ros and ros2launch are not on PyPI; every ROS 2 install has "
                       "them): test/package/test_launch_files.py checks the files statically"),
]
#: `ros2 ...` as the ros2 script runs it, on this interpreter.
ROS2 = [sys.executable, "-c", "import sys; from ros2cli.cli import main; sys.exit(main())"]
#: What each top-level file is launched with in the test, and the nodes it must bring up.
RUNS = {
    "sim_avoidance.launch.py": ([], ["sim_node", "avoidance"]),
    "sim_teleop_record.launch.py": (["record:={tmp}/bag", "source:=demonstrator",
                                     "lockstep:=true"], ["sim_node", "teleop"]),
    "sim_trainer.launch.py": (["output:={tmp}/rb.json", "rl_steps:=1000000"],
                              ["sim_node", "trainer"]),
    "demo_record.launch.py": (["record:={tmp}/bag"], ["sim_node", "teleop"]),
    "demo_train.launch.py": (["bags:=[" + str(REPO / "bags" / "rooms_demo_a") + "]",
                              "output:={tmp}/rb.json", "rl_steps:=1000000"],
                             ["sim_node", "trainer"]),
    "demo_navigate.launch.py": (["rule_base:=default", "goal:=none"], ["sim_node", "avoidance"]),
}


def _prefix(tmp: Path) -> Path:
    """An install prefix with this tree's launch, config and executables (which run the
    python3 on PATH: the test's)."""
    prefix = tmp / "prefix"
    index = prefix / "share" / "ament_index" / "resource_index" / "packages"
    index.mkdir(parents=True)
    (index / "fuzzy_avoid").touch()
    share = prefix / "share" / "fuzzy_avoid"
    shutil.copytree(REPO / "launch", share / "launch")
    shutil.copytree(REPO / "config", share / "config")
    shutil.copy(REPO / "package.xml", share)
    shutil.copytree(REPO / "scripts", prefix / "lib" / "fuzzy_avoid")
    return prefix


class Launch:
    """One `ros2 launch fuzzy_avoid FILE ARGS` in a process group of its own."""

    def __init__(self, procs: ProcessLauncher, tmp: Path, name: str, *args: str,
                 cwd: Path | None = None, label: str = "launch") -> None:
        prefix = tmp / "prefix" if (tmp / "prefix").exists() else _prefix(tmp)
        env = {"AMENT_PREFIX_PATH": f"{prefix}{os.pathsep}"
                                    f"{os.environ.get('AMENT_PREFIX_PATH', '')}",
               "ROS_HOME": str(tmp / "ros"),
               "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}"}
        self.proc: Proc = procs.start([*ROS2, "launch", "fuzzy_avoid", name, *args],
                                      name=label, env=env, cwd=cwd or tmp)

    def log(self) -> str:
        out, err = self.proc.output()
        return out + err

    def wait_for(self, text: str, timeout: float = 60.0) -> None:
        end = time.monotonic() + scaled(timeout)
        while text not in self.log():
            if self.proc.popen.poll() is not None:
                pytest.fail(f"launch exited ({self.proc.popen.returncode}) before "
                            f"{text!r}:\n{self.log()[-4000:]}")
            if time.monotonic() > end:
                pytest.fail(f"no {text!r} after {scaled(timeout):.0f} s:\n{self.log()[-4000:]}")
            time.sleep(0.1)

    def exit_code(self, timeout: float = 60.0) -> int:
        """Wait for the launch to end by itself; then nothing of it may be left."""
        try:
            code = self.proc.wait(timeout)
        except subprocess.TimeoutExpired:
            pytest.fail(f"the launch did not end by itself:\n{self.log()[-4000:]}")
        assert_group_gone(self.proc)
        return code

    def interrupt(self) -> int:
        """Ctrl-C, as a terminal sends it (SIGINT to the process group)."""
        os.killpg(self.proc.pid, signal.SIGINT)
        return self.exit_code(timeout=60.0)


def assert_group_gone(proc: Proc) -> None:
    """No process of the launch's group is left (sim_node once ran on alone)."""
    end = time.monotonic() + scaled(10.0)
    while True:
        try:
            os.killpg(proc.pid, 0)
        except ProcessLookupError:
            return
        if time.monotonic() > end:
            pytest.fail(f"processes of the launch are still running:\n{proc.output()}")
        time.sleep(0.1)


def nodes_up(ros: RosHarness, nodes: list[str], launch: Launch, timeout: float = 90.0) -> Any:
    probe = ros.node("launch_probe")
    ros.spin_until(lambda: set(nodes) <= set(probe.get_node_names())
                   or launch.proc.popen.poll() is not None, timeout=timeout,
                   what=f"{nodes} up")
    assert launch.proc.popen.poll() is None, launch.log()[-4000:]
    return probe


def test_the_run_is_planned_for_every_file() -> None:
    assert sorted(RUNS) == sorted(p.name for p in (REPO / "launch").glob("*.launch.py"))


@pytest.mark.parametrize("name", sorted(RUNS))
def test_a_launch_file_brings_its_nodes_up_and_ctrl_c_ends_it(
        name: str, ros: RosHarness, procs: ProcessLauncher, tmp_path: Path) -> None:
    args, nodes = RUNS[name]
    launch = Launch(procs, tmp_path, name, *(a.format(tmp=tmp_path) for a in args))
    nodes_up(ros, nodes, launch)
    assert launch.interrupt() == 0, launch.log()[-4000:]
    text = launch.log()
    assert "Traceback" not in text and "unknown parameter" not in text, text


# ------------------------------------------------------------------ a node that ends


@pytest.mark.parametrize(("name", "args", "who"), [
    ("sim_avoidance.launch.py", ["world:=bogus"], "sim_node"),
    ("demo_navigate.launch.py", [], "avoidance"),  # no trained rule base in a fresh folder
])
def test_a_failing_node_ends_the_launch_with_exit_1(
        name: str, args: list[str], who: str, ros_domain: int, procs: ProcessLauncher,
        tmp_path: Path) -> None:
    launch = Launch(procs, tmp_path, name, *args)
    assert launch.exit_code() == 1, launch.log()[-4000:]
    assert f"{who}-" in launch.log() and "exited with code 1" in launch.log()


def test_a_finished_trainer_ends_the_launch(ros_domain: int, procs: ProcessLauncher,
                                            tmp_path: Path) -> None:
    launch = Launch(procs, tmp_path, "sim_trainer.launch.py", f"output:={tmp_path}/rb.json",
                    "rl_steps:=60", "checkpoint_every:=0")
    assert launch.exit_code(timeout=120) == 0, launch.log()[-4000:]
    assert "60 reinforcement steps done" in launch.log()
    assert (tmp_path / "rb.json").is_file()


def test_a_finished_demonstrator_ends_the_launch(ros_domain: int, procs: ProcessLauncher,
                                                 tmp_path: Path) -> None:
    # the docstring's recipe, shorter
    launch = Launch(procs, tmp_path, "sim_teleop_record.launch.py", "record:=my_demo",
                    "source:=demonstrator", "lockstep:=true", "max_steps:=40")
    assert launch.exit_code(timeout=120) == 0, launch.log()[-4000:]
    assert (tmp_path / "my_demo" / "metadata.yaml").is_file()


# ------------------------------------------------------------------ refused before a start


@pytest.mark.parametrize(("args", "message"), [
    (["source:=keyboard", "prefix:=no-such-terminal -e"],
     "prefix 'no-such-terminal -e': 'no-such-terminal' is not installed"),
    (["source:=demonstrator", "lockstep:=true", "use_sim_time:=false"],
     "lockstep:=true needs use_sim_time:=true"),
])
def test_a_launch_that_cannot_work_is_refused_before_anything_starts(
        args: list[str], message: str, ros_domain: int, procs: ProcessLauncher,
        tmp_path: Path) -> None:
    launch = Launch(procs, tmp_path, "sim_teleop_record.launch.py", "record:=x", *args)
    assert launch.exit_code() == 1, launch.log()[-4000:]
    assert message in launch.log() and "process started" not in launch.log()
    assert "Traceback" not in launch.log()


@pytest.mark.skipif(shutil.which("xterm") is not None, reason="xterm is installed here")
def test_the_keyboard_without_xterm_says_so(ros_domain: int, procs: ProcessLauncher,
                                            tmp_path: Path) -> None:
    launch = Launch(procs, tmp_path, "sim_teleop_record.launch.py", "record:=x")
    assert launch.exit_code() == 1
    assert "'xterm' is not installed" in launch.log() and "process started" not in launch.log()


# ------------------------------------------------------------------ the demo's stage 3


def test_demo_navigate_reproduces_the_demo(ros_domain: int, procs: ProcessLauncher,
                                           tmp_path: Path) -> None:
    """The docstring's recipe (with the shipped rule base): the goal reaches the avoidance
    node before sim_node starts, the robot drives from the course's start to the goal on
    sim time without a collision, and the launch ends by itself."""
    launch = Launch(procs, tmp_path, "demo_navigate.launch.py", "rule_base:=default")
    assert launch.exit_code(timeout=120) == 0, launch.log()[-4000:]
    log = launch.log()
    assert log.index("navigating to goal (9.400, 3.500)") < log.index("world 'course_9'")
    assert "sim time on /clock" in log
    assert "goal (9.400, 3.500) reached" in log and " 0 collisions" in log, log[-4000:]
    path = float(log.split("reached: path ")[1].split()[0])
    assert path > math.dist((1.0, 3.5), (9.4, 3.5)) - 0.2 - 1e-6  # from the start


def test_demo_navigate_in_real_time(ros: RosHarness, procs: ProcessLauncher,
                                    tmp_path: Path) -> None:
    from nav_msgs.msg import Odometry

    from fuzzy_avoid.ros.qos import SENSOR_SUB_QOS

    launch = Launch(procs, tmp_path, "demo_navigate.launch.py", "rule_base:=default",
                    "lockstep:=false")
    probe = ros.node("nav_probe")
    xs: list[float] = []
    probe.create_subscription(Odometry, "/odom", lambda m: xs.append(m.pose.pose.position.x),
                              SENSOR_SUB_QOS)
    ros.spin_until(lambda: bool(xs) and xs[-1] > 1.5, timeout=60,
                   what="the robot on its way to the goal")
    assert "real time" in launch.log() and "wall-clock stamps" in launch.log()
    assert launch.interrupt() == 0


# ------------------------------------------------------------------ two robots


def test_two_robots_in_two_namespaces_share_one_tf(ros: RosHarness, procs: ProcessLauncher,
                                                    tmp_path: Path) -> None:
    launches = [Launch(procs, tmp_path, "sim_avoidance.launch.py", f"namespace:=robot{k}",
                       label=f"launch-robot{k}") for k in (1, 2)]
    try:
        from tf2_msgs.msg import TFMessage
    except ImportError:
        TFMessage = None  # noqa: N806 -- a launch install without tf2_msgs
    tf: list[Any] = []
    probe = ros.node("tf_probe")
    if TFMessage is not None:
        probe.create_subscription(TFMessage, "/tf", tf.append, 100)
    ros.spin_until(lambda: {"/robot1/sim_node", "/robot2/avoidance"} <= {
        f"{ns.rstrip('/')}/{n}" for n, ns in probe.get_node_names_and_namespaces()},
        timeout=90, what="both robots' nodes")
    for launch in launches:
        launch.wait_for("sonars on /robot")
    if TFMessage is not None:
        children = lambda: {t.child_frame_id for m in tf for t in m.transforms}  # noqa: E731
        ros.spin_until(lambda: {"robot1/base_link", "robot2/base_link"} <= children(),
                       timeout=60, what="both robots' odom -> base_link on /tf")
        assert "base_link" not in children()
        for msg in tf:
            for t in msg.transforms:
                assert t.header.frame_id == t.child_frame_id.replace("base_link", "odom")
    for launch in launches:
        assert launch.interrupt() == 0
        assert "frame_id '" not in launch.log()  # no node warned about a frame
