"""The robot in a world: kinematics eq. (19), collisions, collision policies -- one or N.

:class:`Simulator` steps one robot; :class:`BatchSimulator` steps N robots in the same world
at once with numpy and gives the same readings and the same motion for the same poses.

Kinematics (eq. 19), with ΔT the time step, v = y1 the speed and y2 the steering per step:
θ(t+1) = θ(t) + y2;  x(t+1) = x(t) + v ΔT cos θ(t+1);  y(t+1) = y(t) + v ΔT sin θ(t+1).
Commands are clamped: |v| <= :data:`MAX_SPEED` (0.5 m/s), |y2| <= :data:`MAX_STEER` (30 deg);
headings are kept in (-pi, pi].

Collision: the robot disc (R_v = 0.20 m) touches an obstacle anywhere along the straight
move of the step (a swept-disc test, so a grazing pass cannot slip through between two
poses).  Then the step does not happen and the collision policy acts:

* ``stop`` -- the robot stays where it was; its heading still turns by y2 (a disc turning
  on the spot cannot collide), so a controller can turn away;
* ``backtrack`` -- the paper's training method (§V-B): the robot goes back to its pose of
  four steps before (fewer if it has not made four free steps since the last collision or
  reset) with its heading reversed; a new trial starts there;
* ``reset`` -- back to the start pose.

Every pose a policy produces is free, so a scan never sees the robot inside an obstacle.
``time`` and ``steps`` count every step, collisions included, and never go back (a reset
moves the robot, not the clock): sim time stays monotonic for ``clock``.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Sequence
from typing import Literal, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fuzzy_avoid.core.angles import wrap_angle
from fuzzy_avoid.core.constants import (
    L_MAX,
    L_MIN,
    ROBOT_RADIUS,
    SONAR_COUNT,
    TIME_STEP,
    Y2_MAX,
)
from fuzzy_avoid.core.robots import robot_indices
from fuzzy_avoid.errors import InputError, WorldError
from sim_node.alloc import keep_freed_memory
from sim_node.artifacts import NO_ARTIFACTS, ArtifactChannel, SonarArtifacts
from sim_node.geometry import (
    CentreDistances,
    WorldGeometry,
    centre_distances,
    centre_distances_1,
    point_segment_distance,
    segment_segment_distance,
    world_geometry,
)
from sim_node.sonar import dense_scan, ragged_scan, rep117_in_place
from sim_node.world import Pose, World

#: Largest |speed| (m/s) a command may ask for; larger values are clamped.
MAX_SPEED = 0.5
#: Largest |steering per step| (rad): the paper's y2 range, ±30 deg.
MAX_STEER = Y2_MAX
#: Steps the ``backtrack`` policy goes back (§V-B).
BACKTRACK_STEPS = 4
CollisionPolicy = Literal["stop", "backtrack", "reset"]
COLLISION_POLICIES: tuple[str, ...] = ("stop", "backtrack", "reset")

Floats = NDArray[np.float64]
_MIN = np.minimum.reduce
#: Far more than the rounding of a reading or a clearance (m): see Simulator._may_read_near.
_NEAR_MARGIN = 1e-9


class StepResult(NamedTuple):
    """What one :meth:`Simulator.step` did.

    ``pose`` is the pose after the step (after the collision policy when ``collided``);
    ``attempted`` the pose the step aimed at; ``speed``/``steer`` the commands applied
    after clamping; ``time`` the sim time after the step.
    """

    collided: bool
    pose: Pose
    attempted: Pose
    speed: float
    steer: float
    time: float


def _wrap(theta: float) -> float:
    return math.pi - (math.pi - theta) % (2.0 * math.pi)


def kinematics(poses: ArrayLike, speed: ArrayLike, steer: ArrayLike,
               time_step: float = TIME_STEP) -> Floats:
    """Eq. (19) for poses (N, 3) or (3,): the next poses, commands used as given."""
    p = np.asarray(poses, dtype=np.float64)
    theta = wrap_angle(p[..., 2] + np.asarray(steer, dtype=np.float64))
    step = np.asarray(speed, dtype=np.float64) * time_step
    return np.stack(
        [p[..., 0] + step * np.cos(theta), p[..., 1] + step * np.sin(theta), theta], axis=-1
    )


def _check_common(time_step: float, noise: float, policy: str) -> None:
    if not (isinstance(time_step, (int, float)) and math.isfinite(time_step) and time_step > 0):
        raise InputError(f"time_step must be a finite number > 0, got {time_step!r}")
    if not (isinstance(noise, (int, float)) and math.isfinite(noise) and noise >= 0):
        raise InputError(f"noise must be a finite number >= 0, got {noise!r}")
    if policy not in COLLISION_POLICIES:
        raise InputError(
            f"collision_policy must be one of {', '.join(COLLISION_POLICIES)}, got {policy!r}"
        )


def _resolve_pose(world: World, start: Pose | Sequence[float] | str | None, what: str) -> Pose:
    if start is None:
        return world.default_start
    if isinstance(start, str):
        return world.start(start)
    vals = [float(v) for v in start]
    if len(vals) != 3 or not all(math.isfinite(v) for v in vals):
        raise InputError(f"{what} must be (x, y, theta) with finite values, got {start!r}")
    return Pose(vals[0], vals[1], _wrap(vals[2]))


def _check_free(world: World, poses: Floats, what: str) -> None:
    clearance = world.distance_to_obstacles(poses[:, :2])
    bad = np.flatnonzero(clearance <= ROBOT_RADIUS)
    if len(bad):
        i = int(bad[0])
        x, y = poses[i, 0], poses[i, 1]
        label = what if len(poses) == 1 else f"{what}[{i}]"
        raise InputError(
            f"{label}: the robot at ({x:.3f}, {y:.3f}) touches an obstacle of world "
            f"'{world.name}' (clearance {clearance[i]:.3f} m <= R_v = {ROBOT_RADIUS} m)"
        )


def _clamp_commands(speed: ArrayLike, steer: ArrayLike, n: int) -> tuple[Floats, Floats]:
    v = np.broadcast_to(np.asarray(speed, dtype=np.float64), (n,))
    s = np.broadcast_to(np.asarray(steer, dtype=np.float64), (n,))
    if not (np.isfinite(v).all() and np.isfinite(s).all()):
        raise InputError("speed and steer must be finite (got NaN or inf)")
    return np.clip(v, -MAX_SPEED, MAX_SPEED), np.clip(s, -MAX_STEER, MAX_STEER)


def _swept_collisions(geo: WorldGeometry, z0: NDArray[np.complex128],
                      z1: NDArray[np.complex128], dists: CentreDistances
                      ) -> NDArray[np.bool_]:
    """Which robots' discs touch an obstacle on the moves z0 -> z1 (N,).

    ``dists`` are the centre distances at z1.  The disc touches an obstacle
    when the distance from the move (a segment) to it is <= R_v; only obstacles within
    R_v + |move| of z1 can be touched, so only those are tested exactly.
    """
    move = z1 - z0
    reach = ROBOT_RADIUS + np.abs(move)[:, None]
    hit = np.zeros(len(z0), dtype=bool)
    ri, si = np.nonzero(dists.seg <= reach)
    if len(ri):
        dist = segment_segment_distance(z0[ri], move[ri], geo.a[si], geo.d[si])
        hit[ri[dist <= ROBOT_RADIUS]] = True
    ri, ci = np.nonzero(dists.circ - geo.r <= reach)
    if len(ri):
        safe = np.where(move[ri] != 0, move[ri], 1.0)
        dist = np.where(move[ri] != 0, point_segment_distance(geo.c[ci], z0[ri], safe),
                        np.abs(geo.c[ci] - z0[ri])) - geo.r[ci]
        hit[ri[dist <= ROBOT_RADIUS]] = True
    return hit


def _artifact_setup(artifacts: SonarArtifacts | None, seed: int | None
                    ) -> tuple[SonarArtifacts, float | None, ArtifactChannel | None]:
    """The artifacts a simulator uses, cos of their critical angle, and their channel
    (None when none is on, so that the ideal sonar's path is taken)."""
    arts = NO_ARTIFACTS if artifacts is None else artifacts
    if not isinstance(arts, SonarArtifacts):
        raise InputError(f"artifacts must be a SonarArtifacts, got {type(arts).__name__}")
    channel = ArtifactChannel(arts, seed) if (arts.dropout or arts.crosstalk or arts.delay) \
        else None
    return arts, arts.specular_cos, channel


def _scan_age(channel: ArtifactChannel | None) -> NDArray[np.intp]:
    return np.zeros(SONAR_COUNT, dtype=np.intp) if channel is None else channel.age.copy()


def _swept_collision_1(geo: WorldGeometry, z0: complex, z1: complex, dist: Floats) -> bool:
    """:func:`_swept_collisions` for one robot, ``dist`` its centre distances at z1 in the
    single-robot layout: the same numbers from the same numpy operations, without the
    (N, M) bookkeeping."""
    move = np.asarray([z1 - z0])
    reach = ROBOT_RADIUS + np.abs(move)
    m = geo.n_segments
    si = (dist[:m] <= reach).nonzero()[0]
    if len(si):
        k = len(si)
        near = segment_segment_distance(np.full(k, z0), np.full(k, move[0]), geo.a[si],
                                        geo.d[si])
        if np.count_nonzero(near <= ROBOT_RADIUS):
            return True
    ci = (dist[m:] - geo.r <= reach).nonzero()[0]
    if not len(ci):
        return False
    k = len(ci)
    c, z = geo.c[ci], np.full(k, z0)
    if move[0] != 0:
        near = point_segment_distance(c, z, np.full(k, move[0])) - geo.r[ci]
    else:
        near = np.abs(c - z) - geo.r[ci]
    return bool(np.count_nonzero(near <= ROBOT_RADIUS))


class Simulator:
    """One robot in a world (see the module docstring for kinematics and policies).

    ``start`` is a pose (x, y, theta), the name of one of the world's starts, or None for
    the world's first start.  ``seed`` seeds the noise generator (and the artifacts' own).
    ``artifacts``: sonar artifacts of real rings (:mod:`sim_node.artifacts`), none when None.
    """

    def __init__(self, world: World, *, time_step: float = TIME_STEP, noise: float = 0.0,
                 seed: int | None = None, start: Pose | Sequence[float] | str | None = None,
                 collision_policy: CollisionPolicy | str = "stop",
                 artifacts: SonarArtifacts | None = None) -> None:
        _check_common(time_step, noise, collision_policy)
        self.world = world
        self.time_step = float(time_step)
        self.noise = float(noise)
        self.collision_policy = str(collision_policy)
        self._geo = world_geometry(world)
        self._rng = np.random.default_rng(seed)
        self.artifacts, self._specular, self._channel = _artifact_setup(artifacts, seed)
        self.start = _resolve_pose(world, start, "start")
        _check_free(world, np.asarray([self.start]), "start")
        self._history: deque[Pose] = deque(maxlen=BACKTRACK_STEPS)
        self.time = 0.0
        self.steps = 0
        self.collisions = 0
        self._set_pose(self.start)

    def _set_pose(self, pose: Pose, dists: tuple[Floats, Floats] | None = None,
                  nearest: float | None = None) -> None:
        self._pose = pose
        if dists is None:
            dists = centre_distances_1(self._geo, complex(pose.x, pose.y))
        self._dist, self._tproj = dists
        self._nearest_now = nearest  # centre to the nearest surface, when already known

    def _may_read_near(self) -> bool:
        """Whether a true reading can fall below l_min here: every reading is at least the
        rim's clearance, so when that is clearly larger the -inf test has nothing to do."""
        nearest = self._nearest_now
        if nearest is None:
            nearest = self._nearest_now = self._nearest(self._dist)
        return nearest - ROBOT_RADIUS <= L_MIN + _NEAR_MARGIN

    def _nearest(self, dist: Floats) -> float:
        """Distance from the centre to the nearest obstacle surface."""
        return float(_MIN(dist - self._geo.all_r))

    @property
    def pose(self) -> Pose:
        """The current pose (x, y, theta) in the world frame."""
        return self._pose

    @property
    def clearance(self) -> float:
        """Gap (m) between the robot's rim and the nearest obstacle."""
        return self._nearest(self._dist) - ROBOT_RADIUS

    def true_ranges(self) -> Floats:
        """Exact nearest distance per cone (24,), +inf beyond l_max; no noise, no l_min."""
        x, y, theta = self._pose
        raw = dense_scan(self._geo, x, y, theta, self._dist, self._tproj)
        return np.where(raw > L_MAX, np.inf, raw)

    def scan(self) -> Floats:
        """REP 117 readings (24,) at the current pose, with this simulator's noise and
        sonar artifacts."""
        x, y, theta = self._pose
        raw = dense_scan(self._geo, x, y, theta, self._dist, self._tproj, self._specular)
        channel = self._channel
        if channel is None:
            return rep117_in_place(raw, self.noise, self._rng, self._may_read_near())
        raw = channel.crosstalk(raw)
        return channel.deliver(rep117_in_place(raw, self.noise, self._rng))

    @property
    def scan_age(self) -> NDArray[np.intp]:
        """Per sonar (24,): how many scans before the last :meth:`scan` the reading it
        delivered was measured (0 unless readings are delivered late)."""
        return _scan_age(self._channel)

    def step(self, speed: float, steer: float) -> StepResult:
        """Move one time step with speed v (m/s) and steering y2 (rad), both clamped."""
        v, s = float(speed), float(steer)
        if not (math.isfinite(v) and math.isfinite(s)):
            raise InputError(f"speed and steer must be finite, got {speed!r}, {steer!r}")
        v = min(max(v, -MAX_SPEED), MAX_SPEED)
        s = min(max(s, -MAX_STEER), MAX_STEER)
        x, y, theta = self._pose
        theta1 = _wrap(theta + s)
        dist = v * self.time_step
        attempted = Pose(x + dist * math.cos(theta1), y + dist * math.sin(theta1), theta1)
        z1 = complex(attempted.x, attempted.y)
        dists = centre_distances_1(self._geo, z1)
        nearest = self._nearest(dists[0])
        collided = nearest <= ROBOT_RADIUS
        if not collided and nearest <= ROBOT_RADIUS + abs(dist):
            collided = _swept_collision_1(self._geo, complex(x, y), z1, dists[0])
        self.steps += 1
        self.time = self.steps * self.time_step
        if not collided:
            self._history.append(self._pose)
            self._set_pose(attempted, dists, nearest)
        else:
            self.collisions += 1
            self._set_pose(self._after_collision(theta1))
        return StepResult(collided, self._pose, attempted, v, s, self.time)

    def _after_collision(self, turned: float) -> Pose:
        x, y, _ = self._pose
        if self.collision_policy == "stop":
            return Pose(x, y, turned)
        if self.collision_policy == "reset":
            self._history.clear()
            return self.start
        back = self._history[0] if self._history else self._pose
        self._history.clear()
        return Pose(back.x, back.y, _wrap(back.theta + math.pi))

    def reset(self, pose: Pose | Sequence[float] | str | None = None) -> Pose:
        """Put the robot at ``pose`` (or its start pose); the clock keeps running.

        Raises ValueError if the pose touches an obstacle.
        """
        target = self.start if pose is None else _resolve_pose(self.world, pose, "pose")
        _check_free(self.world, np.asarray([target]), "pose")
        self._history.clear()
        self._set_pose(target)
        return target


class BatchSimulator:
    """N robots in the same world, stepped together (see the module docstring).

    ``starts``: None (the world's first start for all), a start name, one pose (3,), or
    poses (N, 3).  Readings and motion equal :class:`Simulator`'s for the same poses; the
    noise of all N robots comes from one generator seeded with ``seed`` (and the
    artifacts', as :class:`Simulator`'s: a batch of one draws what one robot draws).
    """

    def __init__(self, world: World, n: int, *, time_step: float = TIME_STEP,
                 noise: float = 0.0, seed: int | None = None,
                 starts: ArrayLike | str | None = None,
                 collision_policy: CollisionPolicy | str = "stop",
                 artifacts: SonarArtifacts | None = None) -> None:
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
            raise InputError(f"n must be a positive integer, got {n!r}")
        _check_common(time_step, noise, collision_policy)
        keep_freed_memory()  # large temporaries every step: see sim_node/alloc.py
        self.world = world
        self.n = int(n)
        self.time_step = float(time_step)
        self.noise = float(noise)
        self.collision_policy = str(collision_policy)
        self._geo = world_geometry(world)
        self._rng = np.random.default_rng(seed)
        self.artifacts, self._specular, self._channel = _artifact_setup(artifacts, seed)
        self.starts = self._resolve_starts(starts)
        _check_free(world, self.starts, "starts")
        self._poses = self.starts.copy()
        self._hist = np.zeros((BACKTRACK_STEPS, self.n, 3))
        self._hist_ptr = np.zeros(self.n, dtype=np.intp)
        self._hist_len = np.zeros(self.n, dtype=np.intp)
        self.collisions = np.zeros(self.n, dtype=np.int64)
        self.steps = 0
        self.time = 0.0
        self._dists: CentreDistances | None = None

    def _resolve_starts(self, starts: ArrayLike | str | None) -> Floats:
        if starts is None or isinstance(starts, str):
            pose = _resolve_pose(self.world, starts, "starts")
            return np.tile(np.asarray(pose, dtype=np.float64), (self.n, 1))
        arr = np.asarray(starts, dtype=np.float64)
        if arr.shape == (3,):
            arr = np.tile(arr, (self.n, 1))
        if arr.shape != (self.n, 3) or not np.isfinite(arr).all():
            raise InputError(f"starts must be a name, None, (3,) or ({self.n}, 3) finite "
                             f"poses, got shape {arr.shape}")
        arr = arr.copy()
        arr[:, 2] = wrap_angle(arr[:, 2])
        return arr

    @property
    def poses(self) -> Floats:
        """Current poses (N, 3): x, y, theta (a copy)."""
        return self._poses.copy()

    def _centre_dists(self) -> CentreDistances:
        if self._dists is None:
            z = self._poses[:, 0] + 1j * self._poses[:, 1]
            self._dists = centre_distances(self._geo, z)
        return self._dists

    def clearance(self) -> Floats:
        """Gap (m) between each robot's rim and its nearest obstacle (N,)."""
        return self._centre_dists().nearest(self._geo.r) - ROBOT_RADIUS

    def true_ranges(self) -> Floats:
        """Exact nearest distances (N, 24), +inf beyond l_max; no noise, no l_min."""
        raw = ragged_scan(self._geo, self._poses, self._centre_dists())
        return np.where(raw > L_MAX, np.inf, raw)

    def scan(self) -> Floats:
        """REP 117 readings (N, 24) at the current poses, with the batch's noise and sonar
        artifacts."""
        raw = ragged_scan(self._geo, self._poses, self._centre_dists(), self._specular)
        channel = self._channel
        if channel is None:
            return rep117_in_place(raw, self.noise, self._rng)
        raw = channel.crosstalk(raw)
        return channel.deliver(rep117_in_place(raw, self.noise, self._rng))

    @property
    def scan_age(self) -> NDArray[np.intp]:
        """Per sonar (24,), the same for every robot: as :attr:`Simulator.scan_age`."""
        return _scan_age(self._channel)

    def step(self, speed: ArrayLike, steer: ArrayLike) -> NDArray[np.bool_]:
        """Move every robot one step; ``speed``, ``steer`` (N,) or scalars, clamped.

        Returns which robots collided (the policy has then acted on them).
        """
        v, s = _clamp_commands(speed, steer, self.n)
        old = self._poses
        new = kinematics(old, v, s, self.time_step)
        z0 = old[:, 0] + 1j * old[:, 1]
        z1 = new[:, 0] + 1j * new[:, 1]
        dists = centre_distances(self._geo, z1)
        nearest = dists.nearest(self._geo.r)
        collided = nearest <= ROBOT_RADIUS
        near = ~collided & (nearest <= ROBOT_RADIUS + np.abs(v) * self.time_step)
        if near.any():
            idx = np.flatnonzero(near)
            sub = CentreDistances(dists.seg[idx], dists.tproj[idx], dists.circ[idx])
            swept = _swept_collisions(self._geo, z0[idx], z1[idx], sub)
            collided[idx[swept]] = True
        free = ~collided
        # history of free steps (ring buffer per robot)
        fi = np.flatnonzero(free)
        self._hist[self._hist_ptr[fi], fi] = old[fi]
        self._hist_ptr[fi] = (self._hist_ptr[fi] + 1) % BACKTRACK_STEPS
        self._hist_len[fi] = np.minimum(self._hist_len[fi] + 1, BACKTRACK_STEPS)
        poses = new
        ci = np.flatnonzero(collided)
        if len(ci):
            self.collisions[ci] += 1
            poses[ci] = self._after_collision(ci, old[ci], new[ci, 2])
            again = centre_distances(self._geo, poses[ci, 0] + 1j * poses[ci, 1])
            for mine, fresh in zip(dists, again, strict=True):
                mine[ci] = fresh
        self._poses = poses
        self._dists = dists
        self.steps += 1
        self.time = self.steps * self.time_step
        return collided

    def _after_collision(self, ci: NDArray[np.intp], old: Floats, turned: Floats) -> Floats:
        out = old.copy()
        if self.collision_policy == "stop":
            out[:, 2] = turned
        elif self.collision_policy == "reset":
            out = self.starts[ci].copy()
            self._hist_len[ci] = 0
        else:
            have = self._hist_len[ci] > 0
            oldest = (self._hist_ptr[ci] - self._hist_len[ci]) % BACKTRACK_STEPS
            back = self._hist[oldest, ci]
            out = np.where(have[:, None], back, old)
            out[:, 2] = wrap_angle(out[:, 2] + np.pi)
            self._hist_len[ci] = 0
        return out

    def reset(self, indices: ArrayLike | None = None, poses: ArrayLike | None = None) -> None:
        """Put robots ``indices`` (all when None; ints or a bool mask) at ``poses`` (k, 3)
        or at their start poses; their backtrack history is cleared, the clock runs on.

        Raises ValueError if a pose touches an obstacle.
        """
        idx = np.arange(self.n) if indices is None else robot_indices(indices, self.n)
        if poses is None:
            target = self.starts[idx]
        else:
            target = np.asarray(poses, dtype=np.float64)
            if target.shape == (3,):
                target = np.tile(target, (len(idx), 1))
            if target.shape != (len(idx), 3) or not np.isfinite(target).all():
                raise InputError(f"poses must have shape ({len(idx)}, 3) and be finite, "
                                 f"got {target.shape}")
            target = target.copy()
            target[:, 2] = wrap_angle(target[:, 2])
            _check_free(self.world, target, "poses")
        self._poses = self._poses.copy()
        self._poses[idx] = target
        self._hist_len[idx] = 0
        self._dists = None


__all__ = [
    "BACKTRACK_STEPS",
    "COLLISION_POLICIES",
    "MAX_SPEED",
    "MAX_STEER",
    "SONAR_COUNT",
    "BatchSimulator",
    "Pose",
    "Simulator",
    "StepResult",
    "WorldError",
    "kinematics",
    "wrap_angle",
]
