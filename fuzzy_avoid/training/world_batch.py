"""Robots spread over several worlds, stepped as one batch: the experience of shared RL.

:class:`WorldBatch` holds one :class:`sim_node.sim.BatchSimulator` per world, each with the
same number of robots, and presents them as one simulator of N = worlds x robots robots
(robot i lives in world i // robots): ``scan() -> (N, 24)``, ``step(v, s) -> (N,)``,
``poses -> (N, 3)``.  A learner that pools the experience of all N robots into one rule base
(:class:`fuzzy_avoid.core.reinforcement.ReinforcementLearner` with ``shared``) learns from
many worlds at once instead of overfitting one arena.

Worlds are named shipped worlds or generated ones (:mod:`sim_node.worldgen`, given by seed),
so a batch is rebuilt exactly from its description (:meth:`WorldBatch.describe`) and its
simulators' state (:func:`fuzzy_avoid.training.in_process.simulator_state`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fuzzy_avoid.core.robots import robot_indices
from fuzzy_avoid.errors import CheckpointError, InputError
from fuzzy_avoid.training.in_process import (
    apply_collision_policy,
    restore_simulator,
    simulator_state,
)
from sim_node.sim import BatchSimulator
from sim_node.world import World, load_world
from sim_node.worldgen import generate_world

FloatArray = NDArray[np.float64]


def world_from_ref(ref: str | int) -> World:
    """A world from its reference: an int is a generated world's seed, a str a world name
    or file (as :func:`sim_node.world.load_world` takes it)."""
    if isinstance(ref, bool):
        raise InputError(f"not a world reference: {ref!r}")
    if isinstance(ref, (int, np.integer)):
        return generate_world(int(ref))
    return load_world(ref)


class WorldBatch:
    """``robots`` robots in each of ``worlds`` (references: generated seeds or names).

    ``noise`` is the sonar noise ratio n of every world, or one value per world (cycled
    when shorter).  Start poses are drawn free with ``clearance`` (m, centre to obstacle)
    from ``rng``; every world's simulator gets a seed from ``rng`` too.
    """

    def __init__(self, worlds: Sequence[str | int], robots: int, *,
                 rng: np.random.Generator, noise: float | Sequence[float] = 0.0,
                 clearance: float = 0.45, time_step: float = 0.3,
                 collision_policy: str = "backtrack",
                 sims: Sequence[Any] | None = None) -> None:
        """``sims``: the simulators of a restored batch (:meth:`restore`), one per world."""
        if not worlds:
            raise InputError("a world batch needs at least one world")
        if robots < 1:
            raise InputError(f"need at least one robot per world, got {robots}")
        self.refs = list(worlds)
        self.robots = int(robots)
        levels = [float(noise)] if isinstance(noise, (int, float)) else [float(v) for v in noise]
        if not levels or any(not (np.isfinite(v) and v >= 0) for v in levels):
            raise InputError(f"noise must be ratios >= 0, got {noise!r}")
        self.noise = [levels[k % len(levels)] for k in range(len(self.refs))]
        self.time_step = float(time_step)
        self.collision_policy = collision_policy
        if sims is not None:
            self.sims = list(sims)
            self.worlds = [sim.world for sim in self.sims]
        else:
            self.worlds = [world_from_ref(r) for r in self.refs]
            self.sims = []
            for world, n in zip(self.worlds, self.noise, strict=True):
                starts = world.sample_free_poses(self.robots, rng, clearance=clearance)
                self.sims.append(BatchSimulator(
                    world, self.robots, time_step=self.time_step, noise=n,
                    seed=int(rng.integers(2**63 - 1)), starts=starts,
                    collision_policy=collision_policy))
        self.n = self.robots * len(self.sims)

    # -- one simulator of N robots --------------------------------------------------------

    def _split(self, idx: NDArray[np.intp]) -> list[tuple[int, NDArray[np.intp],
                                                          NDArray[np.intp]]]:
        """(world k, positions in ``idx``, robot indices within world k) for each world."""
        out = []
        world = idx // self.robots
        for k in np.unique(world):
            at = np.flatnonzero(world == k)
            out.append((int(k), at, idx[at] - int(k) * self.robots))
        return out

    @property
    def poses(self) -> FloatArray:
        """Every robot's pose (N, 3)."""
        return np.concatenate([s.poses for s in self.sims])

    def scan(self) -> FloatArray:
        """REP 117 readings (N, 24) of every robot, with each world's noise."""
        return np.concatenate([s.scan() for s in self.sims])

    def step(self, speed: ArrayLike, steer: ArrayLike) -> NDArray[np.bool_]:
        """Move every robot one step; returns which collided (the policy has acted)."""
        v = np.asarray(speed, dtype=np.float64).reshape(self.n)
        s = np.asarray(steer, dtype=np.float64).reshape(self.n)
        r = self.robots
        return np.concatenate([sim.step(v[k * r:(k + 1) * r], s[k * r:(k + 1) * r])
                               for k, sim in enumerate(self.sims)])

    def fail(self, robots: ArrayLike) -> None:
        """Apply the collision policy to ``robots`` as if their last step had collided."""
        idx = robot_indices(robots, self.n)
        for k, _, local in self._split(idx):
            apply_collision_policy(self.sims[k], local)

    def relocate(self, robots: ArrayLike, rng: np.random.Generator,
                 clearance: float) -> FloatArray:
        """Move ``robots`` to free poses drawn from ``rng`` in their own worlds; returns them."""
        idx = robot_indices(robots, self.n)
        poses = np.zeros((len(idx), 3))
        for k, at, local in self._split(idx):
            p = self.worlds[k].sample_free_poses(len(local), rng, clearance=clearance)
            self.sims[k].reset(local, p)
            poses[at] = p
        return poses

    def world_of(self, robot: int) -> int:
        """Which world robot ``robot`` lives in."""
        return int(robot) // self.robots

    # -- description and state ------------------------------------------------------------

    def describe(self) -> dict[str, Any]:
        """JSON-able description that, with :meth:`state`, rebuilds this batch."""
        return {"worlds": [int(r) if isinstance(r, (int, np.integer)) else str(r)
                           for r in self.refs],
                "robots": self.robots, "noise": self.noise, "time_step": self.time_step,
                "collision_policy": self.collision_policy}

    def state(self) -> tuple[list[dict[str, Any]], dict[str, NDArray[Any]]]:
        """Every simulator's state: (JSON parts, arrays keyed ``w{k}_NAME``)."""
        metas, arrays = [], {}
        for k, sim in enumerate(self.sims):
            meta, arr = simulator_state(sim)
            metas.append(meta)
            arrays.update({f"w{k}_{name}": value for name, value in arr.items()})
        return metas, arrays

    @classmethod
    def restore(cls, description: Mapping[str, Any], metas: Sequence[Mapping[str, Any]],
                arrays: Mapping[str, NDArray[Any]]) -> WorldBatch:
        """The batch :meth:`describe` and :meth:`state` saved, in exactly that state."""
        try:
            refs = list(description["worlds"])
            time_step = float(description["time_step"])
            worlds = [world_from_ref(r) for r in refs]
            if len(metas) != len(worlds):
                raise CheckpointError(f"checkpoint: {len(metas)} simulator states for "
                                      f"{len(worlds)} worlds")
            sims = []
            for k, (world, meta) in enumerate(zip(worlds, metas, strict=True)):
                prefix = f"w{k}_"
                mine = {name[len(prefix):]: value for name, value in arrays.items()
                        if name.startswith(prefix)}
                sims.append(restore_simulator(world, meta, mine, time_step))
            return cls(refs, int(description["robots"]), rng=np.random.default_rng(0),
                       noise=list(description["noise"]), time_step=time_step,
                       collision_policy=str(description["collision_policy"]), sims=sims)
        except KeyError as exc:
            raise CheckpointError(f"checkpoint: the world batch lacks {exc.args[0]!r}") from None
