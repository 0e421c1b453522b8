"""Node processes for the demo (and anything that runs the pipeline as processes).

Every node starts in its own process group with its output in a log file, and is reaped
-- SIGINT, then SIGTERM, then SIGKILL -- however the run ends; :func:`wait_for` waits on a
condition while watching that the nodes stay alive.
"""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TextIO

from fuzzy_avoid.errors import DemoError


def say(text: str, stream: TextIO | None = None) -> None:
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


def wait_for(what: str, done: Callable[[], bool], nodes: Sequence[Node], timeout: float,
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
                say(f"  {what}: {text}")
        if idle is not None:
            idle(0.2)
        else:
            time.sleep(0.2)
