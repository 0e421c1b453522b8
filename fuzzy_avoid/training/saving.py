"""What a save of the trainer did, and why a file could not be written (ROS-free).

Kept apart from :mod:`fuzzy_avoid.training.online` so that the node and its tests can
speak about saves without the learner.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from fuzzy_avoid.errors import RuleBaseFileError, one_line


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


__all__ = ["SaveResult", "save_failure_reason"]
