"""`ros2 run fuzzy_avoid trainer`: supervised learning from bags or live demonstrations, then
on-line RL over ROS -- against sim_node, or on a robot inside the guard.

A thin rclpy shell around :mod:`fuzzy_avoid.training` (``setup``, ``online``, ``live``,
``robot``):

1. **Supervised phase** (at start-up, before spinning): the pairs of the ``bags`` are read
   (a bad bag fails here, naming it, before anything is trained) and the rule base is
   trained by the on-line GDRFPA scheme from ``init``.  The result is saved to ``output``
   at once.
2. **Live demonstrations** (``demonstrations:=live``, or the service ``~/demonstrate``):
   whoever drives the robot on ``cmd_vel`` teaches the rule base on-line; each command is
   paired with the scan it answered by the bags' rule and recorded, with the sonars, into
   a bag (:mod:`fuzzy_avoid.ros.trainer_live`).  The node publishes nothing meanwhile.
3. **Reinforcement phase** (the default after the bags, or ``~/reinforce``): every complete
   scan is one learning step; the command goes out on ``cmd_vel``.

   * ``target:=sim`` (default): against a running ``sim_node``.  A scan is the 24 sonars
     and the ``bumper`` with the same stamp (:mod:`fuzzy_avoid.core.interfaces`), received
     with the sensor-data QoS; a contact ends the trial and sim_node backtracks.  With the
     simulator in lockstep the node answers each scan exactly once (repeats of an answered
     stamp are not new steps; if the simulator keeps repeating an answered scan for
     ``resend_after`` seconds -- our command was lost, e.g. before discovery completed --
     the same command is sent again, which is not a second decision).  If no complete
     scan arrives for ``sim_timeout`` seconds after the simulator was heard, the node
     stops the robot, saves, says so and exits with code 1.
   * ``target:=robot``: real time, nothing moved back, no bumper needed (a ``bumper`` that
     publishes is used).  Every exploratory command goes through the guard built from the
     same ``safety.*`` parameters as the avoidance node's, and the guard's command is what
     is published; a command the guard had to override is a failure (r = -1, the trial
     ends), as is an entry into eq. (9)'s zone (:mod:`fuzzy_avoid.training.robot`).  A
     watchdog thread (the avoidance node's, same ``sensor_timeout``) publishes a zero
     command while any sonar is stale and learning pauses until every sonar is fresh.

Hand-over without a restart (``~/demonstrate``, ``~/reinforce``, ``~/pause`` or the
parameter ``paused``, ``~/save``), checkpoints (every ``checkpoint_every`` steps or live
pairs, at each switch, at the end, on SIGINT/SIGTERM; ``resume`` continues from them),
saves that fail without ending the run (:mod:`fuzzy_avoid.ros.trainer_saves`) and
``/diagnostics`` (:mod:`fuzzy_avoid.ros.trainer_status`): docs/ros.md, "The trainer".
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from diagnostic_msgs.msg import DiagnosticArray
from rcl_interfaces.msg import SetParametersResult
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.parameter import Parameter
from sensor_msgs.msg import Range
from std_srvs.srv import SetBool, Trigger

from fuzzy_avoid.core.constants import SONAR_COUNT
from fuzzy_avoid.core.interfaces import BUMPER, DIAGNOSTICS
from fuzzy_avoid.core.scan_assembler import ScanAssembler
from fuzzy_avoid.errors import InputError, ParameterError, RecorderError, StartupError
from fuzzy_avoid.files.atomic import why_unwritable
from fuzzy_avoid.ros.avoidance_node import guard_config
from fuzzy_avoid.ros.clock import NodeTime
from fuzzy_avoid.ros.cmd_vel import CmdVelPublisher
from fuzzy_avoid.ros.convert import stamp_to_seconds
from fuzzy_avoid.ros.node_support import WARN_PERIOD, declare_parameters, run, waiting_for
from fuzzy_avoid.ros.qos import SENSOR_SUB_QOS
from fuzzy_avoid.ros.readings import ReadingInput
from fuzzy_avoid.ros.specs import TRAINER
from fuzzy_avoid.ros.trainer_handover import PHASE_NAMES, set_paused, switch_phase
from fuzzy_avoid.ros.trainer_live import LiveTap
from fuzzy_avoid.ros.trainer_saves import (
    _command_line,
    _resume_command,
    final_failure,
    periodic_failure,
)
from fuzzy_avoid.ros.trainer_status import diagnostics
from fuzzy_avoid.training.robot import GuardedExploration
from fuzzy_avoid.training.setup import TrainerSetup, start_or_resume

if TYPE_CHECKING:
    from rclpy.context import Context

SPEC = TRAINER

#: Index of the bumper in the scan assembler of target sim (after the 24 sonars).
BUMPER_INDEX = SONAR_COUNT
#: How often the robot target's watchdog looks (s, steady clock), as the avoidance node's.
WATCHDOG_PERIOD = 0.02
#: How often the live phase pairs and learns, and the recorder is ticked (s).
TICK_PERIOD = 0.1
#: How often /diagnostics is published (s, steady clock).
DIAGNOSTICS_PERIOD = 1.0

__all__ = ["SPEC", "TrainerNode", "_resume_command", "main"]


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
        self.robot = v["target"] == "robot"
        self.rl_steps: int = v["rl_steps"]
        self.time_step: float = v["time_step"]
        self.sim_timeout: float = v["sim_timeout"]
        self.sensor_timeout: float = v["sensor_timeout"]
        self.resend_after: float = v["resend_after"]
        self.checkpoint_every: int = v["checkpoint_every"]
        self.log_every: int = v["log_every"]
        output = Path(v["output"]).expanduser()
        self.record = (Path(v["record"]).expanduser() if v["record"].strip()
                       else output.with_name(output.stem + "_demos"))
        if v["input"] == "scan" and v["demonstrations"] == "live":
            raise ParameterError("parameter 'demonstrations': live demonstrations are paired "
                                 "and recorded from the 24 sonar topics as bags are; with "
                                 "input:=scan use demonstrations:=bags")
        if v["demonstrations"] == "live":
            why = why_unwritable(self.record / "live_001" / "metadata.yaml")
            if why is not None:
                raise StartupError(f"parameter 'record': {why}")
        if v["sonar_prefix"].rstrip("/").rsplit("/", 1)[-1] != "sonar":
            self.log.warning(f"sonar_prefix '{v['sonar_prefix']}': the bags of live "
                             f"demonstrations keep these topic names, and train-sl pairs "
                             f".../sonar/sNN topics only")
        self.explorer = (GuardedExploration(guard_config({**v, "safety": True}))
                         if self.robot else None)
        try:
            self.trainer = start_or_resume(
                TrainerSetup(
                    output=output,
                    checkpoint=Path(v["checkpoint"]).expanduser() if v["checkpoint"] else None,
                    resume=v["resume"], init=v["init"], bags=tuple(v["bags"]),
                    recipe=v["recipe"], tau=v["tau"], psi=v["psi"],
                    eligibility=v["eligibility"], spg=v["spg"],
                    seed=v["seed"], time_step=v["time_step"], command=_command_line(),
                    demonstrations=v["demonstrations"], target=v["target"]),
                say=self.log.info)
        except InputError as exc:
            raise ParameterError(str(exc)) from exc
        self.trainer.stats.block = self.log_every

        self.clock = NodeTime(self.node)
        self.assembler = ScanAssembler(SONAR_COUNT if self.robot else BUMPER_INDEX + 1)
        # step of the newest checkpoint on disk (what a restart would resume from)
        self._checkpoint_step: int = self.trainer.steps
        self._live_saved = self.trainer.pairs
        self._live_logged = self.trainer.pairs
        self.paused: bool = v["paused"]
        self._finished = False
        self._saved_final = False
        self._last_scan = time.monotonic()
        self._answered_stamp: float | None = None
        self._answered_at = 0.0
        self._last_cmd = (0.0, 0.0)
        self._waiting_logged = -math.inf
        self._bumper_hit = False
        self._stale = False  # robot: the watchdog holds the robot (executor side: resumed)
        self._stale_seen = threading.Event()  # set by the watchdog thread
        self.stops = 0  # zero commands from the watchdog
        self.scans = 0  # complete scans met while reinforcing (not paused)
        self.cmd_pub = CmdVelPublisher(self.node, stamped=v["stamped"], frame_id=v["frame_id"])
        self.input = ReadingInput(self.node, self._on_value, kind=v["input"],
                                  sonar_prefix=v["sonar_prefix"],
                                  scan_origin=(v["scan_x"], v["scan_y"], v["scan_yaw"]))
        self._bumper_sub = self.node.create_subscription(
            Range, BUMPER, self._on_bumper, SENSOR_SUB_QOS)
        self.live = LiveTap(self.node, lambda: self.trainer,
                            sonar_topics=self.input.topics if v["input"] == "sonar" else (),
                            record=self.record, compression=v["compression"],
                            paused=lambda: self.paused, say=self._say,
                            custom_data={"source": "fuzzy_avoid trainer, live demonstrations",
                                         "trainer_command": _command_line()},
                            stamped=v["stamped"])
        self.diag_pub = self.node.create_publisher(DiagnosticArray, DIAGNOSTICS, 10)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        # timers on the steady clock: under use_sim_time a stopped simulator also stops
        # /clock, and a timer on the node clock would never see it go
        self._timers = [
            self.node.create_timer(min(0.5, self.sim_timeout / 4), self._on_sim_watchdog,
                                   clock=steady),
            self.node.create_timer(TICK_PERIOD, self._on_tick, clock=steady),
            self.node.create_timer(DIAGNOSTICS_PERIOD, self._on_diagnostics, clock=steady),
        ]
        self._services = [
            self.node.create_service(Trigger, "~/demonstrate", self._on_demonstrate),
            self.node.create_service(Trigger, "~/reinforce", self._on_reinforce),
            self.node.create_service(SetBool, "~/pause", self._on_pause),
            self.node.create_service(Trigger, "~/save", self._on_save),
        ]
        self.node.add_on_set_parameters_callback(self._on_set_parameters)
        self._closing = threading.Event()
        self._watchdog: threading.Thread | None = None
        if self.robot:
            self._watchdog = threading.Thread(target=self._watch, name="trainer-watchdog",
                                              daemon=True)
            self._watchdog.start()
        if self.trainer.phase == "live":
            self._start_live_tap()
        elif self.trainer.steps >= self.rl_steps:
            self._finish(f"{self.trainer.steps} of {self.rl_steps} reinforcement steps done")
            return
        what = (f"live demonstrations: {self.trainer.pairs} pairs so far; learning from "
                f"whatever drives {self.live.cmd_topic}" if self.trainer.phase == "live" else
                f"reinforcement learning: step {self.trainer.steps} of {self.rl_steps}")
        where = (f"target robot, guard: {self.explorer.config.describe()}"
                 if self.explorer is not None else f"target sim, with {BUMPER}")
        self.log.info(f"{what}; {where}; waiting for scans ({self.input.describe()})"
                      + ("; paused" if self.paused else ""))

    # -- readings -----------------------------------------------------------------------------

    def _on_bumper(self, msg: Any) -> None:
        try:
            value, stamp = float(msg.range), stamp_to_seconds(msg.header.stamp)
        except Exception as exc:  # noqa: BLE001 -- a bad message is no reading
            self.log.warning(f"{BUMPER}: ignored a message: {exc}", throttle_duration_sec=5.0)
            return
        if self.robot:  # a contact sensor beside the scan: the next step collided
            if math.isinf(value) and value < 0 and self._reinforcing():
                self._bumper_hit = True
            return
        self._on_value(BUMPER_INDEX, value, stamp)

    def _reinforcing(self) -> bool:
        """Learning by reinforcement right now (not live, not paused, not finished)."""
        return not (self._finished or self.paused) and self.trainer.phase == "rl"

    def _on_value(self, index: int, value: float, stamp: float) -> None:
        if self._finished:
            return
        now = time.monotonic()
        try:
            if self.robot:
                clock_now, rebased = self.clock.now()
                if rebased:
                    self.assembler.rebase(clock_now)
                complete = self.assembler.add(index, value, stamp, clock_now)
            else:
                complete = self.assembler.add(index, value, stamp, now)
            if not self._reinforcing():
                return  # a complete scan waits, untaken, for the phase that answers it
            if complete:
                self._decide(now)
            elif (not self.robot and stamp == self._answered_stamp and stamp != 0.0
                  and now - self._answered_at > self.resend_after):
                self._answered_at = now  # the simulator still waits: our command was lost
                self._publish(*self._last_cmd)
        except Exception as exc:  # noqa: BLE001 -- stop and save, never lose the learner
            self.log.error(f"learning step failed: {type(exc).__name__}: {exc}")
            self.exit_code = 1
            self._finish("stopped after an error")

    def _decide(self, now: float) -> None:
        """One learning step on the assembled scan (target sim or robot)."""
        scan = self.assembler.take()
        self.scans += 1
        if self.explorer is not None:
            clock_now, _ = self.clock.now()
            age = self.clock.stamp_age(scan.stamp)
            if clock_now - scan.first_arrival > self.sensor_timeout or (
                    age is not None and age > self.sensor_timeout):
                self._hold_stale(clock_now, "a scan older than sensor_timeout")
                return
            if self._stale or self._stale_seen.is_set():
                self._stale_seen.clear()
                self.explorer.interrupt(self.trainer)
                if self._stale:
                    self.log.info("all sonars fresh again: learning goes on (a new trial)")
                self._stale = False
            collided, self._bumper_hit = self._bumper_hit, False
            decision = self.explorer.decide(self.trainer, scan.ranges, collided)
            self._last_cmd = (decision.speed, decision.steer / self.time_step)
        else:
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
            self.log.info(self._progress_line())
        if self.checkpoint_every and t % self.checkpoint_every == 0 and t < self.rl_steps:
            self.save_now("reinforcement (in progress)")
        if t >= self.rl_steps:
            self._finish(f"{t} reinforcement steps done")

    def _progress_line(self) -> str:
        s = self.trainer.status()
        if s["phase"] == "live":
            skipped = sum(self.trainer.live_counts.get("skipped", {}).values())
            return (f"live demonstrations: {s['pairs']} pairs from {s['commands']} commands "
                    f"({skipped} gave none), rule coverage {s['coverage']}/243")
        text = (f"step {s['steps']}/{self.rl_steps}: collisions {s['collisions']}, failures "
                f"{s['failures_per_1000']:.1f} per 1000 steps")
        if self.robot:
            text += f", guard interventions {s['interventions_per_1000']:.1f} per 1000 steps"
        return (f"{text}, rule coverage {s['coverage']}/243, mean r {s['mean_r']:.3f}, "
                f"|dw| {s['dw']:.3g}, {s['rate']:.0f} steps/s")

    def _publish(self, linear: float, angular: float) -> None:
        self.cmd_pub.publish(linear, angular)

    def _say(self, text: str, warn: bool = False) -> None:
        if warn:  # (one call site per severity: rclpy refuses a site that changes it)
            self.log.warning(text)
        else:
            self.log.info(text)

    # -- watchdogs ----------------------------------------------------------------------------

    def _watch(self) -> None:
        """target robot: the watchdog thread, one look every WATCHDOG_PERIOD."""
        while not self._closing.wait(WATCHDOG_PERIOD) and self.node.context.ok():
            try:
                now, _ = self.clock.now()
                if self._reinforcing() and self.assembler.heard and \
                        self.assembler.stale(now, self.sensor_timeout):
                    self._hold_stale(now, "no new stamp")
            except Exception as exc:  # noqa: BLE001 -- the watchdog must not die
                self.cmd_pub.stop()
                self.log.error(f"watchdog: {type(exc).__name__}: {exc}; stopped the robot",
                               throttle_duration_sec=WARN_PERIOD)

    def _hold_stale(self, now: float, why: str) -> None:
        """Stale sonars on the robot: a zero command (repeated while it lasts), learning
        paused; the executor's next fresh scan begins a new trial."""
        self._stale_seen.set()
        self._stale = True
        self.stops += 1
        self.cmd_pub.stop()
        stale = self.assembler.stale(now, self.sensor_timeout)
        names = (", ".join(f"s{k:02d}" for k in stale) or "all") \
            if self.input.kind == "sonar" else self.input.topics[0]
        self.log.warning(f"sonar data older than sensor_timeout {self.sensor_timeout} s "
                         f"(stale: {names}; {why}): publishing zero cmd_vel, learning paused",
                         throttle_duration_sec=WARN_PERIOD)

    def _on_sim_watchdog(self) -> None:
        """target sim: a simulator that stopped answering ends the run; both targets: say
        what the node waits for."""
        if self._finished:
            return
        now = time.monotonic()
        if self.trainer.phase == "live" and not self.live.heard_commands and \
                now - self._waiting_logged > WARN_PERIOD:
            self._waiting_logged = now
            self.log.info(f"live demonstrations: waiting for a demonstrator on "
                          f"{self.live.cmd_topic} ({self.live.cmd_type})")
        if not self.assembler.heard:
            if now - self._waiting_logged > WARN_PERIOD:
                self._waiting_logged = now
                self.log.info(f"{waiting_for(self.node, self.input.topics)}; "
                              f"{'the robot' if self.robot else 'the simulator'} is not driven")
            self._last_scan = now
            return
        if self.robot or not self._reinforcing():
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

    # -- live demonstrations ------------------------------------------------------------------

    def _start_live_tap(self) -> str:
        try:
            path = self.live.start()
        except RecorderError as exc:
            raise StartupError(f"parameter 'record': {exc}") from exc
        return f"recording to {path}"

    def _on_tick(self) -> None:
        if self._finished or self.trainer.phase != "live":
            return
        try:
            self.live.tick()
        except Exception as exc:  # noqa: BLE001 -- keep what was learned
            self.log.error(f"live learning failed: {type(exc).__name__}: {exc}")
            self.exit_code = 1
            self._finish("stopped after an error")
            return
        pairs = self.trainer.pairs
        if pairs // self.log_every > self._live_logged // self.log_every:
            self.log.info(self._progress_line())
        self._live_logged = pairs
        if self.checkpoint_every and \
                pairs // self.checkpoint_every > self._live_saved // self.checkpoint_every:
            self.save_now("live demonstrations (in progress)")
        self._live_saved = pairs

    # -- hand-over ----------------------------------------------------------------------------

    def switch(self, phase: str) -> tuple[bool, str]:
        """Switch to ``live`` or ``rl``; (done, what happened) for the service's answer."""
        return switch_phase(self, phase)

    def set_paused(self, paused: bool) -> str:
        """Pause (stop the robot once, save) or go on; what happened."""
        return set_paused(self, paused)

    def _on_demonstrate(self, _request: Any, response: Any) -> Any:
        response.success, response.message = self.switch("live")
        return response

    def _on_reinforce(self, _request: Any, response: Any) -> Any:
        response.success, response.message = self.switch("rl")
        return response

    def _on_pause(self, request: Any, response: Any) -> Any:
        result = self.node.set_parameters([Parameter("paused", value=bool(request.data))])[0]
        response.success = bool(result.successful)
        response.message = self._pause_text if result.successful else result.reason
        return response

    def _on_set_parameters(self, params: list[Any]) -> Any:
        for p in params:
            if p.name == "paused":
                if not isinstance(p.value, bool):
                    return SetParametersResult(successful=False,
                                               reason=f"paused must be true or false, got "
                                                      f"{p.value!r}")
                if self._finished:
                    return SetParametersResult(successful=False,
                                               reason="the trainer has finished")
                self._pause_text = self.set_paused(p.value)
        return SetParametersResult(successful=True)

    _pause_text = ""

    def _on_save(self, _request: Any, response: Any) -> Any:
        text = self.save_now(f"{PHASE_NAMES[self.trainer.phase]} (in progress)")
        response.success = text.startswith("saved ")
        response.message = text
        return response

    # -- diagnostics --------------------------------------------------------------------------

    def _now(self) -> float:
        """Now on the assembler's clock: the node clock (robot), steady time (sim)."""
        return self.clock.now()[0] if self.robot else time.monotonic()

    def _on_diagnostics(self) -> None:
        now = self._now()
        s = self.trainer.status()
        figures: dict[str, Any] = {
            **s, "target": "robot" if self.robot else "sim", "paused": self.paused,
            "finished": self._finished, "rl_steps": self.rl_steps, "scans": self.scans,
            "stale": self.assembler.stale(now, self.sensor_timeout) if self.assembler.heard
            else None, "heard": self.assembler.heard, "sensor_timeout": self.sensor_timeout,
            "oldest": now - self.assembler.oldest_advance(), "watchdog_stops": self.stops,
            "causes": dict(self.trainer.stats.causes), "rules": dict(self.trainer.stats.rules),
            "recording": self.live.recorder.path if self.live.recorder is not None else None,
            "skipped": dict(self.trainer.live_counts.get("skipped", {})),
            "guard": self.explorer.config.describe() if self.explorer is not None else "off",
        }
        msg = diagnostics(self.node.get_name(), figures)
        msg.header.stamp = self.node.get_clock().now().to_msg()
        self.diag_pub.publish(msg)

    # -- end ----------------------------------------------------------------------------------

    def _finish(self, why: str) -> None:
        """Stop the robot, save everything, and let run() end the spin loop."""
        if self._finished:
            return
        self._finished = True
        self._close_live()
        self._publish(0.0, 0.0)
        self._save_final(why)

    def _close_live(self) -> None:
        if self.trainer.phase == "live":
            error = self.live.close()
            self.trainer.flush_live()
            if error:
                self.log.warning(f"closing the live demonstrations' bag: {error}")
        else:
            self.live.close()

    # -- saving -------------------------------------------------------------------------------

    def save_now(self, stage: str) -> str:
        """A save during training: on failure one warning, and learning goes on; one phrase
        saying what was saved."""
        saved = self.trainer.try_save(stage)
        if saved.checkpoint_error is None:
            self._checkpoint_step = saved.step
        if saved.ok:
            return f"saved {saved.output} and {saved.checkpoint}"
        t = saved.step
        following = t + self.checkpoint_every if self.checkpoint_every else None
        retry = (f"the next save (step {following})" if following is not None
                 and following < self.rl_steps and self.trainer.phase == "rl"
                 else "the next save" if self.trainer.phase == "live" or self.paused
                 else f"the final save (step {self.rl_steps})")
        text = periodic_failure(saved, next_save=retry, checkpoint_step=self._checkpoint_step)
        self.log.warning(text)
        return f"not saved: {text}"

    def _save_final(self, why: str) -> None:
        """The last save: whatever cannot be written goes to a temporary directory; exit
        code 1 if the rule base is not at ``output``."""
        if self._saved_final:
            return
        self._saved_final = True
        self.trainer.stats.close_block()
        t = self.trainer.steps
        if self.trainer.phase == "live":
            stage = f"live demonstrations ({self.trainer.pairs} pairs)"
        else:
            stage = ("reinforcement" if t >= self.rl_steps
                     else f"reinforcement (stopped at step {t})")
        saved = self.trainer.try_save(stage)
        s = self.trainer.status()
        summary = (f"({self.trainer.collisions} collisions, {s['failures']} failures, "
                   f"{s['interventions']} guard interventions, {s['pairs']} live pairs; "
                   f"{s['rate']:.1f} learning steps/s)")
        if saved.ok:
            self.log.info(f"{why}; saved {saved.output} and {saved.checkpoint} at step {t} "
                          f"{summary}")
            return
        rescued = self.trainer.rescue(stage, saved)
        text = final_failure(why, summary[1:], saved, rescued)
        if saved.output_error is None:
            self.log.warning(text)
        else:
            self.log.error(text)
            self.exit_code = 1

    def done(self) -> bool:
        return self._finished

    def close(self) -> None:
        """SIGINT/SIGTERM or the end: stop the robot and save (the context is still valid)."""
        self._closing.set()
        if self._watchdog is not None:
            self._watchdog.join(timeout=1.0)
        if not self._finished:
            self._finished = True
            self._close_live()
            self._publish(0.0, 0.0)
            self._save_final("shutting down")


def main(argv: Sequence[str] | None = None) -> int:
    return run(SPEC, TrainerNode, argv)


if __name__ == "__main__":
    raise SystemExit(main())
