"""Every error the package raises on bad input, under one base: :class:`FuzzyAvoidError`.

The command line and the node runner catch :class:`FuzzyAvoidError` and print its message
as one line (it names the file, field, parameter or topic at fault); anything else that
escapes is a bug and shows its traceback.  Each class also derives from the builtin
exception it refines (``ValueError``, ``RuntimeError``, ...), so callers that catch those
keep working.
"""

from __future__ import annotations


class FuzzyAvoidError(Exception):
    """Base of every error the package raises on bad input or an unusable environment."""


class InputError(FuzzyAvoidError, ValueError):
    """An argument out of its documented range or of the wrong shape; names it."""


class CliError(FuzzyAvoidError):
    """A command-line usage problem: printed as one line, exit code ``code``."""

    def __init__(self, message: str, code: int = 1) -> None:
        super().__init__(message)
        self.code = code


class ParameterError(FuzzyAvoidError, ValueError):
    """A ROS parameter has a wrong type or value; the message names the parameter."""


class StartupError(FuzzyAvoidError, RuntimeError):
    """A node cannot start (bad world, bad rule base, unreadable bag...): one clear line."""


class BagError(FuzzyAvoidError, ValueError):
    """A bag cannot be read, written or repaired: the message names the path and the problem."""


class RecorderError(BagError):
    """Recording cannot start or continue; the message names the bag and what to do."""


class RuleBaseFileError(FuzzyAvoidError, ValueError):
    """A rule-base file (or rule base to save) that is not valid; names file and field."""

    def __init__(self, source: str, field: str | None, problem: str) -> None:
        self.source = source
        self.field = field
        self.problem = problem
        where = f"{source}: {field}" if field else source
        super().__init__(f"{where}: {problem}")


class FllError(FuzzyAvoidError, ValueError):
    """An FLL text that does not describe a fuzzy_avoid rule base; names source and line."""


class CheckpointError(FuzzyAvoidError, ValueError):
    """A checkpoint is missing, corrupt or inconsistent; the message names the file."""


class WorldError(FuzzyAvoidError, ValueError):
    """A world cannot be loaded; the message names the file and the field."""


class PlanningError(FuzzyAvoidError, ValueError):
    """No collision-free path (or the start or goal is not free); the message says which."""


class BaselineMissingError(FuzzyAvoidError, FileNotFoundError):
    """A baseline's rule-base file has not been produced yet; the message says how."""


class DemoError(FuzzyAvoidError, RuntimeError):
    """A demo stage failed; the message says which and where its log is."""


class TerminalError(FuzzyAvoidError, RuntimeError):
    """The keyboard source needs a terminal and stdin is not one."""


def one_line(exc: BaseException) -> str:
    """The message of ``exc`` on one line, with the file name of an ``OSError`` that omits it."""
    text = str(exc) or type(exc).__name__
    if isinstance(exc, OSError) and exc.filename and str(exc.filename) not in text:
        text = f"{exc.filename}: {text}"
    return " ".join(text.split())


__all__ = [
    "BagError",
    "BaselineMissingError",
    "CheckpointError",
    "CliError",
    "DemoError",
    "FllError",
    "FuzzyAvoidError",
    "InputError",
    "ParameterError",
    "PlanningError",
    "RecorderError",
    "RuleBaseFileError",
    "StartupError",
    "TerminalError",
    "WorldError",
    "one_line",
]
