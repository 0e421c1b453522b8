"""Benchmark: the full Table VII (7 noise levels x 1000 runs of s1 -> g1 in lab_l4).

Targets: <= 5 minutes on this machine for the default rule base, inside the guard (the
sonar filter and safety layer the experiment measures by default; issue 8), and the guarded
run within 2x of the unguarded one of ``--no-safety``, timed beside it in the same run
(issue 22).  Where the guarded run's time goes is printed too: the guard's filter
(``DecisionStep.sense``) and safety layer (``Guard.limit``), timed around the calls, and
the rest (simulator, controller, navigator, bookkeeping).  The baseline of the batch,
measured in the same run: the same task run one robot at a time (``runs=1`` per call, the
per-step numpy overhead paid per robot), timed on a sample of runs and extrapolated to the
same 7000 runs -- so the ratio says what the batch simulator buys.

    python bench/bench_table7.py [--runs 1000] [--controller default] [--sample 20]

Exits 1 when a target is missed (the 5 minutes with --runs >= 1000), like the other
benchmarks.
"""

from __future__ import annotations

import argparse
import os
import time
from typing import Any


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=1000)
    ap.add_argument("--controller", default="default")
    ap.add_argument("--world", default="lab_l4")
    ap.add_argument("--sample", type=int, default=20,
                    help="single-robot runs timed for the baseline (spread over the noise)")
    args = ap.parse_args(argv)

    from fuzzy_avoid.core.decision import DecisionStep
    from fuzzy_avoid.core.safety import GUARD_ON, Guard
    from fuzzy_avoid.experiments.baselines import controller
    from fuzzy_avoid.experiments.evaluation import run_navigation
    from fuzzy_avoid.experiments.table7 import DEFAULT_MAX_STEPS, NOISE, measure
    from sim_node.world import load_world

    world = load_world(args.world)
    ctrl = controller(args.controller)
    total = len(NOISE) * args.runs

    spent = {"filter": 0.0, "safety layer": 0.0}

    def timed(f: Any, key: str) -> Any:
        def run(*a: Any, **k: Any) -> Any:
            t = time.perf_counter()
            try:
                return f(*a, **k)
            finally:
                spent[key] += time.perf_counter() - t
        return run

    sense, limit = DecisionStep.sense, Guard.limit
    DecisionStep.sense = timed(sense, "filter")  # type: ignore[method-assign]
    Guard.limit = timed(limit, "safety layer")  # type: ignore[method-assign]
    t0 = time.perf_counter()
    try:
        results = measure(world, [ctrl], list(NOISE), runs=args.runs, start="s1", goal="g1",
                          max_steps=DEFAULT_MAX_STEPS, seed=0, guard=GUARD_ON)
    finally:
        DecisionStep.sense, Guard.limit = sense, limit  # type: ignore[method-assign]
    batch = time.perf_counter() - t0
    t0 = time.perf_counter()
    measure(world, [ctrl], list(NOISE), runs=args.runs, start="s1", goal="g1",
            max_steps=DEFAULT_MAX_STEPS, seed=0)
    unguarded = time.perf_counter() - t0

    t0 = time.perf_counter()
    steps = 0
    for k in range(args.sample):
        n = NOISE[k % len(NOISE)]
        r = run_navigation(world, ctrl, runs=1, start="s1", goal="g1", noise=n, seed=k,
                           max_steps=DEFAULT_MAX_STEPS)
        steps += int(r.steps[0])
    single = (time.perf_counter() - t0) / args.sample * total

    print(f"load {os.getloadavg()[0]:.2f} (1-min), {os.cpu_count()} CPUs; world "
          f"{world.name}, controller {ctrl.name}")
    for row in results[ctrl.name]:
        print(f"  n={row['noise']:.1f}  SI {row['SI']:.3f}  SSI {row['SSI_rad']:.4f} rad  "
              f"VSI {row['VSI_cm_per_s']:.2f} cm/s  collisions {row['collisions']}  "
              f"timeouts {row['timeouts']}")
    print(f"Table VII, {len(NOISE)} x {args.runs} runs on the batch simulator, guarded: "
          f"{batch:.1f} s ({total / batch:.0f} runs/s); unguarded (--no-safety): "
          f"{unguarded:.1f} s -> the guard costs x{batch / unguarded:.2f}")
    rest = batch - sum(spent.values())
    print("  guarded run: " + ", ".join(f"{k} {v:.1f} s" for k, v in spent.items())
          + f", the rest {rest:.1f} s (simulator, controller, navigator, bookkeeping)")
    guard_ok = batch <= 2.0 * unguarded
    print(f"target (guarded <= 2x unguarded): {'met' if guard_ok else 'MISSED'}")
    print(f"one robot at a time (baseline, unguarded, {args.sample} runs, mean "
          f"{steps / args.sample:.0f} steps, extrapolated to {total}): {single:.1f} s -> the "
          f"unguarded batch is x{single / unguarded:.1f}")
    ok = batch <= 300.0 if args.runs >= 1000 else None
    if ok is not None:
        print(f"target (<= 300 s for 7 x 1000 runs): {'met' if ok else 'MISSED'}")
    return 1 if ok is False or not guard_ok else 0


if __name__ == "__main__":
    raise SystemExit(main())
