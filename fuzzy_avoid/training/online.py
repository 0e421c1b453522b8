"""The ``trainer`` node's method without ROS: supervised phase from bags, then on-line RL.

:func:`supervised_from_bags` is the coarse phase (§III-A/B, §V-A): demonstration pairs
from bags (:func:`fuzzy_avoid.bag.pairs.read_pairs`, which fails on the first bad bag before
anything is trained) and the on-line GDRFPA scheme (:func:`fuzzy_avoid.core.supervised.
train_online`).

:class:`OnlineTrainer` is the fine phase as a scan-in, command-out object: every complete
scan (24 raw REP 117 readings plus the simulator's bumper) is one learning step of a
:class:`~fuzzy_avoid.core.reinforcement.ReinforcementLearner` (N = 1), which returns the
perturbed action to apply.  It saves the learned rule base (with provenance) and an exact
checkpoint of the learner, both atomically, and resumes from that checkpoint; a save that
fails (:meth:`OnlineTrainer.try_save`) says why and leaves the learner running, so that no
unwritable file ends a run.  The node
(:mod:`fuzzy_avoid.ros.trainer_node`) only moves messages; tests drive this class directly
with the library simulator.
"""

from __future__ import annotations

import math
import tempfile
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
from fuzzy_avoid.core.rl_params import recipe_params
from fuzzy_avoid.core.rulebase import RuleBase
from fuzzy_avoid.core.sensing import group_distances
from fuzzy_avoid.core.supervised import train_online
from fuzzy_avoid.errors import (
    BagError,
    CheckpointError,
    FuzzyAvoidError,
    InputError,
    RuleBaseFileError,
    StartupError,
    one_line,
)
from fuzzy_avoid.files.atomic import why_unwritable
from fuzzy_avoid.files.checkpoint import checkpoint_paths, load_checkpoint, save_checkpoint
from fuzzy_avoid.files.rulebase_json import load_rulebase, save_rulebase

#: Checkpoint ``extra`` tag of the trainer node.
TRAINER_KIND = "fuzzy_avoid.trainer/1"
#: Name prefix of the temporary directory a save falls back to (:meth:`OnlineTrainer.rescue`).
RESCUE_PREFIX = "fuzzy_avoid-trainer-"


def save_failure_reason(exc: BaseException) -> str:
    """Why a save failed, without the file's name (the caller names the file once).

    An ``OSError``'s reason is its ``strerror`` (e.g. "Not a directory (... is a regular
    file)"); a rule base the file format refuses gives its field and problem.
    """
    if isinstance(exc, RuleBaseFileError):
        return f"{exc.field}: {exc.problem}" if exc.field else exc.problem
    if isinstance(exc, OSError) and exc.strerror:
        return exc.strerror
    return one_line(exc)


@dataclass(frozen=True)
class SaveResult:
    """What one save did: the paths written (or tried) and, for each failure, why.

    The reasons name no file (:func:`save_failure_reason`); ``checkpoint`` is the JSON
    file of the checkpoint.
    """

    step: int
    checkpoint: Path
    output: Path
    checkpoint_error: str | None = None
    output_error: str | None = None

    @property
    def ok(self) -> bool:
        """Both files were written."""
        return self.checkpoint_error is None and self.output_error is None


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
        """A fresh learner.  Not ``failure="zone"``: that would need the simulator to move
        the robot back at a zone entry, and over ROS it backtracks on contact only."""
        params = params or RLParams()
        if params.failure == "zone":
            raise InputError("the trainer cannot end trials with failure='zone' (the robot "
                             "moved back at a zone entry): sim_node backtracks on a contact; "
                             "use 'entry' or 'contact'")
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
        failed = None
        if self.learner.params.failure == "entry":  # eq. (9): entering the zone fails
            failed = self.learner.zone_entries(d[None, :]) & (not collided)
        out = self.learner.step(d[None, :], [bool(collided)], failed)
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

    def rulebase(self, stage: str, checkpoint: Path | None = None) -> RuleBase:
        """The current rule base with provenance; ``stage`` says how far training got.

        ``checkpoint`` is where the matching checkpoint was written, if not at the usual
        place (a rescued one), so that the provenance points at a file that exists.
        """
        return self.learner.rulebase(0, provenance={
            "made_by": "fuzzy_avoid trainer",
            "stage": stage,
            **self.meta,
            "checkpoint": str(checkpoint or self.checkpoint),
        })

    def save(self, stage: str) -> tuple[Path, Path]:
        """Write the checkpoint, then the rule base (both atomically); returns both paths.

        Raises on the first file that cannot be written; :meth:`try_save` never does.
        """

        ck = save_checkpoint(self.checkpoint, self.learner,
                             extra={"kind": TRAINER_KIND, "meta": self.meta})
        save_rulebase(self.rulebase(stage), self.output)
        return ck, self.output

    def _write_checkpoint(self, path: Path) -> str | None:
        """Write the checkpoint to ``path``; None, or why it could not be written."""
        try:
            save_checkpoint(path, self.learner, extra={"kind": TRAINER_KIND, "meta": self.meta})
        except OSError as exc:
            return save_failure_reason(exc)
        return None

    def _write_rulebase(self, stage: str, path: Path, checkpoint: Path) -> str | None:
        """Write the rule base to ``path``; None, or why it could not be written."""
        try:
            save_rulebase(self.rulebase(stage, checkpoint), path)
        except (OSError, RuleBaseFileError) as exc:
            return save_failure_reason(exc)
        return None

    def try_save(self, stage: str) -> SaveResult:
        """Write the checkpoint, then the rule base, each whatever became of the other.

        Never raises for a file that cannot be written (an unwritable directory, a full
        disk, a rule base the file format refuses): a failed save must not end the run,
        so the learner stays as it is and the result says what failed and why.  A
        checkpoint that was written stays even when the rule base fails (a restart
        resumes from it), and the rule base is still written when the checkpoint fails
        (it is the result).
        """
        ck_error = self._write_checkpoint(self.checkpoint)
        out_error = self._write_rulebase(stage, self.output, self.checkpoint)
        return SaveResult(self.steps, self.checkpoint, self.output, ck_error, out_error)

    def rescue(self, stage: str, failed: SaveResult, directory: Path | None = None
               ) -> SaveResult:
        """Write what ``failed`` could not write into a new temporary directory instead.

        The last resort of a final save, when the process is about to end and the learner
        would be lost with it.  The directory is made by :func:`tempfile.mkdtemp` in
        ``directory`` (default: the system's, ``TMPDIR``); the files keep their names.
        The result holds the rescued paths (and the original paths of what ``failed``
        did write), with the reasons the rescue itself failed, if it did.
        """
        if failed.ok:
            return failed
        try:
            where = Path(tempfile.mkdtemp(prefix=RESCUE_PREFIX, dir=directory))
        except OSError as exc:
            why = f"no temporary directory: {save_failure_reason(exc)}"
            return SaveResult(failed.step, failed.checkpoint, failed.output,
                              why if failed.checkpoint_error else None,
                              why if failed.output_error else None)
        ck, ck_error = failed.checkpoint, None
        if failed.checkpoint_error is not None:
            ck = where / failed.checkpoint.name
            ck_error = self._write_checkpoint(ck)
        out, out_error = failed.output, None
        if failed.output_error is not None:
            out = where / failed.output.name
            out_error = self._write_rulebase(stage, out, ck if ck_error is None
                                             else failed.checkpoint)
        return SaveResult(failed.step, ck, out, ck_error, out_error)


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
    recipe: str = "shared"
    tau: float = 0.25
    psi: float = 1.0
    eligibility: str = "recipe"
    spg: bool = True
    seed: int | None = 0
    time_step: float = TIME_STEP
    command: str = ""

    @property
    def checkpoint_path(self) -> Path:
        return self.checkpoint or self.output.with_suffix(".ckpt.json")


def refuse_unwritable(setup: TrainerSetup) -> None:
    """Raise :class:`~fuzzy_avoid.errors.StartupError` naming the parameter if the rule base
    or the checkpoint of ``setup`` could not be written.

    Checked before anything is read, trained or written: a run must not learn for hours
    only to fail at its first save, nor leave a checkpoint beside an output it then
    refuses (``output:=DIR`` used to write ``DIR.ckpt.json`` first).
    """
    ck_json = checkpoint_paths(setup.checkpoint_path)
    why = why_unwritable(setup.output)
    if why is not None:
        raise StartupError(f"parameter 'output': {why}")
    why = why_unwritable(ck_json)
    if why is not None:
        if setup.checkpoint:
            raise StartupError(f"parameter 'checkpoint': {why}")
        raise StartupError(f"parameter 'output' (the checkpoint beside it): {why}")
    if ck_json.resolve() == setup.output.resolve():
        raise StartupError(f"parameter 'checkpoint': {ck_json} is also the 'output': the rule "
                           "base would overwrite the checkpoint")


def start_or_resume(setup: TrainerSetup, say: Callable[[str], None] = print) -> OnlineTrainer:
    """The trainer of ``setup``: resumed from its checkpoint when there is one (and
    ``resume``), else started -- the supervised phase on the bags first, if any -- and
    saved at step 0.  Bad input raises a :class:`~fuzzy_avoid.errors.StartupError` naming
    the parameter, an output that cannot be written before anything is written
    (:func:`refuse_unwritable`); ``say`` receives progress lines.
    """
    refuse_unwritable(setup)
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
    own = {} if setup.eligibility == "recipe" else {"eligibility": setup.eligibility}
    try:
        params = recipe_params(setup.recipe, tau=setup.tau, psi=setup.psi, spg=setup.spg,
                               time_step=setup.time_step, **own)
    except InputError as exc:
        raise StartupError(f"parameter 'recipe' or 'eligibility': {exc}") from exc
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
    stage = "supervised" if setup.bags else "initial"
    saved = trainer.try_save(stage)
    if not saved.ok:
        raise StartupError(_startup_save_failed(trainer, stage, saved, bool(setup.bags)))
    say(f"saved {saved.output} and {saved.checkpoint} (step 0)")
    return trainer


def _startup_save_failed(trainer: OnlineTrainer, stage: str, saved: SaveResult,
                         supervised: bool) -> str:
    """The error of a failed step-0 save (the files passed :func:`refuse_unwritable`, so
    something changed or filled up in between).  Nothing of the reinforcement phase is
    lost yet; a supervised phase's result is rescued to a temporary directory."""
    failures = [f"{path} ({why})" for path, why in ((saved.checkpoint, saved.checkpoint_error),
                                                    (saved.output, saved.output_error))
                if why is not None]
    text = f"cannot save at step 0: {' and '.join(failures)}"
    if saved.checkpoint_error is None:
        return (f"{text}; the checkpoint was written: a restart with the parameter "
                f"checkpoint:={saved.checkpoint} resumes from it")
    if not supervised:
        return text
    rescued = trainer.rescue(stage, saved)
    if rescued.checkpoint_error is None:
        return (f"{text}; the supervised phase's result is kept in {rescued.checkpoint}: "
                f"resume from it with the parameter checkpoint:={rescued.checkpoint}")
    return f"{text}; the supervised phase's result could not be kept ({rescued.checkpoint_error})"
