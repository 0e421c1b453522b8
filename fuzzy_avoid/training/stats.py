"""What a training session shows its user: steps, failures, guard interventions, coverage.

:class:`LearningStats` is kept by the ``trainer``'s core (:class:`fuzzy_avoid.training.
online.OnlineTrainer`) and saved in its checkpoints, so the figures of a resumed run go
on: reinforcement-learning steps, *failures* (steps that ended a trial, by cause: a
contact on the bumper, an entry into eq. (9)'s zone, a command the guard had to override),
guard interventions (decisions the guard changed, :data:`fuzzy_avoid.core.guard_decision.
INTERVENTIONS`, on exploratory commands and while the robot recovers), both also per 1000
decisions over the last :data:`WINDOW`, a history of both per block of learning steps (the
curve a session's report shows), the decisions of recovery, and the *rule coverage*
of the inputs learned from (the rules fired with a normalised strength of at least 0.5, as
``train-sl`` counts them).  Numpy only.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fuzzy_avoid.core.constants import RULE_COUNT
from fuzzy_avoid.core.rulebase import firing_strengths

#: Steps the "per 1000 steps" rates look back over.
WINDOW = 1000
#: Normalised firing strength at which an input covers a rule (as fuzzy_avoid.core.coverage).
COVERAGE_THRESHOLD = 0.5
#: Why a trial ended.
CAUSES = ("contact", "zone", "guard")


class LearningStats:
    """Counters of one trainer (module docstring); ``block`` steps per history entry."""

    def __init__(self, block: int = 1000) -> None:
        self.block = max(1, int(block))
        self.steps = 0
        self.failures = 0
        self.causes = dict.fromkeys(CAUSES, 0)
        self.interventions = 0
        self.recovery = 0  # decisions while the robot recovered (no learning step)
        self.rules: dict[str, int] = {}
        self.history: list[dict[str, int]] = []
        self.hits: NDArray[np.int64] = np.zeros(RULE_COUNT, dtype=np.int64)
        self._recent: deque[list[bool]] = deque(maxlen=WINDOW)
        #: The counters at the start of the current history block.
        self._block_start = self._counters()

    # -- what happens -----------------------------------------------------------------------

    def learning_step(self, causes: tuple[str, ...] = ()) -> None:
        """One reinforcement-learning step; ``causes`` (of :data:`CAUSES`): why it ended a
        trial (none: it did not)."""
        if self.steps - self._block_start["steps"] >= self.block:
            self.close_block()  # here, so that the last step's guard decision is in its block
        self.steps += 1
        failed = bool(causes)
        if failed:
            self.failures += 1
            for cause in causes:
                self.causes[cause] += 1
        self._recent.append([failed, False])

    def guard_decided(self, rule: str, intervened: bool, exploring: bool = True) -> None:
        """The guard's decision (its rule's name) on the command of the last learning step
        (``exploring``), or on the rule base's while the robot recovers (no learning step:
        a decision of its own in the rates)."""
        self.rules[rule] = self.rules.get(rule, 0) + 1
        self.interventions += int(intervened)
        if exploring and self._recent:
            self._recent[-1][1] = self._recent[-1][1] or intervened
        elif not exploring:
            self.recovery += 1
            self._recent.append([False, intervened])

    def cover(self, breakpoints: ArrayLike, d: ArrayLike) -> None:
        """Count the rules inputs ``d`` (N, 5) fire with a normalised strength >= 0.5."""
        rows = np.ascontiguousarray(np.asarray(d, dtype=np.float64).reshape(-1, 5))
        if not len(rows):
            return
        mu = firing_strengths(np.asarray(breakpoints, dtype=np.float64), rows)
        total = mu.sum(axis=1, keepdims=True)
        share = np.divide(mu, total, out=np.zeros_like(mu), where=total > 0)
        self.hits += (share >= COVERAGE_THRESHOLD).sum(axis=0)

    def close_block(self) -> None:
        """End the current history block (if it holds any step)."""
        now = self._counters()
        if self.steps > self._block_start["steps"]:
            self.history.append({"step": self.steps,
                                 **{k: v - self._block_start.get(k, 0) for k, v in now.items()}})
        self._block_start = now

    def _counters(self) -> dict[str, int]:
        """What a history block counts: learning steps, recovery decisions, failures (and
        those of them the guard's overrides), guard interventions."""
        return {"steps": self.steps, "recovery": self.recovery, "failures": self.failures,
                "guard_failures": self.causes["guard"], "interventions": self.interventions}

    # -- figures ----------------------------------------------------------------------------

    @property
    def covered(self) -> int:
        """Rules covered by the inputs learned from so far."""
        return int((self.hits > 0).sum())

    def per_1000(self) -> tuple[float, float]:
        """(failures, interventions) per 1000 decisions (learning steps and recovery
        decisions) over the last :data:`WINDOW`."""
        n = len(self._recent)
        if n == 0:
            return 0.0, 0.0
        failures = sum(1 for f, _ in self._recent if f)
        interventions = sum(1 for _, i in self._recent if i)
        return 1000.0 * failures / n, 1000.0 * interventions / n

    # -- saving -----------------------------------------------------------------------------

    def to_json(self) -> dict[str, Any]:
        """Everything but the rule hits (an array: :attr:`hits`)."""
        return {"steps": self.steps, "failures": self.failures, "causes": dict(self.causes),
                "interventions": self.interventions, "recovery": self.recovery,
                "rules": dict(self.rules),
                "history": [dict(h) for h in self.history], "block": self.block,
                "block_start": dict(self._block_start),
                "recent": [[bool(f), bool(i)] for f, i in self._recent]}

    @classmethod
    def from_json(cls, data: Mapping[str, Any], hits: ArrayLike | None = None,
                  block: int | None = None) -> LearningStats:
        """The stats :meth:`to_json` described (missing fields start at zero)."""
        stats = cls(block if block is not None else int(data.get("block", 1000)))
        stats.steps = int(data.get("steps", 0))
        stats.failures = int(data.get("failures", 0))
        stats.causes.update({k: int(v) for k, v in dict(data.get("causes", {})).items()
                             if k in stats.causes})
        stats.interventions = int(data.get("interventions", 0))
        stats.recovery = int(data.get("recovery", 0))
        stats.rules = {str(k): int(v) for k, v in dict(data.get("rules", {})).items()}
        stats.history = [{str(k): int(v) for k, v in dict(h).items()}
                         for h in data.get("history", [])]
        start = data.get("block_start")
        stats._block_start = ({str(k): int(v) for k, v in start.items()}
                              if isinstance(start, Mapping) else stats._counters())
        stats._recent.extend([bool(f), bool(i)] for f, i in data.get("recent", []))
        if hits is not None:
            arr = np.asarray(hits, dtype=np.int64).reshape(-1)
            if arr.shape == (RULE_COUNT,):
                stats.hits = arr.copy()
        return stats


__all__ = ["CAUSES", "COVERAGE_THRESHOLD", "WINDOW", "LearningStats"]
