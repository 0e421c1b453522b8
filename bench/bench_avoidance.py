"""Benchmark: `avoidance` latency (last sonar of a scan -> its cmd_vel), resident memory, and
how soon its watchdog stops the robot after the sonars fall silent.

Both are compared with a minimal rclpy node measured by the same probe in the same run: a
node that only collects the 24 readings of a scan and answers with a Twist.  Targets:
p99 latency of the guarded node within 1.3x of the minimal node's (issue 22; issue 8 had
1.5x), resident memory <= 1.5x.

Where the time goes (``--explain``): the avoidance node runs with timers around its
callbacks (the 24 reading callbacks of a scan, the decision step, the cmd_vel publish,
the /diagnostics timer, the watchdog thread) and the garbage collector's pauses, and
the bench sets them beside each scan's latency: how much of a scan's latency the node
spent in its own code, in which part, and what overlapped the slowest scans.

How: this script is the probe (its own process).  It starts each node as a subprocess on a
ROS_DOMAIN_ID of its own (domain_coordinator) with LOCALHOST discovery, publishes a scan of
24 Range messages with one stamp, takes the time just after publishing the 24th, and waits
for the cmd_vel the scan causes; scans go one at a time.  Rounds alternate between the
nodes so that load changes on the machine hit both.  Memory is VmRSS of the node process
(the ROS wheels' bootstrapper re-executes in place, so the PID is the node's) after the run.

The watchdog (issue 13.2): the probe publishes scans at 10 Hz with stamps on the node's
clock, then stops; the figure is the time from its last publish to the first zero Twist,
against the ideal of exactly ``sensor_timeout`` (the baseline; target: within 50 ms of it).

    python bench/bench_avoidance.py [--scans 500] [--rounds 2] [--stops 8] [--explain]

Exits 1 when a target is missed, like the other benchmarks.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import os
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

MINIMAL_NODE = r"""
import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data, QoSProfile, ReliabilityPolicy, HistoryPolicy
from sensor_msgs.msg import Range
from geometry_msgs.msg import Twist

rclpy.init()
node = Node("minimal_collector")
pub = node.create_publisher(Twist, "cmd_vel", QoSProfile(
    history=HistoryPolicy.KEEP_LAST, depth=10, reliability=ReliabilityPolicy.RELIABLE))
values = [0.0] * 24
fresh = [False] * 24
count = [0]

def on_range(k, msg):
    values[k] = msg.range
    if not fresh[k]:
        fresh[k] = True
        count[0] += 1
    if count[0] == 24:
        for i in range(24):
            fresh[i] = False
        count[0] = 0
        out = Twist()
        out.linear.x = min(values)
        pub.publish(out)

subs = [node.create_subscription(Range, f"sonar/s{k + 1:02d}",
                                 (lambda m, k=k: on_range(k, m)), qos_profile_sensor_data)
        for k in range(24)]
try:
    rclpy.spin(node)
except (KeyboardInterrupt, ExternalShutdownException):
    pass
"""


#: The avoidance node with timers: run as ``python -c EXPLAIN_NODE OUT.json --ros-args ...``.
EXPLAIN_NODE = r"""
import atexit, collections, gc, json, sys, time
import fuzzy_avoid.ros.avoidance_node as an
from fuzzy_avoid.ros.cmd_vel import CmdVelPublisher
out_path = sys.argv.pop(1)
events = collections.defaultdict(list)
def timed(cls, name, key):
    f = getattr(cls, name)
    def w(self, *a, **k):
        t = time.perf_counter()
        try:
            return f(self, *a, **k)
        finally:
            events[key].append((t, time.perf_counter() - t))
    setattr(cls, name, w)
timed(an.AvoidanceNode, "_on_reading", "reading")
timed(an.AvoidanceNode, "_decide", "decide")
timed(an.AvoidanceNode, "_command", "step")
timed(an.AvoidanceNode, "_on_diagnostics", "diagnostics")
timed(an.AvoidanceNode, "_on_watchdog", "watchdog")
timed(CmdVelPublisher, "publish", "publish")
gc_start = [0.0]
def on_gc(phase, info):
    if phase == "start":
        gc_start[0] = time.perf_counter()
    else:
        events[f"gc{info['generation']}"].append((gc_start[0], time.perf_counter() - gc_start[0]))
gc.callbacks.append(on_gc)
atexit.register(lambda: json.dump(events, open(out_path, "w")))
sys.exit(an.main(sys.argv[1:]))
"""


def _percentile(values: list[float], q: float) -> float:
    s = sorted(values)
    if not s:
        return math.nan
    pos = (len(s) - 1) * q
    lo = math.floor(pos)
    hi = min(lo + 1, len(s) - 1)
    return s[lo] + (s[hi] - s[lo]) * (pos - lo)


def _rss_mb(pid: int) -> float:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024.0
    return math.nan


class ProbeNode:
    """Publishes scans and times the answers (in this process)."""

    def __init__(self, domain: int) -> None:
        import rclpy
        from geometry_msgs.msg import PoseStamped, Twist
        from nav_msgs.msg import Odometry
        from rclpy.executors import SingleThreadedExecutor
        from sensor_msgs.msg import Range

        from fuzzy_avoid.core.interfaces import SONAR_FRAMES, SONAR_TOPICS
        from fuzzy_avoid.ros.qos import CMD_QOS, POSE_QOS, SENSOR_PUB_QOS

        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain)
        self.node = rclpy.create_node("latency_probe", context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.pubs = [self.node.create_publisher(Range, t, SENSOR_PUB_QOS) for t in SONAR_TOPICS]
        self.msgs = []
        for k in range(24):
            m = Range(radiation_type=0, field_of_view=0.2618, min_range=0.1, max_range=2.1)
            m.header.frame_id = SONAR_FRAMES[k]
            m.range = 0.5 + 0.06 * k
            self.msgs.append(m)
        self.received = 0
        self.t_recv = 0.0
        self.node.create_subscription(Twist, "cmd_vel", self._on_cmd, CMD_QOS)
        self.odom_pub = self.node.create_publisher(Odometry, "odom", SENSOR_PUB_QOS)
        self.goal_pub = self.node.create_publisher(PoseStamped, "goal_pose", POSE_QOS)
        self.Odometry, self.PoseStamped = Odometry, PoseStamped
        self.stamp = 1
        self.t_zero = 0.0
        self.timeline: list[tuple[float, float, float]] = []  # per scan: publish, 24th, answer

    def _on_cmd(self, msg: Any) -> None:
        self.t_recv = time.perf_counter()
        self.received += 1
        if msg.linear.x == 0.0 and msg.angular.z == 0.0:
            self.t_zero = self.t_recv

    def spin_until(self, cond: Any, timeout: float) -> bool:
        end = time.monotonic() + timeout
        while not cond():
            if time.monotonic() > end:
                return False
            self.executor.spin_once(timeout_sec=0.01)
        return True

    def connected(self) -> bool:
        return (all(p.get_subscription_count() > 0 for p in self.pubs)
                and self.node.count_publishers("cmd_vel") > 0)

    def one_scan(self, timeout: float = 2.0) -> float | None:
        """Publish one scan; seconds from the 24th publish to the cmd_vel (None: no answer)."""
        self.stamp += 1
        before = self.received
        first = time.perf_counter()
        for m, p in zip(self.msgs, self.pubs, strict=True):
            m.header.stamp.sec = self.stamp
            p.publish(m)
        t0 = time.perf_counter()
        if not self.spin_until(lambda: self.received > before, timeout):
            return None
        self.timeline.append((first, t0, self.t_recv))
        return self.t_recv - t0

    def scans_then_silence(self, seconds: float = 1.5, rate: float = 10.0) -> float:
        """Scans stamped now at ``rate`` for ``seconds``, then none: the seconds from the last
        publish to the first zero Twist after it (nan: none within 5 s)."""
        end = time.monotonic() + seconds
        t_last = 0.0
        while time.monotonic() < end:
            stamp = self.node.get_clock().now().to_msg()
            for m, p in zip(self.msgs, self.pubs, strict=True):
                m.header.stamp = stamp
                p.publish(m)
            t_last = time.perf_counter()
            self.spin_until(lambda: False, 1.0 / rate)
        if not self.spin_until(lambda: self.t_zero > t_last, 5.0):
            return math.nan
        return self.t_zero - t_last

    def navigate(self) -> None:
        """Give the avoidance node odometry and a far goal, so the navigator runs too."""
        odom = self.Odometry()
        odom.header.frame_id = "odom"
        odom.pose.pose.orientation.w = 1.0
        self.odom_pub.publish(odom)
        goal = self.PoseStamped()
        goal.header.frame_id = "map"
        goal.pose.position.x = 50.0
        goal.pose.position.y = 3.0
        self.goal_pub.publish(goal)

    def close(self) -> None:
        import rclpy

        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.shutdown(context=self.context)


@contextlib.contextmanager
def node_process(argv: list[str], env: dict[str, str], log: Path) -> Iterator[Any]:
    """A node started in its own process group (output to ``log``); SIGINT at the end,
    SIGKILL if it does not exit within 10 s."""
    with log.open("wb") as out:
        proc = subprocess.Popen(argv, env=env, stdout=out, stderr=subprocess.STDOUT,
                                start_new_session=True)
    try:
        yield proc
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGINT)
            try:
                proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait(timeout=10)


def measure(probe: ProbeNode, argv: list[str], env: dict[str, str], scans: int,
            warmup: int, log: Path, navigate: bool = False) -> tuple[list[float], float]:
    with node_process(argv, env, log) as proc:
        if not probe.spin_until(probe.connected, 60.0):
            raise RuntimeError(f"{argv[-1]}: no DDS connection within 60 s (log: {log})")
        if navigate:
            probe.spin_until(lambda: probe.goal_pub.get_subscription_count() > 0, 10.0)
            probe.navigate()
            probe.spin_until(lambda: False, 0.5)
        samples: list[float] = []
        answered = 0
        deadline = time.monotonic() + 60.0
        while answered < warmup:  # until the best-effort readers have matched every writer
            if probe.one_scan(timeout=0.5) is not None:
                answered += 1
            elif time.monotonic() > deadline:
                raise RuntimeError(f"no cmd_vel within 60 s (log: {log})")
        for i in range(scans):
            dt = probe.one_scan()
            if dt is None:
                raise RuntimeError(f"no cmd_vel for timed scan {i} (log: {log})")
            samples.append(dt)
            if proc.poll() is not None:
                raise RuntimeError(f"node exited with {proc.returncode} (log: {log})")
        rss = _rss_mb(proc.pid)
    return samples, rss


def explain(probe: ProbeNode, name: str, argv: list[str], env: dict[str, str], scans: int,
            warmup: int, tmp: Path) -> None:
    """Run the avoidance node with timers (EXPLAIN_NODE) and print where each scan's time
    went: in the node's own callbacks (which), outside them (executor, DDS, scheduling),
    and what overlapped the slowest 1 % of the scans."""
    out = tmp / f"explain-{name}.json"
    run = [sys.executable, "-c", EXPLAIN_NODE, str(out), *argv[argv.index("--ros-args"):]]
    probe.timeline = []
    lat, _ = measure(probe, run, env, scans, warmup, tmp / f"explain-{name}.log")
    events = json.loads(out.read_text())
    timeline = probe.timeline[-scans:]

    def inside(key: str, a: float, b: float) -> list[float]:
        return [d for t, d in events.get(key, []) if a <= t <= b]

    rows = []
    for first, _t0, recv in timeline:
        readings = inside("reading", first, recv)
        step, publish, decide = (sum(inside(k, first, recv)) for k in ("step", "publish",
                                                                          "decide"))
        busy = sum(readings)
        rows.append({"window": recv - first, "busy": busy, "readings": busy - decide,
                     "step": step, "publish": publish, "decide (rest)": decide - step - publish,
                     "outside the callbacks": recv - first - busy})
    print(f"\n{name}: where a scan's time goes, {len(rows)} scans (first publish -> cmd_vel; "
          f"latency as above from the 24th publish: p50 {1e3 * _percentile(lat, 0.5):.2f}, "
          f"p99 {1e3 * _percentile(lat, 0.99):.2f} ms)")
    for key in ("window", "busy", "readings", "step", "publish", "decide (rest)",
                "outside the callbacks"):
        v = [r[key] for r in rows]
        print(f"  {key:22s} p50 {1e3 * _percentile(v, 0.5):6.3f}  p99 "
              f"{1e3 * _percentile(v, 0.99):6.3f} ms")
    slow = sorted(range(len(lat)), key=lat.__getitem__)[-max(1, len(lat) // 100):]
    for key in ("diagnostics", "watchdog", "gc0", "gc1", "gc2"):
        hits = sum(1 for i in slow if inside(key, timeline[i][0] - 0.001, timeline[i][2]))
        pauses = [d for _, d in events.get(key, [])]
        longest = f", longest {1e3 * max(pauses):.2f} ms" if pauses else ""
        print(f"  {key:22s} overlaps {hits} of the {len(slow)} slowest scans "
              f"({len(pauses)} in the run{longest})")


def watchdog(probe: ProbeNode, argv: list[str], env: dict[str, str], stops: int,
             log: Path) -> list[float]:
    """Stop delays (s) of the avoidance node's watchdog over ``stops`` silences."""
    with node_process(argv, env, log):
        if not probe.spin_until(probe.connected, 60.0):
            raise RuntimeError(f"watchdog: no DDS connection within 60 s (log: {log})")
        probe.scans_then_silence()  # warm-up: every best-effort reader matched
        return [probe.scans_then_silence() for _ in range(stops)]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scans", type=int, default=500, help="timed scans per round and node")
    ap.add_argument("--warmup", type=int, default=50)
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--rule-base", default="default")
    ap.add_argument("--stops", type=int, default=8, help="watchdog silences to time")
    ap.add_argument("--sensor-timeout", type=float, default=0.9,
                    help="the avoidance node's sensor_timeout for the watchdog figure")
    ap.add_argument("--explain", action="store_true",
                    help="also run the node with timers and say where a scan's time goes")
    args = ap.parse_args(argv)

    from domain_coordinator import domain_id

    env = dict(os.environ)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env.pop("ROS_LOCALHOST_ONLY", None)
    env.pop("ROS_STATIC_PEERS", None)
    os.environ.update(ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    targets = {
        "minimal": [sys.executable, "-c", MINIMAL_NODE, "minimal"],
        "avoidance": [sys.executable, "-m", "fuzzy_avoid.ros.avoidance_node", "--ros-args", "-p",
                      f"rule_base:={args.rule_base}", "-p", "sensor_timeout:=10.0"],
    }
    lat: dict[str, list[float]] = {"minimal": [], "avoidance": [], "avoidance+navigator": []}
    rss: dict[str, list[float]] = {k: [] for k in lat}
    with domain_id() as dom, tempfile.TemporaryDirectory() as tmp:
        env["ROS_DOMAIN_ID"] = str(dom)
        os.environ["ROS_DOMAIN_ID"] = str(dom)
        probe = ProbeNode(int(dom))
        try:
            for r in range(args.rounds):
                for name in ("minimal", "avoidance", "avoidance+navigator"):
                    argv_ = targets["avoidance" if name.startswith("avoidance") else name]
                    log = Path(tmp) / f"{name}-{r}.log"
                    s, m = measure(probe, argv_, env, args.scans, args.warmup, log,
                                   navigate=name == "avoidance+navigator")
                    lat[name] += s
                    rss[name].append(m)
                    print(f"round {r + 1}/{args.rounds} {name:20s} p50 "
                          f"{1e3 * _percentile(s, 0.5):6.2f} ms  p99 "
                          f"{1e3 * _percentile(s, 0.99):6.2f} ms  RSS {m:6.1f} MB", flush=True)
            stop_argv = [*targets["avoidance"][:-2], "-p",
                         f"sensor_timeout:={args.sensor_timeout}"]
            delays = watchdog(probe, stop_argv, env, args.stops, Path(tmp) / "watchdog.log")
            if args.explain:
                for name, extra in (("guarded", []), ("unguarded", ["-p", "safety:=false"])):
                    explain(probe, name, [*targets["avoidance"], *extra], env, args.scans,
                            args.warmup, Path(tmp))
        finally:
            probe.close()

    base_p99 = _percentile(lat["minimal"], 0.99)
    base_rss = max(rss["minimal"])
    ok = True
    print(f"\nload: {os.getloadavg()[0]:.2f} (1-min), {os.cpu_count()} CPUs; "
          f"{args.rounds} x {args.scans} scans per node")
    for name in lat:
        p50 = _percentile(lat[name], 0.5)
        p99 = _percentile(lat[name], 0.99)
        m = max(rss[name])
        print(f"{name:20s} p50 {1e3 * p50:6.2f} ms  p99 {1e3 * p99:6.2f} ms "
              f"(x{p99 / base_p99:.2f} of minimal)  RSS {m:6.1f} MB (x{m / base_rss:.2f})")
        if name != "minimal":
            ok &= p99 <= 1.3 * base_p99 and m <= 1.5 * base_rss
    print(f"targets (p99 <= 1.3x, RSS <= 1.5x of the minimal node): {'met' if ok else 'MISSED'}")
    worst = max(delays) if delays and not any(math.isnan(d) for d in delays) else math.nan
    stop_ok = worst <= args.sensor_timeout + 0.05
    print(f"\nwatchdog: sonars silent -> first zero Twist in {1e3 * min(delays):.0f}.."
          f"{1e3 * worst:.0f} ms over {len(delays)} silences (x{worst / args.sensor_timeout:.3f} "
          f"of sensor_timeout {args.sensor_timeout:g} s; target <= timeout + 50 ms): "
          f"{'met' if stop_ok else 'MISSED'}")
    ok &= stop_ok
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
