"""What the ``trainer`` is asked to do, and how it starts: fresh (the supervised phase on
the bags first) or resumed from its checkpoint (ROS-free).

:class:`TrainerSetup` is the node's parameters as plain values; :func:`start_or_resume`
turns them into an :class:`~fuzzy_avoid.training.online.OnlineTrainer`, refusing before
anything is read or written an output that could not be written
(:func:`refuse_unwritable`).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from fuzzy_avoid.core.constants import TIME_STEP
from fuzzy_avoid.core.rl_params import recipe_params
from fuzzy_avoid.errors import (
    BagError,
    CheckpointError,
    FuzzyAvoidError,
    InputError,
    StartupError,
    one_line,
)
from fuzzy_avoid.files.atomic import why_unwritable
from fuzzy_avoid.files.checkpoint import checkpoint_paths
from fuzzy_avoid.files.rulebase_json import load_rulebase
from fuzzy_avoid.training.online import OnlineTrainer, supervised_from_bags
from fuzzy_avoid.training.saving import SaveResult

#: Where the trainer's robot runs: against sim_node (lockstep, bumper, backtracking) or on
#: a robot (real time, the guard on every command).
TARGETS = ("sim", "robot")
#: Where the demonstrations come from.
DEMONSTRATIONS = ("bags", "live")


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
    demonstrations: str = "bags"
    target: str = "sim"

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
            f"({trainer.collisions} collisions so far, {trainer.pairs} live pairs) in phase "
            f"{trainer.phase}; bags not re-read")
        if setup.demonstrations == "live" and trainer.phase != "live":
            trainer.start_live()
            say("demonstrations:=live: learning from live demonstrations")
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
                            "simulator": ("sim_node over ROS" if setup.target == "sim" else
                                          "none: a robot (or a stand-in) over ROS, guarded"),
                            "target": setup.target}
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
    if setup.demonstrations == "live":
        trainer.start_live(init)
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


__all__ = ["DEMONSTRATIONS", "TARGETS", "TrainerSetup", "refuse_unwritable", "start_or_resume"]
