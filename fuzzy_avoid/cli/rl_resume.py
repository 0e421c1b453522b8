"""Where a resumed ``train-rl`` run writes, and what it says about the options it ignores.

``--resume CKPT`` continues the run saved in ``CKPT``.  Its settings come from the
checkpoint: every option given beside ``--resume`` that it does not use (``--world``,
``--seed``, ``--tau``, ...) is named on stderr.  It writes where the run wrote (the rule
base, the picture or none, the checkpoint) only when ``CKPT`` is that run's own checkpoint
(the file its metadata names); a checkpoint copied elsewhere is a run of its own, which
writes beside the copy (``X.ckpt.json`` -> ``X.json``), so resuming a copy never touches
the original run's files.  Both recipes (:mod:`fuzzy_avoid.cli.train_rl`,
:mod:`fuzzy_avoid.cli.train_rl_shared`) resume by these rules.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

from fuzzy_avoid.errors import CheckpointError, FuzzyAvoidError, one_line
from fuzzy_avoid.files.checkpoint import checkpoint_paths

R = TypeVar("R")


def load_run(path: Path, resume: Callable[[Path], tuple[R, Any]]) -> R:
    """The run saved in ``path``; any problem with the file is one line naming it.

    The checkpoint's own format is checked by :func:`~fuzzy_avoid.files.checkpoint.
    load_checkpoint`; the training run's fields in it (simulator state, relocation) are
    read by ``resume`` (``RLTraining.resume`` or ``SharedTraining.resume``), whose
    complaints about a malformed field are ``TypeError``/``ValueError``/``KeyError``: those
    are the file's fault here.
    """
    try:
        training, _ = resume(path)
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


def png_of(option: Path | None, out: Path) -> Path | None:
    """The picture ``--png`` asks for: a path, None for 'none', default beside ``out``."""
    if option is not None and str(option).lower() == "none":
        return None
    return option or out.with_suffix(".png")


def where(out: Path, ckpt: Path, png: Path | None) -> dict[str, str]:
    """Where a run writes, absolute, kept in its checkpoint for the next --resume."""
    return {"output": str(out.expanduser().resolve()),
            "checkpoint": str(checkpoint_paths(ckpt.expanduser()).resolve()),
            "png": "none" if png is None else str(png.expanduser().resolve())}


#: Options a resumed run takes from its checkpoint instead: (dest, option text).
_RUN_SETTINGS = (("world", "--world"), ("start", "--start"), ("seed", "--seed"),
                 ("noise", "--noise"), ("tau", "--tau"), ("psi", "--psi"),
                 ("eligibility", "--eligibility"), ("critic", "--critic"),
                 ("failure", "--failure"), ("centres", "--centres"),
                 ("reward", "--reward"), ("anneal", "--anneal"), ("why", "--why"),
                 ("train_worlds", "--train-worlds"), ("robots", "--robots"),
                 ("train_noise", "--train-noise"), ("validate_every", "--validate-every"))


def name_ignored(args: argparse.Namespace, meta: dict[str, object]) -> None:
    """Say which of the options given beside --resume it does not use."""
    ignored = [f"{flag} {getattr(args, dest)}" for dest, flag in _RUN_SETTINGS
               if getattr(args, dest, None) is not None]
    ignored += [flag for flag in ("no_spg", "relocate_trapped") if getattr(args, flag)]
    ignored = [f"--{text.replace('_', '-')}" if not text.startswith("--") else text
               for text in ignored]
    if args.init is not None and args.init != meta.get("init"):
        ignored.insert(0, f"--init {args.init} (the run started from {meta.get('init')})")
    if ignored:
        print(f"train-rl: resuming {args.resume}: the run's settings come from the "
              f"checkpoint; ignoring {', '.join(ignored)}", file=sys.stderr)


def same_run(resume: Path, meta: dict[str, object]) -> bool:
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


def resumed_paths(args: argparse.Namespace, meta: dict[str, object]
                   ) -> tuple[Path, Path, Path | None]:
    """(rule base, checkpoint, picture) of a resumed run (see the module docstring)."""
    ckpt = args.checkpoint or args.resume
    recorded_png = meta.get("png")
    if same_run(args.resume, meta):
        out = args.output or Path(str(meta.get("output") or beside(args.resume)))
        if args.png is not None:
            return out, ckpt, png_of(args.png, out)
        if recorded_png == "none":
            return out, ckpt, None
        return out, ckpt, Path(str(recorded_png)) if recorded_png else out.with_suffix(".png")
    out = args.output or beside(checkpoint_paths(args.resume))
    if args.output is None and meta.get("output"):
        print(f"train-rl: {args.resume} is not the checkpoint of the run that wrote "
              f"{meta.get('output')} (a copy?): writing beside it, {out}", file=sys.stderr)
    declined = args.png is None and recorded_png == "none"
    return out, ckpt, None if declined else png_of(args.png, out)


def beside(checkpoint: Path) -> Path:
    """The rule base a checkpoint ``X.ckpt.json`` belongs to: ``X.json``."""
    name = Path(checkpoint).name
    stem = name[: -len(".ckpt.json")] if name.endswith(".ckpt.json") else Path(name).stem
    return Path(checkpoint).with_name(stem + ".json")


__all__ = ["beside", "load_run", "name_ignored", "png_of", "resumed_paths", "same_run", "where"]
