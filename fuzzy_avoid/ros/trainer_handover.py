"""The ``trainer``'s hand-over without a restart: switching between live demonstrations and
reinforcement learning, pausing and going on.

What a switch does, in order: the robot is stopped (to live: the operator takes over a
stopped robot) or the waiting commands are learned (to reinforcement), the reinforcement
learner is rebased or the demonstrations start from its rule base
(:class:`fuzzy_avoid.training.online.OnlineTrainer`), the guard forgets its history, the
live bag is opened or closed (:class:`fuzzy_avoid.ros.trainer_live.LiveTap`), and
everything is saved.  A pause stops the robot once (then the node is silent, so an operator
may drive), begins a new trial at the next step and saves.  A scan a lockstep simulator
waits on is answered at once when reinforcement learning (re)starts.
"""

from __future__ import annotations

import time
from typing import TYPE_CHECKING

from fuzzy_avoid.errors import RecorderError

if TYPE_CHECKING:
    from fuzzy_avoid.ros.trainer_node import TrainerNode

#: How the log and the services name the phases.
PHASE_NAMES = {"live": "live demonstrations", "rl": "reinforcement learning"}


def switch_phase(node: TrainerNode, phase: str) -> tuple[bool, str]:
    """Switch to ``live`` or ``rl``; (done, what happened) for the service's answer."""
    if node._finished:
        return False, "the trainer has finished"
    if phase == node.trainer.phase:
        return True, f"already {PHASE_NAMES[phase]}"
    if phase == "rl" and node.trainer.steps >= node.rl_steps:
        return False, (f"rl_steps ({node.rl_steps}) reinforcement steps are done: "
                       f"nothing left to reinforce")
    if phase == "live":
        if node.input.kind != "sonar":
            return False, ("live demonstrations are paired from the 24 sonar topics; "
                           "this trainer reads input:=scan")
        node._publish(0.0, 0.0)  # the operator takes over a stopped robot
        if node.explorer is not None:
            node.explorer.interrupt(node.trainer)
        node.trainer.start_live()
        try:
            where = node.live.start()
        except RecorderError as exc:
            node.trainer.start_rl()
            return False, f"cannot record the live demonstrations: {exc}; still reinforcing"
        text = f"learning from live demonstrations, recording to {where}"
    else:
        error = node.live.stop()
        learned = node.trainer.start_rl()
        if node.explorer is not None:
            node.explorer.interrupt(node.trainer)
        text = (f"reinforcement learning from step {node.trainer.steps} "
                f"({node.trainer.pairs} live pairs learned, {learned} at the switch)")
        if error:
            text += f"; the bag reported: {error}"
    saved = node.save_now(f"switched to {PHASE_NAMES[phase]}")
    node.log.info(f"{text}; {saved}")
    if phase == "rl" and not node.paused and node.assembler.complete():
        node._decide(time.monotonic())  # a lockstep simulator waits on this scan
    return True, f"{text}; {saved}"


def set_paused(node: TrainerNode, paused: bool) -> str:
    """Pause (stop the robot once, save) or go on; what happened."""
    if paused == node.paused:
        return "already paused" if paused else "not paused"
    node.paused = paused
    if paused:
        if node.trainer.phase == "rl":
            node._publish(0.0, 0.0)
        if node.explorer is not None:
            node.explorer.interrupt(node.trainer)
        else:
            node.trainer.interrupt()
        saved = node.save_now(f"paused ({PHASE_NAMES[node.trainer.phase]})")
        text = f"paused: neither learning nor driving; {saved}"
    else:
        text = f"going on: {PHASE_NAMES[node.trainer.phase]}"
        node._last_scan = time.monotonic()
    node.log.info(text)
    if not paused and node.trainer.phase == "rl" and node.assembler.complete():
        node._decide(time.monotonic())
    return text


__all__ = ["PHASE_NAMES", "set_paused", "switch_phase"]
