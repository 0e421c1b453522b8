"""Benchmark: the trainer on a robot, with sim_node standing in for it in real time.

Two measurements, each with its baseline in the same run (issue 19's targets):

``rl`` -- guarded on-line reinforcement learning for ``--minutes`` of wall-clock time from a
rule base (default the shipped ``supervised`` baseline): ``sim_node`` in real time
(``lockstep:=false``, ``collision_policy:=stop``, its ``bumper`` remapped to
``sim_only/bumper`` so the trainer never hears it) and ``trainer`` with ``target:=robot``, as
two processes on loopback with a ROS_DOMAIN_ID of their own.  The bench listens to
``sim_only/bumper`` (contacts), ``odom`` (one per simulator step: the scans published) and
the trainer's ``/diagnostics``.  It prints

* contacts: sim_node's own count (its last log line) and the bumper's (target 0);
* learning steps against the complete scans the trainer received and against the scans
  sim_node published while the trainer learned (target >= 95 %);
* guard interventions per 1000 decisions (learning steps and the recovery decisions in
  between), overrides of exploratory commands and all failures per 1000 learning steps,
  per block of ``--block`` learning steps, from the trainer's checkpoint (target: falling);
* the rule base after the session and its start, each alone (unguarded) on the held-out
  ``tune`` split with the same budget (:func:`fuzzy_avoid.experiments.validation.
  tune_validator`): collision-free runs and mean speed, and the ratio (target: better);
* the load average at the start, every minute and at the end (the machine may be shared).

``--world`` is a shipped world or ``gen:SEED`` (a generated world of the ``train`` split:
``sim_node.worldgen``; never ``tune`` nor ``report``).

``live`` -- a live demonstration session: the scripted demonstrator (``teleop
source:=demonstrator``) drives sim_node through ``cmd_vel`` for ``--commands`` commands
while the trainer learns from it (``demonstrations:=live``, ``target:=robot``) and records
its bag; then ``fuzzy-avoid train-sl`` on that bag from the same start (the baseline).  It
prints the largest difference of breakpoints and steering centres (target <= 1e-9) and
the pairs each learned from.

Writes everything (logs, rule bases, bags, ``results.json``) under ``--out``.
Usage:
  python bench/bench_robot_trainer.py rl [--world rooms] [--minutes 30] [--out DIR]
  python bench/bench_robot_trainer.py live [--commands 3000] [--lockstep] [--out DIR]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parent.parent
SUPERVISED = REPO / "fuzzy_avoid" / "data" / "baselines" / "supervised.json"
PY = sys.executable


def _start(argv: list[str], env: dict[str, str], log: Path) -> subprocess.Popen[bytes]:
    with log.open("wb") as fh:
        return subprocess.Popen(argv, stdout=fh, stderr=subprocess.STDOUT, env=env,
                                start_new_session=True, cwd=str(log.parent))


def _stop(proc: subprocess.Popen[bytes], timeout: float = 30.0) -> int:
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGINT)
        try:
            proc.wait(timeout)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(10)
    return int(proc.returncode)


def _load() -> float:
    return round(os.getloadavg()[0], 2)


class Monitor:
    """The bench's own rclpy node: contacts, simulator steps, the trainer's diagnostics."""

    def __init__(self, domain: int) -> None:
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from nav_msgs.msg import Odometry
        from rclpy.executors import SingleThreadedExecutor
        from sensor_msgs.msg import Range

        from fuzzy_avoid.ros.qos import SENSOR_SUB_QOS

        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain)
        self.node = rclpy.create_node("bench_monitor", context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.contacts = 0
        self.sim_steps = 0
        self.learning: dict[str, str] = {}
        self.samples: list[dict[str, Any]] = []
        self.node.create_subscription(Range, "sim_only/bumper", self._on_bumper, SENSOR_SUB_QOS)
        self.node.create_subscription(Odometry, "odom", self._on_odom, SENSOR_SUB_QOS)
        self.node.create_subscription(DiagnosticArray, "/diagnostics", self._on_diag, 10)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self) -> None:
        while not self._stop.is_set():
            self.executor.spin_once(timeout_sec=0.1)

    def _on_bumper(self, msg: Any) -> None:
        if math.isinf(msg.range) and msg.range < 0:
            self.contacts += 1

    def _on_odom(self, _msg: Any) -> None:
        self.sim_steps += 1

    def _on_diag(self, msg: Any) -> None:
        for s in msg.status:
            if s.name.endswith(": learning"):
                self.learning = {kv.key: kv.value for kv in s.values}

    def steps(self) -> int:
        return int(self.learning.get("steps", "0") or 0)

    def close(self) -> None:
        import rclpy

        self._stop.set()
        self._thread.join(5)
        self.node.destroy_node()
        rclpy.shutdown(context=self.context)


def _world(spec: str, out: Path) -> tuple[str, str]:
    """(sim_node's world parameter, a name for the report)."""
    if spec.startswith("gen:"):
        from sim_node.worldgen import write_world

        seed = int(spec[4:])
        path = write_world(seed, out / f"generated_{seed}.yaml")
        return str(path), f"generated world (train split seed {seed})"
    return spec, spec


def _validate(paths: dict[str, Path], worlds: int, starts: int, steps: int
              ) -> dict[str, dict[str, float]]:
    from fuzzy_avoid.experiments.validation import tune_validator
    from fuzzy_avoid.files.rulebase_json import load_rulebase

    validate, desc = tune_validator(worlds=worlds, starts=starts, steps=steps)
    scores = {name: validate(load_rulebase(str(p))) for name, p in paths.items()}
    scores["budget"] = {k: v for k, v in desc.items() if isinstance(v, (int, float))}
    return scores


def run_rl(args: argparse.Namespace, env: dict[str, str], out: Path) -> dict[str, Any]:
    world, world_name = _world(args.world, out)
    rb = out / "robot_rl.json"
    loads = [_load()]
    sim = _start([PY, "-m", "sim_node", "--ros-args", "-p", f"world:={world}", "-p",
                  "lockstep:=false", "-p", "collision_policy:=stop", "-p", "markers:=false",
                  "-r", "bumper:=sim_only/bumper"], env, out / "sim_node.log")
    monitor = Monitor(int(env["ROS_DOMAIN_ID"]))
    trainer = _start([PY, "-m", "fuzzy_avoid.ros.trainer_node", "--ros-args", "-p",
                      "target:=robot", "-p", f"init:={args.init}", "-p", f"output:={rb}",
                      "-p", "rl_steps:=1000000000", "-p", f"log_every:={args.block}", "-p",
                      "checkpoint_every:=1000", "-p", f"seed:={args.seed}"],
                     env, out / "trainer.log")
    try:
        end_wait = time.monotonic() + 120
        while monitor.steps() == 0:
            if time.monotonic() > end_wait or trainer.poll() is not None:
                raise SystemExit(f"the trainer did not start learning; see {out}/trainer.log")
            time.sleep(0.2)
        started = time.monotonic()
        steps0, sim0 = monitor.steps(), monitor.sim_steps
        print(f"learning for {args.minutes:g} min (load {loads[0]})", file=sys.stderr)
        minute = 0
        while time.monotonic() - started < args.minutes * 60:
            time.sleep(1.0)
            if trainer.poll() is not None:
                raise SystemExit(f"the trainer ended early; see {out}/trainer.log")
            if int((time.monotonic() - started) // 60) > minute:
                minute += 1
                loads.append(_load())
                print(f"  {minute} min: steps {monitor.steps()}, contacts {monitor.contacts}, "
                      f"interventions/1000 "
                      f"{monitor.learning.get('guard interventions per 1000 steps')}, "
                      f"load {loads[-1]}", file=sys.stderr)
        seconds = time.monotonic() - started
        final_diag = dict(monitor.learning)
        steps1, sim1 = monitor.steps(), monitor.sim_steps
    finally:
        code = _stop(trainer, 60)
        sim_code = _stop(sim)
        monitor.close()
    loads.append(_load())
    sim_log = (out / "sim_node.log").read_text(errors="replace")
    found = re.findall(r"stopping after (\d+) steps, (\d+) collisions", sim_log)
    sim_steps, sim_collisions = (int(found[-1][0]), int(found[-1][1])) if found else (-1, -1)
    ck = json.loads(rb.with_suffix(".ckpt.json").read_text())
    stats = ck["extra"]["session"]["stats"]
    steps = int(stats["steps"])
    history = stats["history"]
    # per 1000 decisions: learning steps and the recovery decisions in between
    curve = [{"to_step": h["step"], "decisions": h["steps"] + h.get("recovery", 0),
              "interventions_per_1000": 1000.0 * h["interventions"]
              / (h["steps"] + h.get("recovery", 0)),
              "guard_failures_per_1000": 1000.0 * h.get("guard_failures", 0) / h["steps"],
              "failures_per_1000": 1000.0 * h["failures"] / h["steps"]}
             for h in history]
    third = max(1, len(curve) // 3)
    first = sum(c["interventions_per_1000"] for c in curve[:third]) / third
    last = sum(c["interventions_per_1000"] for c in curve[-third:]) / third
    scans = int(final_diag.get("scans received", "0"))
    scores = _validate({"start": Path(args.init), "after": rb}, args.val_worlds,
                       args.val_starts, args.val_steps)
    return {
        "world": world_name, "minutes": seconds / 60.0, "init": str(args.init),
        "exit_codes": {"trainer": code, "sim_node": sim_code},
        "contacts": {"sim_node": sim_collisions, "bumper": monitor.contacts},
        "learning_steps": steps, "scans_received": scans,
        "sim_steps_while_learning": sim1 - sim0, "learning_steps_in_that_window": steps1 - steps0,
        "sim_steps": sim_steps,
        "learning_share_of_received": steps / scans if scans else 0.0,
        "learning_share_of_published": (steps1 - steps0) / max(sim1 - sim0, 1),
        "failures": stats["failures"], "failure_causes": stats["causes"],
        "recovery_decisions": stats.get("recovery", 0),
        "interventions": stats["interventions"], "guard_rules": stats["rules"],
        "interventions_per_1000": {"first_third": first, "last_third": last,
                                   "whole": 1000.0 * stats["interventions"]
                                   / max(steps + stats.get("recovery", 0), 1)},
        "curve": curve, "validation": scores, "load": loads,
    }


def run_live(args: argparse.Namespace, env: dict[str, str], out: Path) -> dict[str, Any]:
    import numpy as np

    from fuzzy_avoid.files.rulebase_json import load_rulebase

    rb, record = out / "live.json", out / "demos"
    loads = [_load()]
    lock = "true" if args.lockstep else "false"
    sim = _start([PY, "-m", "sim_node", "--ros-args", "-p", "world:=rooms", "-p",
                  f"lockstep:={lock}", "-p", "markers:=false"], env, out / "sim_node.log")
    trainer = _start([PY, "-m", "fuzzy_avoid.ros.trainer_node", "--ros-args", "-p",
                      "demonstrations:=live", "-p", "target:=robot", "-p", f"output:={rb}",
                      "-p", f"record:={record}", "-p", f"init:={args.init}", "-p",
                      "log_every:=500"], env, out / "trainer.log")
    started = time.monotonic()
    try:
        time.sleep(3.0)  # (the demonstrator waits for its topics itself)
        teleop = subprocess.run(
            [PY, "-m", "teleop", "--ros-args", "-p", "source:=demonstrator", "-p",
             f"max_steps:={args.commands}", "-p", "world:=rooms"], env=env,
            capture_output=True, text=True, timeout=args.commands * 2 + 120, cwd=str(out))
        (out / "teleop.log").write_text(teleop.stderr)
    finally:
        code = _stop(trainer, 60)
        _stop(sim)
    session = time.monotonic() - started
    loads.append(_load())
    t0 = time.monotonic()
    replay = out / "replayed.json"
    subprocess.run([PY, "-m", "fuzzy_avoid", "train-sl", str(record / "live_001"), "-o",
                    str(replay), "--init", str(args.init), "--png", "none", "--quiet"],
                   check=True, env=env, capture_output=True)
    replay_s = time.monotonic() - t0
    live, again = load_rulebase(str(rb)), load_rulebase(str(replay))
    counts = live.provenance["live_demonstrations"]
    return {
        "commands_asked": args.commands, "lockstep": args.lockstep,
        "teleop_exit": teleop.returncode,
        "trainer_exit": code, "session_s": session, "train_sl_s": replay_s,
        "live": {"commands": counts["commands"], "pairs": counts["pairs"],
                 "skipped": counts["skipped"]},
        "train_sl_pairs": again.provenance.get("pairs_trained"),
        "max_diff_breakpoints": float(np.abs(np.array(live.breakpoints)
                                             - np.array(again.breakpoints)).max()),
        "max_diff_steer": float(np.abs(np.array(live.steer) - np.array(again.steer)).max()),
        "max_diff_speed": float(np.abs(np.array(live.speed) - np.array(again.speed)).max()),
        "load": loads,
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = p.add_subparsers(dest="what", required=True)
    rl = sub.add_parser("rl")
    rl.add_argument("--world", default="rooms")
    rl.add_argument("--minutes", type=float, default=30.0)
    rl.add_argument("--init", default=str(SUPERVISED))
    rl.add_argument("--block", type=int, default=500, help="steps per curve point")
    rl.add_argument("--seed", type=int, default=0)
    rl.add_argument("--val-worlds", type=int, default=20)
    rl.add_argument("--val-starts", type=int, default=20)
    rl.add_argument("--val-steps", type=int, default=300)
    live = sub.add_parser("live")
    live.add_argument("--commands", type=int, default=3000)
    live.add_argument("--init", default="paper-initial")
    live.add_argument("--lockstep", action="store_true")
    for s in (rl, live):
        s.add_argument("--out", type=Path, default=None)
    args = p.parse_args(argv)
    out = (args.out or Path("out") / f"bench_robot_{args.what}").resolve()
    out.mkdir(parents=True, exist_ok=True)
    from domain_coordinator import domain_id

    with domain_id() as dom:
        env = dict(os.environ, ROS_DOMAIN_ID=str(dom), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
        result = run_rl(args, env, out) if args.what == "rl" else run_live(args, env, out)
    (out / "results.json").write_text(json.dumps(result, indent=1) + "\n")
    if args.what == "rl":
        v = result["validation"]
        ratio = v["after"]["collision_free"] / max(v["start"]["collision_free"], 1e-9)
        print(f"world {result['world']}, {result['minutes']:.1f} min, load {result['load']}")
        print(f"contacts: sim_node {result['contacts']['sim_node']}, bumper "
              f"{result['contacts']['bumper']} (target 0)")
        print(f"learning steps {result['learning_steps']} = "
              f"{100 * result['learning_share_of_received']:.1f} % of the "
              f"{result['scans_received']} scans received, "
              f"{100 * result['learning_share_of_published']:.1f} % of the "
              f"{result['sim_steps_while_learning']} published (target >= 95 %)")
        ipk = result["interventions_per_1000"]
        print(f"guard interventions per 1000 steps: first third {ipk['first_third']:.1f}, "
              f"last third {ipk['last_third']:.1f}, whole {ipk['whole']:.1f}")
        print(f"recovery decisions (the guard drove the rule base, no learning) "
              f"{result['recovery_decisions']}; failures {result['failure_causes']}")
        print("curve (to step: guard interventions per 1000 decisions, overrides of "
              "exploratory commands and all failures per 1000 learning steps): " + ", ".join(
                  f"{c['to_step']}: {c['interventions_per_1000']:.1f}, "
                  f"{c['guard_failures_per_1000']:.1f}, {c['failures_per_1000']:.1f}"
                  for c in result["curve"]))
        print(f"alone on the tune split ({v['budget']}): start collision-free "
              f"{v['start']['collision_free']:.4f} (speed {v['start']['mean_speed']:.3f} m/s), "
              f"after {v['after']['collision_free']:.4f} (speed "
              f"{v['after']['mean_speed']:.3f} m/s); ratio {ratio:.3f}")
        ok = (result["contacts"]["sim_node"] == 0 and result["learning_share_of_received"] >= 0.95
              and ratio > 1.0 and ipk["last_third"] < ipk["first_third"])
    else:
        print(f"live session: {result['live']['commands']} commands, {result['live']['pairs']} "
              f"pairs, {result['session_s']:.0f} s (lockstep {result['lockstep']}), load "
              f"{result['load']}; train-sl on its bag: {result['train_sl_pairs']} pairs, "
              f"{result['train_sl_s']:.1f} s")
        print(f"largest difference: breakpoints {result['max_diff_breakpoints']:.3g} m, "
              f"steering {result['max_diff_steer']:.3g} rad, speed "
              f"{result['max_diff_speed']:.3g} m/s (target <= 1e-9)")
        ok = max(result["max_diff_breakpoints"], result["max_diff_steer"]) <= 1e-9 and \
            result["live"]["pairs"] == result["train_sl_pairs"]
    print(f"wrote {out / 'results.json'}")
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
