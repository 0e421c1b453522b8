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
is a failure: at the next scan the learner makes its terminal step there (r = -1, the trial
ends, the rules that proposed the command are blamed), and so is a contact on a bumper
where the robot has one; an entry into eq. (9)'s zone ends the trial too (the shared
recipe's ``failure="entry"``), the robot going on from where it is.  Nobody moves the
robot: it recovers by itself.  While it recovers the guard drives the current rule base,
as the avoidance node does -- no exploration, nothing learned -- until the guard lets that
rule base's command pass; the next trial begins there, where the robot stands.  Recovery
steps are no learning steps: the learner is not blamed for commands it did not choose,
and the exploration eq. (18) opens after a failure is not spent inside the guard's own
turn.  When the sequence of scans breaks (stale sonars, a pause, a switch of phase)
:meth:`GuardedExploration.interrupt` forgets the guard's history and any failure or
recovery under way, and the learner starts a new trial without a failure signal.
"""

from __future__ import annotations

from collections.abc import Sequence

from fuzzy_avoid.core.decision import DecisionStep, FuzzyController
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
        #: The rule base drives inside the guard until the guard lets its command pass.
        self.recovering: FuzzyController | None = None
        self.last: RobotDecision | None = None

    def decide(self, trainer: OnlineTrainer, ranges: Sequence[float],
               collided: bool = False) -> RobotDecision:
        """One decision on a raw scan (a learning step, unless recovering); returns the
        guard's decision to publish."""
        view = self.step.sense(ranges)
        if self.recovering is not None and collided:  # a contact while the guard drove:
            trainer.interrupt()  # counted, and nothing the learner chose is blamed
            trainer.decide(ranges, True)
        elif self.overridden or collided:  # the trial ends here: the terminal step (its
            trainer.decide(ranges, collided, guard_failed=self.overridden)  # action unused)
            self.recovering = FuzzyController(trainer.current(), "recovery", single=True)
        self.overridden = False
        if self.recovering is not None:
            greedy = self.recovering.act(view)
            decision = self.step.limit(greedy[0], greedy[1])[0]
            if not decision.intervened:  # recovered: the next step begins a new trial
                self.recovering = None
                trainer.interrupt()
            trainer.stats.guard_decided(decision.rule.value, decision.intervened,
                                        exploring=False)
        else:
            action = trainer.decide(ranges, False)
            decision = self.step.limit(action[0], action[1])[0]
            self.overridden = decision.intervened
            trainer.stats.guard_decided(decision.rule.value, decision.intervened)
        self.last = decision
        return decision

    def interrupt(self, trainer: OnlineTrainer) -> None:
        """The scans broke off (stale sonars, a pause, a switch): forget the guard's
        history, the pending failure and the recovery; the learner's next step begins a
        new trial."""
        self.step.reset()
        self.overridden = False
        self.recovering = None
        self.last = None
        trainer.interrupt()


__all__ = ["GuardedExploration"]
