"""Test harness: ROS isolation, in-process nodes, subprocesses that are always reaped.

ROS isolation: every test marked ``ros`` (or using a ROS fixture) runs only when
``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` is set (``make test`` and ``.ci/run`` set it),
and holds a ``ROS_DOMAIN_ID`` for its in-process contexts and the processes it starts:
one of ``FUZZY_AVOID_TEST_DOMAINS=LO-HI`` when given, else the exported ``ROS_DOMAIN_ID``,
else a free one from 1 up (``support/domains.py``; the header of the run says which).

Fixtures:

* ``ros_domain`` -- a free domain id, exported to ``os.environ`` for the test's duration;
* ``ros`` -- a :class:`RosHarness`: its own rclpy ``Context`` on that domain, an executor,
  and helpers to spin until a condition holds;
* ``procs`` -- start executables as subprocesses (own process group, the test's domain);
  every one is terminated and reaped at teardown, however the test ended.

Deadlines scale with the machine: ``RosHarness.spin_until`` and ``Proc.wait``/``Proc.stop``
take the seconds a wait needs on an idle machine and stretch them by
``support.deadlines.slowdown()``, measured while the suite runs (the header of the run shows
it); ``scaled(seconds)`` does the same for a test's own deadlines.
"""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any

import pytest
from support import domains
from support.deadlines import scaled, slowdown

REPO = Path(__file__).resolve().parent.parent
VENV_BIN = Path(sys.executable).parent


def pytest_report_header() -> list[str]:
    return [f"machine slowdown {slowdown():.2f} (waits on DDS and processes are stretched by "
            "it; support/deadlines.py)",
            f"ROS domains: {domains.ALLOWED.start}..{domains.ALLOWED.stop - 1} "
            f"({domains.SOURCE}; support/domains.py)"]


def _require_localhost() -> None:
    value = os.environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE")
    if value != "LOCALHOST":
        pytest.fail(
            "refusing to run a ROS test without ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST "
            f"(it is {value!r}): DDS would multicast off this machine. Use `make test`, or "
            "export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST.",
            pytrace=False,
        )
    for var in ("ROS_LOCALHOST_ONLY", "ROS_STATIC_PEERS"):
        if os.environ.get(var):
            pytest.fail(f"unset {var}: it overrides LOCALHOST discovery", pytrace=False)


@pytest.fixture(autouse=True)
def _ros_marker_guard(request: pytest.FixtureRequest) -> None:
    if request.node.get_closest_marker("ros") is not None:
        _require_localhost()


@pytest.fixture
def ros_domain(monkeypatch: pytest.MonkeyPatch) -> Iterator[int]:
    """A ROS_DOMAIN_ID the user allows and no other run on this machine holds, exported
    while the test runs (support/domains.py)."""
    _require_localhost()
    stack = contextlib.ExitStack()
    try:
        dom = stack.enter_context(domains.hold_domain())
    except domains.DomainChoiceError as exc:
        pytest.fail(str(exc), pytrace=False)
    with stack:
        monkeypatch.setenv("ROS_DOMAIN_ID", str(dom))
        yield int(dom)


class RosHarness:
    """An isolated rclpy context with one executor, for nodes run inside the test process."""

    def __init__(self, domain: int) -> None:
        import rclpy
        from rclpy.executors import SingleThreadedExecutor

        self.domain = domain
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.nodes: list[Any] = []

    def node(self, name: str, **kwargs: Any) -> Any:
        """A plain rclpy node in this context, spun by this harness's executor."""
        from rclpy.node import Node

        node = Node(name, context=self.context, **kwargs)
        self.add(node)
        return node

    def add(self, node: Any) -> Any:
        self.nodes.append(node)
        self.executor.add_node(node)
        return node

    def spin_for(self, seconds: float) -> None:
        """Spin for about ``seconds`` (up to one spin of 0.05 s more).

        Every spin_once has the same timeout: rclpy's executor starts a fresh pass over the
        ready entities whenever the arguments change, so a shrinking timeout served the
        first subscriptions again and again and starved the later ones (odom after the 24
        sonars) once messages came faster than the test took them.
        """
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.05)

    def spin_until(self, condition: Callable[[], bool], timeout: float = 30.0,
                   what: str = "condition") -> None:
        """Spin until ``condition()`` is true; fail the test after ``timeout`` seconds on an
        idle machine (stretched by the machine's slowdown)."""
        factor = slowdown()
        end = time.monotonic() + timeout * factor
        while not condition():
            if time.monotonic() > end:
                pytest.fail(f"timed out after {timeout * factor:.1f} s ({timeout:g} s x "
                            f"slowdown {factor:.2f}) waiting for {what}")
            self.executor.spin_once(timeout_sec=0.05)

    def close(self) -> None:
        import rclpy

        for node in self.nodes:
            self.executor.remove_node(node)
            node.destroy_node()
        self.executor.shutdown()
        if self.context.ok():
            rclpy.shutdown(context=self.context)


@pytest.fixture
def ros(ros_domain: int) -> Iterator[RosHarness]:
    """An rclpy context of the test's own, on the test's domain."""
    harness = RosHarness(ros_domain)
    try:
        yield harness
    finally:
        harness.close()


@pytest.fixture
def avoidance_nodes(ros: RosHarness) -> Iterator[Callable[..., Any]]:
    """``start(**overrides)``: an in-process avoidance node on the test's context (messages
    still cross DDS), closed at the end of the test."""
    made: list[Any] = []

    def start(**overrides: Any) -> Any:
        from fuzzy_avoid.ros.avoidance_node import AvoidanceNode

        node = AvoidanceNode(ros.context, overrides=overrides)
        ros.add(node.node)
        made.append(node)
        return node

    yield start
    for node in made:
        node.close()


class Proc:
    """A started executable: its Popen plus the paths of its captured output."""

    def __init__(self, popen: subprocess.Popen[bytes], stdout_path: Path, stderr_path: Path,
                 name: str) -> None:
        self.popen = popen
        self.name = name
        self.stdout_path = stdout_path
        self.stderr_path = stderr_path

    @property
    def pid(self) -> int:
        return self.popen.pid

    def output(self) -> tuple[str, str]:
        """(stdout, stderr) captured so far."""
        return (
            self.stdout_path.read_text(errors="replace") if self.stdout_path.exists() else "",
            self.stderr_path.read_text(errors="replace") if self.stderr_path.exists() else "",
        )

    def wait(self, timeout: float) -> int:
        """The exit code; ``timeout`` is for an idle machine (stretched by the slowdown)."""
        return self.popen.wait(timeout=scaled(timeout))

    def signal(self, sig: int) -> None:
        if self.popen.poll() is None:
            os.kill(self.popen.pid, sig)

    def stop(self, timeout: float = 10.0) -> int:
        """SIGINT, then SIGTERM, then SIGKILL to the process group; always reaps."""
        for sig, wait in ((signal.SIGINT, scaled(timeout)), (signal.SIGTERM, scaled(3.0))):
            if self.popen.poll() is not None:
                break
            try:
                os.killpg(self.popen.pid, sig)
            except ProcessLookupError:
                break
            try:
                self.popen.wait(timeout=wait)
            except subprocess.TimeoutExpired:
                continue
        if self.popen.poll() is None:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(self.popen.pid, signal.SIGKILL)
            self.popen.wait(timeout=10)
        return self.popen.returncode


class ProcessLauncher:
    """Starts executables in their own process group with the test's environment."""

    def __init__(self, log_dir: Path) -> None:
        self.log_dir = log_dir
        self.procs: list[Proc] = []

    def start(self, argv: Sequence[str], *, name: str | None = None,
              env: dict[str, str] | None = None, cwd: Path | None = None,
              stdin: int | None = subprocess.DEVNULL, **kwargs: Any) -> Proc:
        full_env = dict(os.environ)
        full_env.update(env or {})
        label = name or Path(argv[0]).name
        stem = self.log_dir / f"{len(self.procs):02d}-{label}"
        out_path, err_path = stem.with_suffix(".out"), stem.with_suffix(".err")
        with out_path.open("wb") as out, err_path.open("wb") as err:
            popen = subprocess.Popen(
                list(argv), stdout=out, stderr=err, stdin=stdin, env=full_env,
                cwd=str(cwd) if cwd else None, start_new_session=True, **kwargs,
            )
        proc = Proc(popen, out_path, err_path, label)
        self.procs.append(proc)
        return proc

    def close(self) -> None:
        for proc in reversed(self.procs):
            proc.stop(timeout=5.0)


@pytest.fixture
def procs(tmp_path: Path) -> Iterator[ProcessLauncher]:
    """Start subprocesses that are stopped and reaped when the test ends."""
    log_dir = tmp_path / "proc-logs"
    log_dir.mkdir()
    launcher = ProcessLauncher(log_dir)
    try:
        yield launcher
    finally:
        launcher.close()


def exe(name: str) -> list[str]:
    """argv prefix that runs one of the package's executables from the dev venv."""
    modules = {
        "sim_node": "sim_node",
        "teleop": "teleop",
        "trainer": "fuzzy_avoid.ros.trainer_node",
        "avoidance": "fuzzy_avoid.ros.avoidance_node",
        "fuzzy-avoid": "fuzzy_avoid",
    }
    return [sys.executable, "-m", modules[name]]
