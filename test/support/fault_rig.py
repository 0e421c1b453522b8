"""The attacker's rig of issue 20, over real DDS: sim_node as a process, a relay between it
and the avoidance node that delays or rewrites sonar readings, a second publisher, and a
listener that counts the simulator's collisions and keeps every command."""

from __future__ import annotations

import math
import time
from collections import deque
from collections.abc import Callable, Sequence
from typing import Any

from conftest import ProcessLauncher, RosHarness, exe
from fuzzy_avoid.core.interfaces import sonar_topics


def start_sim(procs: ProcessLauncher, world: str, *, lockstep: bool, use_sim_time: bool = False,
              start: str = "") -> Any:
    """sim_node as a process (no markers, no TF: only what the avoidance node reads)."""
    args = ["-p", f"world:={world}", "-p", f"lockstep:={str(lockstep).lower()}",
            "-p", f"use_sim_time:={str(use_sim_time).lower()}", "-p", "markers:=false",
            "-p", "publish_tf:=false"]
    if start:
        args += ["-p", f"start:={start}"]
    return procs.start([*exe("sim_node"), "--ros-args", *args], name=f"sim_node-{world}")


class Watch:
    """Counts sim_node's collisions (``bumper`` reads -inf after a step that collided) and
    its steps, and keeps every ``cmd_vel`` with the wall time it came."""

    def __init__(self, ros: RosHarness) -> None:
        from geometry_msgs.msg import Twist
        from sensor_msgs.msg import Range

        from fuzzy_avoid.ros.qos import CMD_QOS, SENSOR_SUB_QOS

        self.ros = ros
        self.node = ros.node("fault_watch")
        self.steps = 0
        self.collisions = 0
        self.cmds: list[tuple[float, Any]] = []
        self._last_stamp: tuple[int, int] | None = None
        self.node.create_subscription(Range, "bumper", self._on_bumper, SENSOR_SUB_QOS)
        self.node.create_subscription(Twist, "cmd_vel",
                                      lambda m: self.cmds.append((time.monotonic(), m)),
                                      CMD_QOS)

    def _on_bumper(self, msg: Any) -> None:
        stamp = (msg.header.stamp.sec, msg.header.stamp.nanosec)
        if stamp == self._last_stamp:  # a lockstep re-publish of the same step
            return
        self._last_stamp = stamp
        self.steps += 1
        if msg.range == -math.inf:
            self.collisions += 1

    def forward_since(self, t: float) -> list[float]:
        """linear.x of every forward command received after wall time ``t``."""
        return [c.linear.x for when, c in self.cmds if when > t and c.linear.x > 0.0]

    def run_steps(self, steps: int, timeout: float = 300.0) -> None:
        self.ros.spin_until(lambda: self.steps >= steps, timeout=timeout,
                            what=f"{steps} simulator steps (got {self.steps})")


Rewrite = Callable[[int, Any], Any | None]


class Relay:
    """Sonar readings from ``src/sNN`` to ``dst/sNN`` through ``rewrite(index, msg)`` (the
    message to send, or None to drop it), each held back ``delay(index)`` seconds with its
    stamp untouched -- what a bridge, a logger or a bad driver between sim and node does."""

    def __init__(self, ros: RosHarness, src: str = "sonar", dst: str = "relay",
                 delay: Callable[[int], float] = lambda _k: 0.0,
                 rewrite: Rewrite | None = None) -> None:
        from sensor_msgs.msg import Range

        from fuzzy_avoid.ros.qos import SENSOR_PUB_QOS, SENSOR_SUB_QOS

        self.node = ros.node("sonar_relay")
        self.delay = delay
        self.rewrite = rewrite
        self.pubs = [self.node.create_publisher(Range, t, SENSOR_PUB_QOS)
                     for t in sonar_topics(dst)]
        self._queue: deque[tuple[float, int, Any]] = deque()
        for k, topic in enumerate(sonar_topics(src)):
            self.node.create_subscription(Range, topic, lambda m, k=k: self._on(k, m),
                                          SENSOR_SUB_QOS)
        self.node.create_timer(0.005, self._flush)

    def _on(self, k: int, msg: Any) -> None:
        out = msg if self.rewrite is None else self.rewrite(k, msg)
        if out is None:
            return
        wait = self.delay(k)
        if wait <= 0.0:
            self.pubs[k].publish(out)
        else:
            self._queue.append((time.monotonic() + wait, k, out))

    def _flush(self) -> None:
        now = time.monotonic()
        while self._queue and self._queue[0][0] <= now:
            _, k, msg = self._queue.popleft()
            self.pubs[k].publish(msg)


class Intruder:
    """A second publisher on some sonar topics: answers every reading of the real driver
    on those topics with ``value``, under the same stamp."""

    def __init__(self, ros: RosHarness, sonars: Sequence[int], value: float,
                 prefix: str = "sonar") -> None:
        from sensor_msgs.msg import Range

        from fuzzy_avoid.ros.qos import SENSOR_PUB_QOS, SENSOR_SUB_QOS

        self.node = ros.node("sonar_intruder")
        self.sent = 0
        topics = sonar_topics(prefix)
        self.pubs = {k: self.node.create_publisher(Range, topics[k - 1], SENSOR_PUB_QOS)
                     for k in sonars}
        self._seen: dict[int, tuple[int, int]] = {}
        for k in sonars:
            self.node.create_subscription(Range, topics[k - 1],
                                          lambda m, k=k: self._on(k, m, value), SENSOR_SUB_QOS)

    def _on(self, k: int, msg: Any, value: float) -> None:
        stamp = (msg.header.stamp.sec, msg.header.stamp.nanosec)
        if msg.range == value or self._seen.get(k) == stamp:
            return  # its own message (it listens to the topic it writes), or answered
        self._seen[k] = stamp
        fake = type(msg)()
        fake.header = msg.header
        fake.radiation_type, fake.field_of_view = msg.radiation_type, msg.field_of_view
        fake.min_range, fake.max_range, fake.range = msg.min_range, msg.max_range, value
        self.pubs[k].publish(fake)
        self.sent += 1
