"""In-process reinforcement learning on the library simulator (§V-B training method).

:class:`RLTraining` couples a :class:`~fuzzy_avoid.core.reinforcement.ReinforcementLearner` of N
runs with a :class:`sim_node.sim.BatchSimulator` of N robots: each learning step scans
(eq. 1 group distances), lets the learner update and choose the perturbed action, and steps
the simulator by ΔT.  At a collision the simulator backtracks the robot four steps and
reverses its heading (``collision_policy="backtrack"``, the paper's training method); the
next learning step receives the collision flag and ends the trial (see
:mod:`fuzzy_avoid.core.reinforcement` for what a trial boundary resets).  With the learner's
``failure="zone"`` an entry into eq. (9)'s failure zone ends the trial the same way: the
step's scan shows the entry, the simulator's collision policy is applied to that robot
(:func:`apply_collision_policy`: the same backtrack as after a contact), the robot is
scanned again, and the learner gets the backtracked state with the run marked ``failed``.

Everything a run produces per step is recorded in a :class:`Trace` (poses, collisions,
reinforcement, ||Δω||, applied actions) for the trajectory pictures, Table V and the
comparison metrics.  :meth:`RLTraining.save` checkpoints learner, simulator and trace
together; :meth:`RLTraining.resume` continues bit for bit.

The world's robots are independent: one BatchSimulator steps all N at once, so Table V's
runs for six values of tau cost little more than one.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fuzzy_avoid.core.reinforcement import ReinforcementLearner, RLParams, jsonable_rng_state
from fuzzy_avoid.core.rulebase import RuleBase
from fuzzy_avoid.core.sensing import group_distances
from fuzzy_avoid.errors import CheckpointError, InputError
from fuzzy_avoid.files.checkpoint import load_checkpoint, save_checkpoint
from sim_node.geometry import CentreDistances
from sim_node.sim import BatchSimulator, Simulator
from sim_node.world import Pose, load_world

FloatArray = NDArray[np.float64]

#: Checkpoint ``extra`` tag of an in-process training run.
TRAINING_KIND = "fuzzy_avoid.rl_training/1"


@dataclass
class Trace:
    """Per-step records of N runs; arrays grow in chunks, views cut to ``length``.

    ``poses[t]`` is every robot's pose after step t (after the collision policy acted),
    ``collided[t]`` whether step t ended in a collision, ``failed[t]`` whether step t
    entered eq. (9)'s zone and so ended the trial (``failure="zone"``; poses[t] is then
    the backtracked pose, as for a collision), ``r[t]`` the external
    reinforcement the learner saw at step t, ``dw[t]`` the norms ||Δω_m|| of step t,
    ``actions[t]`` the applied (speed, steer) of step t, ``sigma[t]`` the SPG's standard
    deviations of step t.
    """

    n: int
    length: int = 0

    def __post_init__(self) -> None:
        self._cap = 0
        self._poses = np.empty((0, self.n, 3))
        self._collided = np.empty((0, self.n), dtype=bool)
        self._r = np.empty((0, self.n), dtype=np.float32)
        self._dw = np.empty((0, self.n, 2), dtype=np.float32)
        self._actions = np.empty((0, self.n, 2), dtype=np.float32)
        self._sigma = np.empty((0, self.n, 2), dtype=np.float32)
        self._moved = np.empty((0, self.n), dtype=bool)
        self._failed = np.empty((0, self.n), dtype=bool)

    def reserve(self, extra: int) -> None:
        need = self.length + extra
        if need <= self._cap:
            return
        cap = max(need, 2 * self._cap, 1024)
        for name in ("_poses", "_collided", "_r", "_dw", "_actions", "_sigma", "_moved",
                     "_failed"):
            old = getattr(self, name)
            new = np.zeros((cap, *old.shape[1:]), dtype=old.dtype)
            new[: self.length] = old[: self.length]
            setattr(self, name, new)
        self._cap = cap

    def append(self, poses: FloatArray, collided: NDArray[np.bool_], r: FloatArray,
               dw: FloatArray, actions: FloatArray, sigma: FloatArray) -> None:
        if self.length >= self._cap:
            self.reserve(1)
        t = self.length
        self._poses[t] = poses
        self._collided[t] = collided
        self._r[t] = r
        self._dw[t] = dw
        self._actions[t] = actions
        self._sigma[t] = sigma
        self._moved[t] = False
        self._failed[t] = False
        self.length = t + 1

    def mark_moved(self, runs: NDArray[np.intp], poses: FloatArray) -> None:
        """The last step's pose of ``runs`` was replaced by a relocation to ``poses``."""
        t = self.length - 1
        self._moved[t, runs] = True
        self._poses[t, runs] = poses

    def mark_failed(self, runs: NDArray[np.intp], poses: FloatArray) -> None:
        """The last step of ``runs`` entered eq. (9)'s zone; the policy moved them to ``poses``."""
        t = self.length - 1
        self._failed[t, runs] = True
        self._poses[t, runs] = poses

    @property
    def poses(self) -> FloatArray:
        return self._poses[: self.length]

    @property
    def collided(self) -> NDArray[np.bool_]:
        return self._collided[: self.length]

    @property
    def r(self) -> NDArray[np.float32]:
        return self._r[: self.length]

    @property
    def dw(self) -> NDArray[np.float32]:
        return self._dw[: self.length]

    @property
    def actions(self) -> NDArray[np.float32]:
        return self._actions[: self.length]

    @property
    def sigma(self) -> NDArray[np.float32]:
        return self._sigma[: self.length]

    @property
    def failed(self) -> NDArray[np.bool_]:
        """``failed[t]``: step t entered eq. (9)'s zone and ended the trial."""
        return self._failed[: self.length]

    @property
    def ended(self) -> NDArray[np.bool_]:
        """``ended[t]``: step t ended a trial (a collision, or a zone entry)."""
        return self.collided | self.failed

    @property
    def moved(self) -> NDArray[np.bool_]:
        """``moved[t]``: the run was relocated after step t (its pose jumps)."""
        return self._moved[: self.length]

    def arrays(self) -> dict[str, NDArray[Any]]:
        return {"trace_poses": self.poses, "trace_collided": self.collided,
                "trace_r": self.r, "trace_dw": self.dw, "trace_actions": self.actions,
                "trace_sigma": self.sigma, "trace_moved": self.moved,
                "trace_failed": self.failed}

    @classmethod
    def from_arrays(cls, n: int, arrays: Mapping[str, NDArray[Any]]) -> Trace:
        trace = cls(n)
        length = len(arrays["trace_poses"])
        trace.reserve(length)
        trace._poses[:length] = arrays["trace_poses"]
        trace._collided[:length] = arrays["trace_collided"]
        trace._r[:length] = arrays["trace_r"]
        trace._dw[:length] = arrays["trace_dw"]
        trace._actions[:length] = arrays["trace_actions"]
        trace._sigma[:length] = arrays["trace_sigma"]
        trace._moved[:length] = arrays["trace_moved"]
        trace._failed[:length] = arrays["trace_failed"]
        trace.length = length
        return trace


class SingleRobot:
    """A :class:`sim_node.sim.Simulator` behind the BatchSimulator calls RLTraining uses.

    For one robot the scalar simulator is faster than a batch of one (docs/design.md, "The
    simulator"); this adapter gives it the batch shapes: ``scan() -> (1, 24)``,
    ``step(v, s) -> (1,)``, ``poses -> (1, 3)``.
    """

    def __init__(self, sim: Any) -> None:
        self.sim = sim
        self.n = 1

    @property
    def poses(self) -> FloatArray:
        return np.array([tuple(self.sim.pose)])

    def scan(self) -> FloatArray:
        return np.asarray(self.sim.scan())[None, :]

    def reset(self, indices: ArrayLike, poses: ArrayLike) -> None:
        """Move the robot (index 0) to ``poses[0]``; its backtrack history is cleared."""
        if len(np.asarray(indices).reshape(-1)):
            self.sim.reset(tuple(float(v) for v in np.asarray(poses).reshape(-1, 3)[0]))

    def step(self, speed: ArrayLike, steer: ArrayLike) -> NDArray[np.bool_]:
        v = float(np.asarray(speed).reshape(-1)[0])
        s = float(np.asarray(steer).reshape(-1)[0])
        return np.array([self.sim.step(v, s).collided])


def apply_collision_policy(sim: Any, runs: NDArray[np.intp]) -> None:
    """Treat robots ``runs`` as if their last step had collided: apply the policy now.

    For ``failure="zone"`` (eq. 9's failure ends a trial): the same move a contact makes
    the simulator do (backtrack: the pose of four free steps before, heading reversed;
    stop: stay; reset: the start), without counting a contact.  sim_node's simulators
    have no public call for it, so this uses their own policy code, as
    :func:`simulator_state` reads their state.
    """
    if not len(runs):
        return
    if isinstance(sim, SingleRobot):
        one = sim.sim
        one._set_pose(one._after_collision(one.pose.theta))
        return
    idx = np.asarray(runs, dtype=np.intp)
    poses = sim._poses.copy()
    poses[idx] = sim._after_collision(idx, poses[idx], poses[idx, 2])
    sim._poses = poses
    sim._dists = None


def derive_seeds(seed: int | None) -> tuple[int | None, int | None]:
    """Independent seeds for the learner and the simulator from one user seed."""
    if seed is None:
        return None, None
    a, b = np.random.SeedSequence(seed).generate_state(2)
    return int(a), int(b)


def relocation_seed(seed: int | None) -> int | None:
    """A third independent seed, for the poses of relocated robots."""
    if seed is None:
        return None
    return int(np.random.SeedSequence(seed).generate_state(3)[2])


@dataclass(frozen=True)
class Relocation:
    """Move a robot trapped in a loop to a random free pose (the paper did it by hand).

    Every ``every`` steps, a run whose last ``window`` positions revisit earlier ones (within
    ``radius``, at least ``gap`` steps older) for at least ``revisit`` of the time, inside a
    region spanning at most ``extent`` of the world's diagonal, is moved to a uniformly
    drawn free pose with ``clearance`` and starts a new trial (no failure signal).  Also
    when it collided ``stuck_collisions`` times within the window (back and forth between
    two obstacles, Fig. 10(a)).
    """

    every: int = 500
    window: int = 1000
    revisit: float = 0.8
    radius: float = 0.15
    gap: int = 20
    extent: float = 0.5
    stuck_collisions: int = 20
    clearance: float = 0.45


def revisit_fraction(xy: FloatArray, radius: float = 0.15, gap: int = 20) -> float:
    """Fraction of positions within ``radius`` of one at least ``gap`` steps older."""
    m = len(xy)
    if m <= gap:
        return 0.0
    pts = xy.astype(np.float32)
    hit = np.zeros(m, dtype=bool)
    r2 = radius * radius
    for lo in range(gap, m, 512):
        hi = min(m, lo + 512)
        d2 = ((pts[lo:hi, None, :] - pts[None, : hi - gap, :]) ** 2).sum(axis=2)
        valid = np.arange(hi - gap)[None, :] <= np.arange(lo, hi)[:, None] - gap
        hit[lo:hi] = ((d2 <= r2) & valid).any(axis=1)
    return float(hit[gap:].mean())


class RLTraining:
    """N reinforcement-learning runs in one world, stepped together.

    Build with :meth:`create` (fresh) or :meth:`resume` (from a checkpoint).  ``meta``
    holds JSON-able facts for provenance (init source, world, seed, ...).
    """

    def __init__(self, learner: ReinforcementLearner, world: Any, sim: Any,
                 meta: Mapping[str, Any], trace: Trace | None = None,
                 pending: NDArray[np.bool_] | None = None, record: bool = True,
                 relocation: Relocation | None = None,
                 relocation_rng: np.random.Generator | None = None,
                 relocations: NDArray[np.int64] | None = None) -> None:
        if relocation is not None and not record:
            raise InputError("relocating trapped robots needs the trace (record=True)")
        self.learner = learner
        self.world = world
        self.sim = sim
        self.meta = dict(meta)
        self.record = record
        self.trace = trace if trace is not None else Trace(learner.n)
        #: Collision flags of the last simulator step, not yet given to the learner.
        self.pending = (np.zeros(learner.n, dtype=bool) if pending is None
                        else np.asarray(pending, dtype=bool).copy())
        self.relocation = relocation
        self.relocation_rng = relocation_rng or np.random.default_rng()
        #: How often each run was relocated.
        self.relocations = (np.zeros(learner.n, dtype=np.int64) if relocations is None
                            else np.asarray(relocations, dtype=np.int64).copy())

    @classmethod
    def create(cls, init: RuleBase, world: Any, *, n: int = 1, params: RLParams | None = None,
               seed: int | None = 0, taus: ArrayLike | None = None,
               starts: ArrayLike | None = None, noise: float = 0.0, record: bool = True,
               relocation: Relocation | None = None,
               meta: Mapping[str, Any] | None = None) -> RLTraining:
        """A fresh run: ``starts`` (N, 3) or (3,) poses, default the world's first start."""

        params = params or RLParams()
        learner_seed, sim_seed = derive_seeds(seed)
        learner = ReinforcementLearner(init, n, params, seed=learner_seed, taus=taus)
        if starts is None:
            start = np.array(world.default_start, dtype=float)
            start_arr = np.tile(start, (n, 1))
        else:
            start_arr = np.array(starts, dtype=float).reshape(-1, 3)
            if len(start_arr) == 1:
                start_arr = np.tile(start_arr, (n, 1))
            if start_arr.shape != (n, 3):
                raise InputError(f"starts must be one pose or {n} poses, got {len(start_arr)}")
        sim: Any
        if n == 1:
            sim = SingleRobot(Simulator(world, time_step=params.time_step, noise=noise,
                                        seed=sim_seed, start=tuple(start_arr[0]),
                                        collision_policy="backtrack"))
        else:
            sim = BatchSimulator(world, n, time_step=params.time_step, noise=noise,
                                 seed=sim_seed, starts=start_arr, collision_policy="backtrack")
        info = {"world": getattr(world, "name", str(world)), "world_source":
                str(getattr(world, "ref", "") or getattr(world, "source", "")), "n": n,
                "seed": seed, "noise": noise,
                "starts": start_arr.tolist()}
        info.update(meta or {})
        return cls(learner, world, sim, info, record=record, relocation=relocation,
                   relocation_rng=np.random.default_rng(relocation_seed(seed)))

    # -- stepping ---------------------------------------------------------------------------

    def step(self) -> NDArray[np.bool_]:
        """One learning step of every run; returns the collision flags of this step."""
        ranges = self.sim.scan()
        d, _ = group_distances(ranges)
        failed = None
        if self.learner.params.failure == "zone":  # eq. (9): entering the zone ends a trial
            failed = self.learner.zone_entries(d) & ~self.pending
            if failed.any():
                idx = np.flatnonzero(failed)
                apply_collision_policy(self.sim, idx)
                d[idx] = group_distances(self.sim.scan())[0][idx]
                if self.record and self.trace.length:
                    self.trace.mark_failed(idx, np.asarray(self.sim.poses)[idx])
        act = self.learner.step(d, self.pending, failed)
        collided = np.asarray(self.sim.step(act[:, 0], act[:, 1]), dtype=bool).reshape(-1)
        if self.record:
            last = self.learner.last
            assert last is not None
            self.trace.append(np.asarray(self.sim.poses), collided, last.r, last.dw_norm, act,
                              last.sigma)
        self.pending = collided
        rel = self.relocation
        if rel is not None and self.learner.t % rel.every == 0 and self.trace.length >= rel.window:
            self._relocate_trapped(rel)
        return collided

    def trapped_runs(self, rel: Relocation) -> NDArray[np.intp]:
        """Runs that the relocation rule finds trapped now (see :class:`Relocation`)."""
        xmin, ymin, xmax, ymax = self.world.bounds
        diag = math.hypot(xmax - xmin, ymax - ymin)
        poses = self.trace.poses[-rel.window:]
        hits = self.trace.ended[-rel.window:].sum(axis=0)
        out = []
        for i in range(self.learner.n):
            xy = poses[:, i, :2]
            if hits[i] >= rel.stuck_collisions:
                out.append(i)
                continue
            extent = float(np.hypot(*(xy.max(axis=0) - xy.min(axis=0))))
            small = extent <= rel.extent * diag
            if small and revisit_fraction(xy, rel.radius, rel.gap) >= rel.revisit:
                out.append(i)
        return np.array(out, dtype=np.intp)

    def _relocate_trapped(self, rel: Relocation) -> None:
        idx = self.trapped_runs(rel)
        if not len(idx):
            return
        poses = self.world.sample_free_poses(len(idx), self.relocation_rng,
                                             clearance=rel.clearance)
        self.sim.reset(idx, poses)
        self.learner.new_trial(idx)
        self.trace.mark_moved(idx, np.asarray(self.sim.poses)[idx])
        self.relocations[idx] += 1

    def run(self, steps: int, *, on_step: Callable[[RLTraining], None] | None = None,
            stop: Callable[[], bool] | None = None) -> int:
        """Run up to ``steps`` more learning steps; returns how many were done.

        ``on_step`` is called after every step (progress, checkpoints); ``stop`` is polled
        before every step (a signal handler's flag).
        """
        if self.record:
            self.trace.reserve(steps)
        done = 0
        while done < steps:
            if stop is not None and stop():
                break
            self.step()
            done += 1
            if on_step is not None:
                on_step(self)
        return done

    # -- figures ------------------------------------------------------------------------------

    @property
    def steps(self) -> int:
        return self.learner.t

    def collisions(self) -> NDArray[np.int64]:
        """Collisions so far per run (counted when the simulator reports them)."""
        return self.learner.state.collisions + self.pending

    def failures(self) -> NDArray[np.int64]:
        """Eq. (9) failures so far per run: entries into the r = -1 zone (contacts from
        outside it included), counted at the learning steps (plus a contact reported by
        the last step, like :meth:`collisions`)."""
        return self.learner.state.failures + (self.pending & ~self.learner.state.in_zone)

    def summary(self, run: int = 0) -> dict[str, Any]:
        """Steps, collisions, mean r and the last ||Δω|| of one run."""
        s = self.learner.state
        last = self.learner.last
        return {
            "steps": self.steps,
            "collisions": int(self.collisions()[run]),
            "eq9_failures": int(self.failures()[run]),
            "mean_reinforcement": float(s.r_sum[run] / max(1, self.steps)),
            "final_dw_norm": [float(v) for v in last.dw_norm[run]] if last else [0.0, 0.0],
            "se": [float(v) for v in s.se[run]],
        }

    # -- checkpoints ----------------------------------------------------------------------------

    def save(self, path: str | Path, extra: Mapping[str, Any] | None = None) -> Path:
        """Checkpoint learner + simulator + trace (atomically; see reinforcement)."""
        sim_meta, sim_arrays = simulator_state(self.sim)
        arrays: dict[str, NDArray[Any]] = {f"sim_{k}": v for k, v in sim_arrays.items()}
        arrays["pending"] = self.pending
        arrays["relocations"] = self.relocations
        if self.record:
            arrays.update(self.trace.arrays())
        doc = {"kind": TRAINING_KIND, "meta": self.meta, "sim": sim_meta,
               "record": self.record,
               "relocation": asdict(self.relocation) if self.relocation else None,
               "relocation_rng": jsonable_rng_state(self.relocation_rng.bit_generator.state),
               **dict(extra or {})}
        return save_checkpoint(path, self.learner, extra=doc, extra_arrays=arrays)

    @classmethod
    def resume(cls, path: str | Path, world: Any | None = None) -> tuple[RLTraining,
                                                                           dict[str, Any]]:
        """Continue a run saved by :meth:`save`; returns (training, the saved extra)."""

        learner, extra, arrays = load_checkpoint(path)
        if extra.get("kind") != TRAINING_KIND:
            raise CheckpointError(f"{path}: not a checkpoint of an in-process training run")
        meta = dict(extra.get("meta", {}))
        if world is None:
            world = load_world(str(meta.get("world_source") or meta.get("world")))
        sim = restore_simulator(world, extra.get("sim", {}),
                                {k[4:]: v for k, v in arrays.items() if k.startswith("sim_")},
                                learner.params.time_step)
        record = bool(extra.get("record", True))
        trace = Trace.from_arrays(learner.n, arrays) if record else None
        rel_doc = extra.get("relocation")
        relocation = Relocation(**rel_doc) if isinstance(rel_doc, dict) else None
        rng = np.random.default_rng()
        if "relocation_rng" in extra:
            rng.bit_generator.state = extra["relocation_rng"]
        training = cls(learner, world, sim, meta, trace=trace, pending=arrays["pending"],
                       record=record, relocation=relocation, relocation_rng=rng,
                       relocations=arrays.get("relocations"))
        return training, extra


#: BatchSimulator attributes that make up its state (see simulator_state).
_SIM_ARRAYS = ("starts", "_poses", "_hist", "_hist_ptr", "_hist_len", "collisions")


def simulator_state(sim: Any) -> tuple[dict[str, Any], dict[str, NDArray[Any]]]:
    """The simulator's complete state for a checkpoint: (JSON part, arrays part).

    sim_node's simulators have no state API, so this reads the attributes that define
    their state -- poses, the four-step backtrack history, counters, clock and the noise
    RNG.  ``test_rl_training`` checks that a resumed run is bit-identical, so a change of
    those internals cannot go unnoticed.
    """
    if isinstance(sim, SingleRobot):
        one = sim.sim
        meta = {
            "kind": "single", "time_step": float(one.time_step), "noise": float(one.noise),
            "collision_policy": str(one.collision_policy), "steps": int(one.steps),
            "time": float(one.time), "collisions": int(one.collisions),
            "rng": jsonable_rng_state(one._rng.bit_generator.state),
        }
        hist = np.array([tuple(p) for p in one._history], dtype=np.float64).reshape(-1, 3)
        return meta, {"start": np.array(tuple(one.start)), "pose": np.array(tuple(one.pose)),
                      "history": hist}
    meta = {
        "kind": "batch",
        "n": int(sim.n), "time_step": float(sim.time_step), "noise": float(sim.noise),
        "collision_policy": str(sim.collision_policy), "steps": int(sim.steps),
        "time": float(sim.time), "rng": jsonable_rng_state(sim._rng.bit_generator.state),
    }
    arrays = {name.lstrip("_"): np.array(getattr(sim, name)) for name in _SIM_ARRAYS}
    if sim._dists is not None:  # the distances the next scan uses: kept, so it is bit-exact
        arrays.update({f"dists_{k}": np.array(v) for k, v in sim._dists._asdict().items()})
    return meta, arrays


def restore_simulator(world: Any, meta: Mapping[str, Any], arrays: Mapping[str, NDArray[Any]],
                      time_step: float) -> Any:
    """A simulator in exactly the state :func:`simulator_state` saved."""

    sim: Any
    try:
        if meta["kind"] == "single":
            one = Simulator(world, time_step=float(meta["time_step"]),
                            noise=float(meta["noise"]), start=tuple(arrays["start"]),
                            collision_policy=str(meta["collision_policy"]))
            one.reset(tuple(float(v) for v in arrays["pose"]))
            for row in np.asarray(arrays["history"]).reshape(-1, 3):
                one._history.append(Pose(*(float(v) for v in row)))
            one.steps = int(meta["steps"])
            one.time = float(meta["time"])
            one.collisions = int(meta["collisions"])
            one._rng.bit_generator.state = meta["rng"]
            sim = SingleRobot(one)
            step = one.time_step
        else:
            sim = BatchSimulator(world, int(meta["n"]), time_step=float(meta["time_step"]),
                                 noise=float(meta["noise"]), starts=arrays["starts"],
                                 collision_policy=str(meta["collision_policy"]))
            for name in _SIM_ARRAYS:
                current = getattr(sim, name)
                value = np.array(arrays[name.lstrip("_")], dtype=current.dtype)
                if value.shape != current.shape:
                    raise CheckpointError(f"simulator array {name} has shape {value.shape}, "
                                          f"expected {current.shape}")
                setattr(sim, name, value)
            sim.steps = int(meta["steps"])
            sim.time = float(meta["time"])
            sim._rng.bit_generator.state = meta["rng"]
            sim._dists = (CentreDistances(*(np.array(arrays[f"dists_{k}"])
                                            for k in CentreDistances._fields))
                          if "dists_seg" in arrays else None)
            step = sim.time_step
    except KeyError as exc:
        raise CheckpointError(f"checkpoint: simulator state lacks {exc.args[0]!r}") from None
    if abs(step - time_step) > 1e-12:
        raise CheckpointError(f"checkpoint: simulator ΔT {step} differs from the learner's "
                              f"{time_step}")
    return sim
