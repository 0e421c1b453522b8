"""Goal seeking fused with the learned obstacle avoidance (paper §VI; ROS-free, vectorised).

The paper evaluates its rule base inside "the fuzzy navigator proposed in [18]" with the
behaviour fusion of [27]; neither is in the text.  This module is our version, the one
docs/design.md fixes in outline.  Everything works on N robots at once (arrays with a leading
axis N), so the batch evaluation and the ``avoidance`` node run the same code (the node
with N = 1).

The rule, per robot and decision step (all angles in ``base_link``, radians):

1. **Goal bearing and distance.**  phi = wrap(atan2(g_y - y, g_x - x) - theta) in
   (-pi, pi], D = |g - p|.
2. **Goal seeking** steers straight at the goal: y2_goal = clip(phi, -30°, +30°).  With
   eq. (19) (turn first, then move) the robot heads exactly at the goal whenever
   |phi| <= 30°.
3. **Free distance along the goal direction**: d_g = R_v + the contact distance of the
   robot's own disc moving along phi (:func:`fuzzy_avoid.core.free_path.contact_distance`):
   only the sonars whose cones reach that path count, each at the point of its echo arc
   nearest the path -- far out that is the sonar whose cone holds phi and its neighbours
   (the old *dynamic sensor group*, :func:`goal_group`), close by more of the ring, from
   all 24 sonars so a goal behind the robot uses the rear ones.  A blocked (-inf) or
   unusable (NaN) sonar ahead counts as an echo on the rim; d_g is clipped to
   [d_min, d_max] like eq. (1).  The scan is the filtered one
   (:mod:`fuzzy_avoid.core.sonar_filter`) wherever a filter is kept, so no single raw reading
   decides the fusion.
4. **Fusion weight** of goal seeking, from how far the goal direction is free compared with
   the distance to the goal, capped at a look-ahead H = 1.5 m (an obstacle farther along the
   goal direction than that is no reason to leave it yet): rho = d_g / min(D, H) and

       w = clip((rho - rho_near) / (rho_far - rho_near), 0, 1),  rho_near = 0.3, rho_far = 0.7.

   The goal direction free for 0.7 of the way to the goal (or to the look-ahead) gives
   w = 1: pure goal seeking; an obstacle at less than 0.3 of it gives w = 0: pure
   avoidance; in between the weight moves linearly.  H, rho_near and rho_far were chosen by
   a sweep (H in {1.2, 1.5, 1.8, 2.3} m, rho_near in {0.2 .. 0.5}, rho_far in
   {0.6 .. 1.0}) on ten random courses of 4-9 circles with two different avoidance
   modules (a hand-written rule base and the potential field of
   :mod:`fuzzy_avoid.experiments.baselines`): these values reached every goal without collision with
   the shortest paths; a longer look-ahead made detours longer, a shorter one or a lower
   ramp caused collisions.
   **Near-field safety.**  The three-sonar wedge is narrow close to the robot (at 0.3 m it
   spans less than the robot's width), so an obstacle beside the path can slip past it
   while goal seeking alone drives the robot along it.  Therefore the weight is also capped
   by the free distance d_c of the robot-wide corridor (half width c = R_v + 0.1 m) along
   the goal direction and along the direction goal seeking moves the robot this step
   (phi clipped to ±30°): every echo whose cone comes within c of the corridor's axis
   blocks it at its along-axis distance (the smallest the cone allows); NaN counts as an
   echo at l_min, +inf as no echo.  The cap is 0 for d_c <= 0.15 m and 1 for d_c >= 0.45 m,
   linear in between: w = min(w, clip((d_c - 0.15) / 0.30, 0, 1)).  (In the same sweep
   plus the ten shipped courses this removed collisions of all three modules tried, at a
   path length within a percent or two.)
5. **Fused command.**  Steering y2 = w y2_goal + (1 - w) y2_avoid.  Speed comes from the
   avoidance module (its learned speed centres say how fast is safe near obstacles), limited
   near the goal so the robot does not overshoot: v = min(v_avoid, D / dT).
6. **Arrival.**  D <= goal_tolerance: the command is (0, 0) and the robot is reported as
   arrived.

``navigate`` is a pure function of its inputs; :class:`Navigator` only carries parameters.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fuzzy_avoid.core.angles import wrap_angle
from fuzzy_avoid.core.constants import (
    D_MAX,
    D_MIN,
    L_MIN,
    ROBOT_RADIUS,
    SONAR_COUNT,
    SONAR_FOV,
    TIME_STEP,
    Y2_MAX,
    Y2_MIN,
)
from fuzzy_avoid.core.free_path import contact_distance
from fuzzy_avoid.core.sensing import SONAR_ANGLES, clean_ranges
from fuzzy_avoid.errors import InputError

FloatArray = NDArray[np.float64]

#: Default goal tolerance: the robot's centre within one robot radius of the goal.
GOAL_TOLERANCE = ROBOT_RADIUS
#: Look-ahead H (m) capping the distance to the goal in the fusion ratio (step 4).
LOOK_AHEAD = 1.5
#: Sonar spacing (rad); sonar k's axis is at (8 - k) * spacing.
_SPACING = 2.0 * math.pi / SONAR_COUNT
_HALF_FOV = SONAR_FOV / 2.0


@dataclass(frozen=True)
class NavigatorParams:
    """Parameters of the fusion rule (see the module docstring).

    ``goal_tolerance`` (m): arrival radius; ``rho_near`` < ``rho_far``: the free-distance
    ratios at which the goal-seeking weight is 0 and 1; ``horizon`` (m): the look-ahead H
    that caps the distance to the goal in the ratio; ``time_step`` (s): dT, for the
    no-overshoot speed limit; ``corridor_half_width`` (m), ``near_stop`` < ``near_full``
    (m): the near-field safety cap (step 4).
    """

    goal_tolerance: float = GOAL_TOLERANCE
    rho_near: float = 0.3
    rho_far: float = 0.7
    horizon: float = LOOK_AHEAD
    time_step: float = TIME_STEP
    corridor_half_width: float = ROBOT_RADIUS + 0.1
    near_stop: float = 0.15
    near_full: float = 0.45

    def __post_init__(self) -> None:
        if not (math.isfinite(self.goal_tolerance) and self.goal_tolerance > 0):
            raise InputError(f"goal_tolerance must be > 0 m, got {self.goal_tolerance}")
        if not 0.0 <= self.rho_near < self.rho_far:
            raise InputError(
                f"need 0 <= rho_near < rho_far, got rho_near={self.rho_near}, "
                f"rho_far={self.rho_far}"
            )
        if not D_MIN < self.horizon <= D_MAX:
            raise InputError(f"horizon must be in (d_min, d_max] = ({D_MIN}, {D_MAX}] m, "
                             f"got {self.horizon}")
        if not self.time_step > 0:
            raise InputError(f"time_step must be > 0 s, got {self.time_step}")
        if not self.corridor_half_width > 0:
            raise InputError(f"corridor_half_width must be > 0 m, got "
                             f"{self.corridor_half_width}")
        if not 0.0 <= self.near_stop < self.near_full:
            raise InputError(f"need 0 <= near_stop < near_full, got near_stop="
                             f"{self.near_stop}, near_full={self.near_full}")


@dataclass(frozen=True)
class NavCommand:
    """The navigator's output for N robots (arrays of shape (N,)).

    ``speed`` (m/s) and ``steer`` (rad per step) are the fused command; ``weight`` is w, the
    goal-seeking share; ``goal_free`` is d_g (m), ``corridor_free`` d_c (m, +inf when
    nothing is in the corridor); ``distance`` is D (m), ``bearing`` phi (rad);
    ``arrived`` is True where D <= goal_tolerance (the command is then zero).
    """

    speed: FloatArray
    steer: FloatArray
    weight: FloatArray
    goal_free: FloatArray
    corridor_free: FloatArray
    distance: FloatArray
    bearing: FloatArray
    arrived: NDArray[np.bool_]


def goal_bearing(poses: ArrayLike, goals: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """Bearing phi of the goal in ``base_link`` and distance D: poses (N, 3), goals (N, 2)."""
    p = np.asarray(poses, dtype=np.float64).reshape(-1, 3)
    g = np.asarray(goals, dtype=np.float64).reshape(-1, 2)
    dx = g[:, 0] - p[:, 0]
    dy = g[:, 1] - p[:, 1]
    return wrap_angle(np.arctan2(dy, dx) - p[:, 2]), np.hypot(dx, dy)


def goal_group(bearing: ArrayLike) -> NDArray[np.intp]:
    """0-based indices (N, 3) of the dynamic group: the sonar covering phi and its neighbours.

    Sonar k (1-based) points at (8 - k) * 15°, so the sonar whose cone contains phi is
    k = 8 - round(phi / 15°) (mod 24); ties at a cone boundary go to the rounding of numpy.
    """
    phi = np.asarray(bearing, dtype=np.float64).reshape(-1)
    centre = np.mod(7 - np.rint(phi / _SPACING).astype(np.intp), SONAR_COUNT)  # 0-based
    return np.mod(centre[:, None] + np.arange(-1, 2)[None, :], SONAR_COUNT)


def goal_free_distance(ranges: ArrayLike, bearing: ArrayLike) -> FloatArray:
    """d_g (N,): how far the robot's path along the goal bearing is free, R_v + contact (m).

    ``ranges`` (N, 24) REP 117 scans (the filtered scan where there is one); the contact
    distance of :func:`fuzzy_avoid.core.free_path.contact_distance` along phi for the robot's
    own disc: only echoes whose cones reach the swept path of width 2 R_v count (the
    sonar around phi and its neighbours far out, more of the ring close by), blocked or
    unusable readings at the worst case.  Clipped to [d_min, d_max] like eq. (1).
    """
    scans = np.asarray(ranges, dtype=np.float64).reshape(-1, SONAR_COUNT)
    phi = np.asarray(bearing, dtype=np.float64).reshape(-1)
    return np.clip(ROBOT_RADIUS + contact_distance(scans, phi, ROBOT_RADIUS), D_MIN, D_MAX)


def corridor_free_distance(ranges: ArrayLike, direction: ArrayLike,
                           half_width: float = ROBOT_RADIUS + 0.1) -> FloatArray:
    """d_c (N,): how far the corridor of ``half_width`` along ``direction`` is free (m).

    An echo of sonar k at centre distance r = R_v + l lies somewhere in the 15° cone
    around the sonar's axis, at angle delta from ``direction``; it may block the corridor if
    its smallest possible lateral offset r sin(max(0, delta - 7.5°)) is below
    ``half_width`` (cones that point more than 90° away from the direction never do), and
    then at the smallest along-axis distance the cone allows, r cos(min(delta + 7.5°, 90°)).
    NaN counts as an echo at l_min (unusable = very near), +inf as no echo.  +inf when
    nothing blocks.
    """
    raw = np.asarray(ranges, dtype=np.float64).reshape(-1, SONAR_COUNT)
    cleaned, usable = clean_ranges(raw)
    echo = (raw != np.inf) | ~usable
    r = ROBOT_RADIUS + np.where(usable, cleaned, L_MIN)
    delta = np.abs(wrap_angle(SONAR_ANGLES[None, :]
                              - np.asarray(direction, dtype=np.float64).reshape(-1, 1)))
    low = np.maximum(delta - _HALF_FOV, 0.0)
    lateral = np.where(low < math.pi / 2, r * np.sin(np.minimum(low, math.pi / 2)), np.inf)
    along = r * np.cos(np.minimum(delta + _HALF_FOV, math.pi / 2))
    blocks = echo & (lateral < half_width)
    return np.where(blocks, along, np.inf).min(axis=1)


def fusion_weight(goal_free: ArrayLike, distance: ArrayLike,
                  params: NavigatorParams | None = None) -> FloatArray:
    """w (N,) in [0, 1]: the goal-seeking share, from d_g and D (module docstring, step 4)."""
    p = params or NavigatorParams()
    reach = np.maximum(np.minimum(np.asarray(distance, dtype=np.float64), p.horizon), 1e-9)
    rho = np.asarray(goal_free, dtype=np.float64) / reach
    return np.clip((rho - p.rho_near) / (p.rho_far - p.rho_near), 0.0, 1.0)


def navigate(poses: ArrayLike, goals: ArrayLike, ranges: ArrayLike, avoid_speed: ArrayLike,
             avoid_steer: ArrayLike, params: NavigatorParams | None = None,
             perturb: Callable[[FloatArray], FloatArray] | None = None) -> NavCommand:
    """Fuse goal seeking with the avoidance command for N robots (module docstring).

    ``poses`` (N, 3) [x, y, theta] and ``goals`` (N, 2) in one frame; ``ranges`` (N, 24) the
    scan the avoidance command was computed from -- the filtered scan of
    :mod:`fuzzy_avoid.core.sonar_filter` where one is kept, so that no single raw reading decides
    the fusion; ``avoid_speed`` / ``avoid_steer`` (N,) the avoidance module's output (m/s,
    rad per step).  ``perturb``, if given, is applied to the free-path distances d_g and
    d_c before they are used (the ``inputs`` noise model of
    :mod:`fuzzy_avoid.experiments.evaluation`).
    """
    p = params or NavigatorParams()
    bearing, distance = goal_bearing(poses, goals)
    free = goal_free_distance(ranges, bearing)
    steer_goal = np.clip(bearing, Y2_MIN, Y2_MAX)
    corridor = np.minimum(
        corridor_free_distance(ranges, bearing, p.corridor_half_width),
        corridor_free_distance(ranges, steer_goal, p.corridor_half_width),
    )
    if perturb is not None:
        free = np.clip(perturb(free), D_MIN, D_MAX)
        corridor = perturb(corridor)
    cap = np.clip((corridor - p.near_stop) / (p.near_full - p.near_stop), 0.0, 1.0)
    w = np.minimum(fusion_weight(free, distance, p), cap)
    v_a = np.asarray(avoid_speed, dtype=np.float64).reshape(-1)
    s_a = np.asarray(avoid_steer, dtype=np.float64).reshape(-1)
    steer = w * steer_goal + (1.0 - w) * s_a
    speed = np.minimum(v_a, distance / p.time_step)
    arrived = distance <= p.goal_tolerance
    speed = np.where(arrived, 0.0, speed)
    steer = np.where(arrived, 0.0, steer)
    return NavCommand(speed=speed, steer=steer, weight=w, goal_free=free,
                      corridor_free=corridor, distance=distance, bearing=bearing,
                      arrived=arrived)


class Navigator:
    """Holds :class:`NavigatorParams`; :meth:`step` is :func:`navigate` with them."""

    def __init__(self, params: NavigatorParams | None = None) -> None:
        self.params = params or NavigatorParams()

    def step(self, poses: ArrayLike, goals: ArrayLike, ranges: ArrayLike,
             avoid_speed: ArrayLike, avoid_steer: ArrayLike) -> NavCommand:
        """One decision for N robots; see :func:`navigate`."""
        return navigate(poses, goals, ranges, avoid_speed, avoid_steer, self.params)


__all__ = [
    "GOAL_TOLERANCE",
    "LOOK_AHEAD",
    "NavCommand",
    "Navigator",
    "NavigatorParams",
    "corridor_free_distance",
    "fusion_weight",
    "goal_bearing",
    "goal_free_distance",
    "goal_group",
    "navigate",
    "wrap_angle",
]
