"""Benchmark of the guard behind any rule base (issue 20.4): contacts in guarded batch runs.

Target: 0 contacts in >= 10 000 guarded runs of random and adversarial rule bases (full
speed straight ahead, full speed in a full left or right turn, random output centres over
the file format's whole universe: :mod:`fuzzy_avoid.experiments.adversarial`) from random
free starts in generated worlds of the tune split, no goal, 300 steps (90 s) each.  The
baseline, measured in the same run on the same starts: the unguarded runs of the same rule
bases (how often these rule bases collide without the guard).  The mean distance driven
is printed too: the guard must hold by steering and slowing, not by freezing the robots.

    python bench/bench_any_rulebase.py [--worlds 12] [--starts 120] [--random 4]

Exits 1 when a target is missed, like the other benchmarks.  The machine is shared: the
wall time printed is indicative only.
"""

from __future__ import annotations

import argparse
import os
import time

from fuzzy_avoid.core.safety import GUARD_OFF, GUARD_ON
from fuzzy_avoid.experiments.adversarial import adversarial_rule_bases, guarded_contacts
from fuzzy_avoid.experiments.generalize import world_seeds

TARGET_RUNS = 10_000


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--worlds", type=int, default=12, help="generated worlds (tune split)")
    ap.add_argument("--starts", type=int, default=120, help="random starts per world")
    ap.add_argument("--random", type=int, default=4, help="random rule bases")
    ap.add_argument("--steps", type=int, default=300, help="steps per run")
    args = ap.parse_args(argv)

    rbs = adversarial_rule_bases(random_count=args.random)
    seeds = world_seeds("tune", args.worlds)
    t0 = time.monotonic()
    guarded = guarded_contacts(rbs, seeds, starts=args.starts, steps=args.steps,
                               guard=GUARD_ON)
    t1 = time.monotonic()
    bare = guarded_contacts(rbs, seeds, starts=args.starts, steps=args.steps,
                            guard=GUARD_OFF)
    print(f"{'rule base':12s} {'runs':>6s} {'guarded contacts':>17s} {'mean m':>7s} "
          f"{'unguarded contacts':>19s}")
    for name in rbs:
        g, b = guarded[name], bare[name]
        print(f"{name:12s} {g['runs']:6d} {g['collided']:17d} {g['distance_m']:7.2f} "
              f"{b['collided']:12d} ({100.0 * b['collided'] / max(b['runs'], 1):4.1f} %)")
    runs = sum(r["runs"] for r in guarded.values())
    hits = sum(r["collided"] for r in guarded.values())
    base = sum(r["collided"] for r in bare.values())
    print(f"\nload: {os.getloadavg()[0]:.2f} (1-min), {os.cpu_count()} CPUs; guarded runs "
          f"{runs} in {t1 - t0:.0f} s (indicative: shared machine)")
    print(f"baseline (unguarded, same starts): {base} contacts in {runs} runs")
    ok = hits == 0 and runs >= TARGET_RUNS
    print(f"guarded: {hits} contacts in {runs} runs (target: 0 in >= {TARGET_RUNS}): "
          f"{'met' if ok else 'MISSED'}")
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
