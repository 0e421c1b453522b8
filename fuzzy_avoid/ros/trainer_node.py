"""`ros2 run fuzzy_avoid trainer`: supervised learning from bags, then on-line RL over ROS.

A thin rclpy shell around :mod:`fuzzy_avoid.training.online`:

1. **Supervised phase** (at start-up, before spinning): the pairs of the ``bags`` are read
   (a bad bag fails here, naming it, before anything is trained) and the rule base is
   trained by the on-line GDRFPA scheme from ``init``.  The result is saved to ``output``
   at once.  With no bags, RL starts from ``init`` itself.
2. **Reinforcement phase** against a running ``sim_node``: every complete scan -- the 24
   sonars and the ``bumper`` with the same stamp (:mod:`fuzzy_avoid.core.interfaces`) -- is one
   learning step; the perturbed action goes out on ``cmd_vel``.  Sonars and bumper are
   received with the sensor-data QoS.  With the simulator in lockstep the node answers
   each scan exactly once (repeats of an answered stamp are not new steps; if the
   simulator keeps repeating an answered scan for ``resend_after`` seconds -- our command
   was lost, e.g. before discovery completed -- the same command is sent again, which is
   not a second decision).

The learner's state is checkpointed every ``checkpoint_every`` steps, at the end and on
SIGINT/SIGTERM (atomically), together with the rule base; with ``resume`` (default) a
restart continues from the checkpoint (the bags are not re-read).  If no complete scan
arrives for ``sim_timeout`` seconds after the simulator was heard, the node stops the
robot, saves, says so and exits with code 1.
"""

from __future__ import annotations

import math
import shlex
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.parameter import Parameter
from sensor_msgs.msg import Range

from fuzzy_avoid.core.interfaces import BUMPER, SONAR_TOPICS
from fuzzy_avoid.core.scan_assembler import ScanAssembler
from fuzzy_avoid.errors import InputError, ParameterError
from fuzzy_avoid.ros.cmd_vel import CmdVelPublisher
from fuzzy_avoid.ros.convert import stamp_to_seconds
from fuzzy_avoid.ros.node_support import (
    declare_parameters,
    run,
)
from fuzzy_avoid.ros.qos import SENSOR_SUB_QOS
from fuzzy_avoid.ros.readings import ReadingInput
from fuzzy_avoid.ros.specs import TRAINER
from fuzzy_avoid.training.online import TrainerSetup, start_or_resume

if TYPE_CHECKING:
    from rclpy.context import Context



SPEC = TRAINER

#: Index of the bumper in the scan assembler (after the 24 sonars).
BUMPER_INDEX = len(SONAR_TOPICS)


def _command_line() -> str:
    """The command that started this process, as a user would type it."""
    args = sys.argv[1:]
    return shlex.join(["ros2", "run", "fuzzy_avoid", "trainer", *args])


class TrainerNode:
    """The node object :func:`fuzzy_avoid.ros.node_support.run` spins (module docstring)."""

    def __init__(self, context: Context, *,
                 overrides: dict[str, Any] | None = None) -> None:

        self.exit_code = 0
        params = [Parameter(k, value=v) for k, v in (overrides or {}).items()]
        self.node = Node(SPEC.node_name, context=context, parameter_overrides=params)
        self.log = self.node.get_logger()
        v = declare_parameters(self.node, SPEC)
        v["bags"] = [b for b in v["bags"] if b.strip()]
        self.values = v
        self.rl_steps: int = v["rl_steps"]
        self.time_step: float = v["time_step"]
        self.sim_timeout: float = v["sim_timeout"]
        self.resend_after: float = v["resend_after"]
        self.checkpoint_every: int = v["checkpoint_every"]
        self.log_every: int = v["log_every"]
        try:
            self.trainer = start_or_resume(
                TrainerSetup(
                    output=Path(v["output"]).expanduser(),
                    checkpoint=Path(v["checkpoint"]).expanduser() if v["checkpoint"] else None,
                    resume=v["resume"], init=v["init"], bags=tuple(v["bags"]),
                    tau=v["tau"], psi=v["psi"], eligibility=v["eligibility"], spg=v["spg"],
                    seed=v["seed"], time_step=v["time_step"], command=_command_line()),
                say=self.log.info)
        except InputError as exc:
            raise ParameterError(str(exc)) from exc

        self.assembler = ScanAssembler(BUMPER_INDEX + 1)
        self._finished = False
        self._saved_final = False
        self._last_scan = time.monotonic()
        self._answered_stamp: float | None = None
        self._answered_at = 0.0
        self._last_cmd = (0.0, 0.0)
        self._waiting_logged = 0.0
        self.cmd_pub = CmdVelPublisher(self.node, stamped=v["stamped"], frame_id=v["frame_id"])
        self.input = ReadingInput(self.node, self._on_value, kind=v["input"],
                                  sonar_prefix=v["sonar_prefix"],
                                  scan_origin=(v["scan_x"], v["scan_y"], v["scan_yaw"]))
        self._bumper_sub = self.node.create_subscription(
            Range, BUMPER, self._on_bumper, SENSOR_SUB_QOS)
        # on the steady clock: under use_sim_time a stopped simulator also stops /clock,
        # and a timer on the node clock would never see it go
        self._watchdog = self.node.create_timer(
            min(0.5, self.sim_timeout / 4), self._on_watchdog,
            clock=Clock(clock_type=ClockType.STEADY_TIME))
        if self.trainer.steps >= self.rl_steps:
            self._finish(f"{self.trainer.steps} of {self.rl_steps} reinforcement steps done")
        else:
            self.log.info(f"reinforcement learning: step {self.trainer.steps} of "
                          f"{self.rl_steps}; waiting for scans ({self.input.describe()}) and "
                          f"{BUMPER}")

    # -- start-up ---------------------------------------------------------------------------

    # -- scans ------------------------------------------------------------------------------

    def _on_bumper(self, msg: Any) -> None:
        try:
            value, stamp = float(msg.range), stamp_to_seconds(msg.header.stamp)
        except Exception as exc:  # noqa: BLE001 -- a bad message is no reading
            self.log.warning(f"{BUMPER}: ignored a message: {exc}", throttle_duration_sec=5.0)
            return
        self._on_value(BUMPER_INDEX, value, stamp)

    def _on_value(self, index: int, value: float, stamp: float) -> None:
        if self._finished:
            return
        now = time.monotonic()
        try:
            if self.assembler.add(index, value, stamp, now):
                self._decide(now)
            elif (stamp == self._answered_stamp and stamp != 0.0
                  and now - self._answered_at > self.resend_after):
                self._answered_at = now  # the simulator still waits: our command was lost
                self._publish(*self._last_cmd)
        except Exception as exc:  # noqa: BLE001 -- stop and save, never lose the learner
            self.log.error(f"learning step failed: {type(exc).__name__}: {exc}")
            self.exit_code = 1
            self._finish("stopped after an error")

    def _decide(self, now: float) -> None:
        scan = self.assembler.take()
        bumper = scan.ranges[BUMPER_INDEX]
        collided = math.isinf(bumper) and bumper < 0
        speed, steer = self.trainer.decide(scan.ranges[:BUMPER_INDEX], collided)
        self._last_cmd = (speed, steer / self.time_step)
        self._publish(*self._last_cmd)
        self._answered_stamp = scan.stamp
        self._answered_at = now
        self._last_scan = now
        t = self.trainer.steps
        if t % self.log_every == 0:
            s = self.trainer.status()
            self.log.info(f"step {t}/{self.rl_steps}: collisions {s['collisions']}, mean r "
                          f"{s['mean_r']:.3f}, |dw| {s['dw']:.3g}, {s['rate']:.0f} steps/s")
        if self.checkpoint_every and t % self.checkpoint_every == 0 and t < self.rl_steps:
            self.trainer.save("reinforcement (in progress)")
        if t >= self.rl_steps:
            self._finish(f"{t} reinforcement steps done")

    def _publish(self, linear: float, angular: float) -> None:
        self.cmd_pub.publish(linear, angular)

    # -- watchdog, end ------------------------------------------------------------------------

    def _on_watchdog(self) -> None:
        if self._finished:
            return
        now = time.monotonic()
        if not self.assembler.heard:
            if now - self._waiting_logged > 10.0:
                self._waiting_logged = now
                self.log.info("waiting for the simulator (no sonar reading yet)")
            self._last_scan = now
            return
        if now - self._last_scan > self.sim_timeout:
            missing = self.assembler.missing()
            names = ", ".join("bumper" if k == BUMPER_INDEX + 1 else f"s{k:02d}"
                              for k in missing[:6])
            self.log.error(
                f"simulator gone: no complete scan for {now - self._last_scan:.1f} s "
                f"(missing: {names}{' ...' if len(missing) > 6 else ''}); stopping the robot")
            self.exit_code = 1
            self._finish("stopped: simulator gone")

    def _finish(self, why: str) -> None:
        """Stop the robot, save everything, and let run() end the spin loop."""
        if self._finished:
            return
        self._finished = True
        self._publish(0.0, 0.0)
        self._save_final(why)

    def _save_final(self, why: str) -> None:
        if self._saved_final:
            return
        self._saved_final = True
        done = self.trainer.steps >= self.rl_steps
        ck, out = self.trainer.save("reinforcement" if done else
                                    f"reinforcement (stopped at step {self.trainer.steps})")
        rate = self.trainer.status()["rate"]
        self.log.info(f"{why}; saved {out} and {ck} at step {self.trainer.steps} "
                      f"({self.trainer.collisions} collisions; {rate:.1f} learning steps/s)")

    def done(self) -> bool:
        return self._finished

    def close(self) -> None:
        """SIGINT/SIGTERM or the end: stop the robot and save (the context is still valid)."""
        if not self._finished:
            self._finished = True
            self._publish(0.0, 0.0)
            self._save_final("shutting down")


def main(argv: Sequence[str] | None = None) -> int:
    return run(SPEC, TrainerNode, argv)


if __name__ == "__main__":
    raise SystemExit(main())
