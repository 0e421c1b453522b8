"""Benchmark: the trainer over ROS against sim_node in lockstep, >= 150 learning steps/s.

Starts ``sim_node`` (lockstep, backtrack, rl_arena, no markers) and the ``trainer`` node
(reinforcement learning from the paper's initial rule base, no bags) as two processes on
loopback with a ROS_DOMAIN_ID of their own (domain_coordinator), and reads the trainer's
steady-state rate (learning steps per second after its first decision, from its final log
line).  Baseline in the same run, against a fresh sim_node: a minimal controller that only
answers each complete scan (24 sonars + bumper) with a constant command -- what the
lockstep loop costs without any learning.

Prints both figures and their ratio; exits 1 if the trainer is below 150 steps/s.
Usage: python bench/bench_trainer.py [--steps N] [--world NAME]
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

TARGET = 150.0

BASELINE = r"""
import sys, time, rclpy
from functools import partial
from geometry_msgs.msg import Twist
from sensor_msgs.msg import Range
from fuzzy_avoid.core.interfaces import BUMPER, CMD_VEL, SONAR_TOPICS
from fuzzy_avoid.ros.qos import CMD_QOS, SENSOR_SUB_QOS
from fuzzy_avoid.core.scan_assembler import ScanAssembler

steps = int(sys.argv[1])
rclpy.init()
node = rclpy.create_node("minimal_controller")
pub = node.create_publisher(Twist, CMD_VEL, CMD_QOS)
asm = ScanAssembler(len(SONAR_TOPICS) + 1)
cmd = Twist()
cmd.linear.x = 0.15
state = {"n": 0, "t0": None, "t1": None}

def on_range(k, msg):
    stamp = msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec
    if asm.add(k, float(msg.range), stamp, time.monotonic()):
        asm.take()
        now = time.monotonic()
        if state["t0"] is None:
            state["t0"] = now
        state["n"] += 1
        state["t1"] = now
        pub.publish(cmd)

subs = [node.create_subscription(Range, t, partial(on_range, k), SENSOR_SUB_QOS)
        for k, t in enumerate((*SONAR_TOPICS, BUMPER))]
while state["n"] < steps:
    rclpy.spin_once(node, timeout_sec=0.1)
rate = (state["n"] - 1) / (state["t1"] - state["t0"])
print(f"RATE {rate:.1f}")
node.destroy_node()
rclpy.shutdown()
"""


def _start(argv: list[str], env: dict[str, str], log: Path) -> subprocess.Popen[bytes]:
    with log.open("wb") as fh:
        return subprocess.Popen(argv, stdout=fh, stderr=subprocess.STDOUT, env=env,
                                start_new_session=True)


def _stop(proc: subprocess.Popen[bytes]) -> None:
    import signal

    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGINT)
        try:
            proc.wait(10)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(10)


def _sim(world: str, env: dict[str, str], log: Path) -> subprocess.Popen[bytes]:
    return _start([sys.executable, "-m", "sim_node", "--ros-args", "-p", f"world:={world}",
                   "-p", "lockstep:=true", "-p", "collision_policy:=backtrack", "-p",
                   "markers:=false"], env, log)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--steps", type=int, default=3000)
    ap.add_argument("--world", default="rl_arena")
    args = ap.parse_args()
    from domain_coordinator import domain_id

    with domain_id() as dom, tempfile.TemporaryDirectory() as tmp:
        env = dict(os.environ, ROS_DOMAIN_ID=str(dom), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
        env.pop("ROS_LOCALHOST_ONLY", None)
        env.pop("ROS_STATIC_PEERS", None)
        d = Path(tmp)
        print(f"bench_trainer: {args.steps} lockstep steps against sim_node ({args.world}), "
              f"ROS_DOMAIN_ID {dom}, LOCALHOST discovery")

        sim = _sim(args.world, env, d / "sim1.log")
        try:
            base = subprocess.run([sys.executable, "-c", BASELINE, str(args.steps)], env=env,
                                  capture_output=True, text=True, timeout=600)
        finally:
            _stop(sim)
        m = re.search(r"RATE ([\d.]+)", base.stdout)
        if not m:
            print(f"  baseline failed: {base.stderr[-2000:]}")
            return 1
        baseline = float(m.group(1))
        print(f"  baseline (minimal controller answering scans): {baseline:.0f} steps/s")

        sim = _sim(args.world, env, d / "sim2.log")
        started = time.monotonic()
        try:
            trainer = subprocess.run(
                [sys.executable, "-m", "fuzzy_avoid.ros.trainer_node", "--ros-args", "-p",
                 f"output:={d / 'rb.json'}", "-p", f"rl_steps:={args.steps}", "-p",
                 "init:=paper-initial", "-p", "checkpoint_every:=0", "-p", "log_every:=1000"],
                env=env, capture_output=True, text=True, timeout=900)
        finally:
            _stop(sim)
        wall = time.monotonic() - started
        m = re.search(r"\(\d+ collisions; ([\d.]+) learning steps/s\)", trainer.stderr)
        if trainer.returncode != 0 or not m:
            print(f"  trainer failed (exit {trainer.returncode}): {trainer.stderr[-2000:]}")
            return 1
        rate = float(m.group(1))
        print(f"  trainer (learning step + cmd_vel per scan): {rate:.0f} learning steps/s "
              f"({wall:.1f} s wall for the whole run incl. start-up)")
        print(f"  trainer / baseline: {rate / baseline:.2f}")
        ok = rate >= TARGET
        print(f"  {'PASS' if ok else 'FAIL'}: {rate:.0f} {'>=' if ok else '<'} {TARGET:.0f} "
              f"learning steps/s")
        return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
