"""`fuzzy-avoid train-rl`: reinforcement learning in-process on the library simulator.

``--resume CKPT`` continues the run saved in ``CKPT`` (:mod:`fuzzy_avoid.cli.rl_resume` says
where it writes and which options it ignores).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

from fuzzy_avoid.cli.rl_resume import load_run, name_ignored, png_of, resumed_paths, where
from fuzzy_avoid.cli.rl_run import (
    save_checkpoint,
    say_interrupted,
    stop_on_signals,
    write_rulebase,
)
from fuzzy_avoid.cli.train_rl_shared import add_arguments as add_shared_arguments
from fuzzy_avoid.cli.train_rl_shared import run_shared
from fuzzy_avoid.core.rl_params import recipe_params
from fuzzy_avoid.errors import (
    CliError,
)
from fuzzy_avoid.experiments.common import provenance
from fuzzy_avoid.files.checkpoint import checkpoint_paths
from fuzzy_avoid.files.rulebase_json import load_rulebase
from fuzzy_avoid.progress import Progress
from fuzzy_avoid.training.in_process import Relocation, RLTraining
from fuzzy_avoid.training.shared import SHARED_KIND
from sim_node.world import load_world


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "train-rl",
        help="fine-tune a rule base by reinforcement learning in the simulator (§III-C)",
        description="Reinforcement learning of the output centres (modified Sutton-Barto "
        "model with the stochastic perturbation generator, Table IV parameters) on the "
        "library simulator, in-process.  The shared recipe (default) trains one rule base "
        "from many robots in generated worlds and keeps the best one validated on the "
        "held-out tune split; --recipe paper trains one robot in one world as the paper "
        "does (at a collision it backtracks four steps and reverses its heading).  Writes "
        "the learned rule base (with provenance), a picture (the validation curve, or a "
        "trajectory like Fig. 9), and checkpoints to resume from.",
    )
    p.add_argument("--recipe", choices=("shared", "paper"), default="shared",
                   help="shared: many robots in many worlds learn one rule base (default; "
                   "docs/design.md, 'Making RL learn'); paper: one robot in one world")
    p.add_argument("--init", default=None, metavar="FILE",
                   help="initial rule base: a file, 'default' or 'paper-initial' (required, "
                   "except with --resume)")
    p.add_argument("--world", default=None,
                   help="world name or file: --recipe paper trains in it (default rl_arena); "
                   "the shared recipe adds it to its generated worlds")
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
    p.add_argument("--eligibility", choices=("printed", "perturbation", "noise"), default=None,
                   help="eq. 16 with the applied action y' (printed, the paper's), the "
                   "perturbation y' - y (classic ASE) or the SPG's draw (noise, the shared "
                   "recipe's)")
    p.add_argument("--critic", choices=("gradient", "printed"), default=None,
                   help="eq. 14 along the slope of G (gradient) or with the sign as printed "
                   "(default: the learner's, see docs/design.md)")
    p.add_argument("--failure", choices=("contact", "zone", "entry"), default=None,
                   help="what ends a trial: a contact (the paper's), also entering eq. 9's "
                   "r = -1 zone with the robot backtracked (zone), or entering the zone "
                   "where the robot goes on (entry, the shared recipe's)")
    p.add_argument("--centres", choices=("eq17", "additive"), default=None,
                   help="eq. 17's normalised centres (the paper's) or b = b_m + omega "
                   "(additive, the shared recipe's)")
    p.add_argument("--reward", choices=("eq9", "progress"), default=None,
                   help="eq. 9 (the paper's) or eq. 9 with the reward scaled by the speed up "
                   "to b_1 (progress, the shared recipe's)")
    p.add_argument("--anneal", type=float, default=None, metavar="T",
                   help="lower eq. 15's alpha to alpha T/(T + s) after s learning steps "
                   "(default: the recipe's)")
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
    add_shared_arguments(p)
    p.set_defaults(func=_run)


#: train-rl flag -> RLParams field, for the flags that change a learner parameter.
PARAM_FLAGS = (("tau", "tau"), ("psi", "psi"), ("eligibility", "eligibility"),
               ("critic", "critic_update"), ("failure", "failure"), ("centres", "centres"),
               ("reward", "reward"), ("anneal", "anneal"))


def _is_shared_checkpoint(path: Path) -> bool:
    """Does the checkpoint at ``path`` hold a shared run (else the paper's recipe)?"""
    try:
        doc = json.loads(checkpoint_paths(path).read_text())
    except (OSError, ValueError):
        return False  # the resume itself then says what is wrong with the file
    return isinstance(doc, dict) and isinstance(doc.get("extra"), dict) and \
        doc["extra"].get("kind") == SHARED_KIND


def _run(args: argparse.Namespace) -> int:
    if args.steps < 1:
        raise CliError("--steps must be >= 1", 2)
    if args.checkpoint_every < 0:
        raise CliError("--checkpoint-every must be >= 0", 2)
    if not args.resume and (args.init is None or args.output is None):
        raise CliError("give --init and -o (or --resume CKPT to continue a run)", 2)
    args.world_given = args.world is not None
    changes: dict[str, object] = {field: getattr(args, name) for name, field in PARAM_FLAGS
                                  if getattr(args, name) is not None}
    if args.no_spg:
        changes["spg"] = False
    shared = _is_shared_checkpoint(args.resume) if args.resume else args.recipe == "shared"
    if shared:
        return run_shared(args, changes)
    prov = provenance()
    training, out, ckpt, png = _start(args, changes, prov)
    return _train(args, training, prov, out, ckpt, png)


def _start(args: argparse.Namespace, changes: dict[str, object], prov: dict[str, Any]
           ) -> tuple[RLTraining, Path, Path, Path | None]:
    """The run of the paper's recipe: resumed from ``--resume``, or created from the flags;
    with where it writes (rule base, checkpoint, picture)."""
    if args.resume:
        training = load_run(args.resume, RLTraining.resume)
        training.meta.setdefault("commands", []).append(prov["command"])
        name_ignored(args, training.meta)
        out, ckpt, png = resumed_paths(args, training.meta)
    else:
        try:
            params = recipe_params("paper", **changes)
        except (ValueError, TypeError) as exc:
            raise CliError(str(exc), 2) from None
        noise = 0.0 if args.noise is None else args.noise
        if noise < 0:
            raise CliError("--noise must be >= 0", 2)
        init = load_rulebase(args.init)
        world = load_world(args.world or "rl_arena")
        start = world.start(args.start) if args.start else world.default_start
        out = Path(args.output)
        ckpt = args.checkpoint or out.with_suffix(".ckpt.json")
        png = png_of(args.png, out)
        training = RLTraining.create(
            init, world, params=params, seed=0 if args.seed is None else args.seed,
            starts=[tuple(start)], noise=noise,
            relocation=Relocation() if args.relocate_trapped else None,
            meta={"init": str(args.init), "start": args.start or next(iter(world.starts)),
                  "commands": [prov["command"]],
                  **({"why": args.why} if args.why else {})},
        )
    training.meta.update(where(out, ckpt, png))
    return training, out, ckpt, png


def _train(args: argparse.Namespace, training: RLTraining, prov: dict[str, Any], out: Path,
           ckpt: Path, png: Path | None) -> int:
    """Train up to ``--steps``, then write the checkpoint, the rule base and the picture."""
    from fuzzy_avoid.plots.rl import plot_trajectory

    remaining = args.steps - training.steps
    if remaining < 0:
        raise CliError(f"{args.resume}: the checkpoint is already at step {training.steps}, "
                       f"beyond --steps {args.steps}", 2)

    progress = Progress(args.steps, "train-rl", enabled=not args.quiet, start=training.steps)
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

    with stop_on_signals() as stop:
        training.run(remaining, on_step=on_step, stop=lambda: bool(stop))
    summary = {**training.summary(), "relocations": int(training.relocations[0])}
    progress.close(training.steps, collisions=summary["collisions"])
    # first: whatever happens to the rule base, the run is kept
    ckpt_error = save_checkpoint(training.save, ckpt)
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
    if not write_rulebase(rb, out, ckpt, training.steps, ckpt_error):
        return 1
    if png is not None:
        plot_trajectory(training.world, training.trace.poses[:, 0],
                        training.trace.collided[:, 0], png, moved=training.trace.moved[:, 0],
                        failed=training.trace.failed[:, 0],
                        title=f"train-rl in {training.meta.get('world')}: {training.steps} "
                        f"steps, {summary['collisions']} collisions, tau "
                        f"{float(training.learner.tau[0]):g}")
    interrupted = bool(stop)
    if args.json:
        print(json.dumps({**summary, "output": str(out), "checkpoint": str(ckpt),
                          "png": str(png) if png else None, "interrupted": interrupted}))
    wrote = ", ".join(str(p) for p in (out, None if ckpt_error else ckpt, png) if p)
    print(f"train-rl: wrote {wrote} ({training.steps} steps, {summary['collisions']} "
          "collisions)", file=sys.stderr)
    if interrupted:
        return say_interrupted(stop, training.steps, ckpt, args.steps)
    return 1 if ckpt_error is not None else 0
