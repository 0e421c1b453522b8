r"""The `fuzzy-avoid` command line: one entry point, subcommands contributed by modules.

Each module listed in :data:`COMMANDS` defines ``register(subparsers)`` that adds its
subcommand(s) and sets ``func`` (``args -> int`` exit code) on each parser.  Command modules
import matplotlib and rclpy only inside ``func`` (they are needed by a few commands only),
so that ``fuzzy-avoid --help`` stays fast.

Errors a user can cause (a bad file, a bad argument) are :class:`~fuzzy_avoid.errors.
FuzzyAvoidError`\ s whose message names the file or field, and the operating system's own
(``OSError``: no such file, no space left, permission denied); they print as one line on
stderr with a non-zero exit code (``FUZZY_AVOID_DEBUG=1`` shows the traceback).  Anything
else is a bug of ours and ends with its traceback.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
from collections.abc import Sequence

from fuzzy_avoid import __version__
from fuzzy_avoid.errors import CliError, FuzzyAvoidError, one_line

#: The command modules of :mod:`fuzzy_avoid.cli`, in help order (alphabetical).
COMMANDS = ("bag", "demo", "experiment", "goal", "report", "rulebase", "train_rl", "train_sl",
            "world")


class _Parser(argparse.ArgumentParser):
    """argparse with the exit code 2 and one-line errors on stderr (its default style)."""


def build_parser() -> argparse.ArgumentParser:
    """The full parser, with every command module's subcommands registered."""
    parser = _Parser(
        prog="fuzzy-avoid",
        description="Learn and use fuzzy obstacle avoidance for a 24-sonar ring robot "
        "(Ye, Yung & Wang 2003): rule bases, simulator worlds, bags, training, experiments.",
    )
    parser.add_argument("--version", action="version", version=f"fuzzy-avoid {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name in COMMANDS:
        importlib.import_module(f"fuzzy_avoid.cli.{name}").register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the process exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help(sys.stderr)
        return 2
    from fuzzy_avoid.experiments.common import mark_start, restore_start

    before = mark_start(list(argv) if argv is not None else None)
    try:
        return int(args.func(args) or 0)
    except KeyboardInterrupt:
        print("fuzzy-avoid: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # stdout closed early (e.g. `| head`): not an error of ours.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 0
    except (FuzzyAvoidError, OSError) as exc:
        if os.environ.get("FUZZY_AVOID_DEBUG"):
            raise
        code = exc.code if isinstance(exc, CliError) else 1
        print(f"fuzzy-avoid: error: {one_line(exc)}", file=sys.stderr)
        return code
    finally:
        restore_start(before)


