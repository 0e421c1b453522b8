"""`fuzzy-avoid demo`: the README's main job -- record, train, navigate, report, over ROS."""

from __future__ import annotations

import argparse
from pathlib import Path


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "demo",
        help="run the end-to-end demo: record, train, navigate over ROS, report",
        description="Record a demonstration with the scripted demonstrator (teleop + "
        "sim_node), train with the trainer node (supervised + a short reinforcement phase, "
        "lockstep), run the avoidance node with the navigator in an unseen course, print "
        "a summary and write the report. Nodes run as subprocesses on loopback "
        "(ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST), on the exported ROS_DOMAIN_ID when one "
        "is set, else on a free one the demo picks (domain_coordinator).  Exits 1 with the "
        "reason when a stage fails, the robot does not reach the goal included.",
    )
    p.add_argument("-o", "--output", type=Path, default=Path("demo_out"),
                   help="directory for the demo's files (default: demo_out)")
    p.add_argument("--quick", action="store_true",
                   help="tiny budgets (a short demonstration and RL phase): a smoke test")
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from fuzzy_avoid.demo.pipeline import run_demo

    return run_demo(args.output, budget="quick" if args.quick else "normal")
