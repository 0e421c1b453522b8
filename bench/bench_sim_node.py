"""Benchmark of sim_node in lockstep over DDS (issue 5): steps per second with a controller.

Targets: ``sim_node`` in lockstep with a minimal controller node (another process, over
DDS) >= 200 steps/s (>= 60x real time at dT = 0.3 s), and >= 45 % of the rate of a
physics-free rclpy node that only publishes the same 24 Range + odom messages per command,
measured in the same run.

Three processes per measurement, each with this run's own ROS_DOMAIN_ID (from
domain_coordinator) and ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST:

* the server: ``python -m sim_node`` (lockstep, world ``rl_arena``, markers on) -- or the
  baseline, ``--role echo`` here: pre-built 24 Range + odom, a new stamp per command, no
  physics, the same re-publish while waiting, publishers without QoS-event handlers (as
  sim_node's);
* the controller, ``--role controller`` here: answers every complete scan (24 sonars + odom
  with a new stamp) with one cmd_vel from a crude reflex (turn when s7-s9 see < 0.6 m),
  times ``--steps`` steps after ``--warmup`` steps and prints a JSON line; its
  subscriptions have no QoS-event handlers either (rclpy's executor rebuilds its wait set
  from every entity, which is what limits a 25-topic controller).

sim_node additionally publishes ``bumper`` and ``clock`` every step (part of its job).
The two servers are measured alternately, ``--rounds`` times each, best round reported.

Run: ``.venv/bin/python bench/bench_sim_node.py`` (about a minute).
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
import time
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve()
REPO = HERE.parent.parent
RATE_TARGET = 200.0
RATIO_TARGET = 0.45
TIME_STEP = 0.3


# ------------------------------------------------------------------------------ roles


def _spin(node: Any, context: Any, done: Any) -> None:
    from rclpy.executors import SingleThreadedExecutor

    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    while context.ok() and not done():
        executor.spin_once(timeout_sec=0.05)


def role_echo() -> int:
    """Physics-free server: per cmd_vel, the same 24 Range + odom with a new stamp."""
    import rclpy
    from builtin_interfaces.msg import Time
    from geometry_msgs.msg import Twist
    from nav_msgs.msg import Odometry
    from rclpy.event_handler import PublisherEventCallbacks
    from rclpy.node import Node
    from rclpy.signals import SignalHandlerOptions
    from sensor_msgs.msg import Range

    from fuzzy_avoid.core.interfaces import SONAR_FRAMES, SONAR_TOPICS
    from fuzzy_avoid.ros.qos import CMD_QOS, SENSOR_PUB_QOS

    context = rclpy.Context()
    rclpy.init(context=context, signal_handler_options=SignalHandlerOptions.NO)
    stop = {"flag": False}
    signal.signal(signal.SIGINT, lambda *_: stop.__setitem__("flag", True))
    signal.signal(signal.SIGTERM, lambda *_: stop.__setitem__("flag", True))
    node = Node("echo_sim", context=context)
    ranges = []
    for frame in SONAR_FRAMES:
        m = Range(radiation_type=Range.ULTRASOUND, field_of_view=0.2618, min_range=0.1,
                  max_range=2.1, range=1.0)
        m.header.frame_id = frame
        ranges.append(m)
    odom = Odometry()
    odom.header.frame_id = "odom"
    odom.child_frame_id = "base_link"
    quiet = PublisherEventCallbacks(use_default_callbacks=False)  # as sim_node does
    pubs = [node.create_publisher(Range, t, SENSOR_PUB_QOS, event_callbacks=quiet)
            for t in SONAR_TOPICS]
    odom_pub = node.create_publisher(Odometry, "odom", SENSOR_PUB_QOS, event_callbacks=quiet)
    state = {"ticks": 0, "last": time.monotonic()}

    def publish(new_stamp: bool) -> None:
        if new_stamp:
            state["ticks"] += 1
            total = round(state["ticks"] * TIME_STEP * 1e9)
            stamp = Time(sec=total // 1_000_000_000, nanosec=total % 1_000_000_000)
            odom.header.stamp = stamp
            odom.pose.pose.position.x = 0.001 * state["ticks"]
            for m in ranges:
                m.header.stamp = stamp
        odom_pub.publish(odom)
        for m, p in zip(ranges, pubs, strict=True):
            p.publish(m)
        state["last"] = time.monotonic()

    def on_cmd(msg: Twist) -> None:
        publish(True)

    def on_timer() -> None:
        if time.monotonic() - state["last"] >= 1.0:
            publish(False)

    node.create_subscription(Twist, "cmd_vel", on_cmd, CMD_QOS)
    node.create_timer(1.0, on_timer)
    publish(True)
    _spin(node, context, lambda: stop["flag"])
    node.destroy_node()
    rclpy.shutdown(context=context)
    return 0


def role_controller(steps: int, warmup: int, timeout: float) -> int:
    """Answer each complete scan (24 sonars + odom, new stamp) once; time ``steps``."""
    import rclpy
    from geometry_msgs.msg import Twist
    from nav_msgs.msg import Odometry
    from rclpy.event_handler import SubscriptionEventCallbacks
    from rclpy.node import Node
    from rclpy.signals import SignalHandlerOptions
    from sensor_msgs.msg import Range

    from fuzzy_avoid.core.interfaces import SONAR_TOPICS
    from fuzzy_avoid.ros.qos import CMD_QOS, SENSOR_SUB_QOS

    context = rclpy.Context()
    rclpy.init(context=context, signal_handler_options=SignalHandlerOptions.NO)
    node = Node("bench_controller", context=context)
    pub = node.create_publisher(Twist, "cmd_vel", CMD_QOS)
    counts: dict[int, int] = {}
    front: dict[int, float] = {}
    state: dict[str, Any] = {"answered": set(), "n": 0, "t0": None, "t1": None}
    cmd = Twist()

    def complete(stamp: int) -> None:
        if stamp in state["answered"]:
            return
        state["answered"].add(stamp)
        counts.pop(stamp, None)
        near = front.pop(stamp, math.inf)
        cmd.linear.x = 0.1 if near < 0.6 else 0.3
        cmd.angular.z = 1.5 if near < 0.6 else 0.0
        pub.publish(cmd)
        state["n"] += 1
        if state["n"] == warmup:
            state["t0"] = time.perf_counter()
        elif state["n"] == warmup + steps:
            state["t1"] = time.perf_counter()

    def on_reading(index: int, msg: Any) -> None:
        stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        if index in (6, 7, 8):
            r = msg.range
            value = 0.1 if r == -math.inf else r
            front[stamp] = min(front.get(stamp, math.inf), value)
        counts[stamp] = counts.get(stamp, 0) + 1
        if counts[stamp] == 25:
            complete(stamp)

    quiet = SubscriptionEventCallbacks(use_default_callbacks=False)  # fewer wait-set entities
    for k, topic in enumerate(SONAR_TOPICS):
        node.create_subscription(Range, topic, lambda m, k=k: on_reading(k, m), SENSOR_SUB_QOS,
                                 event_callbacks=quiet)
    node.create_subscription(Odometry, "odom", lambda m: on_reading(-1, m), SENSOR_SUB_QOS,
                             event_callbacks=quiet)
    end = time.monotonic() + timeout
    _spin(node, context, lambda: state["t1"] is not None or time.monotonic() > end)
    node.destroy_node()
    rclpy.shutdown(context=context)
    if state["t1"] is None:
        print(json.dumps({"error": f"only {state['n']} steps in {timeout} s"}))
        return 1
    rate = steps / (state["t1"] - state["t0"])
    print(json.dumps({"steps": steps, "rate": rate}))
    return 0


# ------------------------------------------------------------------------------ driver


def _stop(proc: subprocess.Popen[bytes]) -> None:
    for sig, wait in ((signal.SIGINT, 5.0), (signal.SIGTERM, 3.0)):
        if proc.poll() is not None:
            return
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, sig)
        try:
            proc.wait(timeout=wait)
            return
        except subprocess.TimeoutExpired:
            continue
    with contextlib.suppress(ProcessLookupError):
        os.killpg(proc.pid, signal.SIGKILL)
    proc.wait(timeout=10)


def measure(server: list[str], env: dict[str, str], steps: int, warmup: int,
            timeout: float, log_dir: Path, label: str) -> float:
    """Start ``server`` and a controller; the controller's rate (steps/s)."""
    with open(log_dir / f"{label}-server.log", "wb") as log:
        srv = subprocess.Popen(server, env=env, stdout=log, stderr=subprocess.STDOUT,
                               stdin=subprocess.DEVNULL, start_new_session=True, cwd=REPO)
    try:
        ctl = subprocess.run(
            [sys.executable, str(HERE), "--role", "controller", "--steps", str(steps),
             "--warmup", str(warmup), "--timeout", str(timeout)],
            env=env, capture_output=True, text=True, timeout=timeout + 60, cwd=REPO,
            start_new_session=True)
    finally:
        _stop(srv)
    lines = [ln for ln in ctl.stdout.splitlines() if ln.startswith("{")]
    if ctl.returncode != 0 or not lines:
        raise RuntimeError(f"{label}: controller failed ({ctl.returncode}): "
                           f"{(lines or [ctl.stderr.strip()[-400:]])[-1]}")
    result = json.loads(lines[-1])
    return float(result["rate"])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--role", choices=("bench", "echo", "controller"), default="bench")
    ap.add_argument("--steps", type=int, default=2000, help="timed steps per round")
    ap.add_argument("--warmup", type=int, default=300, help="untimed steps first")
    ap.add_argument("--rounds", type=int, default=2, help="rounds per server")
    ap.add_argument("--timeout", type=float, default=120.0, help="seconds per round")
    args = ap.parse_args(argv)
    if args.role == "echo":
        return role_echo()
    if args.role == "controller":
        return role_controller(args.steps, args.warmup, args.timeout)

    import tempfile

    from domain_coordinator import domain_id

    log_dir = Path(tempfile.mkdtemp(prefix="bench_sim_node."))
    sim = [sys.executable, "-m", "sim_node", "--ros-args", "-p", "world:=rl_arena",
           "-p", "lockstep:=true", "-p", "collision_policy:=backtrack"]
    echo = [sys.executable, str(HERE), "--role", "echo"]
    rates: dict[str, list[float]] = {"sim_node": [], "baseline": []}
    load = os.getloadavg()
    with domain_id() as dom:
        env = dict(os.environ)
        env["ROS_DOMAIN_ID"] = str(dom)
        env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
        for var in ("ROS_LOCALHOST_ONLY", "ROS_STATIC_PEERS"):
            env.pop(var, None)
        print(f"bench_sim_node: ROS_DOMAIN_ID {dom}, LOCALHOST discovery; {args.rounds} "
              f"rounds x ({args.warmup} + {args.steps}) steps per server; load average "
              f"{load[0]:.2f} on {os.cpu_count()} CPUs; logs in {log_dir}", flush=True)
        for r in range(args.rounds):
            for label, server in (("sim_node", sim), ("baseline", echo)):
                rate = measure(server, env, args.steps, args.warmup, args.timeout, log_dir,
                               f"{label}-{r}")
                rates[label].append(rate)
                print(f"  round {r + 1}: {label:8s} {rate:7.1f} steps/s", flush=True)
    best_sim, best_base = max(rates["sim_node"]), max(rates["baseline"])
    ratio = best_sim / best_base
    print(f"sim_node lockstep + controller: {best_sim:.1f} steps/s = "
          f"{best_sim * TIME_STEP:.0f}x real time (target >= {RATE_TARGET:.0f} steps/s: "
          f"{'met' if best_sim >= RATE_TARGET else 'NOT met'})")
    verdict = "met" if ratio >= RATIO_TARGET else "NOT met"
    print(f"  baseline, physics-free node publishing 24 Range + odom per command: "
          f"{best_base:.1f} steps/s -> sim_node reaches {100 * ratio:.0f} % of it "
          f"(target >= {100 * RATIO_TARGET:.0f} %: {verdict})")
    return 0 if best_sim >= RATE_TARGET and ratio >= RATIO_TARGET else 1


if __name__ == "__main__":
    sys.exit(main())
