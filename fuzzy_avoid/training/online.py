"""The ``trainer`` node's method without ROS: supervised phase from bags, then on-line RL.

:func:`supervised_from_bags` is the coarse phase (§III-A/B, §V-A): demonstration pairs
from bags (:func:`fuzzy_avoid.bag.pairs.read_pairs`, which fails on the first bad bag before
anything is trained) and the on-line GDRFPA scheme (:func:`fuzzy_avoid.core.supervised.
train_online`).

:class:`OnlineTrainer` is the fine phase as a scan-in, command-out object: every complete
scan (24 raw REP 117 readings plus the simulator's bumper) is one learning step of a
:class:`~fuzzy_avoid.core.reinforcement.ReinforcementLearner` (N = 1), which returns the
perturbed action to apply.  It saves the learned rule base (with provenance) and an exact
checkpoint of the learner, both atomically, and resumes from that checkpoint.  The node
(:mod:`fuzzy_avoid.ros.trainer_node`) only moves messages; tests drive this class directly
with the library simulator.
"""

from __future__ import annotations

import math
import time
from collections import deque
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from fuzzy_avoid.bag.pairs import read_pairs
from fuzzy_avoid.core.constants import TIME_STEP
from fuzzy_avoid.core.reinforcement import ReinforcementLearner, RLParams
from fuzzy_avoid.core.rulebase import RuleBase
from fuzzy_avoid.core.sensing import group_distances
from fuzzy_avoid.core.supervised import train_online
from fuzzy_avoid.errors import (
    BagError,
    CheckpointError,
    FuzzyAvoidError,
    InputError,
    StartupError,
    one_line,
)
from fuzzy_avoid.files.checkpoint import checkpoint_paths, load_checkpoint, save_checkpoint
from fuzzy_avoid.files.rulebase_json import load_rulebase, save_rulebase

#: Checkpoint ``extra`` tag of the trainer node.
TRAINER_KIND = "fuzzy_avoid.trainer/1"


def supervised_from_bags(bags: Sequence[str], init: RuleBase, *,
                         progress: Callable[[int, float], None] | None = None,
                         time_step: float = 0.3) -> tuple[RuleBase, dict[str, Any]]:
    """Supervised learning on the pairs of ``bags``; returns (rule base, summary).

    Raises :class:`fuzzy_avoid.errors.BagError` naming the first bad bag, or when the bags
    hold no usable pair -- in both cases before any training.
    """

    pairs = read_pairs(list(bags), time_step=time_step)
    if len(pairs) == 0:
        raise BagError(f"no training pairs in {', '.join(map(str, bags))}: {pairs.summary()}")
    result = train_online(init, pairs.d, pairs.y2d, progress=progress,
                          provenance={"supervised_bags": [str(b) for b in bags],
                                      "supervised_pairs": len(pairs)})
    summary = {"bags": [str(b) for b in bags], "pairs_read": pairs.summary(),
               "warnings": list(pairs.warnings), **result.summary()}
    return result.rulebase, summary


class OnlineTrainer:
    """One RL learner answering scans, with saving and exact resume.

    ``meta`` is JSON-able provenance (bags, supervised summary, init, command...) that is
    stored in the checkpoint and in every saved rule base.
    """

    def __init__(self, learner: ReinforcementLearner, *, output: Path, checkpoint: Path,
                 meta: Mapping[str, Any]) -> None:
        if learner.n != 1:
            raise InputError("the trainer drives one robot")
        self.learner = learner
        self.output = Path(output)
        self.checkpoint = checkpoint_paths(checkpoint)
        self.meta = dict(meta)
        self.recent_r: deque[float] = deque(maxlen=500)
        self.first_decision: float | None = None  # monotonic time of this session's first
        self.t0 = learner.t

    @classmethod
    def start(cls, init: RuleBase, *, output: Path, checkpoint: Path,
              params: RLParams | None = None, seed: int | None = 0,
              meta: Mapping[str, Any] | None = None) -> OnlineTrainer:
        """A fresh learner.  Only ``failure="contact"``: a zone failure would need the
        simulator to move the robot back, and over ROS it backtracks on contact only."""
        params = params or RLParams()
        if params.failure != "contact":
            raise ValueError("the trainer ends trials at contacts only (failure='contact'): "
                             "sim_node backtracks on a collision, not on an eq. (9) zone entry")
        learner = ReinforcementLearner(init, 1, params, seed=seed)
        return cls(learner, output=output, checkpoint=checkpoint,
                   meta={"seed": seed, **dict(meta or {})})

    @classmethod
    def resume(cls, checkpoint: Path, *, output: Path) -> OnlineTrainer:
        """Continue from a trainer checkpoint (CheckpointError if it is not one)."""
        learner, extra, _ = load_checkpoint(checkpoint)
        if extra.get("kind") != TRAINER_KIND:
            raise CheckpointError(f"{checkpoint_paths(checkpoint)}: not a trainer checkpoint")
        return cls(learner, output=output, checkpoint=checkpoint,
                   meta=dict(extra.get("meta", {})))

    # -- the learning step --------------------------------------------------------------------

    def decide(self, ranges: Sequence[float], collided: bool) -> tuple[float, float]:
        """One learning step on a raw scan; returns (speed m/s, steering per step rad).

        ``collided`` says that the step that led to this scan ended in a collision (the
        simulator's bumper).  Unusable (NaN) readings count as very near, as in the
        avoidance node.
        """
        if self.first_decision is None:
            self.first_decision = time.monotonic()
            self.t0 = self.learner.t
        d, _ = group_distances(np.asarray(ranges, dtype=np.float64), unusable="very_near")
        out = self.learner.step(d[None, :], [bool(collided)])
        last = self.learner.last
        assert last is not None
        self.recent_r.append(float(last.r[0]))
        return float(out[0, 0]), float(out[0, 1])

    @property
    def steps(self) -> int:
        return self.learner.t

    @property
    def collisions(self) -> int:
        return int(self.learner.state.collisions[0])

    def status(self) -> dict[str, Any]:
        """Figures for a progress log line."""
        last = self.learner.last
        dw = float(math.hypot(*last.dw_norm[0])) if last is not None else 0.0
        done = self.steps - self.t0
        elapsed = 0.0 if self.first_decision is None else time.monotonic() - self.first_decision
        return {
            "steps": self.steps,
            "collisions": self.collisions,
            "mean_r": float(np.mean(self.recent_r)) if self.recent_r else 0.0,
            "dw": dw,
            # learning steps per second of this session, after its first decision
            "rate": (done - 1) / elapsed if done > 1 and elapsed > 0 else 0.0,
        }

    # -- saving -----------------------------------------------------------------------------

    def rulebase(self, stage: str) -> RuleBase:
        """The current rule base with provenance; ``stage`` says how far training got."""
        return self.learner.rulebase(0, provenance={
            "made_by": "fuzzy_avoid trainer",
            "stage": stage,
            **self.meta,
            "checkpoint": str(self.checkpoint),
        })

    def save(self, stage: str) -> tuple[Path, Path]:
        """Write the checkpoint, then the rule base (both atomically); returns both paths."""

        ck = save_checkpoint(self.checkpoint, self.learner,
                             extra={"kind": TRAINER_KIND, "meta": self.meta})
        save_rulebase(self.rulebase(stage), self.output)
        return ck, self.output


@dataclass(frozen=True)
class TrainerSetup:
    """What the trainer was asked to do (the node's parameters, ROS-free).

    ``checkpoint`` None means ``output`` with ``.ckpt.json``; ``command`` is the command
    line, kept in the provenance of everything saved.
    """

    output: Path
    checkpoint: Path | None = None
    resume: bool = True
    init: str = "paper-initial"
    bags: tuple[str, ...] = ()
    tau: float = 0.25
    psi: float = 1.0
    eligibility: str = "printed"
    spg: bool = True
    seed: int | None = 0
    time_step: float = TIME_STEP
    command: str = ""

    @property
    def checkpoint_path(self) -> Path:
        return self.checkpoint or self.output.with_suffix(".ckpt.json")


def start_or_resume(setup: TrainerSetup, say: Callable[[str], None] = print) -> OnlineTrainer:
    """The trainer of ``setup``: resumed from its checkpoint when there is one (and
    ``resume``), else started -- the supervised phase on the bags first, if any -- and
    saved at step 0.  Bad input raises a :class:`~fuzzy_avoid.errors.StartupError` naming
    the parameter; ``say`` receives progress lines.
    """
    ck_json = checkpoint_paths(setup.checkpoint_path)
    if setup.resume and ck_json.exists():
        try:
            trainer = OnlineTrainer.resume(ck_json, output=setup.output)
        except CheckpointError as exc:
            raise StartupError(f"parameter 'checkpoint': {exc}") from exc
        trainer.meta.setdefault("commands", []).append(setup.command)
        say(f"resuming from {ck_json} at step {trainer.steps} "
            f"({trainer.collisions} collisions so far); bags not re-read")
        return trainer
    params = RLParams(tau=setup.tau, psi=setup.psi, eligibility=setup.eligibility,  # type: ignore[arg-type]
                      spg=setup.spg, time_step=setup.time_step)
    try:
        init = load_rulebase(setup.init)
    except (FuzzyAvoidError, OSError) as exc:
        raise StartupError(f"parameter 'init': cannot load '{setup.init}': "
                           f"{one_line(exc)}") from exc
    meta: dict[str, Any] = {"command": setup.command, "commands": [setup.command],
                            "init": setup.init, "bags": list(setup.bags),
                            "simulator": "sim_node over ROS"}
    if setup.bags:
        say(f"supervised phase: reading {len(setup.bags)} bag(s)")
        started = time.monotonic()

        def progress(n: int, ese: float) -> None:
            if n % 2000 == 0:
                say(f"supervised: {n} pairs, ESE {ese:.4g}")

        try:
            init, summary = supervised_from_bags(list(setup.bags), init, progress=progress,
                                                 time_step=setup.time_step)
        except BagError as exc:
            raise StartupError(f"parameter 'bags': {exc}") from exc
        meta["supervised"] = summary
        say(f"supervised phase done in {time.monotonic() - started:.1f} s: "
            f"{summary['pairs']} pairs, ESE {summary['final_ese']:.4g} "
            f"({summary['final_error_deg']:.2f} deg)")
    trainer = OnlineTrainer.start(init, output=setup.output, checkpoint=setup.checkpoint_path,
                                  params=params, seed=setup.seed, meta=meta)
    ck, out = trainer.save("supervised" if setup.bags else "initial")
    say(f"saved {out} and {ck} (step 0)")
    return trainer
