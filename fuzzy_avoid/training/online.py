"""The ``trainer`` node's method without ROS: the supervised phase from bags, then on-line
learning -- by reinforcement, or from live demonstrations -- with saving and exact resume.

:func:`supervised_from_bags` is the coarse phase (§III-A/B, §V-A): demonstration pairs
from bags (:func:`fuzzy_avoid.bag.pairs.read_pairs`, which fails on the first bad bag before
anything is trained) and the on-line GDRFPA scheme (:func:`fuzzy_avoid.core.supervised.
train_online`).

:class:`OnlineTrainer` is the rest as a scan-in, command-out object with two phases:

* ``rl``: every complete scan (24 raw REP 117 readings; whether the step that led to it
  collided; whether the guard had to override the last command) is one learning step of
  a :class:`~fuzzy_avoid.core.reinforcement.ReinforcementLearner` (N = 1), which returns
  the perturbed action to apply;
* ``live``: readings and commands of whoever drives the robot are paired by the bags'
  rule and trained as they come (:mod:`fuzzy_avoid.training.live`).

A switch from ``live`` to ``rl`` rebases the reinforcement learner on the rule base the
demonstrations made (:func:`rebased`: its centres become eq. (17)'s bases; the critic, the
random stream and the counters go on); a switch back starts the demonstrations from the
learner's current rule base.  :class:`~fuzzy_avoid.training.stats.LearningStats` keeps
what the user sees.  The trainer saves the current rule base (with provenance) and an exact
checkpoint (the learner, the phase, the figures, a live phase's learned arrays), both
atomically, and resumes from that checkpoint; a save that fails
(:meth:`OnlineTrainer.try_save`) says why and leaves the learner running, so that no
unwritable file ends a run.  The node (:mod:`fuzzy_avoid.ros.trainer_node`) only moves
messages; tests drive this class directly with the library simulator.
"""

from __future__ import annotations

import json
import math
import tempfile
import time
from collections import deque
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from fuzzy_avoid.bag.pairs import read_pairs
from fuzzy_avoid.core.pairing import Pairs
from fuzzy_avoid.core.reinforcement import ReinforcementLearner, RLParams
from fuzzy_avoid.core.rulebase import RuleBase
from fuzzy_avoid.core.sensing import group_distances
from fuzzy_avoid.core.supervised import train_online
from fuzzy_avoid.errors import (
    BagError,
    CheckpointError,
    InputError,
    RuleBaseFileError,
)
from fuzzy_avoid.files.checkpoint import checkpoint_paths, load_checkpoint, save_checkpoint
from fuzzy_avoid.files.rulebase_json import save_rulebase
from fuzzy_avoid.training.live import SETTLE, LivePairer, LiveSupervised
from fuzzy_avoid.training.saving import SaveResult, save_failure_reason
from fuzzy_avoid.training.stats import LearningStats

#: Checkpoint ``extra`` tag of the trainer node.
TRAINER_KIND = "fuzzy_avoid.trainer/1"
#: Name prefix of the temporary directory a save falls back to (:meth:`OnlineTrainer.rescue`).
RESCUE_PREFIX = "fuzzy_avoid-trainer-"
#: The trainer's phases.
PHASES = ("rl", "live")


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


def rebased(learner: ReinforcementLearner, rule_base: RuleBase) -> ReinforcementLearner:
    """``learner`` continued from ``rule_base``: its breakpoints frozen, its centres the new
    bases of eq. (17) (so the learner's rule base *is* ``rule_base``), omega zero and a new
    trial; the critic, the step counter, the counters and the random stream go on."""
    meta = json.loads(json.dumps(learner.state_meta()))
    meta["init_provenance"] = dict(rule_base.provenance)
    arrays = learner.state_arrays()
    arrays["init_breakpoints"] = np.array(rule_base.breakpoints, dtype=np.float64)
    arrays["init_speed"] = np.array(rule_base.speed, dtype=np.float64)
    arrays["init_steer"] = np.array(rule_base.steer, dtype=np.float64)
    for name in ("w", "e", "mubar", "p_prev", "trial_steps"):
        arrays[name] = np.zeros_like(arrays[name])
    return ReinforcementLearner.from_state(meta, arrays, "rebased learner")


class OnlineTrainer:
    """One robot's on-line learning, with saving and exact resume (module docstring).

    ``meta`` is JSON-able provenance (bags, supervised summary, init, command...) that is
    stored in the checkpoint and in every saved rule base.
    """

    def __init__(self, learner: ReinforcementLearner, *, output: Path, checkpoint: Path,
                 meta: Mapping[str, Any], stats: LearningStats | None = None,
                 live_counts: Mapping[str, Any] | None = None) -> None:
        if learner.n != 1:
            raise InputError("the trainer drives one robot")
        self.learner = learner
        self.output = Path(output)
        self.checkpoint = checkpoint_paths(checkpoint)
        self.meta = dict(meta)
        self.stats = stats or LearningStats()
        self.live: LiveSupervised | None = None
        self.pairer: LivePairer | None = None
        self._live_counts = dict(live_counts or {})
        self.recent_r: deque[float] = deque(maxlen=500)
        self.first_decision: float | None = None  # monotonic time of this session's first
        self.t0 = learner.t

    @classmethod
    def start(cls, init: RuleBase, *, output: Path, checkpoint: Path,
              params: RLParams | None = None, seed: int | None = 0,
              meta: Mapping[str, Any] | None = None) -> OnlineTrainer:
        """A fresh learner.  Not ``failure="zone"``: that would need someone to move the
        robot back at a zone entry, and over ROS the simulator backtracks on contact only
        (a robot not at all)."""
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
        """Continue from a trainer checkpoint (CheckpointError if it is not one), in the
        phase it was saved in."""
        learner, extra, arrays = load_checkpoint(checkpoint)
        if extra.get("kind") != TRAINER_KIND:
            raise CheckpointError(f"{checkpoint_paths(checkpoint)}: not a trainer checkpoint")
        session = dict(extra.get("session", {}))
        stats = LearningStats.from_json(dict(session.get("stats", {})),
                                        arrays.get("coverage_hits"))
        trainer = cls(learner, output=output, checkpoint=checkpoint,
                      meta=dict(extra.get("meta", {})), stats=stats,
                      live_counts=dict(session.get("live", {})))
        if session.get("phase") == "live":
            try:
                start = learner.rulebase(0).replace(breakpoints=arrays["live_breakpoints"],
                                                    steer=arrays["live_steer"])
            except (KeyError, ValueError) as exc:
                raise CheckpointError(f"{checkpoint_paths(checkpoint)}: the live phase's "
                                      f"rule base is missing or bad ({exc})") from None
            trainer.start_live(start)
        return trainer

    # -- phases -------------------------------------------------------------------------------

    @property
    def phase(self) -> str:
        """``live`` (demonstrations) or ``rl`` (reinforcement)."""
        return "live" if self.live is not None else "rl"

    def current(self) -> RuleBase:
        """The rule base learned so far (the provenance of how it was learned)."""
        return self.live.rulebase() if self.live is not None else self.learner.rulebase(0)

    def start_live(self, start: RuleBase | None = None, settle: float = SETTLE) -> None:
        """Learn from live demonstrations from now on, from ``start`` (default: the current
        rule base); no-op when already live."""
        if self.live is not None:
            return
        self.live = LiveSupervised(start if start is not None else self.current())
        self.pairer = LivePairer(self.learner.params.time_step, settle)
        self.pairer.restore(self._live_counts)

    def start_rl(self) -> int:
        """Learn by reinforcement from now on: the commands still waiting are paired and
        learned, then the learner is rebased on the demonstrations' rule base; returns the
        pairs learned at the switch (0 when already reinforcing)."""
        if self.live is None or self.pairer is None:
            return 0
        learned = self.flush_live()
        self._live_counts = self.pairer.summary()
        self.learner = rebased(self.learner, self.live.rulebase())
        self.live = None
        self.pairer = None
        return learned

    def interrupt(self) -> None:
        """The scans broke off (stale data, a pause): the next step begins a new trial,
        without a failure signal."""
        self.learner.new_trial([0])

    # -- the reinforcement step ---------------------------------------------------------------

    def decide(self, ranges: Sequence[float], collided: bool,
               guard_failed: bool = False) -> tuple[float, float]:
        """One learning step on a raw scan; returns (speed m/s, steering per step rad).

        ``collided`` says that the step that led to this scan ended in a collision (the
        bumper); ``guard_failed`` that the guard had to override the command of the last
        step (:mod:`fuzzy_avoid.training.robot`).  Both end the trial, and so does, with the
        recipe's ``failure="entry"``, an entry into eq. (9)'s zone.  Unusable (NaN)
        readings count as very near, as in the avoidance node.
        """
        if self.live is not None:
            raise InputError("the trainer learns from live demonstrations now, not by "
                             "reinforcement")
        if self.first_decision is None:
            self.first_decision = time.monotonic()
            self.t0 = self.learner.t
        d, _ = group_distances(np.asarray(ranges, dtype=np.float64), unusable="very_near")
        zone = False
        if self.learner.params.failure == "entry":  # eq. (9): entering the zone fails
            zone = bool(self.learner.zone_entries(d[None, :])[0])
        collided = bool(collided)
        failed = (zone or bool(guard_failed)) and not collided
        out = self.learner.step(d[None, :], [collided], [failed])
        last = self.learner.last
        assert last is not None
        self.recent_r.append(float(last.r[0]))
        causes = ("contact",) if collided else tuple(
            c for c, on in (("zone", zone), ("guard", guard_failed)) if on)
        self.stats.learning_step(causes)
        self.stats.cover(self.learner.x, d)
        return float(out[0, 0]), float(out[0, 1])

    # -- live demonstrations ------------------------------------------------------------------

    def _pairer(self) -> LivePairer:
        if self.pairer is None:
            raise InputError("the trainer learns by reinforcement now, not from live "
                             "demonstrations")
        return self.pairer

    def reading(self, index: int, t_ns: int, value: float, decoded: bool = True) -> None:
        """A sonar reading of a live demonstration (see :class:`LivePairer`)."""
        self._pairer().reading(index, t_ns, value, decoded)

    def command(self, t_ns: int, linear_x: float, angular_z: float) -> None:
        """A command of whoever drives (see :class:`LivePairer`)."""
        self._pairer().command(t_ns, linear_x, angular_z)

    def learn_due(self, now_ns: int) -> int:
        """Pair and learn the commands old enough (:meth:`LivePairer.due`); how many pairs."""
        return self.learn_pairs(self._pairer().due(now_ns))

    def flush_live(self) -> int:
        """Pair and learn every command still waiting (the end of a live phase)."""
        return self.learn_pairs(self.pairer.flush()) if self.pairer is not None else 0

    def learn_pairs(self, pairs: Pairs) -> int:
        """Train the live learner on ``pairs`` in order; returns how many."""
        if self.live is None or not len(pairs.y2d):
            return 0
        self.live.train(pairs.d, pairs.y2d)
        self.stats.cover(self.live.learner.breakpoints, pairs.d)
        return len(pairs.y2d)

    @property
    def live_counts(self) -> dict[str, Any]:
        """Live demonstrations so far: commands, pairs, skips by reason, clipped."""
        return self.pairer.summary() if self.pairer is not None else dict(self._live_counts)

    @property
    def pairs(self) -> int:
        """Live pairs learned so far (over every live phase)."""
        return int(self.live_counts.get("pairs", 0))

    # -- figures ------------------------------------------------------------------------------

    @property
    def steps(self) -> int:
        return self.learner.t

    @property
    def collisions(self) -> int:
        return int(self.learner.state.collisions[0])

    def status(self) -> dict[str, Any]:
        """Figures for a progress line and /diagnostics."""
        last = self.learner.last
        dw = float(math.hypot(*last.dw_norm[0])) if last is not None else 0.0
        done = self.steps - self.t0
        elapsed = 0.0 if self.first_decision is None else time.monotonic() - self.first_decision
        failures, interventions = self.stats.per_1000()
        return {
            "phase": self.phase,
            "steps": self.steps,
            "collisions": self.collisions,
            "failures": self.stats.failures,
            "interventions": self.stats.interventions,
            "recovery": self.stats.recovery,
            "failures_per_1000": failures,
            "interventions_per_1000": interventions,
            "coverage": self.stats.covered,
            "pairs": self.pairs,
            "commands": int(self.live_counts.get("commands", 0)),
            "mean_r": float(np.mean(self.recent_r)) if self.recent_r else 0.0,
            "dw": dw,
            # learning steps per second of this session, after its first decision
            "rate": (done - 1) / elapsed if done > 1 and elapsed > 0 else 0.0,
        }

    # -- saving -------------------------------------------------------------------------------

    def rulebase(self, stage: str, checkpoint: Path | None = None) -> RuleBase:
        """The current rule base with provenance; ``stage`` says how far training got.

        ``checkpoint`` is where the matching checkpoint was written, if not at the usual
        place (a rescued one), so that the provenance points at a file that exists.
        """
        s = self.stats
        prov: dict[str, Any] = {
            "made_by": "fuzzy_avoid trainer",
            "stage": stage,
            **self.meta,
            "phase": self.phase,
            "training": {"rl_steps": s.steps, "failures": s.failures,
                         "failure_causes": dict(s.causes),
                         "guard_interventions": s.interventions,
                         "recovery_decisions": s.recovery,
                         "rule_coverage": s.covered},
            "checkpoint": str(checkpoint or self.checkpoint),
        }
        if self.live is not None or self._live_counts:
            prov["live_demonstrations"] = {**self.live_counts,
                                           **(self.live.summary() if self.live else {})}
        if self.live is not None:
            return self.live.rulebase(prov)
        return self.learner.rulebase(0, provenance=prov)

    def _checkpoint_data(self) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
        """The checkpoint's ``extra`` and its arrays: phase, figures, a live phase's state."""
        extra = {"kind": TRAINER_KIND, "meta": self.meta,
                 "session": {"phase": self.phase, "stats": self.stats.to_json(),
                             "live": self.live_counts}}
        arrays: dict[str, np.ndarray] = {"coverage_hits": self.stats.hits}
        if self.live is not None:
            arrays["live_breakpoints"] = np.asarray(self.live.learner.breakpoints)
            arrays["live_steer"] = np.asarray(self.live.learner.steer)
        return extra, arrays

    def save(self, stage: str) -> tuple[Path, Path]:
        """Write the checkpoint, then the rule base (both atomically); returns both paths.

        Raises on the first file that cannot be written; :meth:`try_save` never does.
        """
        extra, arrays = self._checkpoint_data()
        ck = save_checkpoint(self.checkpoint, self.learner, extra=extra, extra_arrays=arrays)
        save_rulebase(self.rulebase(stage), self.output)
        return ck, self.output

    def _write_checkpoint(self, path: Path) -> str | None:
        """Write the checkpoint to ``path``; None, or why it could not be written."""
        extra, arrays = self._checkpoint_data()
        try:
            save_checkpoint(path, self.learner, extra=extra, extra_arrays=arrays)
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


__all__ = ["PHASES", "RESCUE_PREFIX", "TRAINER_KIND", "OnlineTrainer", "SaveResult", "rebased",
           "save_failure_reason", "supervised_from_bags"]
