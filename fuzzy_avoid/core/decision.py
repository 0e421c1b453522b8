"""One guarded decision step for N robots: scan, pose, goal in; a command with its reason out.

Everything that drives a robot with this package runs this step -- the ``avoidance`` node
(N = 1, per scan), the batch evaluation of the experiments (N = 1000s) and the tests --
so they decide alike by construction::

    raw scans (N, 24)  --sense-->  filtered view  --controller-->  avoidance command
      --navigator (with a goal, §VI)-->  fused command  --robot limits-->  guard
      --> GuardDecision: the command to send, the rule that decided it, limit, sonars

The stages, each its own piece:

1. **Filter** (:meth:`DecisionStep.sense`): the guard's sonar filter
   (:mod:`fuzzy_avoid.core.sonar_filter`, motion-compensated median of the recent scans) and
   rule 5's raw history; without a guard the raw scan.
2. **Controller**: anything with ``act(view (N, 24)) -> (speed (N,), steer (N,))``
   (:class:`Controller`); :class:`FuzzyController` is a rule base: eq. (1) groups (a group
   with no usable reading counts as very near), eqs. (2)-(4).
3. **Navigator** (with goals): :func:`fuzzy_avoid.core.navigator.navigate` fuses goal
   seeking in; a robot within the goal tolerance is stopped (``arrived``).
4. **Robot limits**: |v| <= ``max_speed`` (0.5 m/s, the top speed of the robot and its
   simulator), |y2| <= ``max_steer`` (30deg per step), NaN read as 0 -- the command the
   robot can execute (rules ``speed_clip``, ``turn_clip``, ``invalid_command``).
5. **Guard** (:meth:`DecisionStep.limit`): the safety layer of :mod:`fuzzy_avoid.core.safety`
   on the filtered view; a robot the navigator or the caller stops (``hold``) is stopped,
   never turned in place (``navigation_stop``).

A caller with a command of its own -- a learner exploring, a teleoperator -- skips stages
2 and 3: ``view = step.sense(raw)``, then ``decision = step.limit(speed, steer)`` puts that
command through the same robot limits and guard; ``decision.intervened`` says where the
guard had to change it.  :meth:`DecisionStep.decide` is the whole step.  The step keeps
the per-robot state of the filter and the layer: ``reset`` and ``keep`` follow the robots.

Numpy only.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fuzzy_avoid.core.constants import SONAR_COUNT, SPEED_BOUNDS, Y2_MAX
from fuzzy_avoid.core.guard_decision import GuardDecision, Rule, per_robot, rule_code
from fuzzy_avoid.core.inference import infer_raw
from fuzzy_avoid.core.navigator import NavCommand, NavigatorParams, navigate
from fuzzy_avoid.core.rulebase import RuleBase
from fuzzy_avoid.core.safety import GUARD_OFF, Guard, GuardConfig
from fuzzy_avoid.core.sensing import group_distances
from fuzzy_avoid.errors import InputError

FloatArray = NDArray[np.float64]

#: The robot's top speed (m/s): the simulator's, and the upper end of a rule base's speeds.
MAX_SPEED = SPEED_BOUNDS[1]


class Controller(Protocol):
    """An obstacle-avoidance module: scans in, (speed m/s, steering rad/step) out."""

    name: str

    def act(self, ranges: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Commands for N scans (N, 24) of REP 117 readings -> speed (N,), steer (N,)."""
        ...


class FuzzyController:
    """A rule base as a :class:`Controller`: eq. (1) groups (unusable -> very near), eq. (3).

    ``single``: answer one scan with the scalar kernel of ``RuleBase.infer`` (the node's
    per-scan path, several times faster for N = 1; it agrees with the batch kernel to
    1e-15); batches always use the batch kernel.
    """

    def __init__(self, rule_base: RuleBase, name: str = "fuzzy", *, single: bool = False
                 ) -> None:
        self.rule_base = rule_base
        self.name = name
        self.single = single
        self._x = np.asarray(rule_base.breakpoints)
        self._b = np.asarray(rule_base.centres)

    def inputs(self, ranges: FloatArray) -> FloatArray:
        """The five inputs d (N, 5) of eq. (1) for scans (N, 24)."""
        d, _ = group_distances(ranges, unusable="very_near")
        return np.ascontiguousarray(d.reshape(-1, 5))

    def act(self, ranges: FloatArray) -> tuple[FloatArray, FloatArray]:
        d = self.inputs(ranges)
        if self.single and len(d) == 1:
            y = np.asarray(self.rule_base.infer(d[0]), dtype=np.float64).reshape(1, 2)
        else:
            y = infer_raw(self._x, self._b, d)
        return y[:, 0], y[:, 1]


@dataclass(frozen=True)
class StepResult:
    """One :meth:`DecisionStep.decide` for N robots.

    ``decision``: the guard's :class:`fuzzy_avoid.core.guard_decision.GuardDecision` (the
    command to send and why); ``view`` (N, 24): the scans the controller and the navigator
    read; ``avoid_speed``, ``avoid_steer`` (N,): the controller's command;
    ``navigation``: the navigator's output, None without goals.
    """

    decision: GuardDecision
    view: FloatArray
    avoid_speed: FloatArray
    avoid_steer: FloatArray
    navigation: NavCommand | None

    @property
    def arrived(self) -> NDArray[np.bool_]:
        """Where the robot is within the goal tolerance at this step (N,)."""
        if self.navigation is None:
            return np.zeros(len(self.decision), dtype=bool)
        return self.navigation.arrived


class DecisionStep:
    """The guarded decision step for ``n`` robots (module docstring).

    ``controller``: the avoidance module (may be replaced between steps, e.g. a reloaded
    rule base); ``guard``: the filter and safety layer (:data:`fuzzy_avoid.core.safety.GUARD_ON`
    as shipped, :data:`fuzzy_avoid.core.safety.GUARD_OFF` for the paper's method);
    ``navigator``: the fusion parameters; ``perturb``: applied to the navigator's
    free-path distances (the ``inputs`` noise model of the experiments); ``max_speed``
    (m/s), ``max_steer`` (rad per step): the robot's limits.
    """

    def __init__(self, controller: Controller | None, n: int = 1, *,
                 guard: GuardConfig = GUARD_OFF, navigator: NavigatorParams | None = None,
                 perturb: Callable[[FloatArray], FloatArray] | None = None,
                 max_speed: float = MAX_SPEED, max_steer: float = Y2_MAX) -> None:
        if not (np.isfinite(max_speed) and max_speed > 0):
            raise InputError(f"max_speed must be a finite number > 0 m/s, got {max_speed!r}")
        if not (np.isfinite(max_steer) and 0 < max_steer <= Y2_MAX + 1e-12):
            raise InputError(f"max_steer must be in (0, {Y2_MAX:.4f}] rad, got {max_steer!r}")
        self.controller = controller
        self.config = guard
        self.guard: Guard = guard.make(n)
        self.navigator = navigator or NavigatorParams()
        self.perturb = perturb
        self.max_speed = float(max_speed)
        self.max_steer = float(max_steer)

    @property
    def n(self) -> int:
        """Robots in the step."""
        return self.guard.n

    def sense(self, ranges: ArrayLike, motion: ArrayLike | None = None,
              unusable: ArrayLike | None = None) -> FloatArray:
        """Stage 1: the view (N, 24) to decide on for raw scans ``ranges`` (N, 24) or (24,);
        ``motion`` (N, 3) [dx, dy, dtheta] since the previous scan (None: as commanded);
        ``unusable`` (N, 24) bool: sonars whose readings must not be used (stale, stamped
        in the future, two publishers): they count as blocked, and a robot with none
        left is stopped (``stale_data``, :class:`fuzzy_avoid.core.safety.Guard`)."""
        scans = np.asarray(ranges, dtype=np.float64)
        if scans.shape[-1:] != (SONAR_COUNT,) or scans.reshape(-1, SONAR_COUNT).shape[0] != self.n:
            raise InputError(f"expected ({self.n}, {SONAR_COUNT}) readings, got {scans.shape}")
        if unusable is not None and np.asarray(unusable).size != self.n * SONAR_COUNT:
            raise InputError(f"unusable: expected ({self.n}, {SONAR_COUNT}) flags, got "
                             f"{np.shape(unusable)}")
        return np.asarray(self.guard.sense(scans.reshape(-1, SONAR_COUNT), motion, unusable),
                          dtype=np.float64)

    def limit(self, speed: ArrayLike, steer: ArrayLike,
              hold: ArrayLike | None = None) -> GuardDecision:
        """Stages 4 and 5: the decision on commands (speed m/s, steer rad per step) (N,) --
        anyone's -- for the scan last sensed; ``hold`` (N,) bool: robots to stop."""
        v_in = per_robot(speed, self.n)
        s_in = per_robot(steer, self.n)
        # (NaN -> 0, and +-inf to the limit, as the robot's driver would clip it)
        v = np.clip(np.where(np.isnan(v_in), 0.0, v_in), -self.max_speed, self.max_speed)
        s = np.clip(np.where(np.isnan(s_in), 0.0, s_in), -self.max_steer, self.max_steer)
        stop = None
        if hold is not None:
            stop = per_robot(hold, self.n, bool)
            v = np.where(stop, 0.0, v)
            s = np.where(stop, 0.0, s)
        decision = self.guard.limit(v, s, stop)
        rule = decision.rule
        over_v = np.abs(v_in) > self.max_speed
        over_s = np.abs(s_in) > self.max_steer
        bad = ~(np.isfinite(v_in) & np.isfinite(s_in))
        if over_v.any() or over_s.any() or bad.any():
            limits = np.full(self.n, rule_code[Rule.PASS], dtype=np.int8)
            limits[over_s] = rule_code[Rule.TURN_CLIP]
            limits[over_v] = rule_code[Rule.SPEED_CLIP]
            limits[bad] = rule_code[Rule.INVALID_COMMAND]
            rule = np.minimum(rule, limits)
        return replace(decision, requested_speed=v_in.copy(), requested_steer=s_in.copy(),
                       rule=rule)

    def decide(self, ranges: ArrayLike, poses: ArrayLike | None = None,
               goals: ArrayLike | None = None, *, hold: ArrayLike | None = None,
               motion: ArrayLike | None = None, unusable: ArrayLike | None = None
               ) -> StepResult:
        """The whole step for raw scans ``ranges`` (N, 24): with ``goals`` (N, 2) the
        navigator steers toward them from ``poses`` (N, 3) [x, y, theta] (one frame);
        ``hold`` (N,) bool: robots the caller stops (e.g. a goal without a pose);
        ``motion``, ``unusable``: as for :meth:`sense`."""
        view = self.sense(ranges, motion, unusable)
        if self.controller is None:
            raise InputError("decide: the step has no controller (give one, or call "
                             "sense and limit with your own command)")
        speed, steer = self.controller.act(view)
        avoid_speed = np.asarray(speed, dtype=np.float64).reshape(-1)
        avoid_steer = np.asarray(steer, dtype=np.float64).reshape(-1)
        navigation = None
        stop = None if hold is None else np.asarray(hold, dtype=bool).reshape(-1)
        if goals is not None:
            if poses is None:
                raise InputError("decide: goals need poses")
            navigation = navigate(poses, np.broadcast_to(np.asarray(goals, dtype=np.float64),
                                                         (self.n, 2)),
                                  view, avoid_speed, avoid_steer, self.navigator,
                                  perturb=self.perturb)
            speed, steer = navigation.speed, navigation.steer
            stop = navigation.arrived if stop is None else stop | navigation.arrived
        if stop is not None and not stop.any():
            stop = None
        return StepResult(decision=self.limit(speed, steer, stop), view=view,
                          avoid_speed=avoid_speed, avoid_steer=avoid_steer,
                          navigation=navigation)

    def reset(self, robots: ArrayLike | None = None) -> None:
        """Forget the filter's history and the layer's state (all robots, or ``robots``);
        free space is confirmed again before they move (``confirming``)."""
        self.guard.reset(robots)

    def keep(self, robots: ArrayLike) -> None:
        """Keep only ``robots`` (indices or a bool mask), in that order."""
        self.guard.keep(robots)


__all__ = ["MAX_SPEED", "Controller", "DecisionStep", "FuzzyController", "StepResult"]
