"""The skeleton every experiment shares, so each module holds only its measure and report.

An experiment module defines ``register(subparsers)`` (built with :func:`add_experiment`
and the option helpers below), a ``measure(...)`` that runs the runs and returns JSON-able
figures, a ``markdown(...)`` that turns them into its report, and a short ``_run(args)``
that checks the arguments and joins the three.  What they have in common lives here:

* the subcommand with its ``-o DIR`` and the options several experiments take
  (``--controllers``, ``--noise``, ``--no-safety``, ``--seed``, ``--quiet``);
* parsing them: one noise-list parser, one controller loader (missing baselines are
  skipped with a warning, none at all is an error), the guards measured;
* a progress line and a log on stderr that ``--quiet`` silences;
* :func:`finish`: the results into ``DIR/NAME.json`` and ``DIR/NAME.md`` with their
  provenance (:func:`fuzzy_avoid.experiments.common.write_results`), then what the command
  prints.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from fuzzy_avoid.core.safety import GUARD_OFF, GUARD_ON, GuardConfig
from fuzzy_avoid.errors import CliError
from fuzzy_avoid.experiments.baselines import available
from fuzzy_avoid.experiments.common import write_results
from fuzzy_avoid.progress import Progress

#: The help of ``--controllers`` (every experiment that compares controllers takes it).
CONTROLLERS_HELP = ("controllers to measure (default: default, paper-initial, supervised, "
                    "reinforcement, potential-field; a rule-base JSON file works)")
#: The help of ``--no-safety`` for the experiments that measure with and without the guard.
NO_SAFETY_HELP = "paper-faithful only: raw readings, no sonar filter, no safety layer"

Run = Callable[[argparse.Namespace], int]


# -- the subcommand and its options -----------------------------------------------------------


def add_experiment(sub: argparse._SubParsersAction[argparse.ArgumentParser], name: str, *,
                   help: str, description: str, run: Run,
                   aliases: Sequence[str] = ()) -> argparse.ArgumentParser:
    """The subcommand ``fuzzy-avoid experiment NAME`` with its ``-o DIR``, running ``run``."""
    p = sub.add_parser(name, aliases=list(aliases), help=help, description=description)
    p.add_argument("-o", "--output", type=Path, required=True, metavar="DIR")
    p.set_defaults(func=run)
    return p


def add_controllers(p: argparse.ArgumentParser, help: str = CONTROLLERS_HELP
                    ) -> None:
    """``--controllers A,B,...`` (default: every baseline)."""
    p.add_argument("--controllers", default=None, metavar="A,B,...", help=help)


def add_noise(p: argparse.ArgumentParser, default: Sequence[float], help: str,
              metavar: str = "N,N,...") -> None:
    """``--noise N,N,...``: sonar noise ratios (parse with :func:`parse_noise`)."""
    p.add_argument("--noise", default=",".join(f"{n:g}" for n in default), metavar=metavar,
                   help=help)


def add_no_safety(p: argparse.ArgumentParser, help: str = NO_SAFETY_HELP
                  ) -> None:
    """``--no-safety``: measure only without the guard (see :func:`guards`)."""
    p.add_argument("--no-safety", action="store_true", help=help)


def add_seed(p: argparse.ArgumentParser, help: str | None = None) -> None:
    """``--seed`` (default 0)."""
    p.add_argument("--seed", type=int, default=0, help=help)


def add_quiet(p: argparse.ArgumentParser, help: str | None = "no progress line"
              ) -> None:
    """``--quiet``: no progress line, no log."""
    p.add_argument("--quiet", action="store_true", help=help)


# -- parsing the options --------------------------------------------------------------------


def parse_noise(text: str, example: str = "0,0.3") -> list[float]:
    """The noise ratios of ``--noise`` (comma-separated, each in [0, 10))."""
    try:
        values = [float(s) for s in text.split(",") if s.strip()]
    except ValueError:
        raise CliError(f"--noise: not a list of numbers: {text!r}", 2) from None
    if not values or any(not 0 <= v < 10 for v in values):
        raise CliError(f"--noise: give ratios >= 0, e.g. {example}", 2)
    return values


def parse_names(text: str | None) -> list[str] | None:
    """A comma-separated list of names, or None when the option was not given."""
    return [s.strip() for s in text.split(",")] if text else None


def load_controllers(text: str | None, experiment: str, *,
                     keep: Callable[[Any], bool] | None = None,
                     why_not: str = "") -> tuple[list[Any], dict[str, str]]:
    """The controllers named by ``--controllers`` that exist, and why the others do not.

    ``keep``: only controllers it accepts are measured (the others are missing with
    ``why_not``).  Every missing one is named on stderr; none at all is an error.
    """
    controllers, missing = available(parse_names(text))
    if keep is not None:
        missing.update({c.name: why_not for c in controllers if not keep(c)})
        controllers = [c for c in controllers if keep(c)]
    if not controllers:
        raise CliError("no controller to measure: " + "; ".join(missing.values()))
    for name, why in missing.items():
        print(f"{experiment}: skipping {name}: {why}", file=sys.stderr)
    return controllers, missing


def guards(no_safety: bool) -> dict[str, GuardConfig]:
    """Guard name -> configuration measured: ``safe`` (what the avoidance node ships) and
    ``paper`` (raw readings, no safety layer), or only ``paper`` with ``--no-safety``."""
    return {"paper": GUARD_OFF} if no_safety else {"safe": GUARD_ON, "paper": GUARD_OFF}


def controller_provenance(controllers: Sequence[Any]) -> dict[str, Any]:
    """Where each controller came from: its rule base's provenance, or its method."""
    return {c.name: getattr(getattr(c, "rule_base", None), "provenance", {"method": c.name})
            for c in controllers}


# -- progress and output ----------------------------------------------------------------------


def progress(total: int, label: str, quiet: bool) -> Progress:
    """The progress line of an experiment (none with ``--quiet``)."""
    return Progress(total, label, enabled=not quiet)


def logger(experiment: str, quiet: bool) -> Callable[[str], None]:
    """``log(text)``: one line ``EXPERIMENT: text`` on stderr, unless ``quiet``."""

    def log(text: str) -> None:
        if not quiet:
            print(f"{experiment}: {text}", file=sys.stderr)

    return log


def output_dir(args: argparse.Namespace) -> Path:
    """``-o DIR``, made if need be."""
    out: Path = args.output
    out.mkdir(parents=True, exist_ok=True)
    return out


def finish(out: Path, name: str, data: Mapping[str, Any], markdown: str,
           parameters: Mapping[str, Any], *, show: str = "path") -> Path:
    """Write ``DIR/NAME.json`` and ``DIR/NAME.md``; then print the Markdown's path
    (``show="path"``), its text (``"text"``) or nothing (``"none"``).  Returns the .md."""
    _, md = write_results(out, name, data, markdown, parameters)
    if show == "path":
        print(md)
    elif show == "text":
        print(md.read_text())
    return md
