"""`fuzzy-avoid train-rl`: reinforcement learning in-process on the library simulator.

``--resume CKPT`` continues the run saved in ``CKPT``.  Its settings come from the
checkpoint: every option given beside ``--resume`` that it does not use (``--world``,
``--seed``, ``--tau``, ...) is named on stderr.  It writes where the run wrote (the rule
base, the picture or none, the checkpoint) only when ``CKPT`` is that run's own checkpoint
(the file its metadata names); a checkpoint copied elsewhere is a run of its own, which
writes beside the copy (``X.ckpt.json`` -> ``X.json``), so resuming a copy never touches
the original run's files.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import sys
from pathlib import Path
from types import FrameType

import numpy as np

from fuzzy_avoid.core.reinforcement import RLParams
from fuzzy_avoid.errors import (
    CheckpointError,
    CliError,
    FuzzyAvoidError,
    RuleBaseFileError,
    one_line,
)
from fuzzy_avoid.experiments.common import provenance
from fuzzy_avoid.files.checkpoint import checkpoint_paths
from fuzzy_avoid.files.rulebase_json import load_rulebase, save_rulebase
from fuzzy_avoid.progress import Progress
from fuzzy_avoid.training.in_process import Relocation, RLTraining
from sim_node.world import load_world


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "train-rl",
        help="fine-tune a rule base by reinforcement learning in the simulator (§III-C)",
        description="Reinforcement learning of the output centres (modified Sutton-Barto "
        "model with the stochastic perturbation generator, Table IV parameters) on the "
        "library simulator, in-process.  At a collision the robot backtracks four steps and "
        "reverses its heading; a new trial starts.  Writes the learned rule base (with "
        "provenance), a trajectory picture like Fig. 9, and checkpoints to resume from.",
    )
    p.add_argument("--init", default=None, metavar="FILE",
                   help="initial rule base: a file, 'default' or 'paper-initial' (required, "
                   "except with --resume)")
    p.add_argument("--world", default=None, help="world name or file (default rl_arena)")
    p.add_argument("--start", default=None, metavar="NAME",
                   help="named start pose of the world (default: its first)")
    p.add_argument("--steps", type=int, required=True, metavar="N",
                   help="learning steps in total (a resumed run continues up to N)")
    p.add_argument("-o", "--output", type=Path, default=None, metavar="OUT.json",
                   help="where to write the learned rule base (required, except with "
                   "--resume: then where the run wrote it)")
    p.add_argument("--tau", type=float, default=None,
                   help="SPG threshold tau of eq. 18 (default Table IV: 0.25)")
    p.add_argument("--psi", type=float, default=None, help="psi of eq. 18 (default 1.0)")
    p.add_argument("--eligibility", choices=("printed", "perturbation"), default=None,
                   help="eq. 16 with the applied action y' (printed, default) or the "
                   "perturbation y' - y (classic ASE)")
    p.add_argument("--critic", choices=("gradient", "printed"), default=None,
                   help="eq. 14 along the slope of G (gradient) or with the sign as printed "
                   "(default: the learner's, see docs/design.md)")
    p.add_argument("--failure", choices=("contact", "zone"), default=None,
                   help="what ends a trial: a contact (default) or also entering eq. 9's "
                   "r = -1 zone (the robot is then backtracked as after a contact)")
    p.add_argument("--no-spg", action="store_true",
                   help="no stochastic perturbation (the original Sutton-Barto model)")
    p.add_argument("--noise", type=float, default=None,
                   help="sonar noise n (sigma = n d) in the simulator (default 0)")
    p.add_argument("--relocate-trapped", action="store_true",
                   help="move a robot trapped in a small loop (or colliding back and forth) "
                   "to a random free pose, as the paper did by hand (§V-B)")
    p.add_argument("--seed", type=int, default=None, help="random seed (default 0)")
    p.add_argument("--why", default=None, metavar="TEXT",
                   help="why this run was made this way, kept in the rule base's provenance "
                   "(e.g. the measurements that chose its settings)")
    p.add_argument("--checkpoint-every", type=int, default=0, metavar="K",
                   help="write a checkpoint every K steps (default: only at the end / on "
                   "interrupt)")
    p.add_argument("--checkpoint", type=Path, default=None, metavar="CKPT",
                   help="checkpoint path (default: OUT with .ckpt.json)")
    p.add_argument("--resume", type=Path, default=None, metavar="CKPT",
                   help="continue the run saved in this checkpoint (its settings come from "
                   "it; a copied checkpoint writes beside itself)")
    p.add_argument("--png", type=Path, default=None,
                   help="trajectory picture (default: OUT with .png; 'none' to skip)")
    p.add_argument("--json", action="store_true",
                   help="print a JSON summary (collisions, steps, final ||Δω||) on stdout")
    p.add_argument("--quiet", action="store_true", help="no progress line")
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:

    from fuzzy_avoid.plots.rl import plot_trajectory

    if args.steps < 1:
        raise CliError("--steps must be >= 1", 2)
    if args.checkpoint_every < 0:
        raise CliError("--checkpoint-every must be >= 0", 2)
    if not args.resume and (args.init is None or args.output is None):
        raise CliError("give --init and -o (or --resume CKPT to continue a run)", 2)
    prov = provenance()
    if args.resume:
        training = _resume(args.resume)
        training.meta.setdefault("commands", []).append(prov["command"])
        _name_ignored(args, training.meta)
        out, ckpt, png = _resumed_paths(args, training.meta)
    else:
        changes: dict[str, object] = {}
        for name, field in (("tau", "tau"), ("psi", "psi"), ("eligibility", "eligibility"),
                            ("critic", "critic_update"), ("failure", "failure")):
            if getattr(args, name) is not None:
                changes[field] = getattr(args, name)
        if args.no_spg:
            changes["spg"] = False
        try:
            params = RLParams(**changes)  # type: ignore[arg-type]
        except ValueError as exc:
            raise CliError(str(exc), 2) from None
        noise = 0.0 if args.noise is None else args.noise
        if noise < 0:
            raise CliError("--noise must be >= 0", 2)
        init = load_rulebase(args.init)
        world = load_world(args.world or "rl_arena")
        start = world.start(args.start) if args.start else world.default_start
        out = Path(args.output)
        ckpt = args.checkpoint or out.with_suffix(".ckpt.json")
        png = _png_of(args.png, out)
        training = RLTraining.create(
            init, world, params=params, seed=0 if args.seed is None else args.seed,
            starts=[tuple(start)], noise=noise,
            relocation=Relocation() if args.relocate_trapped else None,
            meta={"init": str(args.init), "start": args.start or next(iter(world.starts)),
                  "commands": [prov["command"]],
                  **({"why": args.why} if args.why else {})},
        )
    training.meta.update(_where(out, ckpt, png))
    remaining = args.steps - training.steps
    if remaining < 0:
        raise CliError(f"{args.resume}: the checkpoint is already at step {training.steps}, "
                       f"beyond --steps {args.steps}", 2)

    stop = {"signal": 0}

    def _on_signal(signum: int, _frame: FrameType | None) -> None:
        stop["signal"] = signum

    previous = {s: signal.signal(s, _on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    progress = Progress(args.steps, "train-rl", enabled=not args.quiet)
    window = 500
    warned: dict[str, bool] = {}

    def on_step(tr: RLTraining) -> None:
        t = tr.steps
        if args.checkpoint_every and t % args.checkpoint_every == 0:
            try:
                tr.save(ckpt)
            except OSError as exc:  # the run goes on in memory; the next save tries again
                if not warned.get("checkpoint"):
                    warned["checkpoint"] = True
                    print(f"\ntrain-rl: warning: cannot write checkpoint {ckpt} at step {t} "
                          f"({exc.strerror or exc}); training goes on, later checkpoints "
                          f"will try again", file=sys.stderr)
        if t % 50 == 0 or t == args.steps:
            recent = tr.trace.r[-window:, 0] if tr.trace.length else np.zeros(1)
            last = tr.learner.last
            dw = float(np.hypot(*last.dw_norm[0])) if last is not None else 0.0
            progress.update(t, collisions=int(tr.collisions()[0]),
                            mean_r=float(recent.mean()), dw=dw)

    try:
        training.run(remaining, on_step=on_step, stop=lambda: bool(stop["signal"]))
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
    summary = {**training.summary(), "relocations": int(training.relocations[0])}
    progress.close(training.steps, collisions=summary["collisions"])
    ckpt_error: OSError | None = None
    try:
        training.save(ckpt)  # first: whatever happens to the rule base, the run is kept
    except OSError as exc:
        ckpt_error = exc

    rb = training.learner.rulebase(0, provenance={
        "made_by": "fuzzy-avoid train-rl",
        "command": prov["command"],
        "commands": training.meta.get("commands", [prov["command"]]),
        "init": training.meta.get("init"),
        "world": training.meta.get("world"),
        "start": training.meta.get("start"),
        "seed": training.meta.get("seed"),
        "noise": training.meta.get("noise"),
        "relocated_trapped": int(training.relocations[0]),
        "fuzzy_avoid_version": prov["fuzzy_avoid_version"],
        "git_commit": prov["git_commit"],
        "date": prov["date"],
        "checkpoint": str(ckpt),
        **({"why": training.meta["why"]} if training.meta.get("why") else {}),
    })
    try:
        save_rulebase(rb, out)
    except (RuleBaseFileError, OSError) as exc:
        why = exc if isinstance(exc, RuleBaseFileError) else (exc.strerror or exc)
        if ckpt_error is not None:
            print(f"train-rl: could not write {out} ({why}) nor the checkpoint {ckpt} "
                  f"({ckpt_error.strerror or ckpt_error}): the run is lost", file=sys.stderr)
        else:
            print(f"train-rl: could not write {out}: {why}\n"
                  f"train-rl: the run is kept in the checkpoint {ckpt} (step "
                  f"{training.steps}); write its rule base elsewhere with: fuzzy-avoid "
                  f"train-rl --resume {ckpt} --steps {training.steps} -o NEW.json",
                  file=sys.stderr)
        return 1
    if ckpt_error is not None:
        print(f"train-rl: wrote {out}, but could not write the checkpoint {ckpt} "
              f"({ckpt_error.strerror or ckpt_error}): this run cannot be resumed",
              file=sys.stderr)
    if png is not None:
        plot_trajectory(training.world, training.trace.poses[:, 0],
                        training.trace.collided[:, 0], png, moved=training.trace.moved[:, 0],
                        failed=training.trace.failed[:, 0],
                        title=f"train-rl in {training.meta.get('world')}: {training.steps} "
                        f"steps, {summary['collisions']} collisions, tau "
                        f"{float(training.learner.tau[0]):g}")
    interrupted = bool(stop["signal"])
    if args.json:
        print(json.dumps({**summary, "output": str(out), "checkpoint": str(ckpt),
                          "png": str(png) if png else None, "interrupted": interrupted}))
    wrote = ", ".join(str(p) for p in (out, None if ckpt_error else ckpt, png) if p)
    print(f"train-rl: wrote {wrote} ({training.steps} steps, {summary['collisions']} "
          "collisions)", file=sys.stderr)
    if interrupted:
        print(f"train-rl: interrupted at step {training.steps}; continue with: fuzzy-avoid "
              f"train-rl --resume {ckpt} --steps {args.steps}", file=sys.stderr)
        return 128 + int(stop["signal"])  # 130 after SIGINT, 143 after SIGTERM
    return 1 if ckpt_error is not None else 0


def _resume(path: Path) -> RLTraining:
    """The run saved in ``path``; any problem with the file is one line naming it.

    The checkpoint's own format is checked by :func:`~fuzzy_avoid.files.checkpoint.
    load_checkpoint`; the training run's fields in it (simulator state, relocation) are
    read by :meth:`RLTraining.resume`, whose complaints about a malformed field are
    ``TypeError``/``ValueError``/``KeyError``: those are the file's fault here.
    """
    try:
        training, _ = RLTraining.resume(path)
    except CheckpointError as exc:
        if str(path.parent) in str(exc):  # it names the file at fault already
            raise
        raise CheckpointError(f"{path}: {one_line(exc)}") from None
    except FuzzyAvoidError as exc:  # e.g. the world it names: say which checkpoint named it
        raise CheckpointError(f"{path}: {one_line(exc)}") from None
    except (TypeError, ValueError, KeyError, AttributeError) as exc:
        raise CheckpointError(f"{path}: not a usable training checkpoint ("
                              f"{type(exc).__name__}: {one_line(exc)[:160]})") from None
    return training


def _png_of(option: Path | None, out: Path) -> Path | None:
    """The picture ``--png`` asks for: a path, None for 'none', default beside ``out``."""
    if option is not None and str(option).lower() == "none":
        return None
    return option or out.with_suffix(".png")


def _where(out: Path, ckpt: Path, png: Path | None) -> dict[str, str]:
    """Where a run writes, absolute, kept in its checkpoint for the next --resume."""
    return {"output": str(out.expanduser().resolve()),
            "checkpoint": str(checkpoint_paths(ckpt.expanduser()).resolve()),
            "png": "none" if png is None else str(png.expanduser().resolve())}


#: Options a resumed run takes from its checkpoint instead: (dest, option text).
_RUN_SETTINGS = (("world", "--world"), ("start", "--start"), ("seed", "--seed"),
                 ("noise", "--noise"), ("tau", "--tau"), ("psi", "--psi"),
                 ("eligibility", "--eligibility"), ("critic", "--critic"),
                 ("failure", "--failure"), ("why", "--why"))


def _name_ignored(args: argparse.Namespace, meta: dict[str, object]) -> None:
    """Say which of the options given beside --resume it does not use."""
    ignored = [f"{flag} {getattr(args, dest)}" for dest, flag in _RUN_SETTINGS
               if getattr(args, dest) is not None]
    ignored += [flag for flag in ("no_spg", "relocate_trapped") if getattr(args, flag)]
    ignored = [f"--{text.replace('_', '-')}" if not text.startswith("--") else text
               for text in ignored]
    if args.init is not None and args.init != meta.get("init"):
        ignored.insert(0, f"--init {args.init} (the run started from {meta.get('init')})")
    if ignored:
        print(f"train-rl: resuming {args.resume}: the run's settings come from the "
              f"checkpoint; ignoring {', '.join(ignored)}", file=sys.stderr)


def _same_run(resume: Path, meta: dict[str, object]) -> bool:
    """Whether ``resume`` is the checkpoint the run itself wrote (not a copy elsewhere)."""
    given = checkpoint_paths(resume.expanduser())
    recorded = meta.get("checkpoint")
    if not recorded:  # written before checkpoints recorded themselves: the default place
        output = meta.get("output")
        recorded = str(Path(str(output)).with_suffix(".ckpt.json")) if output else None
    if not recorded:
        return False
    try:
        return os.path.samefile(given, str(recorded))
    except OSError:
        return False


def _resumed_paths(args: argparse.Namespace, meta: dict[str, object]
                   ) -> tuple[Path, Path, Path | None]:
    """(rule base, checkpoint, picture) of a resumed run (see the module docstring)."""
    ckpt = args.checkpoint or args.resume
    recorded_png = meta.get("png")
    if _same_run(args.resume, meta):
        out = args.output or Path(str(meta.get("output") or _beside(args.resume)))
        if args.png is not None:
            return out, ckpt, _png_of(args.png, out)
        if recorded_png == "none":
            return out, ckpt, None
        return out, ckpt, Path(str(recorded_png)) if recorded_png else out.with_suffix(".png")
    out = args.output or _beside(checkpoint_paths(args.resume))
    if args.output is None and meta.get("output"):
        print(f"train-rl: {args.resume} is not the checkpoint of the run that wrote "
              f"{meta.get('output')} (a copy?): writing beside it, {out}", file=sys.stderr)
    declined = args.png is None and recorded_png == "none"
    return out, ckpt, None if declined else _png_of(args.png, out)


def _beside(checkpoint: Path) -> Path:
    """The rule base a checkpoint ``X.ckpt.json`` belongs to: ``X.json``."""
    name = Path(checkpoint).name
    stem = name[: -len(".ckpt.json")] if name.endswith(".ckpt.json") else Path(name).stem
    return Path(checkpoint).with_name(stem + ".json")
