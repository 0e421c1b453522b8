"""Running a controller with the navigator on the batch simulator, and measuring the paths.

This is the measuring instrument of §VI (Tables VI and VII): N independent runs of one
navigation task (start -> goal in a world) at once on :class:`sim_node.sim.BatchSimulator`,
each run driven by the decision step of :mod:`fuzzy_avoid.core.decision` -- the very step the
``avoidance`` node runs per scan, so the runs decide as the node does by construction:

    scan -> [filter] -> controller (avoidance: speed, steering) -> navigator (fusion with
         goal seeking) -> robot limits -> [safety layer] -> simulator step

(the bracketed parts with the guard).  The node runs one robot, whose rule base it
evaluates with the scalar kernel of ``RuleBase.infer``; a batch uses the batch kernel
(they agree to 1e-15).  A run ends at the first of: arrival (within the goal tolerance),
collision (the robot disc touches an obstacle: a failure), or ``max_steps`` (a timeout:
also a failure).  With ``collisions="backtrack"`` a collision does not end the run: the
robot goes back as in training and drives on (the greedy replays of the RL experiments),
and ``contacts`` counts the collisions.

Per run it records: steps, time (steps x dT), path length p_a (sum of the step lengths
actually travelled), arrival / collision / timeout, smallest clearance, and the sums that
the smoothness indices of §VI-C need:

* SSI contribution: mean |y2| over the run's steps -- the "absolute average steering angle"
  (rad per step) of Definition 2;
* VSI contribution: mean |v_t - v_(t-1)| over consecutive steps of the run -- the "absolute
  average of the velocity change" (m/s per step) of Definition 3; the first step's start
  from rest and the final stop are not changes of the run's motion and are not counted.

Trajectories (poses, commands) are kept on request (Table VI, Fig. 11); Table VII only
needs the per-run sums.  Robots that have finished are dropped from the batch when fewer
than half remain, so long tails cost little.

Controllers implement :class:`fuzzy_avoid.core.decision.Controller`:
``act(ranges (N, 24)) -> (speed (N,), steer (N,))`` on REP 117 scans;
:class:`fuzzy_avoid.core.decision.FuzzyController` wraps a rule base (both are importable from
here as well).

The guard (``guard``, :class:`fuzzy_avoid.core.safety.GuardConfig`; off unless given) puts the
sonar filter and the safety layer around the controller: the controller and the navigator
decide on the filtered scan, the safety layer limits the fused command, and the filter
compensates the motion the robot made.

Without a goal (``goal=None``) the robot just drives: the controller's command goes to the
robot limits and the safety layer directly, a run ends at a collision or after
``max_steps`` (the no-goal runs of the held-out experiment; ``starts`` then gives every run
a start pose of its own).

Two readings of the paper's noise model (§VI-C: "a Gaussian distribution with mean d, the
actual distance, and standard deviation n x d") are supported, because the text does not
say which distance d is and the results differ greatly:

* ``readings`` (the default, the simulator's ``noise``): every sonar reading l is drawn
  with sigma = n l, then eq. (1) takes the minimum of three noisy readings per group;
* ``inputs`` (:class:`InputNoise`): the readings are exact and each of the five inputs
  d_i of eq. (1) -- the paper's own symbol d -- is drawn with sigma = n d_i and clipped
  to [d_min, d_max]; only rule-base controllers have such inputs.  The navigator's two
  free-path distances (d_g along the goal direction, d_c of the corridor) are distance
  inputs of the same kind and get the same noise (:meth:`InputNoise.perturb`), so the
  fusion sees as noisy a world as the rule base; the sonar filter and the safety layer
  read the exact readings under this model.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from fuzzy_avoid.core.constants import D_MAX, D_MIN, ROBOT_RADIUS, TIME_STEP
from fuzzy_avoid.core.decision import Controller, DecisionStep, FuzzyController
from fuzzy_avoid.core.guard_decision import GuardDecision
from fuzzy_avoid.core.navigator import NavigatorParams
from fuzzy_avoid.core.safety import GUARD_OFF, GuardConfig
from fuzzy_avoid.errors import InputError
from sim_node.artifacts import SonarArtifacts
from sim_node.sim import BatchSimulator

FloatArray = NDArray[np.float64]


class InputNoise(FuzzyController):
    """The rule base of ``inner`` with Gaussian noise on its five inputs, sigma = n d_i.

    The ``inputs`` noise model (module docstring): eq. (1) on the exact readings, then
    d_i' = d_i (1 + n z), z ~ N(0, 1) per input and step, clipped to [d_min, d_max].
    """

    def __init__(self, inner: FuzzyController, noise: float, seed: int | None = 0) -> None:
        if not (np.isfinite(noise) and noise >= 0):
            raise InputError(f"noise must be a finite number >= 0, got {noise!r}")
        super().__init__(inner.rule_base, inner.name)
        self.noise = float(noise)
        self._rng = np.random.default_rng(seed)

    def inputs(self, ranges: FloatArray) -> FloatArray:
        """The noisy inputs d' (N, 5) for scans (N, 24) (draws from the generator)."""
        d = super().inputs(ranges)
        if self.noise:
            d = np.clip(d * (1.0 + self.noise * self._rng.standard_normal(d.shape)),
                        D_MIN, D_MAX)
        return d

    def perturb(self, distances: FloatArray) -> FloatArray:
        """The navigator's free-path distances with the same noise: x (1 + n z), >= 0.

        +inf (nothing in the way) has nothing to perturb and stays +inf, as a reading
        without an echo does under the readings model.
        """
        x = np.asarray(distances, dtype=np.float64)
        if not self.noise:
            return x
        z = self._rng.standard_normal(x.shape)
        with np.errstate(invalid="ignore"):
            return np.where(np.isfinite(x), np.maximum(x * (1.0 + self.noise * z), 0.0), x)


@dataclass
class NavigationRuns:
    """Results of N runs of one task (arrays of shape (N,) unless said otherwise)."""

    controller: str
    world: str
    start: tuple[float, float, float]
    goal: tuple[float, float] | None
    noise: float
    seed: int | None
    time_step: float
    max_steps: int
    steps: NDArray[np.int64]
    arrived: NDArray[np.bool_]
    collided: NDArray[np.bool_]
    path_length: FloatArray
    min_clearance: FloatArray
    mean_abs_steer: FloatArray
    mean_abs_dv: FloatArray
    #: per run, (T_i + 1, 3) poses and (T_i, 2) commands (speed, steer), when recorded
    trajectories: list[FloatArray] = field(default_factory=list)
    commands: list[FloatArray] = field(default_factory=list)
    #: per run start poses (N, 3) when the runs did not share one start
    starts: FloatArray | None = None
    #: what guarded the controller (GuardConfig.describe())
    guard: str = "off (raw readings, no safety layer)"
    #: per run, steps in which the safety layer turned the robot in place
    turning_steps: NDArray[np.int64] | None = None
    #: per run, steps in which the guard changed the command (guard_decision.INTERVENTIONS)
    intervention_steps: NDArray[np.int64] | None = None
    #: per run, contacts with an obstacle (a run that backtracks goes on after each)
    contacts: NDArray[np.int64] | None = None
    #: per run, (T_i, 2) commands as requested before the robot's limits, when recorded
    requested: list[FloatArray] = field(default_factory=list)

    @property
    def runs(self) -> int:
        return len(self.steps)

    @property
    def timed_out(self) -> NDArray[np.bool_]:
        return ~self.arrived & ~self.collided

    @property
    def time(self) -> FloatArray:
        """Seconds until the end of each run."""
        return self.steps * self.time_step

    def safety_index(self) -> float:
        """SI (Definition 1): the share of runs that reach the goal without collision."""
        return float(np.mean(self.arrived & ~self.collided))

    def steering_smoothness(self) -> float:
        """SSI (Definition 2), rad: the mean over runs of each run's mean |y2|."""
        return float(np.nanmean(self.mean_abs_steer))

    def velocity_smoothness(self) -> float:
        """VSI (Definition 3), m/s: the mean over runs of each run's mean |dv|."""
        return float(np.nanmean(self.mean_abs_dv))

    def collision_free_rate(self) -> float:
        """The share of runs that ended without a collision."""
        return float(np.mean(~self.collided))

    def mean_speed(self) -> FloatArray:
        """Per run, the distance covered over the run's time (m/s; 0 for a 0-step run)."""
        return np.where(self.steps > 0, self.path_length / np.maximum(self.time, 1e-12), 0.0)

    def summary(self) -> dict[str, Any]:
        """JSON-able figures of this batch (SI units)."""
        ok = self.arrived & ~self.collided
        return {
            "controller": self.controller,
            "world": self.world,
            "noise": self.noise,
            "runs": self.runs,
            "SI": self.safety_index(),
            "SSI_rad": self.steering_smoothness(),
            "VSI_m_per_s": self.velocity_smoothness(),
            "arrived": int(self.arrived.sum()),
            "collisions": int(self.collided.sum()),
            "timeouts": int(self.timed_out.sum()),
            "mean_time_s_arrived": float(self.time[ok].mean()) if ok.any() else None,
            "mean_path_m_arrived": float(self.path_length[ok].mean()) if ok.any() else None,
            "min_clearance_m": float(self.min_clearance.min()),
            "guard": self.guard,
        }


class _Tally:
    """The per-run sums of N runs while they drive (the fields of :class:`NavigationRuns`)."""

    def __init__(self, start_poses: FloatArray, record: bool) -> None:
        n = len(start_poses)
        self.steps = np.zeros(n, dtype=np.int64)
        self.arrived = np.zeros(n, dtype=bool)
        self.collided = np.zeros(n, dtype=bool)
        self.path = np.zeros(n)
        self.sum_steer = np.zeros(n)
        self.sum_dv = np.zeros(n)
        self.n_dv = np.zeros(n, dtype=np.int64)
        self.last_v = np.full(n, np.nan)
        self.min_clear = np.full(n, np.inf)
        self.turning = np.zeros(n, dtype=np.int64)
        self.intervened = np.zeros(n, dtype=np.int64)
        self.contacts = np.zeros(n, dtype=np.int64)
        self.record = record
        self.traj: list[list[FloatArray]] = [[p.copy()] for p in start_poses] if record else []
        self.cmds: list[list[tuple[float, float]]] = [[] for _ in range(n)] if record else []
        self.asked: list[list[tuple[float, float]]] = [[] for _ in range(n)] if record else []

    def moved(self, ids: NDArray[np.intp], active: NDArray[np.bool_], v: FloatArray,
              s: FloatArray, before: FloatArray, after: FloatArray,
              decision: GuardDecision, guarded: bool) -> None:
        """One step of the ``active`` robots of the batch (run index ``ids``): commands
        ``v``, ``s`` (``decision``'s, zero for the others) took them from poses ``before``
        to ``after``; ``guarded``: count what the safety layer did."""
        mi = ids[active]
        if guarded:
            self.turning[mi] += decision.turning[active]
            self.intervened[mi] += decision.intervened[active]
        va_, sa_ = v[active], s[active]
        self.steps[mi] += 1
        self.sum_steer[mi] += np.abs(sa_)
        prev = self.last_v[mi]
        has_prev = ~np.isnan(prev)
        self.sum_dv[mi[has_prev]] += np.abs(va_[has_prev] - prev[has_prev])
        self.n_dv[mi[has_prev]] += 1
        self.last_v[mi] = va_
        self.path[mi] += np.hypot(after[active, 0] - before[active, 0],
                                  after[active, 1] - before[active, 1])
        if self.record:
            for j in np.flatnonzero(active):
                self.traj[ids[j]].append(after[j].copy())
                self.cmds[ids[j]].append((float(v[j]), float(s[j])))
                self.asked[ids[j]].append((float(decision.requested_speed[j]),
                                           float(decision.requested_steer[j])))

    def runs(self, controller: str, world: str, start_poses: FloatArray,
             goal: FloatArray | None, *, noise: float, seed: int | None, time_step: float,
             max_steps: int, own_starts: bool, config: GuardConfig, guarded: bool
             ) -> NavigationRuns:
        """The results of the runs so far."""
        pose0 = start_poses[0]
        return NavigationRuns(
            controller=controller, world=world,
            start=(float(pose0[0]), float(pose0[1]), float(pose0[2])),
            goal=None if goal is None else (float(goal[0]), float(goal[1])),
            noise=float(noise), seed=seed, time_step=time_step, max_steps=max_steps,
            steps=self.steps, arrived=self.arrived, collided=self.collided,
            path_length=self.path, min_clearance=self.min_clear,
            mean_abs_steer=np.where(self.steps > 0,
                                    self.sum_steer / np.maximum(self.steps, 1), 0.0),
            mean_abs_dv=np.where(self.n_dv > 0, self.sum_dv / np.maximum(self.n_dv, 1), 0.0),
            trajectories=[np.array(t) for t in self.traj] if self.record else [],
            commands=[np.array(c, dtype=float).reshape(-1, 2) for c in self.cmds],
            requested=[np.array(c, dtype=float).reshape(-1, 2) for c in self.asked],
            starts=start_poses.copy() if own_starts else None,
            guard=config.describe(), turning_steps=self.turning if guarded else None,
            intervention_steps=self.intervened if guarded else None,
            contacts=self.contacts,
        )


def _start_poses(world: Any, start: str | tuple[float, float, float], starts: Any,
                 runs: int) -> FloatArray:
    """The start pose of every run: ``starts`` (one per run) or ``start`` for all."""
    if starts is not None:
        return np.asarray(starts, dtype=float).reshape(-1, 3)
    pose = np.asarray(world.start(start) if isinstance(start, str) else start, dtype=float)
    return np.tile(pose, (int(runs), 1))


def _simulators(world: Any, *, time_step: float, noise: float, seed: int | None,
                artifacts: SonarArtifacts | None, collisions: str
                ) -> Callable[[FloatArray], BatchSimulator]:
    """``make(starts)``: a batch simulator of the runs from poses ``starts`` (N, 3), each
    new one seeded from one generator seeded with ``seed``."""
    if collisions not in ("end", "backtrack"):
        raise InputError(f"collisions must be 'end' or 'backtrack', got {collisions!r}")
    rng = np.random.default_rng(seed)

    def make(starts: FloatArray) -> BatchSimulator:
        return BatchSimulator(world, len(starts), time_step=time_step, noise=noise,
                              seed=int(rng.integers(2**63 - 1)), starts=starts,
                              collision_policy="stop" if collisions == "end" else "backtrack",
                              artifacts=artifacts)

    return make


def run_navigation(world: Any, controller: Controller, *, runs: int = 1,
                   start: str | tuple[float, float, float] = "start",
                   goal: str | tuple[float, float] | None = "goal", noise: float = 0.0,
                   seed: int | None = 0, max_steps: int = 1000,
                   params: NavigatorParams | None = None, record: bool = False,
                   time_step: float = TIME_STEP, progress: Any = None,
                   guard: GuardConfig | None = None, starts: Any = None,
                   artifacts: SonarArtifacts | None = None,
                   collisions: str = "end") -> NavigationRuns:
    """Run ``runs`` independent navigations from ``start`` to ``goal`` in ``world``.

    ``start``/``goal`` are names in the world file or explicit (x, y, theta) / (x, y);
    ``goal=None``: no goal, the robot just drives until it collides or ``max_steps``.
    ``starts`` (runs, 3): a start pose per run instead of ``start``.
    ``noise`` is the sonar noise ratio n (sigma = n d).  ``record`` keeps trajectories.
    ``guard``: sonar filter and safety layer around the controller (module docstring);
    None: raw readings, commands as the controller and navigator give them.
    ``progress(done_runs)`` is called now and then if given.  ``artifacts``: sonar
    artifacts of real rings in the simulator (:mod:`sim_node.artifacts`), none when None.
    ``collisions``: ``end`` (a collision ends the run) or ``backtrack`` (the robot goes
    back as in training and the run goes on; ``contacts`` counts them).
    """

    params = params or NavigatorParams(time_step=time_step)
    config = guard or GUARD_OFF
    start_poses = _start_poses(world, start, starts, runs)
    g = None if goal is None else np.asarray(world.goal(goal) if isinstance(goal, str)
                                             else goal, dtype=float)
    perturb: Callable[[FloatArray], FloatArray] | None = getattr(controller, "perturb", None)
    make = _simulators(world, time_step=time_step, noise=noise, seed=seed,
                       artifacts=artifacts, collisions=collisions)
    n = len(start_poses)
    tally = _Tally(start_poses, record)
    ids = np.arange(n)  # run index of each robot in the current batch
    active = np.ones(n, dtype=bool)  # per batch robot: still running
    sim = make(start_poses)
    step = DecisionStep(controller, n, guard=config, navigator=params, perturb=perturb)
    guarded = step.guard.safety is not None
    for _step in range(max_steps):
        if not active.any():
            break
        poses = sim.poses
        ai = ids[active]
        tally.min_clear[ai] = np.minimum(tally.min_clear[ai], sim.clearance()[active])
        result = step.decide(sim.scan(), poses, g)
        if g is not None:
            arrive = active & result.arrived
            tally.arrived[ids[arrive]] = True
            active &= ~arrive
        decision = result.decision
        v = np.where(active, decision.speed, 0.0)
        s = np.where(active, decision.steer, 0.0)
        hit = sim.step(v, s)
        new = sim.poses
        tally.moved(ids, active, v, s, poses, new, decision, guarded)
        crashed = active & hit
        tally.collided[ids[crashed]] = True
        tally.contacts[ids[crashed]] += 1
        if collisions == "end":
            active &= ~crashed
        if len(ids) >= 64 and active.sum() < 0.5 * len(ids):
            # Drop finished robots: a new batch of the running ones at their poses.
            ids = ids[active]
            if len(ids):
                sim = make(new[active])
                step.keep(active)
            active = np.ones(len(ids), dtype=bool)
        if progress is not None:
            progress(int(n - active.sum()))
    # whatever is left has timed out
    return tally.runs(controller.name, str(getattr(world, "name", "?")), start_poses, g,
                      noise=noise, seed=seed, time_step=time_step, max_steps=max_steps,
                      own_starts=starts is not None, config=config, guarded=guarded)


@dataclass(frozen=True)
class PathMetrics:
    """Table VI figures of one run against the shortest path (SI units)."""

    p_a: float
    p_e: float
    e_r: float
    mean_d_ae: float
    max_d_ae: float
    time: float
    arrived: bool
    collided: bool
    min_clearance: float

    def as_dict(self) -> dict[str, Any]:
        return {"p_a_m": self.p_a, "p_e_m": self.p_e, "E_r": self.e_r,
                "mean_d_ae_m": self.mean_d_ae, "max_d_ae_m": self.max_d_ae,
                "time_s": self.time, "arrived": self.arrived, "collided": self.collided,
                "min_clearance_m": self.min_clearance}


def path_metrics(runs: NavigationRuns, index: int, shortest: Any,
                 goal_tolerance: float | None = None) -> PathMetrics:
    """p_a, p_e, E_r = (p_a - p_e)/p_e, mean/max d_ae (§VI-B) of recorded run ``index``.

    The robot stops as soon as it is within the goal tolerance, so p_e is the shortest
    length to that goal region (:meth:`ShortestPath.length_to_region`), not to the goal
    point: otherwise an empty course would show a negative E_r.  d_ae is the distance of
    the robot's position at each time step from the shortest path (to the goal point).
    """
    tol = NavigatorParams().goal_tolerance if goal_tolerance is None else goal_tolerance
    traj = runs.trajectories[index]
    dev = shortest.deviation(traj[:, :2])
    p_a = float(runs.path_length[index])
    p_e = float(shortest.length_to_region(tol))
    return PathMetrics(p_a=p_a, p_e=p_e, e_r=(p_a - p_e) / p_e, mean_d_ae=float(dev.mean()),
                       max_d_ae=float(dev.max()), time=float(runs.time[index]),
                       arrived=bool(runs.arrived[index]), collided=bool(runs.collided[index]),
                       min_clearance=float(runs.min_clearance[index]))


def motion_profile(commands: FloatArray, time_step: float = TIME_STEP) -> dict[str, FloatArray]:
    """Fig. 11's curves from one run's commands (T, 2): v, a, omega, angular acceleration.

    v_t = speed command of step t (m/s), omega_t = y2_t / dT (rad/s); accelerations are the
    step-to-step differences over dT (starting from rest).
    """
    c = np.asarray(commands, dtype=float).reshape(-1, 2)
    v = c[:, 0]
    w = c[:, 1] / time_step
    a = np.diff(np.concatenate([[0.0], v])) / time_step
    alpha = np.diff(np.concatenate([[0.0], w])) / time_step
    t = np.arange(1, len(c) + 1) * time_step
    return {"t": t, "v": v, "a": a, "omega": w, "alpha": alpha}


__all__ = [
    "ROBOT_RADIUS",
    "Controller",
    "FuzzyController",
    "InputNoise",
    "NavigationRuns",
    "PathMetrics",
    "motion_profile",
    "path_metrics",
    "run_navigation",
]
