"""`fuzzy-avoid experiment NAME`: the paper's experiments, one module each.

Each module named in :data:`fuzzy_avoid.experiments.EXPERIMENTS` defines
``register(subparsers)`` adding one experiment subcommand.
"""

from __future__ import annotations

import argparse
import importlib

from fuzzy_avoid.experiments import EXPERIMENTS


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "experiment",
        help="reproduce the paper's experiments (Fig. 8, Tables III, V, VI, VII, ...)",
        description="Reproduce one of the paper's experiments; results go to -o DIR as "
        "Markdown, JSON and PNG, each number saying how it was produced.",
    )
    exp_sub = p.add_subparsers(dest="experiment", metavar="NAME", parser_class=type(p))
    for name in sorted(EXPERIMENTS):
        importlib.import_module(f"fuzzy_avoid.experiments.{name}").register(exp_sub)

    def _no_experiment(_args: argparse.Namespace) -> int:
        p.print_help()
        return 2

    p.set_defaults(func=_no_experiment)
