"""`fuzzy-avoid demo`: the README's main job -- the whole pipeline on the shipped defaults."""

from __future__ import annotations

import argparse
from pathlib import Path


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "demo",
        help="run the end-to-end demo on the shipped defaults",
        description="Run the whole pipeline that exists so far on the shipped defaults and "
        "print a summary.",
    )
    p.add_argument("-o", "--output", type=Path, default=Path("demo_out"),
                   help="directory for the demo's files (default: demo_out)")
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from fuzzy_avoid.demo import run_demo

    return run_demo(args.output)
