"""`fuzzy-avoid train-rl` with the shared recipe (the default): many robots, one rule base.

:func:`run_shared` is called by :mod:`fuzzy_avoid.cli.train_rl` for ``--recipe shared`` and
for ``--resume`` of a shared run's checkpoint.  It builds a
:class:`fuzzy_avoid.training.shared.SharedTraining` (robots in generated ``train`` worlds,
plus any ``--world`` given), validates on the held-out ``tune`` split every
``--validate-every`` learning steps and writes the best validated rule base (``--keep
best``, the default) or the last one, with the validation curve as a picture.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from fuzzy_avoid.cli.rl_resume import load_run, name_ignored, png_of, resumed_paths, where
from fuzzy_avoid.cli.rl_run import (
    save_checkpoint,
    say_interrupted,
    stop_on_signals,
    write_rulebase,
)
from fuzzy_avoid.core.rl_params import recipe_params
from fuzzy_avoid.errors import CliError, InputError
from fuzzy_avoid.experiments.common import provenance
from fuzzy_avoid.experiments.validation import tune_validator
from fuzzy_avoid.files.rulebase_json import load_rulebase
from fuzzy_avoid.progress import Progress
from fuzzy_avoid.training.shared import SharedSetup, SharedTraining

#: Flags of the paper's recipe that a shared run has no use for.
PAPER_ONLY = ("start", "relocate_trapped")


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The flags of the shared recipe (``train-rl --recipe shared``)."""
    g = p.add_argument_group("shared recipe (the default)")
    g.add_argument("--train-worlds", type=int, default=None, metavar="W",
                   help="generated worlds of the train split (default 64)")
    g.add_argument("--robots", type=int, default=None, metavar="R",
                   help="robots per world (default 8)")
    g.add_argument("--train-noise", default=None, metavar="N,N,...",
                   help="sonar noise ratio per world, cycled (default 0)")
    g.add_argument("--validate-every", type=int, default=None, metavar="K",
                   help="validate on the tune split every K learning steps (default: "
                   "--steps / 10; 0: never, and --keep last)")
    g.add_argument("--validation", default="20,20", metavar="WORLDS,STARTS",
                   help="tune-split worlds and starts of a validation (default 20,20)")
    g.add_argument("--keep", choices=("best", "last"), default="best",
                   help="write the best validated rule base (default) or the last")


def _setup(args: argparse.Namespace) -> SharedSetup:
    base = SharedSetup()
    changes: dict[str, Any] = {}
    if args.train_worlds is not None:
        changes["train_worlds"] = args.train_worlds
    if args.robots is not None:
        changes["robots"] = args.robots
    if args.world_given:
        changes["named_worlds"] = (args.world,)
    if args.train_noise is not None:
        try:
            changes["noise"] = tuple(float(v) for v in args.train_noise.split(",") if v.strip())
        except ValueError:
            raise CliError(f"--train-noise: not a list of numbers: {args.train_noise!r}",
                           2) from None
    try:
        return SharedSetup(**{**base.to_dict(), **changes,
                              "named_worlds": tuple(changes.get("named_worlds", ())),
                              "noise": tuple(changes.get("noise", base.noise))})
    except InputError as exc:
        raise CliError(str(exc), 2) from None


def _validation(args: argparse.Namespace) -> tuple[int, int]:
    try:
        worlds, starts = (int(v) for v in args.validation.split(","))
    except ValueError:
        raise CliError(f"--validation: give WORLDS,STARTS, e.g. 20,10, got "
                       f"{args.validation!r}", 2) from None
    if worlds < 1 or starts < 1:
        raise CliError("--validation: WORLDS and STARTS must be >= 1", 2)
    return worlds, starts


def _create(args: argparse.Namespace, prov: dict[str, Any],
            changes: dict[str, Any]) -> SharedTraining:
    unused = [f"--{n.replace('_', '-')}" for n in PAPER_ONLY if getattr(args, n)]
    if unused:
        raise CliError(f"{', '.join(unused)}: only for --recipe paper", 2)
    if args.noise:
        raise CliError("--noise: for --recipe shared use --train-noise (per world)", 2)
    try:
        params = recipe_params("shared", **changes)
    except (InputError, TypeError) as exc:
        raise CliError(str(exc), 2) from None
    init = load_rulebase(args.init)
    worlds, starts = _validation(args)
    every = (args.validate_every if args.validate_every is not None
             else max(1, args.steps // 10))
    meta = {"init": str(args.init), "commands": [prov["command"]],
            "validate_every": every, "validation": [worlds, starts], "keep": args.keep,
            **({"why": args.why} if args.why else {})}
    seed = 0 if args.seed is None else args.seed
    return SharedTraining.create(init, _setup(args), params, seed=seed, meta=meta)


def run_shared(args: argparse.Namespace, changes: dict[str, Any]) -> int:
    """``train-rl`` for a shared run (fresh, or ``--resume`` of a shared checkpoint)."""
    prov = provenance()
    if args.resume:
        training = load_run(args.resume, SharedTraining.resume)
        training.meta.setdefault("commands", []).append(prov["command"])
        name_ignored(args, training.meta)
        out, ckpt, png = resumed_paths(args, training.meta)
    else:
        training = _create(args, prov, changes)
        out = Path(args.output)
        ckpt = args.checkpoint or out.with_suffix(".ckpt.json")
        png = png_of(args.png, out)
    meta = training.meta
    meta.update(where(out, ckpt, png))
    every = int(meta.get("validate_every", 0))
    keep = str(meta.get("keep", "best")) if every else "last"
    if every:
        worlds, starts = meta.get("validation", [20, 20])
        validator, vdesc = tune_validator(worlds=int(worlds), starts=int(starts))
        training.validate_with(validator, every)
        meta["validation_description"] = vdesc
    if args.steps < training.steps:
        raise CliError(f"{args.resume}: the checkpoint is already at step {training.steps}, "
                       f"beyond --steps {args.steps}", 2)

    bar = Progress(args.steps, "train-rl", enabled=not args.quiet, start=training.steps)
    next_ckpt = {"at": (training.steps // args.checkpoint_every + 1) * args.checkpoint_every
                 if args.checkpoint_every else None}

    def on_step(tr: SharedTraining) -> None:
        at = next_ckpt["at"]
        if at is not None and tr.steps >= at:
            next_ckpt["at"] = at + args.checkpoint_every
            try:
                tr.save(ckpt)
            except OSError as exc:
                print(f"\ntrain-rl: warning: cannot write checkpoint {ckpt} "
                      f"({exc.strerror or exc}); training goes on", file=sys.stderr)
        contacts = tr.summary()["collisions"]
        if tr.validation.history:
            bar.update(tr.steps, collisions=contacts,
                       valid=tr.validation.history[-1]["collision_free"])
        else:
            bar.update(tr.steps, collisions=contacts)

    with stop_on_signals() as stop:
        training.run(args.steps, on_step=on_step, stop=lambda: bool(stop))
    summary = training.summary()
    bar.close(training.steps, collisions=summary["collisions"])
    ckpt_error = save_checkpoint(training.save, ckpt)  # first: the run is kept
    which = keep if training.validation.best_step >= 0 else "last"
    rb = training.rulebase(which, provenance={
        "made_by": "fuzzy-avoid train-rl", "command": prov["command"],
        "commands": meta.get("commands", [prov["command"]]), "init": meta.get("init"),
        "seed": meta.get("seed"), "kept": which,
        "validation": meta.get("validation_description"),
        "fuzzy_avoid_version": prov["fuzzy_avoid_version"], "git_commit": prov["git_commit"],
        "date": prov["date"], "checkpoint": str(ckpt),
        **({"why": meta["why"]} if meta.get("why") else {})})
    if not write_rulebase(rb, out, ckpt, training.steps, ckpt_error):
        return 1
    png = _picture(training, png)
    if args.json:
        print(json.dumps({**summary, "kept": which, "output": str(out),
                          "checkpoint": str(ckpt), "png": str(png) if png else None,
                          "interrupted": bool(stop)}))
    wrote = ", ".join(str(p) for p in (out, None if ckpt_error else ckpt, png) if p)
    best = training.validation.best_score
    print(f"train-rl: wrote {wrote} ({training.steps} learning steps of {training.batch.n} "
          f"robots in {len(training.batch.sims)} worlds, {summary['collisions']} contacts; "
          + (f"kept the {which} rule base: step {training.validation.best_step}, "
             f"collision-free {best['collision_free']:.3f} on the tune split)"
             if which == "best" else "kept the last rule base)"), file=sys.stderr)
    if stop:
        return say_interrupted(stop, training.steps, ckpt, args.steps)
    return 1 if ckpt_error is not None else 0


def _picture(training: SharedTraining, png: Path | None) -> Path | None:
    """The validation curve (collision-free rate on the tune split against steps)."""
    if png is None or not training.validation.history:
        return None
    import numpy as np

    from fuzzy_avoid.plots.rl import plot_curves

    hist = training.validation.history
    return plot_curves({"collision-free (tune split)":
                        np.array([h["collision_free"] for h in hist])},
                       png,
                       title=f"train-rl (shared): validation every "
                       f"{training.validate_every} learning steps",
                       xlabel="validation", ylabel="share of runs")


__all__ = ["add_arguments", "run_shared"]
