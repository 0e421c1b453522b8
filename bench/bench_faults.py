"""Benchmark: how soon the avoidance node stops the robot when its data go stale (issue 20).

Target: a stop within ``sensor_timeout`` + 50 ms of the moment the data go stale, for every
stale case of issue 20's table; the baseline, measured in the same run, is the node's own
watchdog on sonars that fall silent (issue 13.2).  A *stop* is the first ``cmd_vel`` after
the fault that does not drive forward (linear.x <= 0: the robot stands or turns on the
spot); where no sonar is usable it must be a zero Twist, and that time is given too.

How: the avoidance node (shipped defaults, sensor_timeout 0.9 s) runs as a subprocess on a
ROS_DOMAIN_ID of its own; this script is the robot.  It publishes the 24 sonars at 10 Hz
(free all round, so the rule base drives forward) stamped on the node's clock -- system
time, or a ``/clock`` it ticks with each scan for the ``use_sim_time`` cases -- then, at a
moment t0, injects the fault and keeps publishing what the fault leaves; the figure is the
first command after t0 that does not go forward, minus t0.  Between repetitions it
publishes fresh scans until the robot drives again.  Cases:

* ``silent``: every sonar stops (the watchdog; the baseline);
* ``front late``: s01-s15 are held back 4 s with their stamps (a relay): silent, then old;
* ``s08 old``: s08's stamps 5 s old, still advancing;
* ``s08 flips``: s08 flips between two frozen stamps;
* ``23 stale``: every sonar but s20 stamped 5 s old;
* ``s08 future``: s08 stamped 30 s ahead;
* ``clock back`` / ``clock 0``: on sim time, /clock jumps back 30 s (or to 0) and the
  sonars fall silent;
* ``clock stands``: on sim time, /clock stops while the last scan is repeated (a lockstep
  simulator waiting for a lost command).

    python bench/bench_faults.py [--repeats 5]

Exits 1 when a target is missed, like the other benchmarks.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_avoidance import node_process

TIMEOUT = 0.9
RATE = 10.0
FREE = 2.3

#: case -> (use_sim_time, all sonars unusable, the fault: (k 1..24, now, t0) -> stamp or
#: None (not published); None: the clock cases, handled apart)
Fault = Callable[[int, float, float], float | None]
CASES: dict[str, tuple[bool, bool, Fault | None]] = {
    "silent": (False, True, lambda k, now, t0: None),
    "front late": (False, False, lambda k, now, t0: None if k <= 15 else now),
    "s08 old": (False, False, lambda k, now, t0: now - 5.0 if k == 8 else now),
    "s08 flips": (False, False, lambda k, now, t0: (
        (t0 if int((now - t0) * RATE) % 2 == 0 else t0 + 0.3) if k == 8 else now)),
    "23 stale": (False, False, lambda k, now, t0: now if k == 20 else now - 5.0),
    "s08 future": (False, False, lambda k, now, t0: now + 30.0 if k == 8 else now),
    "clock back": (True, True, None),
    "clock 0": (True, True, None),
    "clock stands": (True, True, None),
}


class Robot:
    """The probe: 24 sonar publishers, a /clock, and the cmd_vel it gets."""

    def __init__(self, domain: int) -> None:
        import rclpy
        from geometry_msgs.msg import Twist
        from rclpy.executors import SingleThreadedExecutor
        from rosgraph_msgs.msg import Clock
        from sensor_msgs.msg import Range

        from fuzzy_avoid.core.interfaces import SONAR_FRAMES, SONAR_TOPICS
        from fuzzy_avoid.ros.qos import CMD_QOS, SENSOR_PUB_QOS

        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain)
        self.node = rclpy.create_node("fault_robot", context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.pubs = [self.node.create_publisher(Range, t, SENSOR_PUB_QOS) for t in SONAR_TOPICS]
        self.clock_pub = self.node.create_publisher(Clock, "/clock", 10)
        self.Clock = Clock
        self.msgs = []
        for k in range(24):
            m = Range(radiation_type=0, field_of_view=0.2618, min_range=0.1, max_range=2.1,
                      range=FREE)
            m.header.frame_id = SONAR_FRAMES[k]
            self.msgs.append(m)
        self.cmds: list[tuple[float, float, float]] = []
        self.node.create_subscription(
            Twist, "cmd_vel",
            lambda m: self.cmds.append((time.monotonic(), m.linear.x, m.angular.z)), CMD_QOS)
        self.sim = 1000.0  # sim time for the use_sim_time cases

    def spin(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=min(0.005, max(0.0, end - time.monotonic())))

    def spin_until(self, cond: Callable[[], bool], timeout: float) -> bool:
        end = time.monotonic() + timeout
        while not cond():
            if time.monotonic() > end:
                return False
            self.executor.spin_once(timeout_sec=0.005)
        return True

    def connected(self) -> bool:
        return (all(p.get_subscription_count() > 0 for p in self.pubs)
                and self.node.count_publishers("cmd_vel") > 0)

    def tick(self, seconds: float) -> None:
        msg = self.Clock()
        total = round(seconds * 1e9)
        msg.clock.sec, msg.clock.nanosec = total // 1_000_000_000, total % 1_000_000_000
        self.clock_pub.publish(msg)

    def publish(self, stamps: list[float | None]) -> None:
        for m, p, s in zip(self.msgs, self.pubs, stamps, strict=True):
            if s is None:
                continue
            total = round(s * 1e9)
            m.header.stamp.sec, m.header.stamp.nanosec = (total // 1_000_000_000,
                                                          total % 1_000_000_000)
            p.publish(m)

    def now(self, sim: bool) -> float:
        return self.sim if sim else self.node.get_clock().now().nanoseconds * 1e-9

    def fresh_scan(self, sim: bool) -> None:
        if sim:
            self.sim += 1.0 / RATE
            self.tick(self.sim)
            self.spin(0.002)
        self.publish([self.now(sim)] * 24)

    def drive(self, sim: bool, timeout: float = 30.0) -> bool:
        """Fresh scans until the last three commands all drive forward."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            self.fresh_scan(sim)
            self.spin(1.0 / RATE)
            if len(self.cmds) >= 3 and all(c[1] > 0.0 for c in self.cmds[-3:]):
                return True
        return False

    def fault(self, case: str, sim: bool, fault: Fault | None, seconds: float = 3.0
              ) -> tuple[float, float]:
        """Inject ``case``; (s to the first command that does not go forward, s to the
        first zero Twist) after t0 (nan: none within ``seconds``)."""
        t0_wall = time.monotonic()
        t0 = self.now(sim)
        n = len(self.cmds)
        if case == "clock back":
            self.tick(self.sim - 30.0)
        elif case == "clock 0":
            self.tick(0.0)
        last = [self.now(sim)] * 24
        end = t0_wall + seconds
        while time.monotonic() < end:
            if fault is not None:
                now = self.now(sim)
                self.publish([fault(k, now, t0) for k in range(1, 25)])
            elif case == "clock stands":
                self.publish(list(last))  # the same scan again, the clock standing
            self.spin(1.0 / RATE)
        after = self.cmds[n:]
        stop = next((t for t, v, _ in after if v <= 0.0), math.nan)
        zero = next((t for t, v, w in after if v == 0.0 and w == 0.0), math.nan)
        if case in ("clock back", "clock 0"):
            self.sim += 5.0  # the clock resumes ahead of everything before
            self.tick(self.sim)
        return stop - t0_wall, zero - t0_wall

    def close(self) -> None:
        import rclpy

        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.shutdown(context=self.context)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5, help="faults injected per case")
    args = ap.parse_args(argv)

    from domain_coordinator import domain_id

    env = dict(os.environ)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env.pop("ROS_LOCALHOST_ONLY", None)
    env.pop("ROS_STATIC_PEERS", None)
    os.environ.update(ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    results: dict[str, list[tuple[float, float]]] = {c: [] for c in CASES}
    with domain_id() as dom, tempfile.TemporaryDirectory() as tmp:
        env["ROS_DOMAIN_ID"] = str(dom)
        os.environ["ROS_DOMAIN_ID"] = str(dom)
        robot = Robot(int(dom))
        try:
            for sim in (False, True):
                node_argv = [sys.executable, "-m", "fuzzy_avoid.ros.avoidance_node",
                             "--ros-args", "-p", f"sensor_timeout:={TIMEOUT}",
                             "-p", f"use_sim_time:={str(sim).lower()}"]
                log = Path(tmp) / f"avoidance-{sim}.log"
                with node_process(node_argv, env, log):
                    if not robot.spin_until(robot.connected, 60.0):
                        raise RuntimeError(f"no DDS connection within 60 s (log: {log})")
                    for case, (on_sim, _, fault) in CASES.items():
                        if on_sim != sim:
                            continue
                        for _ in range(args.repeats):
                            if not robot.drive(sim):
                                raise RuntimeError(f"{case}: the robot does not drive on "
                                                   f"fresh scans (log: {log})")
                            results[case].append(robot.fault(case, sim, fault))
                        print(f"{case:13s} " + " ".join(
                            f"{1e3 * s:.0f}" for s, _ in results[case]) + " ms", flush=True)
        finally:
            robot.close()

    target = TIMEOUT + 0.05
    ok = True
    base = max(z for _, z in results["silent"])
    print(f"\nload: {os.getloadavg()[0]:.2f} (1-min), {os.cpu_count()} CPUs; sensor_timeout "
          f"{TIMEOUT} s, {args.repeats} faults per case; target: a stop within "
          f"{1e3 * target:.0f} ms")
    print(f"baseline (the watchdog on silent sonars): zero Twist within {1e3 * base:.0f} ms")
    for case, (_, dead, _) in CASES.items():
        stops = [s for s, _ in results[case]]
        zeros = [z for _, z in results[case]]
        worst = max(stops) if not any(math.isnan(s) for s in stops) else math.nan
        met = worst <= target
        if dead:
            worst_zero = max(zeros) if not any(math.isnan(z) for z in zeros) else math.nan
            met &= worst_zero <= target
            extra = f"; zero Twist within {1e3 * worst_zero:.0f} ms"
        else:
            extra = ""
        ok &= met
        print(f"{case:13s} no forward command within {1e3 * min(stops):.0f}..{1e3 * worst:.0f} ms"
              f"{extra} (x{worst / base:.2f} of the baseline): {'met' if met else 'MISSED'}")
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
