"""What the ``trainer`` says about its saves: the resume command, a failed periodic save,
the final save and its rescue (ROS-free text, so the messages are tested on their own).

A save that fails never ends a run (hours of learning are worth more than one file): each
failed save is one warning naming each file it could not write and why, which file it did
write, and the command that resumes from the checkpoint; the final save writes what it
could not write into a temporary directory instead
(:meth:`~fuzzy_avoid.training.online.OnlineTrainer.rescue`) and says where and how to
resume.
"""

from __future__ import annotations

import shlex
import sys
from collections.abc import Sequence
from pathlib import Path

from fuzzy_avoid.training.saving import SaveResult

#: Parameters :func:`_resume_command` sets itself (any earlier ``-p`` of them is dropped).
_RESUME_PARAMS = ("checkpoint", "output", "resume")


def _command_line(args: Sequence[str] | None = None) -> str:
    """The command that started this process (or runs ``args``), as a user would type it."""
    args = sys.argv[1:] if args is None else args
    return shlex.join(["ros2", "run", "fuzzy_avoid", "trainer", *args])


def _resume_command(checkpoint: Path, output: Path, args: Sequence[str] | None = None) -> str:
    """This process's command, set to resume from ``checkpoint`` and save to ``output``.

    What a failed save tells the user to run: the same parameters (so the same
    ``rl_steps``: a finished run only writes its rule base and exits, an unfinished one
    goes on), with ``checkpoint`` pinned -- by default it follows ``output`` -- and
    ``resume`` on.  Earlier ``-p`` settings of these are dropped, the new ones go at the
    end of the last ``--ros-args`` section, where they win over a parameter file.
    """
    given = list(sys.argv[1:] if args is None else args)
    kept: list[str] = []
    i = 0
    while i < len(given):
        if (given[i] in ("-p", "--param") and i + 1 < len(given)
                and given[i + 1].split(":=", 1)[0] in _RESUME_PARAMS):
            i += 2
            continue
        kept.append(given[i])
        i += 1
    ours = ["-p", f"checkpoint:={checkpoint}", "-p", f"output:={output}"]
    if "--ros-args" not in kept:
        kept.append("--ros-args")
    start = len(kept) - 1 - kept[::-1].index("--ros-args")
    end = kept.index("--", start) if "--" in kept[start:] else len(kept)
    return _command_line([*kept[:end], *ours, *kept[end:]])


def periodic_failure(saved: SaveResult, *, next_save: str, checkpoint_step: int) -> str:
    """The warning of a failed save during training: what failed and why, what was kept,
    how to resume, and that training goes on (``next_save``: when the next save comes,
    e.g. "the next save (step 40)"; ``checkpoint_step``: the step of the checkpoint that is
    on disk)."""
    t, ck, out = saved.step, saved.checkpoint, saved.output
    going_on = f"training goes on and {next_save} tries again"
    if saved.checkpoint_error is None:
        return (f"cannot save the rule base {out} at step {t}: {saved.output_error}; "
                f"kept the checkpoint {ck} (step {t}), which a restart resumes from: "
                f"{_resume_command(ck, out)} (once {out} can be written, or with "
                f"another output:=); {going_on}")
    on_disk = (f"a restart resumes from the checkpoint of step {checkpoint_step}"
               if ck.exists() else "no checkpoint is on disk")
    if saved.output_error is None:
        return (f"cannot save the checkpoint {ck} at step {t}: {saved.checkpoint_error}; "
                f"saved the rule base {out} (step {t}), but {on_disk}; {going_on}")
    return (f"cannot save the checkpoint {ck} ({saved.checkpoint_error}) nor the rule "
            f"base {out} ({saved.output_error}) at step {t}: {on_disk}; {going_on} "
            "(if it still cannot, it saves to a temporary directory and says so)")


def final_failure(why: str, summary: str, saved: SaveResult, rescued: SaveResult) -> str:
    """The line of a final save that could not write everything where it belongs: what
    was rescued where, and the command that resumes (``summary``: the run's figures)."""
    parts = [f"{why} (step {saved.step}; {summary}"]
    if saved.output_error is not None:
        parts.append(f"could not write the final rule base {saved.output}: "
                     f"{saved.output_error}")
        parts.append(f"saved it as {rescued.output} instead" if rescued.output_error is None
                     else f"nor a copy in a temporary directory ({rescued.output_error})")
    if saved.checkpoint_error is not None:
        parts.append(f"could not write the checkpoint {saved.checkpoint}: "
                     f"{saved.checkpoint_error}")
        parts.append(f"saved it as {rescued.checkpoint} instead"
                     if rescued.checkpoint_error is None else
                     f"nor in a temporary directory ({rescued.checkpoint_error}): this run "
                     "cannot be resumed")
    if rescued.checkpoint_error is None:
        parts.append(f"to resume from it (a finished run just writes {saved.output}): "
                     f"{_resume_command(rescued.checkpoint, saved.output)}"
                     + (f" once {saved.output} can be written" if saved.output_error
                        else ""))
    return "; ".join(parts)


__all__ = ["final_failure", "periodic_failure"]
