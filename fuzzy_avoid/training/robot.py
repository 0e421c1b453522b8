"""Reinforcement learning on a robot: every exploratory command through the guard (ROS-free).

On a robot nobody puts the robot back after a crash, so the ``trainer``'s ``target:=robot``
never lets the learner drive unguarded.  Per complete scan:

1. the guard senses the raw scan (:meth:`fuzzy_avoid.core.decision.DecisionStep.sense`:
   its sonar filter and memory, as in the ``avoidance`` node);
2. the learner makes its step on the raw scan (:meth:`fuzzy_avoid.training.online.
   OnlineTrainer.decide`) and proposes its perturbed action;
3. the action goes through the robot limits and the guard
   (:meth:`~fuzzy_avoid.core.decision.DecisionStep.limit`); what the guard decides is what
   is published.

A command the guard had to change (:data:`fuzzy_avoid.core.guard_decision.INTERVENTIONS`)
is a failure: at the next step the learner sees r = -1 and the trial ends there, blaming
the rules that proposed it; so is an entry into eq. (9)'s zone (the shared recipe's
``failure="entry"``) and a contact on a bumper where the robot has one.  Nobody moves the
robot: it recovers by itself -- the guard turns it away, or it backs out -- and the next
trial begins where it stands.  When the sequence of scans breaks (stale sonars, a pause,
a switch of phase) :meth:`GuardedExploration.interrupt` forgets the guard's history and
the pending failure, and the learner starts a new trial without a failure signal.
"""

from __future__ import annotations

from collections.abc import Sequence

from fuzzy_avoid.core.decision import DecisionStep
from fuzzy_avoid.core.guard_decision import RobotDecision
from fuzzy_avoid.core.safety import GuardConfig
from fuzzy_avoid.training.online import OnlineTrainer


class GuardedExploration:
    """One robot's learning step inside the guard (module docstring)."""

    def __init__(self, guard: GuardConfig) -> None:
        self.config = guard
        self.step = DecisionStep(None, 1, guard=guard)
        #: The guard changed the last exploratory command: the next step ends the trial.
        self.overridden = False
        self.last: RobotDecision | None = None

    def decide(self, trainer: OnlineTrainer, ranges: Sequence[float],
               collided: bool = False) -> RobotDecision:
        """One learning step on a raw scan; returns the guard's decision to publish."""
        self.step.sense(ranges)
        speed, steer = trainer.decide(ranges, collided, guard_failed=self.overridden)
        decision = self.step.limit(speed, steer)[0]
        self.overridden = decision.intervened
        trainer.stats.guard_decided(decision.rule.value, decision.intervened)
        self.last = decision
        return decision

    def interrupt(self, trainer: OnlineTrainer) -> None:
        """The scans broke off (stale sonars, a pause, a switch): forget the guard's
        history and the pending failure; the learner's next step begins a new trial."""
        self.step.reset()
        self.overridden = False
        self.last = None
        trainer.interrupt()


__all__ = ["GuardedExploration"]
