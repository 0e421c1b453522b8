"""`fuzzy-avoid experiment NAME`: the paper's experiments, one module each.

Each module in :mod:`fuzzy_avoid.experiments` (other than ``common``) defines
``register(subparsers)`` adding one experiment subcommand.
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    from fuzzy_avoid import experiments

    p = sub.add_parser(
        "experiment",
        help="reproduce the paper's experiments (Fig. 8, Tables III, V, VI, VII, ...)",
        description="Reproduce one of the paper's experiments; results go to -o DIR as "
        "Markdown, JSON and PNG, each number saying how it was produced.",
    )
    exp_sub = p.add_subparsers(dest="experiment", metavar="NAME", parser_class=type(p))
    for info in sorted(pkgutil.iter_modules(experiments.__path__), key=lambda i: i.name):
        if info.name.startswith("_") or info.name == "common":
            continue
        module = importlib.import_module(f"{experiments.__name__}.{info.name}")
        module.register(exp_sub)

    def _no_experiment(_args: argparse.Namespace) -> int:
        p.print_help()
        return 2

    p.set_defaults(func=_no_experiment)
