"""The scripted demonstrator: a careful operator's steering, numpy only.

It stands in for the skilled human of the paper's §IV, whose demonstrations the supervised
learner fits as y2d = f(d) from the five group distances d of eq. (1).  So the steering is,
first of all, one fixed smooth function of d (:func:`avoid_steer`):

* each group's *proximity* p_i = clip((r_i - d_i) / (r_i - d_min), 0, 1) is 0 beyond the
  operator's reach r = (0.6, 0.7, 1.0, 0.7, 0.6) m (further ahead than sideways) and 1 at
  d_min (0.30 m);
* left pressure L = 0.5·p1 + p2, right pressure R = p4 + 0.5·p5 (groups 2 and 4 look
  30-60 deg off the heading, groups 1 and 5 beside the robot), front pressure F = p3;
* the side to turn to when something is ahead, s = tanh((R - L + 0.3) / 0.15): away from
  the side under more pressure, and to the left when both are about equal (so a wall met
  square-on is never driven into: the turn only vanishes where L - R = 0.3, where the
  side term itself turns away);
* y2 = 30 deg · tanh(k_side·(R - L) + k_front·F·s), k_side = 0.456, k_front = 3.0.

With these constants the paper's reference pair d = (43.7, 43.7, 156.2, 156.2, 76.2) cm
gives y2 = -0.2095 rad (the paper: -0.2094): the same operator.

How it covers the world (so the data shows many situations), :class:`Demonstrator`'s
``wander``:

* ``episodes`` (the default, used for the shipped bags): the steering stays exactly f(d);
  the map only chooses where each *episode* starts.  After 300 commands, or earlier when
  it drives in a loop (150 positions within 0.6 m), the demonstrator answers a scan with a
  new start pose instead of a command -- a random cell of a 0.1 m grid at least 0.6 m from
  every obstacle, uniform heading -- which the node sends on ``initialpose`` (as an
  operator placing the robot with RViz's "2D Pose Estimate" would); the simulator moves the
  robot and publishes a new scan.  So every recorded command is f(d) of the scan it
  answers: the demonstrations are exactly learnable.
* ``travel``: one continuous drive through doors and rooms.  It adds a bounded turn toward
  a far goal, gated by what it senses: g(d) = clip(1 - max_i p_i / 0.25, 0, 1)^2 is 1 when
  no obstacle is within reach and 0 once any group's proximity reaches 0.25 (d3 < 0.825 m
  ahead, d2 or d4 < 0.6 m, d1 or d5 < 0.525 m); the turn is clip(e, ±25 deg) for the
  heading error e toward a point 0.6 m ahead on a grid path to the goal.  Near obstacles
  y2 = f(d) exactly; in open space it also steers toward where it is going, so the pairs
  are f(d) only approximately there (test/teleop/test_demonstrator.py measures how far).
* ``none``: f(d) alone (no map, e.g. on a real robot).

The near field (:class:`NearField`, on by default).  A careful operator who steers away as
early as f(d) does hardly ever gets near anything: without help the demonstrations hold
almost no pairs with an obstacle close ahead, so a learner never sees what to do there.
So, as a human demonstrator would be asked to, it also shows the near field:

* *near-field episodes* (``episodes`` mode): whenever fewer than 40 % of the commands
  so far came from near-field episodes, the next episode starts close to an
  obstacle -- a grid cell whose clearance (rim to obstacle) is 0.05-0.35 m, heading
  within 45 deg of the nearest obstacle -- and lasts until the robot has been clear of
  the near field (d2, d3, d4 beyond 0.9 m) for three commands (at most 40): it turns away
  by f(d), slowly, and drives off.  The steering is still exactly f(d), so the pairs stay
  exactly learnable; only where the episodes start changes;
* *speed* (every mode): it slows down as the front closes in (from 0.15 m/s when the
  nearest of d2, d3, d4 is beyond 0.9 m down to a creep of 0.03 m/s at 0.35 m), and in a
  dead end (d2, d3 and d4 all within 0.55 m) it backs out at 0.05 m/s while turning by
  f(d) -- if the sonars behind it are clear by 0.3 m; otherwise it turns on the spot at
  the creep speed.  The supervised learner trains steering only (as the paper does); the
  speed is what lets the demonstration get close without touching anything.

What it uses of the simulator (the ``world`` parameter of the teleop node): the world file
(walls, circles, polygons, bounds via :meth:`sim_node.world.World.distance_to_obstacles`)
to lay a 0.1 m clearance grid -- for episode starts, or for travel goals and grid paths --
and the robot's pose from ``odom`` (whose origin is the world origin in the simulator) to
notice loops and to follow paths.  It never uses the simulator's internal state, and never
the map to avoid obstacles: avoidance comes from the sonars only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fuzzy_avoid.core.constants import D_MIN, ROBOT_RADIUS, SUPERVISED_SPEED, Y2_MAX
from fuzzy_avoid.core.sensing import group_distances
from fuzzy_avoid.errors import InputError

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class PolicyParams:
    """Constants of the demonstrator's steering (SI units; see the module docstring)."""

    #: How far the operator reacts to an obstacle, per group (sides less than ahead), m.
    reach: tuple[float, float, float, float, float] = (0.6, 0.7, 1.0, 0.7, 0.6)
    k_side: float = 0.456
    k_front: float = 3.0
    side_scale: float = 0.15
    side_bias: float = 0.3
    #: The travel term is off once a front group's proximity reaches this.
    gate_cut: float = 0.25
    seek_gain: float = 1.0
    seek_max: float = math.radians(25.0)
    lookahead: float = 0.6
    speed: float = SUPERVISED_SPEED


DEFAULT_PARAMS = PolicyParams()


@dataclass(frozen=True)
class NearField:
    """How the demonstrator shows the near field (SI units; module docstring).

    ``share``: the fraction of commands the near-field episodes should make up (a new
    episode is a near-field one while they make up less); ``clearance``: (lowest,
    highest) rim-to-obstacle clearance of a near-field start, m; ``facing``: its heading
    lies within this of the direction to the nearest obstacle, rad; a near-field episode
    ends once d2, d3, d4 have all been beyond ``slow_from`` for ``clear_steps`` commands,
    or after ``episode_steps``; ``slow_from`` > ``slow_to``: front distance (min of d2,
    d3, d4, m) where slowing starts and where it reaches ``creep`` (m/s); ``dead_end``:
    d2, d3, d4 all within this (m) is a dead end: back out at ``back_speed`` (m/s) if
    every rear sonar reads beyond ``rear_clear`` (m).
    """

    share: float = 0.4
    clearance: tuple[float, float] = (0.05, 0.35)
    facing: float = math.radians(45.0)
    clear_steps: int = 3
    episode_steps: int = 40
    slow_from: float = 0.9
    slow_to: float = 0.35
    creep: float = 0.03
    dead_end: float = 0.55
    back_speed: float = 0.05
    rear_clear: float = 0.3


DEFAULT_NEAR_FIELD = NearField()
#: 0-based indices of the sonars that look backwards (s18..s22: 135..225 deg).
_REAR = np.arange(17, 22)


def careful_speed(d: ArrayLike, ranges: ArrayLike | None = None,
                  speed: float = SUPERVISED_SPEED,
                  near: NearField = DEFAULT_NEAR_FIELD) -> float:
    """The careful operator's speed (m/s) for group distances d (5,) and, for backing out,
    the raw readings (24,): slower as the front closes in, backwards out of a dead end."""
    dd = np.asarray(d, dtype=np.float64)
    front = float(min(dd[1], dd[2], dd[3]))
    if front <= near.dead_end and float(max(dd[1], dd[2], dd[3])) <= near.dead_end:
        rear = None if ranges is None else np.asarray(ranges, dtype=np.float64)[_REAR]
        if rear is not None and bool(np.all(rear > near.rear_clear)):
            return -near.back_speed
        return near.creep
    ramp = (front - near.slow_to) / (near.slow_from - near.slow_to)
    return float(near.creep + (speed - near.creep) * np.clip(ramp, 0.0, 1.0))


def proximity(d: ArrayLike, params: PolicyParams = DEFAULT_PARAMS) -> FloatArray:
    """p_i = clip((reach_i - d_i) / (reach_i - d_min), 0, 1) for d (..., 5)."""
    dd = np.asarray(d, dtype=np.float64)
    reach = np.asarray(params.reach, dtype=np.float64)
    return np.clip((reach - dd) / (reach - D_MIN), 0.0, 1.0)


def avoid_steer(d: ArrayLike, params: PolicyParams = DEFAULT_PARAMS) -> FloatArray:
    """The careful operator's steering per step y2 (rad) from group distances d (..., 5)."""
    dd = np.asarray(d, dtype=np.float64)
    if dd.shape[-1:] != (5,):
        raise InputError(f"d must have 5 group distances in its last axis, got {dd.shape}")
    p = proximity(dd, params)
    left = 0.5 * p[..., 0] + p[..., 1]
    right = p[..., 3] + 0.5 * p[..., 4]
    front = p[..., 2]
    side = np.tanh((right - left + params.side_bias) / params.side_scale)
    u = params.k_side * (right - left) + params.k_front * front * side
    return np.asarray(Y2_MAX * np.tanh(u), dtype=np.float64)


def seek_gate(d: ArrayLike, params: PolicyParams = DEFAULT_PARAMS) -> FloatArray:
    """g(d) = clip(1 - max(p2, p3, p4) / gate_cut, 0, 1)^2: 1 with nothing ahead within
    reach, 0 once an obstacle ahead is nearer than half-way from its reach to d_min."""
    p = proximity(d, params).max(axis=-1)
    g = np.clip(1.0 - p / params.gate_cut, 0.0, 1.0)
    return np.asarray(g * g, dtype=np.float64)


def seek_turn(heading_error: ArrayLike, params: PolicyParams = DEFAULT_PARAMS) -> FloatArray:
    """Bounded turn toward a goal direction: clip(gain·e, ±seek_max), e wrapped to (-pi, pi]."""
    e = np.asarray(heading_error, dtype=np.float64)
    e = np.arctan2(np.sin(e), np.cos(e))
    return np.clip(params.seek_gain * e, -params.seek_max, params.seek_max)


def demonstrator_steer(d: ArrayLike, heading_error: ArrayLike | None = None,
                       params: PolicyParams = DEFAULT_PARAMS) -> FloatArray:
    """y2 = clip(avoid(d) + g(d)·seek(e), ±30 deg); without a heading error, avoid(d)."""
    y2 = avoid_steer(d, params)
    if heading_error is not None:
        y2 = y2 + seek_gate(d, params) * seek_turn(heading_error, params)
    return np.clip(y2, -Y2_MAX, Y2_MAX)


class GridPlanner:
    """Grid paths through a world's free space (0.1 m cells, 8-connected wavefront).

    A cell is free when its centre is more than ``clearance`` from every obstacle.
    ``world`` is anything with ``bounds`` and ``distance_to_obstacles(points)`` (a
    :class:`sim_node.world.World`).
    """

    def __init__(self, world: object, resolution: float = 0.1,
                 clearance: float = ROBOT_RADIUS + 0.25) -> None:
        xmin, ymin, xmax, ymax = world.bounds  # type: ignore[attr-defined]
        self.origin = np.array([xmin, ymin], dtype=np.float64)
        self.res = float(resolution)
        self.shape = (max(1, math.ceil((xmax - xmin) / self.res)),
                      max(1, math.ceil((ymax - ymin) / self.res)))
        ii, jj = np.meshgrid(np.arange(self.shape[0]), np.arange(self.shape[1]), indexing="ij")
        centres = self.origin + (np.stack([ii, jj], axis=-1) + 0.5) * self.res
        flat = centres.reshape(-1, 2)
        dist = np.asarray(world.distance_to_obstacles(flat))  # type: ignore[attr-defined]
        self.clearance_map = dist.reshape(self.shape)
        self.free = self.clearance_map > clearance
        self.field: FloatArray | None = None
        self.goal: tuple[float, float] | None = None

    def cell(self, xy: ArrayLike) -> tuple[int, int]:
        p = (np.asarray(xy, dtype=np.float64)[:2] - self.origin) / self.res
        i = int(np.clip(np.floor(p[0]), 0, self.shape[0] - 1))
        j = int(np.clip(np.floor(p[1]), 0, self.shape[1] - 1))
        return i, j

    def centre(self, cell: tuple[int, int]) -> FloatArray:
        return self.origin + (np.asarray(cell, dtype=np.float64) + 0.5) * self.res

    def wavefront(self, goal_cell: tuple[int, int]) -> FloatArray:
        """Steps (8-connected) from every free cell to ``goal_cell``; inf where unreachable."""
        field = np.full(self.shape, np.inf)
        if not self.free[goal_cell]:
            return field
        frontier = np.zeros(self.shape, dtype=bool)
        frontier[goal_cell] = True
        field[goal_cell] = 0.0
        k = 0
        while frontier.any():
            k += 1
            grown = frontier.copy()
            grown[1:, :] |= frontier[:-1, :]
            grown[:-1, :] |= frontier[1:, :]
            g2 = grown.copy()
            g2[:, 1:] |= grown[:, :-1]
            g2[:, :-1] |= grown[:, 1:]
            frontier = g2 & self.free & np.isinf(field)
            field[frontier] = k
        return field

    def set_goal(self, goal_xy: ArrayLike) -> bool:
        """Plan toward ``goal_xy``; False when the goal is not in free space."""
        cell = self.cell(goal_xy)
        if not self.free[cell]:
            return False
        self.field = self.wavefront(cell)
        self.goal = (float(self.centre(cell)[0]), float(self.centre(cell)[1]))
        return True

    def steps_to_goal(self, xy: ArrayLike) -> float:
        """Wavefront steps from the free cell nearest ``xy`` (inf: unreachable / no goal)."""
        start = self._nearest_free(self.cell(xy))
        if self.field is None or start is None:
            return math.inf
        return float(self.field[start])

    def lookahead_point(self, xy: ArrayLike, distance: float) -> FloatArray | None:
        """The point about ``distance`` ahead along the grid path from ``xy``, or None."""
        if self.field is None:
            return None
        cur = self._nearest_free(self.cell(xy))
        if cur is None or not math.isfinite(self.field[cur]):
            return None
        for _ in range(max(1, round(distance / self.res))):
            i, j = cur
            best = cur
            for di in (-1, 0, 1):
                for dj in (-1, 0, 1):
                    ni, nj = i + di, j + dj
                    if 0 <= ni < self.shape[0] and 0 <= nj < self.shape[1] and \
                            self.field[ni, nj] < self.field[best]:
                        best = (ni, nj)
            if best == cur:
                break
            cur = best
        return self.centre(cur)

    def _nearest_free(self, cell: tuple[int, int], radius: int = 6) -> tuple[int, int] | None:
        if self.free[cell]:
            return cell
        i, j = cell
        best: tuple[int, int] | None = None
        best_d = math.inf
        for di in range(-radius, radius + 1):
            for dj in range(-radius, radius + 1):
                ni, nj = i + di, j + dj
                if 0 <= ni < self.shape[0] and 0 <= nj < self.shape[1] and self.free[ni, nj]:
                    dd = di * di + dj * dj
                    if dd < best_d:
                        best, best_d = (ni, nj), dd
        return best

    def random_goal(self, rng: np.random.Generator, from_xy: ArrayLike | None,
                    min_clearance: float = 0.7, min_steps: float = 30.0,
                    tries: int = 50) -> bool:
        """Pick a reachable goal with ``min_clearance``, at least ``min_steps`` cells away."""
        candidates = np.argwhere(self.free & (self.clearance_map > min_clearance))
        if len(candidates) == 0:
            candidates = np.argwhere(self.free)
        if len(candidates) == 0:
            return False
        start = None if from_xy is None else self._nearest_free(self.cell(from_xy))
        fallback: tuple[int, int] | None = None
        for _ in range(tries):
            row = candidates[rng.integers(len(candidates))]
            c = (int(row[0]), int(row[1]))
            field = self.wavefront(c)
            reach = math.inf if start is None else float(field[start])
            if start is None or (math.isfinite(reach) and reach >= min_steps):
                self._use_goal(c, field)
                return True
            if start is not None and math.isfinite(reach) and fallback is None:
                fallback = c
        if fallback is not None:
            self._use_goal(fallback, self.wavefront(fallback))
            return True
        return False

    def _use_goal(self, cell: tuple[int, int], field: FloatArray) -> None:
        centre = self.centre(cell)
        self.field = field
        self.goal = (float(centre[0]), float(centre[1]))


#: How the demonstrator gets around the world (see :class:`Demonstrator`).
WANDER_MODES = ("episodes", "travel", "none")


@dataclass(frozen=True)
class Decision:
    """One answer of the demonstrator: speed (m/s), steering per step y2 (rad), and why.

    ``teleport`` is set (x, y, theta) when the answer is "start a new episode there"
    instead of a command: the node then publishes it on ``initialpose``.
    """

    speed: float
    y2: float
    avoid: float  # avoid_steer(d): what y2 would be without the travel term
    seek: float  # the travel term actually added (gate · turn), rad
    d: tuple[float, float, float, float, float]
    teleport: tuple[float, float, float] | None = None


class Demonstrator:
    """The careful operator: ``decide(ranges, pose) -> Decision`` once per scan.

    ``wander`` says how it covers the world (``world`` is needed for the first two):

    * ``"episodes"`` (default): it steers by y2 = f(d) alone, always; the map only picks
      where each *episode* starts: after ``episode_steps`` commands, or earlier when the
      last ``loop_steps`` positions (from ``pose``) stay within ``loop_size`` m (a loop),
      it answers with a teleport to a random pose -- a cell of the 0.1 m grid with at least
      ``start_clearance`` m to every obstacle, uniform heading -- as an operator placing
      the robot with RViz's "2D Pose Estimate" would.  Every command is then exactly f(d).
    * ``"travel"``: one continuous drive; f(d) plus the gated turn toward far goals on grid
      paths (:func:`seek_gate`, :func:`seek_turn`), so y2 = f(d) only near obstacles.
    * ``"none"``: f(d) alone, no map (what is left on a real robot).

    Deterministic for a given seed and sequence of inputs.
    """

    def __init__(self, world: object | None = None, *, seed: int = 0,
                 params: PolicyParams = DEFAULT_PARAMS, wander: str = "episodes",
                 episode_steps: int = 300, loop_steps: int = 150, loop_size: float = 0.6,
                 start_clearance: float = 0.6, goal_patience: int = 900,
                 goal_radius: float = 0.5,
                 near_field: NearField | None = DEFAULT_NEAR_FIELD) -> None:
        if wander not in WANDER_MODES:
            raise InputError(f"wander must be one of {', '.join(WANDER_MODES)}, got {wander!r}")
        if world is None:
            wander = "none"
        self.params = params
        self.wander = wander
        self.rng = np.random.default_rng(seed)
        self.planner = GridPlanner(world) if world is not None else None
        self.episode_steps = episode_steps
        self.loop_steps = loop_steps
        self.loop_size = loop_size
        self.start_clearance = start_clearance
        self.goal_patience = goal_patience
        self.goal_radius = goal_radius
        self.steps_on_goal = 0
        self.goals_reached = 0
        self.goals_set = 0
        self.episode_commands = 0
        self.episodes = 1
        self.near_field = near_field
        self.near_episodes = 0
        self.near_commands = 0
        self.commands = 0
        self._near_episode = False
        self._clear_for = 0
        self._recent: list[tuple[float, float]] = []
        self._starts: list[tuple[float, float]] = []
        self._near_starts: list[tuple[float, float]] = []

    @property
    def goal(self) -> tuple[float, float] | None:
        return None if self.planner is None or self.wander != "travel" else self.planner.goal

    @property
    def uses_pose(self) -> bool:
        """Whether decisions need the robot's pose (from odometry)."""
        return self.wander in ("episodes", "travel")

    def stop_teleporting(self) -> None:
        """Nobody acts on teleports (no simulator): carry on with f(d) alone."""
        if self.wander == "episodes":
            self.wander = "none"

    def decide(self, ranges: ArrayLike, pose: tuple[float, float, float] | None = None
               ) -> Decision:
        """The answer to one scan of 24 readings (REP 117) and, if known, the robot's pose."""
        d, _ = group_distances(np.asarray(ranges, dtype=np.float64), unusable="very_near")
        dt: tuple[float, float, float, float, float] = (
            float(d[0]), float(d[1]), float(d[2]), float(d[3]), float(d[4]))
        avoid = float(avoid_steer(d, self.params))
        if self.wander == "episodes" and pose is not None:
            teleport = self._episode_over(pose)
            if teleport is not None:
                return Decision(0.0, 0.0, avoid, 0.0, dt, teleport)
        seek = 0.0
        if self.wander == "travel" and pose is not None:
            target = self._target(pose)
            if target is not None:
                err = math.atan2(target[1] - pose[1], target[0] - pose[0]) - pose[2]
                seek = float(seek_gate(d, self.params) * seek_turn(err, self.params))
        y2 = float(np.clip(avoid + seek, -Y2_MAX, Y2_MAX))
        self.episode_commands += 1
        speed = self.params.speed
        self.commands += 1
        if self.near_field is not None:
            speed = careful_speed(d, ranges, self.params.speed, self.near_field)
            clear = float(min(d[1], d[2], d[3])) > self.near_field.slow_from
            self._clear_for = self._clear_for + 1 if clear else 0
            self.near_commands += int(self._near_episode)
        return Decision(speed, y2, avoid, y2 - avoid, dt)

    def _episode_over(self, pose: tuple[float, float, float]) -> tuple[float, float, float] | None:
        """A new start pose when this episode has run its course (or loops), else None."""
        if not self._starts:
            self._starts.append((float(pose[0]), float(pose[1])))
        self._recent.append((float(pose[0]), float(pose[1])))
        if len(self._recent) > self.loop_steps:
            del self._recent[0]
        looping = False
        if len(self._recent) == self.loop_steps:
            xy = np.asarray(self._recent)
            looping = bool(np.hypot(*(xy.max(axis=0) - xy.min(axis=0))) < self.loop_size)
        over = self.episode_commands >= self.episode_steps or looping
        nf = self.near_field
        if self._near_episode and nf is not None:
            over = (self.episode_commands >= nf.episode_steps
                    or (self.episode_commands > 0 and self._clear_for >= nf.clear_steps))
        if not over:
            return None
        start = None
        if nf is not None and self.near_commands < nf.share * self.commands:
            start = self.near_start()
        self._near_episode = start is not None
        if start is None:
            start = self.random_start()
        if start is None:
            return None
        self.episode_commands = 0
        self._clear_for = 0
        self.episodes += 1
        self.near_episodes += int(self._near_episode)
        self._recent.clear()
        return start

    def random_start(self) -> tuple[float, float, float] | None:
        """A new free start pose: a grid cell ``start_clearance`` from obstacles, any heading.

        Of 32 random candidate cells it takes the one farthest from every earlier episode
        start (and from where the robot is), so the episodes spread over the whole world.
        """
        planner = self.planner
        if planner is None:
            return None
        cells = np.argwhere(planner.clearance_map > self.start_clearance)
        if len(cells) == 0:
            return None
        picks = cells[self.rng.integers(len(cells), size=32)]
        centres = planner.origin + (picks + 0.5) * planner.res
        previous = np.asarray(self._starts + self._recent[-1:], dtype=np.float64).reshape(-1, 2)
        if len(previous):
            gaps = np.hypot(centres[:, None, 0] - previous[None, :, 0],
                            centres[:, None, 1] - previous[None, :, 1]).min(axis=1)
            best = int(np.argmax(gaps))
        else:
            best = 0
        theta = float(self.rng.uniform(-math.pi, math.pi))
        x, y = float(centres[best, 0]), float(centres[best, 1])
        self._starts.append((x, y))
        return (x, y, theta)

    def near_start(self) -> tuple[float, float, float] | None:
        """A start close to an obstacle, facing it (:class:`NearField`), or None.

        A grid cell whose clearance from the robot's rim lies in ``near_field.clearance``
        (of 32 random candidates the one farthest from earlier near starts), heading toward
        the nearest obstacle (down the clearance map's gradient) within ``facing``.
        """
        planner, near = self.planner, self.near_field
        if planner is None or near is None:
            return None
        lo, hi = (ROBOT_RADIUS + c for c in near.clearance)
        cmap = planner.clearance_map
        cells = np.argwhere((cmap > lo) & (cmap < hi))
        if len(cells) == 0:
            return None
        picks = cells[self.rng.integers(len(cells), size=32)]
        centres = planner.origin + (picks + 0.5) * planner.res
        previous = np.asarray(self._near_starts, dtype=np.float64).reshape(-1, 2)
        best = 0
        if len(previous):
            gaps = np.hypot(centres[:, None, 0] - previous[None, :, 0],
                            centres[:, None, 1] - previous[None, :, 1]).min(axis=1)
            best = int(np.argmax(gaps))
        gx, gy = np.gradient(cmap, planner.res)
        i, j = (int(v) for v in picks[best])
        toward = math.atan2(-float(gy[i, j]), -float(gx[i, j]))
        theta = toward + float(self.rng.uniform(-near.facing, near.facing))
        theta = math.atan2(math.sin(theta), math.cos(theta))
        x, y = float(centres[best, 0]), float(centres[best, 1])
        self._near_starts.append((x, y))
        self._starts.append((x, y))
        return (x, y, theta)

    def _target(self, pose: tuple[float, float, float]) -> FloatArray | None:
        planner = self.planner
        assert planner is not None
        xy = np.array(pose[:2], dtype=np.float64)
        need_new = planner.goal is None or self.steps_on_goal >= self.goal_patience
        if planner.goal is not None and math.dist(planner.goal, pose[:2]) < self.goal_radius:
            self.goals_reached += 1
            need_new = True
        if not need_new and not math.isfinite(planner.steps_to_goal(xy)):
            need_new = True
        if need_new:
            self.steps_on_goal = 0
            if not planner.random_goal(self.rng, xy):
                return None
            self.goals_set += 1
        self.steps_on_goal += 1
        return planner.lookahead_point(xy, self.params.lookahead)
