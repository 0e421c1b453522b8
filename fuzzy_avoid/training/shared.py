"""Shared reinforcement learning: many robots in many worlds learn one rule base.

The paper trains one robot in one arena (§V-B), and measured in worlds it never saw that
rule base is no better than its supervised start (docs/design.md, "Making RL learn").
:class:`SharedTraining` is the recipe this project uses instead: a
:class:`~fuzzy_avoid.core.reinforcement.ReinforcementLearner` with ``shared`` (one omega,
one v; every robot its own traces) driven by a :class:`~fuzzy_avoid.training.world_batch.
WorldBatch` of robots in generated training worlds (:mod:`sim_node.worldgen`'s ``train``
split, never used for tuning or reporting).  Per learning step:

* every robot is scanned; with ``failure`` ``entry`` a robot that entered eq. (9)'s zone
  fails there and goes on from where it is (``zone``: it is moved back as after a contact);
* the learner takes one step for all robots and returns their actions;
* the batch moves; a contact is a failure of the next step (the simulator has backtracked);
* a trial that lasted :attr:`SharedSetup.trial_cap` steps ends without a failure and the
  robot moves to a random free pose as near to obstacles as a held-out start, so the
  experience keeps covering the near field and no robot circles one place for ever.

A *learning step* is one robot's step: N robots make N learning steps per batch step.

Validation (optional, ``validator``): every ``validate_every`` learning steps the current
rule base is scored by the caller's function (the CLI passes the held-out ``tune`` split,
unguarded: :func:`fuzzy_avoid.experiments.validation.tune_validator`) and the best one is
kept; :meth:`SharedTraining.rulebase` gives the last or the best.  Checkpoints hold the
learner, every simulator, the relocation generator, the validation history and the best
rule base, so :meth:`SharedTraining.resume` continues bit for bit.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from fuzzy_avoid.core.reinforcement import ReinforcementLearner, RLParams, jsonable_rng_state
from fuzzy_avoid.core.rulebase import RuleBase
from fuzzy_avoid.core.sensing import group_distances
from fuzzy_avoid.errors import CheckpointError, InputError
from fuzzy_avoid.files.checkpoint import load_checkpoint, save_checkpoint
from fuzzy_avoid.training.in_process import derive_seeds, relocation_seed
from fuzzy_avoid.training.world_batch import WorldBatch
from sim_node.worldgen import split_seeds

#: Checkpoint ``extra`` tag of a shared training run.
SHARED_KIND = "fuzzy_avoid.shared_training/1"

#: A validation result: at least ``collision_free`` (share of runs) and ``mean_speed`` (m/s).
Score = Mapping[str, float]
Validator = Callable[[RuleBase], Score]


@dataclass(frozen=True)
class SharedSetup:
    """Where and how the robots of a shared run gather experience (JSON-able)."""

    train_worlds: int = 64  # generated worlds of the train split
    robots: int = 8  # robots per world
    named_worlds: tuple[str, ...] = ()  # shipped worlds (or files) added to the generated ones
    noise: tuple[float, ...] = (0.0,)  # sonar noise ratio n per world, cycled
    start_clearance: float = 0.45  # m, centre to obstacle, of the first start poses
    trial_cap: int = 600  # steps; a trial this long ends and the robot moves elsewhere
    restart_clearance: float = 0.30  # m, where such robots go (a held-out start's clearance)

    def __post_init__(self) -> None:
        if self.train_worlds < 0 or self.robots < 1 or self.trial_cap < 1:
            raise InputError("train_worlds must be >= 0, robots and trial_cap >= 1")
        if self.train_worlds == 0 and not self.named_worlds:
            raise InputError("a shared run needs at least one world")
        if not self.noise or any(not (np.isfinite(n) and 0 <= n < 10) for n in self.noise):
            raise InputError(f"noise must be ratios in [0, 10), got {self.noise!r}")
        for name in ("start_clearance", "restart_clearance"):
            value = getattr(self, name)
            if not (np.isfinite(value) and 0.2 < value < 2.0):
                raise InputError(f"{name} must be in (0.2, 2) m, got {value!r}")

    def worlds(self) -> list[str | int]:
        """The batch's world references: generated train seeds, then the named worlds."""
        return [*split_seeds("train", self.train_worlds), *self.named_worlds]

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["named_worlds"] = list(self.named_worlds)
        d["noise"] = list(self.noise)
        return d

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> SharedSetup:
        d = dict(data)
        d["named_worlds"] = tuple(d.get("named_worlds", ()))
        d["noise"] = tuple(d.get("noise", (0.0,)))
        return cls(**d)


@dataclass
class Validation:
    """The validation history of a run and the best rule base so far."""

    history: list[dict[str, float]] = field(default_factory=list)
    best_step: int = -1
    best_score: dict[str, float] = field(default_factory=dict)
    best_centres: NDArray[np.float64] | None = None

    def better(self, score: Score) -> bool:
        """Is ``score`` better than the best so far: more collision-free runs, then faster."""
        if self.best_centres is None:
            return True
        key = (score["collision_free"], score["mean_speed"])
        return key > (self.best_score["collision_free"], self.best_score["mean_speed"])


class SharedTraining:
    """A shared RL run: build with :meth:`create` (fresh) or :meth:`resume`."""

    def __init__(self, learner: ReinforcementLearner, batch: WorldBatch, setup: SharedSetup,
                 meta: Mapping[str, Any], *, rng: np.random.Generator,
                 pending: NDArray[np.bool_] | None = None,
                 validation: Validation | None = None,
                 relocations: int = 0) -> None:
        if not learner.params.shared:
            raise InputError("shared training needs RLParams(shared=True)")
        if learner.n != batch.n:
            raise InputError(f"the learner has {learner.n} runs, the batch {batch.n} robots")
        self.learner = learner
        self.batch = batch
        self.setup = setup
        self.meta = dict(meta)
        self.rng = rng
        self.pending = (np.zeros(batch.n, dtype=bool) if pending is None
                        else np.asarray(pending, dtype=bool).copy())
        self.validation = validation or Validation()
        self.relocations = int(relocations)
        self.validator: Validator | None = None
        self.validate_every = 0

    @classmethod
    def create(cls, init: RuleBase, setup: SharedSetup | None = None,
               params: RLParams | None = None, *, seed: int | None = 0,
               meta: Mapping[str, Any] | None = None) -> SharedTraining:
        """A fresh run from ``init`` (``params`` default: the shared recipe)."""
        from fuzzy_avoid.core.rl_params import recipe_params

        setup = setup or SharedSetup()
        params = replace(params, shared=True) if params is not None else recipe_params("shared")
        learner_seed, batch_seed = derive_seeds(seed)
        batch = WorldBatch(setup.worlds(), setup.robots, rng=np.random.default_rng(batch_seed),
                           noise=setup.noise, clearance=setup.start_clearance,
                           time_step=params.time_step)
        learner = ReinforcementLearner(init, batch.n, params, seed=learner_seed)
        info = {"seed": seed, "setup": setup.to_dict(), "batch": batch.describe()}
        info.update(meta or {})
        return cls(learner, batch, setup, info,
                   rng=np.random.default_rng(relocation_seed(seed)))

    def validate_with(self, validator: Validator | None, every: int) -> None:
        """Score the rule base every ``every`` learning steps with ``validator``."""
        if validator is not None and every < 1:
            raise InputError(f"validate every must be >= 1 learning steps, got {every}")
        self.validator = validator
        self.validate_every = int(every)

    # -- stepping -------------------------------------------------------------------------

    @property
    def steps(self) -> int:
        """Learning steps so far: robots x batch steps."""
        return self.learner.t * self.learner.n

    def step(self) -> None:
        """One batch step: one learning step of every robot."""
        lr = self.learner
        d, _ = group_distances(self.batch.scan())
        failed = None
        if lr.params.failure in ("zone", "entry"):  # eq. (9): entering the zone fails
            failed = lr.zone_entries(d) & ~self.pending
            if lr.params.failure == "zone" and failed.any():
                idx = np.flatnonzero(failed)
                self.batch.fail(idx)
                d[idx] = group_distances(self.batch.scan())[0][idx]
        act = lr.step(d, self.pending, failed)
        self.pending = self.batch.step(act[:, 0], act[:, 1])
        long = lr.state.trial_steps >= self.setup.trial_cap
        if long.any():
            idx = np.flatnonzero(long & ~self.pending)
            if len(idx):
                self.batch.relocate(idx, self.rng, self.setup.restart_clearance)
                lr.new_trial(idx)
                self.relocations += len(idx)

    def run(self, until: int, *, on_step: Callable[[SharedTraining], None] | None = None,
            stop: Callable[[], bool] | None = None) -> int:
        """Step until ``until`` learning steps in total; returns how many were done.

        Validates (when a validator is set) whenever a multiple of ``validate_every`` is
        passed.  ``on_step`` is called after every batch step, ``stop`` polled before it.
        """
        start = self.steps
        while self.steps < until:
            if stop is not None and stop():
                break
            before = self.steps
            self.step()
            if self.validator is not None and (self.steps // self.validate_every
                                               > before // self.validate_every):
                self.validate()
            if on_step is not None:
                on_step(self)
        return self.steps - start

    def validate(self) -> dict[str, float]:
        """Score the current rule base now, record it, keep it if it is the best."""
        if self.validator is None:
            raise InputError("no validator set (validate_with)")
        score = {k: float(v) for k, v in self.validator(self.rulebase()).items()}
        entry = {"step": float(self.steps), **score}
        self.validation.history.append(entry)
        if self.validation.better(score):
            self.validation.best_step = self.steps
            self.validation.best_score = score
            self.validation.best_centres = self.learner.centres()[0].copy()
        return entry

    # -- results --------------------------------------------------------------------------

    def rulebase(self, which: str = "last", provenance: Mapping[str, Any] | None = None
                 ) -> RuleBase:
        """The current (``last``) or the best validated (``best``) rule base."""
        prov = {"rl_recipe": "shared", "rl_setup": self.setup.to_dict(),
                "rl_relocations": self.relocations, **(provenance or {})}
        rb = self.learner.rulebase(0, provenance=prov)
        if which == "last":
            return rb
        if which != "best":
            raise InputError(f"which must be 'last' or 'best', got {which!r}")
        v = self.validation
        if v.best_centres is None:
            raise InputError("no validated rule base yet")
        return rb.replace(speed=v.best_centres[0], steer=v.best_centres[1],
                          provenance={**rb.provenance, "rl_best_step": v.best_step,
                                      "rl_best_validation": dict(v.best_score),
                                      "rl_steps_trained": self.steps})

    def summary(self) -> dict[str, Any]:
        """Steps, contacts, eq. (9) failures, relocations, the last and best validation."""
        s = self.learner.state
        v = self.validation
        return {"steps": self.steps, "robots": self.batch.n,
                "worlds": len(self.batch.sims),
                "collisions": int(s.collisions.sum() + self.pending.sum()),
                "eq9_failures": int(s.failures.sum()), "relocations": self.relocations,
                "validation": v.history[-1] if v.history else None,
                "best": {"step": v.best_step, **v.best_score} if v.best_step >= 0 else None}

    # -- checkpoints ----------------------------------------------------------------------

    def save(self, path: str | Path, extra: Mapping[str, Any] | None = None) -> Path:
        """Checkpoint the whole run (atomically; see :mod:`fuzzy_avoid.files.checkpoint`)."""
        metas, arrays = self.batch.state()
        arrays = {f"sim_{k}": v for k, v in arrays.items()}
        arrays["pending"] = self.pending
        v = self.validation
        if v.best_centres is not None:
            arrays["best_centres"] = v.best_centres
        doc = {"kind": SHARED_KIND, "meta": self.meta, "setup": self.setup.to_dict(),
               "batch": self.batch.describe(), "sims": metas,
               "rng": jsonable_rng_state(self.rng.bit_generator.state),
               "relocations": self.relocations,
               "validation": {"history": v.history, "best_step": v.best_step,
                              "best_score": v.best_score},
               **dict(extra or {})}
        return save_checkpoint(path, self.learner, extra=doc, extra_arrays=arrays)

    @classmethod
    def resume(cls, path: str | Path) -> tuple[SharedTraining, dict[str, Any]]:
        """Continue a run saved by :meth:`save`; returns (training, the saved extra)."""
        learner, extra, arrays = load_checkpoint(path)
        if extra.get("kind") != SHARED_KIND:
            raise CheckpointError(f"{path}: not a checkpoint of a shared training run")
        try:
            setup = SharedSetup.from_dict(extra["setup"])
            batch = WorldBatch.restore(extra["batch"], extra["sims"],
                                       {k[4:]: a for k, a in arrays.items()
                                        if k.startswith("sim_")})
            rng = np.random.default_rng()
            rng.bit_generator.state = extra["rng"]
            doc = extra["validation"]
            validation = Validation(history=list(doc["history"]),
                                    best_step=int(doc["best_step"]),
                                    best_score=dict(doc["best_score"]),
                                    best_centres=arrays.get("best_centres"))
            training = cls(learner, batch, setup, extra["meta"], rng=rng,
                           pending=arrays["pending"], validation=validation,
                           relocations=int(extra["relocations"]))
        except (KeyError, TypeError, ValueError) as exc:
            if isinstance(exc, CheckpointError):
                raise
            raise CheckpointError(f"{path}: not a complete shared training checkpoint "
                                  f"({exc})") from None
        return training, extra


__all__ = ["SHARED_KIND", "Score", "SharedSetup", "SharedTraining", "Validation", "Validator"]
