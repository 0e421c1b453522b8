"""What the guard decided, as a value: the rule that acted, the limit, the sonars (numpy only).

:class:`fuzzy_avoid.core.safety.SafetyLayer` (and so :class:`fuzzy_avoid.core.safety.Guard` and
the decision step of :mod:`fuzzy_avoid.core.decision`) returns a :class:`GuardDecision` for
every step: per robot the command to send and the one asked for, the :class:`Rule` that
decided it, the speed limit the time-to-contact rule applied and the sonars behind it.  A
caller learns whether the guard acted from the rule, never by comparing floats; the
avoidance node publishes the decision and counts the rules, a learner takes an
intervention as its failure signal.  The rules are the safety layer's (its module
docstring numbers them) plus the decision step's robot limits and the caller's stop.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fuzzy_avoid.core.constants import SONAR_COUNT
from fuzzy_avoid.errors import InputError

FloatArray = NDArray[np.float64]


class Rule(StrEnum):
    """What decided a robot's command (the value is the name reports and topics use).

    In order of precedence, the first that applies names the decision:

    * ``stale_data`` -- no sonar can be used: every one is older than the sensor
      timeout, stamped in the future, not advancing or fed by two publishers (the caller
      says which, :meth:`fuzzy_avoid.core.decision.DecisionStep.sense`), or the clock the
      node judges them by jumped; (0, 0).  The avoidance node's watchdog stops go by the
      same name.
    * ``no_data`` -- rule 3: all 24 sonars blocked or unusable; (0, 0).
    * ``navigation_stop`` -- the caller (navigation: at the goal, a goal without a pose)
      asked for a stop; (0, 0), never a turn in place.
    * ``blind_front`` -- rule 2 or 1 acted, and among the sonars behind it is one that
      cannot see: unusable (NaN) in the filtered view or marked by rule 5 (blocked or
      unusable in each of the last ``blocked_scans`` raw scans).
    * ``turn_in_place`` -- rule 2: the path is blocked; speed 0, a turn toward the freer
      side, held until the path ahead is free.
    * ``confirming`` -- free space is not confirmed yet: fewer than ``clear_scans`` scans
      since the guard started or was reset (the scans before count as not clear); speed
      0, the steering as decided.
    * ``time_to_contact`` -- rule 1: the speed was cut to the limit (the filtered view's,
      or the fast view's for an echo not yet confirmed).
    * ``no_steer_back`` -- rule 2's commitment: steering back toward the side just
      escaped from was set to 0.
    * ``invalid_command`` -- the request was not finite (NaN is taken as 0).
    * ``speed_clip`` -- the request exceeded the robot's speed limit
      (:mod:`fuzzy_avoid.core.decision`).
    * ``turn_clip`` -- rule 4: the steering exceeded the turn limit and was clipped.
    * ``pass`` -- the command went through unchanged.
    """

    STALE_DATA = "stale_data"
    NO_DATA = "no_data"
    NAVIGATION_STOP = "navigation_stop"
    BLIND_FRONT = "blind_front"
    TURN_IN_PLACE = "turn_in_place"
    CONFIRMING = "confirming"
    TIME_TO_CONTACT = "time_to_contact"
    NO_STEER_BACK = "no_steer_back"
    INVALID_COMMAND = "invalid_command"
    SPEED_CLIP = "speed_clip"
    TURN_CLIP = "turn_clip"
    PASS = "pass"

    @property
    def code(self) -> int:
        """The rule's index in :data:`RULES` (what :attr:`GuardDecision.rule` holds)."""
        return RULES.index(self)


#: Every rule, in order of precedence; :attr:`GuardDecision.rule` holds indices into it.
RULES: tuple[Rule, ...] = tuple(Rule)
#: Rule -> its index in RULES.
rule_code: dict[Rule, int] = {r: i for i, r in enumerate(RULES)}
#: Rules by which the guard changed the command (the navigation's own stop is not one).
INTERVENTIONS = frozenset(RULES) - {Rule.PASS, Rule.NAVIGATION_STOP}
_INTERVENES = np.array([r in INTERVENTIONS for r in RULES])


def rule_codes(*, no_data: NDArray[np.bool_], turning: NDArray[np.bool_],
               slowed: NDArray[np.bool_], steered_back: NDArray[np.bool_],
               invalid: NDArray[np.bool_], clipped: NDArray[np.bool_],
               blind: NDArray[np.bool_]) -> NDArray[np.int8]:
    """The deciding rule (index into :data:`RULES`) of each robot from what the safety
    layer did (masks (N,)), by the precedence of :class:`Rule`; ``blind``: among the
    sonars behind the limit or the turn is one that cannot see."""
    code = np.full(len(no_data), rule_code[Rule.PASS], dtype=np.int8)
    code[clipped] = rule_code[Rule.TURN_CLIP]
    code[invalid] = rule_code[Rule.INVALID_COMMAND]
    code[steered_back] = rule_code[Rule.NO_STEER_BACK]
    code[slowed] = rule_code[Rule.TIME_TO_CONTACT]
    code[turning] = rule_code[Rule.TURN_IN_PLACE]
    code[(slowed | turning) & blind] = rule_code[Rule.BLIND_FRONT]
    code[no_data] = rule_code[Rule.NO_DATA]
    return code


def per_robot(values: ArrayLike, n: int, dtype: type = np.float64) -> NDArray[Any]:
    """``values`` (a scalar, (1,) or (n,)) as an array (n,) of ``dtype``."""
    a: NDArray[Any] = np.asarray(values, dtype=dtype).reshape(-1)
    if a.shape[0] == n:
        return a
    if a.shape[0] == 1:
        return np.full(n, a[0], dtype=dtype)
    raise InputError(f"expected {n} values (one per robot), got {a.shape[0]}")


@dataclass(frozen=True)
class RobotDecision:
    """One robot's :class:`GuardDecision`: plain floats, the rule, sonars numbered 1..24."""

    rule: Rule
    speed: float
    steer: float
    requested_speed: float
    requested_steer: float
    limit: float
    sonars: tuple[int, ...]
    turning: bool

    @property
    def intervened(self) -> bool:
        """Whether the guard changed the command (:data:`INTERVENTIONS`)."""
        return self.rule in INTERVENTIONS

    def describe(self) -> str:
        """One line for a log or a status: the rule, and what it acted on."""
        what = {
            Rule.PASS: "command passed unchanged",
            Rule.STALE_DATA: "no usable sonar data (stale, in the future, not advancing or "
                             "contested): stopped",
            Rule.CONFIRMING: "free space not confirmed yet (just started or reset): no motion",
            Rule.NO_DATA: "no usable sonar: stopped",
            Rule.NAVIGATION_STOP: "stopped by the navigation (goal reached or no pose)",
            Rule.BLIND_FRONT: "sonars that cannot see block the path",
            Rule.TURN_IN_PLACE: "path ahead blocked: turning in place",
            Rule.TIME_TO_CONTACT: f"speed limited to {self.limit:.3f} m/s (time to contact)",
            Rule.NO_STEER_BACK: "no steering back toward the side just escaped",
            Rule.INVALID_COMMAND: "non-finite command replaced",
            Rule.SPEED_CLIP: "speed clipped to the robot's limit",
            Rule.TURN_CLIP: "steering clipped to the turn limit",
        }[self.rule]
        if self.turning and self.rule is Rule.BLIND_FRONT:
            what += ": turning in place"
        if self.sonars and self.rule not in (Rule.NO_DATA, Rule.STALE_DATA):
            what += " (" + " ".join(f"s{k:02d}" for k in self.sonars) + ")"
        return what


@dataclass(frozen=True)
class GuardDecision:
    """The guard's verdict on one step's commands for N robots (arrays of shape (N,)).

    ``speed`` (m/s) and ``steer`` (rad per step): the command to send;
    ``requested_speed``, ``requested_steer``: what was asked (non-finite values as given);
    ``rule``: the deciding rule of each robot as an index into :data:`RULES`;
    ``limit`` (m/s): the speed the time-to-contact rule allowed along the commanded
    direction where it decided anything (below the requested speed or below
    ``creep_speed``), +inf elsewhere; ``sonars`` (N, 24) bool: the sonars whose echoes
    (current, remembered or bridged) made the rule act (all unusable ones for
    ``no_data`` and ``stale_data``; none for the other rules); ``turning``: where the
    robot turns in place.
    ``decision[i]`` is robot i's :class:`RobotDecision`.
    """

    speed: FloatArray
    steer: FloatArray
    requested_speed: FloatArray
    requested_steer: FloatArray
    rule: NDArray[np.int8]
    limit: FloatArray
    sonars: NDArray[np.bool_] = field(repr=False)
    turning: NDArray[np.bool_]

    #: Not iterable: ``v, s = guard.limit(...)`` must fail, not unpack robots.
    __iter__ = None

    def __len__(self) -> int:
        return len(self.speed)

    def __getitem__(self, i: int) -> RobotDecision:
        return RobotDecision(
            rule=RULES[int(self.rule[i])], speed=float(self.speed[i]),
            steer=float(self.steer[i]), requested_speed=float(self.requested_speed[i]),
            requested_steer=float(self.requested_steer[i]), limit=float(self.limit[i]),
            sonars=tuple(int(k) + 1 for k in np.flatnonzero(self.sonars[i])),
            turning=bool(self.turning[i]))

    @property
    def rules(self) -> tuple[Rule, ...]:
        """The deciding rule of each robot."""
        return tuple(RULES[int(c)] for c in self.rule)

    @property
    def intervened(self) -> NDArray[np.bool_]:
        """Where the guard changed the command (:data:`INTERVENTIONS`), (N,)."""
        return _INTERVENES[self.rule]

    def where(self, rule: Rule) -> NDArray[np.bool_]:
        """Which robots ``rule`` decided, (N,)."""
        return self.rule == rule_code[rule]

    @classmethod
    def passed(cls, speed: ArrayLike, steer: ArrayLike) -> GuardDecision:
        """Commands let through unchanged (the guard off)."""
        v = np.asarray(speed, dtype=np.float64).reshape(-1)
        s = np.asarray(steer, dtype=np.float64).reshape(-1)
        n = len(v)
        return cls(speed=v, steer=s, requested_speed=v, requested_steer=s,
                   rule=np.full(n, rule_code[Rule.PASS], dtype=np.int8), limit=np.full(n, np.inf),
                   sonars=np.zeros((n, SONAR_COUNT), dtype=bool), turning=np.zeros(n, bool))

    def stopped(self, hold: NDArray[np.bool_]) -> GuardDecision:
        """This decision with the robots ``hold`` stopped by the caller (navigation_stop)."""
        if not hold.any():
            return self
        return self.overruled(hold, Rule.NAVIGATION_STOP)

    def overruled(self, robots: NDArray[np.bool_], rule: Rule, *, keep_steer: bool = False,
                  sonars: NDArray[np.bool_] | None = None) -> GuardDecision:
        """This decision with ``robots`` (N,) bool stopped by ``rule``: speed 0, steering 0
        (or as decided, ``keep_steer``: a turn in place may go on), the rule unless one of
        higher precedence decided already; ``sonars`` (N, 24) names what is behind it
        (None: the sonars already named, except that a stop without a turn has none)."""
        if not robots.any():
            return self
        code = rule_code[rule]
        new_rule = np.where(robots, np.minimum(self.rule, code), self.rule).astype(np.int8)
        took = robots & (new_rule == code)
        turning = self.turning & ~(robots if not keep_steer else np.zeros_like(robots))
        if sonars is not None:
            named = np.where(took[:, None], sonars, self.sonars)
        else:
            named = self.sonars & ~(robots & ~turning)[:, None]
        return GuardDecision(
            speed=np.where(robots, 0.0, self.speed),
            steer=self.steer if keep_steer else np.where(robots, 0.0, self.steer),
            requested_speed=self.requested_speed, requested_steer=self.requested_steer,
            rule=new_rule, limit=self.limit, sonars=named, turning=turning)

__all__ = ["INTERVENTIONS", "RULES", "GuardDecision", "RobotDecision", "Rule", "per_robot",
           "rule_code", "rule_codes"]
