"""The safety layer: never drive into what the sonars see (ROS-free, vectorised over N).

Whatever the obstacle-avoidance module and the navigator ask for, the command that reaches
the wheels obeys this contract (per robot, per decision step):

1. **Time to contact.**  Forward motion is limited so that the time to contact with any
   echo in the cones that cross the robot's swept path is at least ``time_to_contact``
   plus the filter's delay: v <= max(0, s - stop_distance) / (T + tau), where s is the
   *contact distance* (below) along the direction of the move, T = ``time_to_contact``
   and tau the delay of the sonar filter (:attr:`fuzzy_avoid.core.sonar_filter.FilterParams.delay`:
   an echo that newly appears takes tau to pass the filter, and the robot may have come
   v tau closer to it meanwhile).
   Reverse motion is checked the same way along the opposite direction.
2. **Blocked front: turn in place, committed.**  When that limit leaves less than
   ``creep_speed`` (the robot would stand still), the layer takes over: speed 0 and a turn
   in place of ``turn_step`` per step toward the freer side.  The side is chosen once, on
   entry (the side with the smaller turn to a direction free for ``release_distance``;
   if neither has one, the side with the longer free direction; a tie goes to the
   requested steering's side, then to the left), and kept until the path straight ahead
   is free for ``release_distance`` beyond ``stop_distance``.  So it neither dithers
   between sides nor deadlocks: in a dead end it keeps turning the same way until it
   faces the way out, a full turn if need be (a disc turning on the spot cannot collide).
   For ``commit_steps`` after a release it does not steer back toward the side it
   escaped from, and a new block within ``side_memory_steps`` turns the same way again.
3. **Nothing usable.**  With all 24 sonars blocked (-inf) or unusable (NaN) the command
   is (0, 0).
4. **Turn limit.**  |y2| <= ``max_steer`` (30deg per 0.3 s step = 1.745 rad/s, the robot's
   limit) always.
5. **What a sonar says of itself stands.**  A sonar whose raw reading was blocked (-inf, or
   finite below l_min) or unusable (NaN) in each of the last ``blocked_scans`` scans is
   taken as blocked whatever the filter's view says.  The filter carries echoes with the
   robot's motion and leaves NaN out of its median, so a front that goes on reading
   blocked or unusable while the robot turns (or while its wheels do not) would otherwise
   be filled in from the readings of its neighbours; these values belong to the sensor,
   not to a point in the world.  Noise (a spurious -inf now and then) rarely lasts that
   many scans on one sonar.  (The raw history is kept by :class:`Guard`; the layer is
   given the sonars it marks.)

Contact distance (:func:`fuzzy_avoid.core.free_path.contact_distance`): how far the robot's
centre can move along a direction before a disc of R_v + ``lateral_margin`` touches a point
of an echo arc -- the arc of radius l across sonar k's cone, where its reading says the
nearest obstacle point is.  Only the sonars whose cones cross the swept path count.
+inf (no echo) counts nothing; -inf (closer than l_min), a finite reading below l_min and
NaN (unusable) are taken at the worst case, an echo on the rim at the sensor -- so a
blocked or unusable sonar ahead of the robot's centre line stops all forward motion that
would bring the rim toward it.  Echoes farther than any of these rules can look for the
command at hand are not weighed (:mod:`fuzzy_avoid.core.point_cloud`).

Near-field memory.  The 24 cones do not cover the ring completely: between two adjacent
cones lies a strip about 5 cm wide that no sonar sees, and the strips beside the heading
run almost parallel to it, so the end of a thin wall met nearly head-on can vanish into one
while the robot closes in.  The layer therefore also keeps, for ``memory_steps`` steps,
the echo arcs of every reading it was given that lay within ``memory_range`` (finite,
at least l_min), carried along with the robot's motion, and counts them like the current
ones.  What was seen near the robot a moment ago still blocks the path it was on.

The decision.  Every step's outcome is a :class:`GuardDecision`: per robot the command to
send, the command asked for, the :class:`Rule` that decided it, the speed limit the
time-to-contact rule applied and the sonars behind it -- a value, so callers never compare
floats to learn whether the layer acted.

Usable by the avoidance node (N = 1, per scan), the batch evaluation (N = 1000s) and a
learner that wants its own exploratory commands judged, through :class:`Guard` (which holds
the sonar filter of :mod:`fuzzy_avoid.core.sonar_filter`, rule 5's raw history and this
layer's per-robot state), or through the whole decision step of
:mod:`fuzzy_avoid.core.decision`::

    guard = GUARD_ON.make(1)              # GUARD_OFF.make(1): the paper's method, untouched
    view = guard.sense(raw_scan)          # (24,) REP 117 readings in, filtered scan out
    speed, steer = rule base / navigator on ``view``
    decision = guard.limit([speed], [steer])    # GuardDecision; decision[0].speed ...

Numpy only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fuzzy_avoid.core.constants import (
    L_MAX,
    L_MIN,
    SONAR_COUNT,
    TIME_STEP,
    Y2_MAX,
)
from fuzzy_avoid.core.free_path import (
    ARC_SAMPLES,
    as_scans,
    bridge_points,
    contact_distance,
    echo_arcs,
    echo_points,
)
from fuzzy_avoid.core.guard_decision import (
    INTERVENTIONS,
    RULES,
    GuardDecision,
    RobotDecision,
    Rule,
    per_robot,
    rule_codes,
)
from fuzzy_avoid.core.point_cloud import (
    Cloud,
    Contacts,
    EchoMemory,
    arcs_within,
    bits_of,
    bridges_within,
    free_side,
    join,
    sonar_mask,
)
from fuzzy_avoid.core.robots import robot_indices
from fuzzy_avoid.core.safety_params import SafetyParams
from fuzzy_avoid.core.sonar_filter import (
    FilterParams,
    PersistentBlocks,
    SonarFilter,
    motion_from_command,
    rep117_ordered,
)
from fuzzy_avoid.errors import InputError

FloatArray = NDArray[np.float64]

#: Relative and absolute slack (m) on how far the layer looks: rounding never hides a point.
_REACH_SLACK = 1e-9
#: Scans of delay the time-to-contact rule counts for the near view: its echoes are read in
#: the newest scan, but the command they limit runs a whole step before the next scan.
NEAR_DELAY_SCANS = 1


def _allowed(contact: FloatArray, p: SafetyParams, delay: float) -> FloatArray:
    return np.maximum(contact - p.stop_distance, 0.0) / (p.time_to_contact + delay)


class SafetyLayer:
    """The safety layer's per-robot state for N robots (turn side, commitment, memory).

    ``apply(ranges, speed, steer, motion)`` returns the :class:`GuardDecision` for one
    decision step: ``ranges`` the scans the command was computed from (filtered or raw),
    ``motion`` (N, 3) [dx, dy, dtheta] how the robots moved since the previous call (for
    the near-field memory; None: not at all); ``delay`` is the age of the view in seconds,
    added to the time to contact.
    """

    def __init__(self, n: int = 1, params: SafetyParams | None = None,
                 delay: float = 0.0) -> None:
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
            raise InputError(f"n must be a positive integer, got {n!r}")
        if not (math.isfinite(delay) and delay >= 0):
            raise InputError(f"delay must be a finite number >= 0 s, got {delay!r}")
        self.params = params or SafetyParams()
        self.delay = float(delay)
        self.n = int(n)
        self._side = np.zeros(self.n, dtype=np.int8)  # side of the current/last turn
        self._turning = np.zeros(self.n, dtype=bool)
        self._since = np.full(self.n, 10**9, dtype=np.int64)  # steps since the last release
        self._near_blocked = np.zeros(self.n, dtype=np.int64)  # steps the near view blocked
        self._memory = EchoMemory(self.n, self.params.memory_steps, self.params.memory_range)

    @property
    def turning(self) -> NDArray[np.bool_]:
        """Which robots are turning in place (a copy)."""
        return self._turning.copy()

    def reset(self, robots: ArrayLike | None = None) -> None:
        """Forget the state of ``robots`` (indices or a bool mask; all when None)."""
        idx = slice(None) if robots is None else robot_indices(robots, self.n)
        self._side[idx] = 0
        self._turning[idx] = False
        self._since[idx] = 10**9
        self._near_blocked[idx] = 0
        self._memory.reset(robots)

    def keep(self, robots: ArrayLike) -> None:
        """Keep only ``robots`` (indices or a bool mask), in that order."""
        idx = robot_indices(robots, self.n)
        if len(idx) == 0:
            raise InputError("keep: at least one robot must remain")
        self._side = self._side[idx].copy()
        self._turning = self._turning[idx].copy()
        self._since = self._since[idx].copy()
        self._near_blocked = self._near_blocked[idx].copy()
        self._memory.keep(idx)
        self.n = len(idx)

    def _reach(self, v_req: FloatArray, near_delay: float) -> FloatArray:
        """How far from the centre (N,) an echo can decide anything this step (m): what the
        speed limit for the request, the creep test and the release test can look at."""
        p = self.params
        horizon = np.maximum(np.abs(v_req), p.creep_speed) * (
            p.time_to_contact + max(self.delay, near_delay))
        look = np.maximum(p.stop_distance + horizon, p.stop_distance + p.release_distance)
        return p.radius + look * (1.0 + _REACH_SLACK) + _REACH_SLACK

    def apply(self, ranges: ArrayLike, speed: ArrayLike, steer: ArrayLike,
              motion: ArrayLike | None = None, near: ArrayLike | None = None,
              near_delay: float = 0.0, blind: NDArray[np.bool_] | None = None
              ) -> GuardDecision:
        """Make one step's requested commands (N,) safe (module docstring, rules 1-4).

        ``near`` (optional, (N, 24)): an unconfirmed view of the same scans that shows
        danger at once (the filter's near view, counted with a delay of ``near_delay`` s):
        it limits the speed by the same time-to-contact rule at once, and a turn in place
        ends only when it too finds the path ahead free; but it makes the robot turn in
        place only once it has left less than ``creep_speed`` for ``blocked_scans`` steps
        in a row (a single unconfirmed reading stops the robot, it does not steer it).
        ``blind`` (optional, (N, 24)): the sonars that cannot be believed (rule 5's marks,
        the caller's unusable ones), read as blocked in both.
        """
        p = self.params
        scans = as_scans(ranges)
        if scans.shape[0] != self.n:
            raise InputError(f"expected {self.n} scans, got {scans.shape[0]}")
        asked_v, asked_s = per_robot(speed, self.n), per_robot(steer, self.n)
        v_req = np.where(np.isnan(asked_v), 0.0, asked_v)
        s_req = np.where(np.isnan(asked_s), 0.0, asked_s)
        if blind is not None:
            scans = np.where(blind, -np.inf, scans)
        if motion is not None and p.memory_steps:
            self._memory.move(np.asarray(motion, dtype=np.float64))
        clean = rep117_ordered(scans)
        usable = clean >= L_MIN  # False for -inf and NaN
        reach = self._reach(v_req, near_delay)
        # the arcs that can matter, and the memory (its points lie close by anyway:
        # weighing them all costs less than sorting them out)
        conf = (join(arcs_within(clean, reach), bridges_within(clean, 2.0 * p.radius, reach)),
                self._memory.cloud())
        was_turning = self._turning
        near_clean, quick_parts = self._near_view(near, blind, scans, near_delay, reach)
        release, ahead, rows_t = self._release(conf + quick_parts)
        steer_c, back = self._commitment(s_req, release, was_turning)
        reverse = v_req < 0
        heading = np.where(reverse, steer_c + math.pi, steer_c)
        along, quick = Contacts.along(conf, heading, p.radius, quick_parts)
        limit = _allowed(along.nearest(), p, self.delay)
        blocked = limit < p.creep_speed
        if quick is not None:
            near_limit = _allowed(quick.nearest(), p, near_delay)
            limit = np.minimum(limit, near_limit)
            self._near_blocked = np.where((near_limit < p.creep_speed) & ~was_turning,
                                          self._near_blocked + 1, 0)
            if p.blocked_scans:
                blocked |= self._near_blocked >= p.blocked_scans
        else:
            self._near_blocked[:] = 0
        speed_c = np.where(reverse, -np.minimum(-v_req, limit), np.minimum(v_req, limit))
        enter = ~was_turning & blocked
        if enter.any():
            self._choose_sides(np.flatnonzero(enter), clean, near_clean, s_req)
        none = ~usable.any(axis=1)
        turning = ((was_turning & ~release) | enter) & ~none
        self._turning = turning
        out_v = np.where(turning | none, 0.0, speed_c)
        out_s = np.where(turning, self._side * p.turn_step, np.where(none, 0.0, steer_c))
        # The decision: which rule acted, and the sonars behind it.
        slowed = (limit < np.abs(v_req)) & ~turning & ~none
        bits = self._behind(slowed, enter & turning, turning, np.abs(v_req), along, quick,
                            ahead, rows_t, near_delay)
        # only now, with the contacts read: the memory is updated in place
        self._memory.add(clean, usable)
        rule = rule_codes(
            no_data=none, turning=turning, slowed=slowed, steered_back=back,
            invalid=~(np.isfinite(asked_v) & np.isfinite(asked_s)),
            clipped=np.abs(s_req) > p.max_steer,
            blind=(bits & bits_of(np.isnan(scans) | (blind if blind is not None else False)))
            != 0)
        decides = limit < np.maximum(np.abs(v_req), p.creep_speed)
        return GuardDecision(
            speed=out_v, steer=out_s, requested_speed=asked_v.copy(),
            requested_steer=asked_s.copy(), rule=rule, limit=np.where(decides, limit, np.inf),
            sonars=np.where(none[:, None], ~usable, sonar_mask(bits)), turning=turning.copy())

    def _release(self, conf: tuple[Cloud, ...]
                 ) -> tuple[NDArray[np.bool_], Contacts | None, NDArray[np.intp]]:
        """Rule 2, release first: which turning robots find the path straight ahead free
        (and those robots' contacts ahead, and which they are; no rotation needed)."""
        p = self.params
        rows_t = np.flatnonzero(self._turning)
        release = np.zeros(self.n, dtype=bool)
        ahead = None
        if rows_t.size:
            ahead = Contacts.ahead([c.take(rows_t) for c in conf], p.radius)
            release[rows_t] = ahead.nearest() - p.stop_distance >= p.release_distance
        self._since = np.where(release, 0, self._since + 1)
        return release, ahead, rows_t

    def _commitment(self, s_req: FloatArray, release: NDArray[np.bool_],
                    was_turning: NDArray[np.bool_]) -> tuple[FloatArray, NDArray[np.bool_]]:
        """Rules 4 and 2's commitment: the steering clipped, and from a release on not back
        toward the escaped side (and where that held it)."""
        p = self.params
        steer_c = np.clip(s_req, -p.max_steer, p.max_steer)
        hold = ((release | ~was_turning) & (self._since < p.commit_steps) & (self._side != 0))
        back = hold & (steer_c * self._side < 0)
        return np.where(back, 0.0, steer_c), back

    def _near_view(self, near: ArrayLike | None, blind: NDArray[np.bool_] | None,
                   scans: FloatArray, near_delay: float, reach: FloatArray
                   ) -> tuple[FloatArray | None, tuple[Cloud, ...]]:
        """The near view (REP 117 ordered) and its arcs and bridges within reach; none when
        there is no near view, or when it equals the confirmed one while its delay is the
        shorter (its points are then the confirmed ones: nothing can change)."""
        if near is None:
            return None, ()
        quick = as_scans(near) if blind is None else np.where(blind, -np.inf, as_scans(near))
        if near_delay <= self.delay and np.array_equal(quick, scans, equal_nan=True):
            return None, ()
        quick_clean = rep117_ordered(quick)
        return quick_clean, (arcs_within(quick_clean, reach),
                             bridges_within(quick_clean, 2.0 * self.params.radius, reach))

    def _choose_sides(self, idx: NDArray[np.intp], clean: FloatArray,
                      near: FloatArray | None, s_req: FloatArray) -> None:
        """Rule 2 on entry: the side to turn to for the robots ``idx`` entering a turn, from
        every point they have (full rings of both views, memory), or the side they turned
        before."""
        p = self.params
        remembered = (self._since[idx] < p.side_memory_steps) & (self._side[idx] != 0)
        parts = [echo_points(clean[idx]), bridge_points(clean[idx], 2.0 * p.radius),
                 self._memory.cloud(idx).points]
        if near is not None:
            parts += [echo_points(near[idx]), bridge_points(near[idx], 2.0 * p.radius)]
        everything = np.concatenate(parts, axis=1)
        side = free_side(everything, p.radius, p.stop_distance + p.release_distance,
                         s_req[idx])
        self._side[idx] = np.where(remembered, self._side[idx], side)

    def _behind(self, slowed: NDArray[np.bool_], entered: NDArray[np.bool_],
                turning: NDArray[np.bool_], speed: FloatArray, along: Contacts,
                quick: Contacts | None, ahead: Contacts | None,
                ahead_rows: NDArray[np.intp], near_delay: float) -> NDArray[np.int32]:
        """The sonar bits (N,) behind each robot's decision: the points that cut the speed
        below the request, made the front count as blocked, or keep the path ahead shut."""
        p = self.params
        bits = np.zeros(self.n, dtype=np.int32)
        rows = np.flatnonzero(slowed)
        if rows.size:
            below = speed[rows][:, None]
            bits[rows] = along.bits(rows, lambda s: _allowed(s, p, self.delay) < below)
            if quick is not None:
                bits[rows] |= quick.bits(rows, lambda s: _allowed(s, p, near_delay) < below)
        rows = np.flatnonzero(entered)
        if rows.size:
            bits[rows] |= along.bits(rows, lambda s: _allowed(s, p, self.delay)
                                     < p.creep_speed)
            if quick is not None:
                bits[rows] |= quick.bits(rows, lambda s: _allowed(s, p, near_delay)
                                         < p.creep_speed)
        if ahead is not None:  # the robots that were turning, in that order
            stuck = ahead.bits(None, lambda s: np.maximum(s, 0.0) - p.stop_distance
                               < p.release_distance)
            bits[ahead_rows] |= np.where(turning[ahead_rows], stuck, 0)
        return bits


class Guard:
    """The sonar filter and the safety layer around any controller, for N robots.

    Per decision step::

        view = guard.sense(raw)                       # filtered scan for the controller
        speed, steer = controller / navigator (view)
        decision = guard.limit(speed, steer)          # GuardDecision: the safe command

    ``sense`` keeps the filter's majority-median view and its near view of the same scan
    for ``limit`` (the views whose delays the time-to-contact rule counts) and returns the
    smoothed view for the controller and the navigator
    (:mod:`fuzzy_avoid.core.sonar_filter`); it also counts the raw scan for rule 5.  The
    robot's motion since the previous scan, which the filter and the near-field memory
    compensate, is taken to be the command ``limit`` returned last (eq. 19: turn by y2,
    then move v dT), unless ``sense`` is given it (e.g. from odometry).  ``sense`` may
    also be told which sonars cannot be used at all (``unusable``: stale, stamped in the
    future, fed by two publishers -- what only the caller knows): their readings are
    dropped (NaN), they count as blocked wherever they look (a blind front is a blocked
    front), and a robot with none left is stopped (``stale_data``).  ``limit`` judges
    whatever command it is given -- a controller's, a navigator's, a learner's
    exploratory one -- once per sensed scan; ``hold`` marks the robots whose caller wants
    them stopped (``navigation_stop``: never a turn in place).  Free space needs
    confirmation: for the first ``clear_scans`` scans after the start or a reset no robot
    moves (``confirming``; a turn in place may go on).  ``filter_params=None`` reads raw
    scans, ``safety=None`` passes commands through unchanged: with both None the guard
    does nothing but stop a robot whose sonars are all unusable (the paper's method as
    published).
    """

    def __init__(self, n: int = 1, *, filter_params: FilterParams | None = None,
                 safety: SafetyParams | None = None) -> None:
        self.n = int(n)
        self.filter = SonarFilter(n, filter_params) if filter_params is not None else None
        delay = self.filter.delay if self.filter is not None else 0.0
        self.safety = SafetyLayer(n, safety, delay) if safety is not None else None
        self._last_steer = np.zeros(self.n)
        self._last_speed = np.zeros(self.n)
        self._motion: FloatArray | None = None
        self._view: FloatArray | None = None
        self._near: FloatArray | None = None
        self._unusable: NDArray[np.bool_] | None = None
        self._blocks = PersistentBlocks(
            n, safety.blocked_scans if safety is not None else 0,
            safety.blocked_window if safety is not None else None)

    @classmethod
    def default(cls, n: int = 1) -> Guard:
        """Filter and safety layer with their default parameters."""
        return cls(n, filter_params=FilterParams(), safety=SafetyParams())

    @property
    def enabled(self) -> bool:
        """Whether the guard filters or limits anything."""
        return self.filter is not None or self.safety is not None

    @property
    def time_step(self) -> float:
        """The scan period dT (s) the filter and the layer assume."""
        if self.filter is not None:
            return self.filter.params.time_step
        return self.safety.params.time_step if self.safety is not None else TIME_STEP

    @property
    def clear_scans(self) -> int:
        """Scans after a start or reset before any robot may move (0 without a filter)."""
        if self.filter is None or self.safety is None:
            return 0
        return self.filter.params.near_votes

    def sense(self, ranges: ArrayLike, motion: ArrayLike | None = None,
              unusable: ArrayLike | None = None) -> FloatArray:
        """The scan the controller and the navigator should decide on (N, 24) or (24,):
        the filter's smoothed view (or the raw scan without a filter).

        ``motion`` (N, 3) [dx, dy, dtheta]: how the robots moved since the previous scan
        (e.g. from odometry); None: as the last command from :meth:`limit` moves them.
        ``unusable`` (N, 24) bool: sonars whose readings must not be used (class
        docstring); None: all can be.
        """
        raw = np.asarray(ranges, dtype=np.float64)
        self._unusable = None
        if unusable is not None:
            bad = np.broadcast_to(np.asarray(unusable, dtype=bool).reshape(-1, SONAR_COUNT),
                                  (self.n, SONAR_COUNT))
            if bad.any():
                self._unusable = bad.copy()
                raw = np.where(bad.reshape(raw.shape), np.nan, raw)
        if not self.enabled:  # the paper's method: nothing to filter, nothing to move
            self._view = raw
            return self._view
        if motion is None:
            step = self.filter.params.time_step if self.filter is not None else TIME_STEP
            motion = motion_from_command(self._last_speed, self._last_steer, step)
        self._motion = np.asarray(motion, dtype=np.float64)
        self._blocks.update(raw)
        if self.filter is None:
            self._view = raw
            return self._view
        self._view = self.filter.update(raw, self._motion)
        self._near = self.filter.near
        return self.filter.smoothed

    def limit(self, speed: ArrayLike, steer: ArrayLike,
              hold: ArrayLike | None = None) -> GuardDecision:
        """The guard's decision on the commands (speed m/s, steer rad per step), each (N,),
        for the scan last given to :meth:`sense`; ``hold`` (N,) bool: robots to stop."""
        if self.safety is None:
            decision = GuardDecision.passed(speed, steer)
        else:
            if self._view is None:
                raise InputError("limit: no scan (call sense first)")
            blind = self._blocks.marked()
            if self._unusable is not None:
                blind = self._unusable if blind is None else blind | self._unusable
            delay = NEAR_DELAY_SCANS * self.time_step
            decision = self.safety.apply(self._view, speed, steer, self._motion, self._near,
                                         delay, blind)
            self._motion = None
            confirming = self._blocks.seen < self.clear_scans
            decision = decision.overruled(confirming, Rule.CONFIRMING, keep_steer=True)
        if hold is not None:
            decision = decision.stopped(per_robot(hold, len(decision), bool))
        if self._unusable is not None:
            dead = self._unusable.all(axis=1)
            decision = decision.overruled(dead, Rule.STALE_DATA, sonars=self._unusable)
        self._last_steer = np.clip(_nan_to_zero(per_robot(decision.steer, self.n)),
                                   -Y2_MAX, Y2_MAX)
        self._last_speed = np.clip(_nan_to_zero(per_robot(decision.speed, self.n)),
                                   -L_MAX, L_MAX)
        return decision

    def reset(self, robots: ArrayLike | None = None) -> None:
        """Forget filter history and turn state (all robots, or ``robots``): the next
        ``clear_scans`` scans confirm free space again."""
        if self.filter is not None:
            self.filter.reset(robots)
        if self.safety is not None:
            self.safety.reset(robots)
        self._blocks.reset(robots)
        idx = slice(None) if robots is None else robot_indices(robots, self.n)
        self._last_steer[idx] = 0.0
        self._last_speed[idx] = 0.0

    def keep(self, robots: ArrayLike) -> None:
        """Keep only ``robots`` (indices or a bool mask), in that order."""
        idx = robot_indices(robots, self.n)
        if self.filter is not None:
            self.filter.keep(idx)
        if self.safety is not None:
            self.safety.keep(idx)
        self._blocks.keep(idx)
        self._last_steer = self._last_steer[idx].copy()
        self._last_speed = self._last_speed[idx].copy()
        self.n = len(idx)


@dataclass(frozen=True)
class GuardConfig:
    """What a :class:`Guard` holds: the filter's and the safety layer's parameters.

    ``None`` switches a part off; :data:`GUARD_OFF` (both off) is the paper's method as
    published, :data:`GUARD_ON` (both at their defaults) the shipped one.
    """

    filter: FilterParams | None = field(default_factory=FilterParams)
    safety: SafetyParams | None = field(default_factory=SafetyParams)

    @property
    def enabled(self) -> bool:
        """Whether anything is switched on."""
        return self.filter is not None or self.safety is not None

    def make(self, n: int = 1) -> Guard:
        """A fresh guard for ``n`` robots."""
        return Guard(n, filter_params=self.filter, safety=self.safety)

    def describe(self) -> str:
        """One line for reports: which parts are on."""
        parts = []
        if self.filter is not None:
            parts.append(f"sonar filter ({self.filter.window} scans, motion-compensated)")
        if self.safety is not None:
            parts.append(f"safety layer (time to contact >= {self.safety.time_to_contact:g} s "
                         "+ filter delay)")
        return " + ".join(parts) if parts else "off (raw readings, no safety layer)"


#: Filter and safety layer off: the paper's method as published (``--no-safety``).
GUARD_OFF = GuardConfig(filter=None, safety=None)
#: Filter and safety layer at their defaults.
GUARD_ON = GuardConfig()


def _nan_to_zero(x: ArrayLike) -> FloatArray:
    a = np.asarray(x, dtype=np.float64)
    return np.where(np.isnan(a), 0.0, a).reshape(-1)


__all__ = [
    "ARC_SAMPLES",
    "GUARD_OFF",
    "GUARD_ON",
    "INTERVENTIONS",
    "RULES",
    "Guard",
    "GuardConfig",
    "GuardDecision",
    "RobotDecision",
    "Rule",
    "SafetyLayer",
    "SafetyParams",
    "contact_distance",
    "echo_arcs",
    "free_side",
]
