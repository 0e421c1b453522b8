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
   many scans on one sonar.

Contact distance (:func:`fuzzy_avoid.core.free_path.contact_distance`): how far the robot's
centre can move along a direction before a disc of R_v + ``lateral_margin`` touches a point
of an echo arc -- the arc of radius l across sonar k's cone, where its reading says the
nearest obstacle point is.  Only the sonars whose cones cross the swept path count.
+inf (no echo) counts nothing; -inf (closer than l_min), a finite reading below l_min and
NaN (unusable) are taken at the worst case, an echo on the rim at the sensor -- so a
blocked or unusable sonar ahead of the robot's centre line stops all forward motion that
would bring the rim toward it.

Near-field memory.  The 24 cones do not cover the ring completely: between two adjacent
cones lies a strip about 5 cm wide that no sonar sees, and the strips beside the heading
run almost parallel to it, so the end of a thin wall met nearly head-on can vanish into one
while the robot closes in.  The layer therefore also keeps, for ``memory_steps`` steps,
the echo arcs of every reading it was given that lay within ``memory_range`` (finite,
at least l_min), carried along with the robot's motion, and counts them like the current
ones.  What was seen near the robot a moment ago still blocks the path it was on.

Usable by the avoidance node (N = 1, per scan) and by the batch evaluation (N = 1000s)
through :class:`Guard`, which holds the sonar filter (:mod:`fuzzy_avoid.core.sonar_filter`) and
the per-robot state of this layer (turn side, commitment, near-field memory) with
``reset()``::

    guard = GUARD_ON.make(1)          # GUARD_OFF.make(1): the paper's method, untouched
    view = guard.sense(raw_scan)      # (24,) REP 117 readings in, filtered scan out
    speed, steer = rule base / navigator on ``view``
    speed, steer = guard.limit([speed], [steer])   # (1,) arrays: the command to send

Numpy only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fuzzy_avoid.core.constants import L_MAX, L_MIN, ROBOT_RADIUS, TIME_STEP, Y2_MAX
from fuzzy_avoid.core.free_path import (
    ARC_SAMPLES,
    as_scans,
    bridge_points,
    contact_distance,
    echo_arcs,
    echo_points,
    points_contact,
)
from fuzzy_avoid.core.robots import robot_indices
from fuzzy_avoid.core.sonar_filter import (
    FAST_VOTES,
    FilterParams,
    SonarFilter,
    motion_from_command,
    rep117_ordered,
)

FloatArray = NDArray[np.float64]

#: Echo arc points per scan (24 sonars x ARC_SAMPLES).
SONAR_POINTS = 24 * ARC_SAMPLES
#: Candidate headings (rad, base_link) for choosing the freer side: 15deg .. 180deg.
_SIDE_STEPS = np.deg2rad(np.arange(15.0, 181.0, 15.0))


@dataclass(frozen=True)
class SafetyParams:
    """Parameters of the safety layer (SI units; see the module docstring).

    ``time_to_contact`` (s): the smallest time to contact allowed for a move (the filter's
    delay is added to it); ``stop_distance`` (m): contact distance that is never used up;
    ``lateral_margin`` (m): added to R_v for the swept path; ``creep_speed`` (m/s): below
    this allowed speed the robot counts as blocked and turns in place; ``turn_step`` (rad
    per step): the turn in place; ``release_distance`` (m): free path straight ahead
    (beyond ``stop_distance``) that ends the turn; ``commit_steps``: steps after a
    release without steering back toward the escaped side; ``side_memory_steps``: a new
    block within this many steps of a release turns the same way; ``memory_steps`` and
    ``memory_range`` (m): how long and how near echoes are remembered (0 steps: no
    memory); ``blocked_scans``: raw scans in a row after which a blocked or unusable
    sonar counts as blocked whatever the filter says (rule 5; 0: never);
    ``max_steer`` (rad per step): the turn limit; ``time_step`` (s): dT.
    """

    time_to_contact: float = 1.0
    stop_distance: float = 0.05
    lateral_margin: float = 0.02
    creep_speed: float = 0.02
    turn_step: float = math.radians(30.0)
    release_distance: float = 0.30
    commit_steps: int = 4
    side_memory_steps: int = 20
    memory_steps: int = 6
    memory_range: float = 0.6
    blocked_scans: int = 3
    max_steer: float = Y2_MAX
    time_step: float = TIME_STEP

    def __post_init__(self) -> None:
        for name in ("time_to_contact", "time_step", "max_steer", "turn_step"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be a finite number > 0, got {v!r}")
        for name in ("stop_distance", "lateral_margin", "creep_speed", "release_distance",
                     "memory_range"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"{name} must be a finite number >= 0, got {v!r}")
        if self.turn_step > self.max_steer + 1e-12:
            raise ValueError(f"turn_step {self.turn_step} exceeds max_steer {self.max_steer}")
        if self.max_steer > Y2_MAX + 1e-12:
            raise ValueError(f"max_steer must be <= {Y2_MAX:.4f} rad (30deg per step)")
        for name in ("commit_steps", "side_memory_steps", "memory_steps", "blocked_scans"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 0:
                raise ValueError(f"{name} must be an integer >= 0, got {v!r}")

    @property
    def radius(self) -> float:
        """Half width of the swept path (m): R_v + lateral_margin."""
        return ROBOT_RADIUS + self.lateral_margin


def all_unusable(ranges: ArrayLike) -> NDArray[np.bool_]:
    """True (N,) where no sonar has a usable reading at or beyond l_min (all -inf/NaN)."""
    raw = rep117_ordered(as_scans(ranges))
    return ~(raw >= L_MIN).any(axis=1)


def speed_limit(ranges: ArrayLike, steer: ArrayLike, params: SafetyParams | None = None,
                delay: float = 0.0, reverse: ArrayLike | bool = False) -> FloatArray:
    """The largest speed (N,) the time-to-contact rule allows for a move after turning
    by ``steer`` (forward, or backward where ``reverse``): max(0, s - stop) / (T + delay).

    Stateless (no near-field memory): what one scan alone allows.
    """
    p = params or SafetyParams()
    st = np.asarray(steer, dtype=np.float64).reshape(-1)
    back = np.broadcast_to(np.asarray(reverse, dtype=bool), st.shape)
    s = contact_distance(ranges, np.where(back, st + math.pi, st), p.radius)
    return _allowed(s, p, delay)


def _allowed(contact: FloatArray, p: SafetyParams, delay: float) -> FloatArray:
    return np.maximum(contact - p.stop_distance, 0.0) / (p.time_to_contact + delay)


def free_side(points: ArrayLike, params: SafetyParams | None = None,
              prefer: ArrayLike | None = None) -> NDArray[np.int8]:
    """The freer side (N,) to turn to: +1 left (CCW), -1 right, for obstacle ``points``
    (N, P) complex in base_link (:func:`fuzzy_avoid.core.free_path.echo_points` of a scan).

    Per side, the smallest turn (15deg steps up to 180deg) to a direction whose contact
    distance exceeds stop + release distance; the side with the smaller such turn wins; if
    neither side has one, the side with the longer free distance.  Ties go to the sign of
    ``prefer`` (the requested steering), then to the left.
    """
    p = params or SafetyParams()
    pts = np.asarray(points)
    n = pts.shape[0]
    k = len(_SIDE_STEPS)
    dirs = np.concatenate([_SIDE_STEPS, -_SIDE_STEPS])[None, :].repeat(n, axis=0)
    s = np.minimum(points_contact(pts, dirs, p.radius), 10.0 * L_MAX)
    left, right = s[:, :k], s[:, k:]
    need = p.stop_distance + p.release_distance
    big = k + 1

    def first_free(side: FloatArray) -> NDArray[np.intp]:
        ok = side >= need
        return np.where(ok.any(axis=1), ok.argmax(axis=1), big)

    fl, fr = first_free(left), first_free(right)
    score = np.where(fl != fr, np.sign(fr - fl), np.sign(left.max(axis=1) - right.max(axis=1)))
    pref = np.zeros(n) if prefer is None else np.sign(
        np.nan_to_num(np.asarray(prefer, dtype=np.float64).reshape(-1)))
    score = np.where(score == 0, pref, score)
    return np.where(score < 0, -1, 1).astype(np.int8)


def near_points(ranges: ArrayLike, near: float) -> NDArray[np.complex128]:
    """The echo arc points (N, 24 * ARC_SAMPLES) of finite readings in [l_min, near]; NaN
    elsewhere (what the near-field memory keeps)."""
    scans = rep117_ordered(as_scans(ranges))
    keep = (scans >= L_MIN) & (scans <= near)
    pts = echo_points(scans)
    return np.where(np.repeat(keep, ARC_SAMPLES, axis=1), pts, np.nan + 0j)


@dataclass(frozen=True)
class SafeCommand:
    """The safety layer's output for N robots (arrays of shape (N,)).

    ``speed`` (m/s) and ``steer`` (rad per step) go to the robot; ``limit`` is the speed
    the time-to-contact rule allowed for the requested steering; ``turning`` where the
    layer turns in place (blocked); ``limited`` where it changed the requested command.
    """

    speed: FloatArray
    steer: FloatArray
    limit: FloatArray
    turning: NDArray[np.bool_]
    limited: NDArray[np.bool_]


class SafetyLayer:
    """The safety layer's per-robot state for N robots (turn side, commitment, memory).

    ``apply(ranges, speed, steer, motion)`` returns the :class:`SafeCommand` for one
    decision step: ``ranges`` the scans the command was computed from (filtered or raw),
    ``motion`` (N, 3) [dx, dy, dtheta] how the robots moved since the previous call (for
    the near-field memory; None: not at all); ``delay`` is the age of the view in seconds,
    added to the time to contact.
    """

    def __init__(self, n: int = 1, params: SafetyParams | None = None,
                 delay: float = 0.0) -> None:
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
            raise ValueError(f"n must be a positive integer, got {n!r}")
        if not (math.isfinite(delay) and delay >= 0):
            raise ValueError(f"delay must be a finite number >= 0 s, got {delay!r}")
        self.params = params or SafetyParams()
        self.delay = float(delay)
        self.n = int(n)
        self._side = np.zeros(self.n, dtype=np.int8)  # side of the current/last turn
        self._turning = np.zeros(self.n, dtype=bool)
        self._since = np.full(self.n, 10**9, dtype=np.int64)  # steps since the last release
        points = SONAR_POINTS * self.params.memory_steps
        self._memory = np.full((self.n, points), np.nan + 0j)  # newest scan first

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
        self._memory[idx] = np.nan

    def keep(self, robots: ArrayLike) -> None:
        """Keep only ``robots`` (indices or a bool mask), in that order."""
        idx = robot_indices(robots, self.n)
        if len(idx) == 0:
            raise ValueError("keep: at least one robot must remain")
        self._side = self._side[idx].copy()
        self._turning = self._turning[idx].copy()
        self._since = self._since[idx].copy()
        self._memory = self._memory[idx].copy()
        self.n = len(idx)

    def apply(self, ranges: ArrayLike, speed: ArrayLike, steer: ArrayLike,
              motion: ArrayLike | None = None, fast: ArrayLike | None = None,
              fast_delay: float = 0.0) -> SafeCommand:
        """Make one step's requested commands (N,) safe (module docstring, rules 1-4).

        ``fast`` (optional, (N, 24)): a quicker but less confirmed view of the same scans
        (the filter's fast view, delay ``fast_delay`` s): it limits the speed by the same
        time-to-contact rule, but only the confirmed ``ranges`` make the robot turn in
        place -- a reading not yet confirmed may stop the robot, never steer it.
        """
        p = self.params
        scans = as_scans(ranges)
        if scans.shape[0] != self.n:
            raise ValueError(f"expected {self.n} scans, got {scans.shape[0]}")
        v_req = np.broadcast_to(_nan_to_zero(speed), (self.n,))
        s_req = np.broadcast_to(_nan_to_zero(steer), (self.n,))
        if motion is not None and p.memory_steps:
            self._move(np.asarray(motion, dtype=np.float64))
        clean = rep117_ordered(scans)
        usable = clean >= L_MIN  # False for -inf and NaN
        now = echo_points(clean)
        parts = [now, bridge_points(clean, 2.0 * p.radius)]
        if p.memory_steps:
            parts.append(self._memory)
        points = np.concatenate(parts, axis=1)
        # Rule 2, release first: a turn ends once the path straight ahead is free.
        ahead = points_contact(points, np.zeros(self.n), p.radius) - p.stop_distance
        release = self._turning & (ahead >= p.release_distance)
        self._since = np.where(release, 0, self._since + 1)
        # Commitment from the release on: no steering back toward the escaped side.
        steer_c = np.clip(s_req, -p.max_steer, p.max_steer)
        hold = ((release | ~self._turning) & (self._since < p.commit_steps)
                & (self._side != 0))
        steer_c = np.where(hold & (steer_c * self._side < 0), 0.0, steer_c)
        reverse = v_req < 0
        heading = np.where(reverse, steer_c + math.pi, steer_c)
        limit = _allowed(points_contact(points, heading, p.radius), p, self.delay)
        blocked = limit < p.creep_speed
        if fast is not None:
            quick = as_scans(fast)
            quick_pts = np.concatenate([echo_points(quick), bridge_points(quick, 2.0 * p.radius)],
                                       axis=1)
            limit = np.minimum(limit, _allowed(points_contact(quick_pts, heading, p.radius), p,
                                               fast_delay))
        speed_c = np.where(reverse, -np.minimum(-v_req, limit), np.minimum(v_req, limit))
        still = self._turning & ~release
        enter = ~self._turning & blocked
        if enter.any():
            idx = np.flatnonzero(enter)
            remembered = (self._since[idx] < p.side_memory_steps) & (self._side[idx] != 0)
            side = free_side(points[idx], p, s_req[idx])
            self._side[idx] = np.where(remembered, self._side[idx], side)
        turning = still | enter
        none = ~usable.any(axis=1)
        turning &= ~none
        self._turning = turning
        if p.memory_steps:
            near = np.repeat(usable & (clean <= p.memory_range), ARC_SAMPLES, axis=1)
            self._memory = np.concatenate(
                [np.where(near, now, np.nan + 0j), self._memory[:, :-SONAR_POINTS]], axis=1)
        out_v = np.where(turning | none, 0.0, speed_c)
        out_s = np.where(turning, self._side * p.turn_step, np.where(none, 0.0, steer_c))
        limited = (np.abs(out_v - v_req) > 1e-12) | (np.abs(out_s - s_req) > 1e-12)
        return SafeCommand(speed=out_v, steer=out_s, limit=limit, turning=turning.copy(),
                           limited=limited)

    def _move(self, motion: FloatArray) -> None:
        m = _nan_to_zero(np.broadcast_to(motion.reshape(-1, 3), (self.n, 3)))
        shift = m[:, 0] + 1j * m[:, 1]
        self._memory = (self._memory - shift[:, None]) * np.exp(-1j * m[:, 2])[:, None]


class Guard:
    """The sonar filter and the safety layer around any controller, for N robots.

    Per decision step::

        view = guard.sense(raw)                      # filtered scan for the controller
        speed, steer = controller / navigator (view)
        speed, steer = guard.limit(speed, steer)     # safe command

    ``sense`` keeps the filter's majority-median view of the same scan for ``limit`` (the
    view whose delay the time-to-contact rule counts) and returns the smoothed view for
    the controller and the navigator (:mod:`fuzzy_avoid.core.sonar_filter`).  The robot's
    motion since the previous scan, which the filter and the near-field memory
    compensate, is taken to be the command ``limit`` returned last (eq. 19: turn by y2,
    then move v dT), unless ``sense`` is given it (e.g. from odometry).
    ``filter_params=None`` reads raw scans, ``safety=None`` passes commands through
    unchanged: with both None the guard does nothing (the paper's method as published).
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
        self._fast: FloatArray | None = None
        # rule 5: which sonars read blocked/unusable in each of the last blocked_scans scans
        persist = safety.blocked_scans if safety is not None else 0
        self._bad = np.zeros((persist, self.n, 24), dtype=bool)
        self._bad_seen = np.zeros(self.n, dtype=np.int64)

    @classmethod
    def default(cls, n: int = 1) -> Guard:
        """Filter and safety layer with their default parameters."""
        return cls(n, filter_params=FilterParams(), safety=SafetyParams())

    @property
    def enabled(self) -> bool:
        """Whether the guard filters or limits anything."""
        return self.filter is not None or self.safety is not None

    def sense(self, ranges: ArrayLike, motion: ArrayLike | None = None) -> FloatArray:
        """The scan the controller and the navigator should decide on (N, 24) or (24,):
        the filter's smoothed view (or the raw scan without a filter).

        ``motion`` (N, 3) [dx, dy, dtheta]: how the robots moved since the previous scan
        (e.g. from odometry); None: as the last command from :meth:`limit` moves them.
        """
        if motion is None:
            step = self.filter.params.time_step if self.filter is not None else TIME_STEP
            motion = motion_from_command(self._last_speed, self._last_steer, step)
        self._motion = np.asarray(motion, dtype=np.float64)
        if len(self._bad):
            raw = rep117_ordered(as_scans(ranges))
            self._bad = np.roll(self._bad, 1, axis=0)
            self._bad[0] = ~(raw >= L_MIN)  # -inf, below l_min, NaN
            self._bad_seen += 1
        if self.filter is None:
            self._view = np.asarray(ranges, dtype=np.float64)
            return self._view
        self._view = self.filter.update(ranges, self._motion)
        self._fast = self.filter.fast
        return self.filter.smoothed

    @property
    def safety_view(self) -> FloatArray | None:
        """The majority-median view of the last sensed scan (what :meth:`limit` reads)."""
        return self._view

    def limit(self, speed: ArrayLike, steer: ArrayLike, ranges: ArrayLike | None = None
              ) -> tuple[FloatArray, FloatArray]:
        """The safe command (speed m/s, steer rad per step), each (N,).

        ``ranges``: the scan to judge the command by; None (the normal use): the safety
        view of the scan last given to :meth:`sense`.
        """
        if self.safety is None:
            v = np.asarray(speed, dtype=np.float64).reshape(-1)
            s = np.asarray(steer, dtype=np.float64).reshape(-1)
        else:
            view = ranges if ranges is not None else self._view
            if view is None:
                raise ValueError("limit: no scan (call sense first, or give ranges)")
            fast = self._fast if ranges is None else None
            if ranges is None and len(self._bad):
                lasting = self._bad.all(axis=0) & (self._bad_seen >= len(self._bad))[:, None]
                view = np.where(lasting, -np.inf, as_scans(view))
                if fast is not None:
                    fast = np.where(lasting, -np.inf, fast)
            delay = ((FAST_VOTES - 1) // 2) * (self.filter.params.time_step if self.filter
                                               is not None else TIME_STEP)
            cmd = self.safety.apply(view, speed, steer, self._motion, fast, delay)
            self._motion = None
            v, s = cmd.speed, cmd.steer
        self._last_steer = np.broadcast_to(np.clip(_nan_to_zero(s), -Y2_MAX, Y2_MAX),
                                           (self.n,)).copy()
        self._last_speed = np.broadcast_to(np.clip(_nan_to_zero(v), -L_MAX, L_MAX),
                                           (self.n,)).copy()
        return v, s

    def reset(self, robots: ArrayLike | None = None) -> None:
        """Forget filter history and turn state (all robots, or ``robots``)."""
        if self.filter is not None:
            self.filter.reset(robots)
        if self.safety is not None:
            self.safety.reset(robots)
        idx = slice(None) if robots is None else robot_indices(robots, self.n)
        self._bad[:, idx] = False
        self._bad_seen[idx] = 0
        self._last_steer[idx] = 0.0
        self._last_speed[idx] = 0.0

    def keep(self, robots: ArrayLike) -> None:
        """Keep only ``robots`` (indices or a bool mask), in that order."""
        idx = robot_indices(robots, self.n)
        if self.filter is not None:
            self.filter.keep(idx)
        if self.safety is not None:
            self.safety.keep(idx)
        self._last_steer = self._last_steer[idx].copy()
        self._last_speed = self._last_speed[idx].copy()
        self._bad = self._bad[:, idx].copy()
        self._bad_seen = self._bad_seen[idx].copy()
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
    return np.where(np.isnan(a), 0.0, a).reshape(-1) if a.ndim < 2 else np.where(
        np.isnan(a), 0.0, a)


__all__ = [
    "ARC_SAMPLES",
    "GUARD_OFF",
    "GUARD_ON",
    "Guard",
    "GuardConfig",
    "SafeCommand",
    "SafetyLayer",
    "SafetyParams",
    "all_unusable",
    "contact_distance",
    "echo_arcs",
    "free_side",
    "near_points",
    "speed_limit",
]
