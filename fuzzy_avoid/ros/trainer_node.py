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

A save that fails never ends the run (hours of learning are worth more than one file):
the node logs one warning naming each file it could not write and why, which file it did
write, and the command that resumes from the checkpoint, then goes on learning; the next
save tries again.  The final save (at the end, on SIGINT/SIGTERM, when the simulator is
gone) writes what it could not write into a new temporary directory instead
(:meth:`~fuzzy_avoid.training.online.OnlineTrainer.rescue`), says where and how to
resume, and the node exits with code 1 if the rule base is not at ``output``.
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
from fuzzy_avoid.training.online import SaveResult, TrainerSetup, start_or_resume

if TYPE_CHECKING:
    from rclpy.context import Context



SPEC = TRAINER

#: Index of the bumper in the scan assembler (after the 24 sonars).
BUMPER_INDEX = len(SONAR_TOPICS)


#: Parameters :func:`_resume_command` sets itself (any earlier ``-p`` of them is dropped).
_RESUME_PARAMS = ("checkpoint", "output", "resume")


def _command_line(args: Sequence[str] | None = None) -> str:
    """The command that started this process (or runs ``args``), as a user would type it."""
    args = sys.argv[1:] if args is None else args
    return shlex.join(["ros2", "run", "fuzzy_avoid", "trainer", *args])


def _resume_command(checkpoint: Path, output: Path, args: Sequence[str] | None = None) -> str:
    """This process's command, set to resume from ``checkpoint`` and save to ``output``.

    What a failed save tells the user to run: the same parameters (so the same
    ``rl_steps``: a finished run only writes its rule base and exits, an unfinished one
    goes on), with ``checkpoint`` pinned -- by default it follows ``output`` -- and
    ``resume`` on.  Earlier ``-p`` settings of these are dropped, the new ones go at the
    end of the last ``--ros-args`` section, where they win over a parameter file.
    """
    given = list(sys.argv[1:] if args is None else args)
    kept: list[str] = []
    i = 0
    while i < len(given):
        if (given[i] in ("-p", "--param") and i + 1 < len(given)
                and given[i + 1].split(":=", 1)[0] in _RESUME_PARAMS):
            i += 2
            continue
        kept.append(given[i])
        i += 1
    ours = ["-p", f"checkpoint:={checkpoint}", "-p", f"output:={output}"]
    if "--ros-args" not in kept:
        kept.append("--ros-args")
    start = len(kept) - 1 - kept[::-1].index("--ros-args")
    end = kept.index("--", start) if "--" in kept[start:] else len(kept)
    return _command_line([*kept[:end], *ours, *kept[end:]])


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
                    recipe=v["recipe"], tau=v["tau"], psi=v["psi"],
                    eligibility=v["eligibility"], spg=v["spg"],
                    seed=v["seed"], time_step=v["time_step"], command=_command_line()),
                say=self.log.info)
        except InputError as exc:
            raise ParameterError(str(exc)) from exc

        self.assembler = ScanAssembler(BUMPER_INDEX + 1)
        # step of the newest checkpoint on disk (what a restart would resume from)
        self._checkpoint_step: int = self.trainer.steps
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
            self._save_periodic()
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

    # -- saving -------------------------------------------------------------------------------

    def _save_periodic(self) -> None:
        """A save during training: on failure one warning, and learning goes on."""
        saved = self.trainer.try_save("reinforcement (in progress)")
        if saved.checkpoint_error is None:
            self._checkpoint_step = saved.step
        if not saved.ok:
            self.log.warning(self._periodic_failure(saved))

    def _periodic_failure(self, saved: SaveResult) -> str:
        """The warning of a failed save during training: what failed and why, what was
        kept, how to resume, and that training goes on."""
        t, ck, out = saved.step, saved.checkpoint, saved.output
        following = t + self.checkpoint_every
        retry = (f"the next save (step {following})" if following < self.rl_steps
                 else f"the final save (step {self.rl_steps})")
        going_on = f"training goes on and {retry} tries again"
        if saved.checkpoint_error is None:
            return (f"cannot save the rule base {out} at step {t}: {saved.output_error}; "
                    f"kept the checkpoint {ck} (step {t}), which a restart resumes from: "
                    f"{_resume_command(ck, out)} (once {out} can be written, or with "
                    f"another output:=); {going_on}")
        on_disk = (f"a restart resumes from the checkpoint of step {self._checkpoint_step}"
                   if ck.exists() else "no checkpoint is on disk")
        if saved.output_error is None:
            return (f"cannot save the checkpoint {ck} at step {t}: {saved.checkpoint_error}; "
                    f"saved the rule base {out} (step {t}), but {on_disk}; {going_on}")
        return (f"cannot save the checkpoint {ck} ({saved.checkpoint_error}) nor the rule "
                f"base {out} ({saved.output_error}) at step {t}: {on_disk}; {going_on} "
                "(if it still cannot, it saves to a temporary directory and says so)")

    def _save_final(self, why: str) -> None:
        """The last save: whatever cannot be written goes to a temporary directory; exit
        code 1 if the rule base is not at ``output``."""
        if self._saved_final:
            return
        self._saved_final = True
        t = self.trainer.steps
        stage = "reinforcement" if t >= self.rl_steps else f"reinforcement (stopped at step {t})"
        saved = self.trainer.try_save(stage)
        rate = self.trainer.status()["rate"]
        summary = f"({self.trainer.collisions} collisions; {rate:.1f} learning steps/s)"
        if saved.ok:
            self.log.info(f"{why}; saved {saved.output} and {saved.checkpoint} at step {t} "
                          f"{summary}")
            return
        rescued = self.trainer.rescue(stage, saved)
        parts = [f"{why} (step {t}; {summary[1:]}"]
        if saved.output_error is not None:
            parts.append(f"could not write the final rule base {saved.output}: "
                         f"{saved.output_error}")
            parts.append(f"saved it as {rescued.output} instead" if rescued.output_error is None
                         else f"nor a copy in a temporary directory ({rescued.output_error})")
        if saved.checkpoint_error is not None:
            parts.append(f"could not write the checkpoint {saved.checkpoint}: "
                         f"{saved.checkpoint_error}")
            parts.append(f"saved it as {rescued.checkpoint} instead"
                         if rescued.checkpoint_error is None else
                         f"nor in a temporary directory ({rescued.checkpoint_error}): this run "
                         "cannot be resumed")
        if rescued.checkpoint_error is None:
            parts.append(f"to resume from it (a finished run just writes {saved.output}): "
                         f"{_resume_command(rescued.checkpoint, saved.output)}"
                         + (f" once {saved.output} can be written" if saved.output_error
                            else ""))
        text = "; ".join(parts)
        if saved.output_error is None:
            self.log.warning(text)
        else:
            self.log.error(text)
            self.exit_code = 1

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
