"""Benchmark of the simulator library (issue 5): one robot step, and a batch of 1000 robots.

Targets (issue 5): one robot step with 24 sonars in a 30-obstacle world <= 100 us; a batch
of 1000 robots >= 100 000 robot-steps/s.  A "step" is what a controller loop needs per
decision: ``step(v, y2)`` (eq. 19, swept collision test, policy) followed by ``scan()``
(the 24 REP 117 readings at the new pose).

The world: 20 circles and 10 boxes (30 obstacles, 44 segments with the bounds) on a
10 m x 10 m floor (gaps >= ~0.8 m), the robot driving a wandering path with the
``backtrack`` policy (collisions included in the timing).

Baselines, measured in the same run (so machine load affects both alike):

* single step: the same step through :class:`BatchSimulator` with n = 1 (the vectorised
  batch path, which the single-robot path specialises);
* batch: 1000 :class:`Simulator` objects stepped one after the other in Python.

A third single-robot figure, with the sonar artifacts of ``experiment generalize
--artifacts`` on, shows what they cost (no target).

Timings are wall-clock, the best of several repeats (the least disturbed by other
processes); the median, the CPU time of the single step (which leaves out time the
process waited for a CPU) and the load average are printed too, since this machine is
shared.

Run: ``.venv/bin/python bench/bench_sim.py`` (no ROS needed).
"""

from __future__ import annotations

import os
import statistics
import sys
import time
from collections.abc import Callable

import numpy as np

from sim_node.artifacts import MEASURED_ARTIFACTS, SonarArtifacts
from sim_node.sim import BatchSimulator, Simulator
from sim_node.world import World, parse_world

SINGLE_TARGET_US = 100.0
BATCH_TARGET = 100_000.0
N_BATCH = 1000


def bench_world() -> World:
    """30 obstacles (20 circles, 10 boxes) on a jittered grid in a 10 m x 10 m room."""
    rng = np.random.default_rng(30)
    cells = [(i, j) for i in range(6) for j in range(6)]
    order = rng.permutation(len(cells))
    circles, boxes = [], []
    for k, idx in enumerate(order[:30]):
        i, j = cells[idx]
        cx = 0.9 + i * 1.65 + rng.uniform(-0.2, 0.2)
        cy = 0.9 + j * 1.65 + rng.uniform(-0.2, 0.2)
        if k < 20:
            circles.append(f"[{cx:.3f}, {cy:.3f}, {rng.uniform(0.15, 0.35):.3f}]")
        else:
            hw, hh = rng.uniform(0.15, 0.35, 2)
            boxes.append(f"[{cx - hw:.3f}, {cy - hh:.3f}, {cx + hw:.3f}, {cy + hh:.3f}]")
    i, j = cells[order[30]]
    text = (f"bounds: [0, 0, 10, 10]\ncircles: [{', '.join(circles)}]\n"
            f"boxes: [{', '.join(boxes)}]\n"
            f"starts: {{s: {{x: {0.9 + i * 1.65:.3f}, y: {0.9 + j * 1.65:.3f}, theta: 0}}}}\n")
    world = parse_world(text, "bench30.yaml", default_name="bench30")
    assert world.obstacle_count == 30
    return world


def best_and_median(fn: Callable[[], float], repeats: int) -> tuple[float, float]:
    """Run ``fn`` (returns seconds per unit) ``repeats`` times: (best, median)."""
    values = [fn() for _ in range(repeats)]
    return min(values), statistics.median(values)


def commands(n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    speed = rng.uniform(0.1, 0.5, n)
    steer = np.clip(np.cumsum(rng.normal(0.0, 0.1, n)) % 1.0 - 0.5, -0.5, 0.5)
    return speed, steer


def time_single(world: World, steps: int, clock: Callable[[], float] = time.perf_counter,
                artifacts: SonarArtifacts | None = None) -> float:
    sim = Simulator(world, collision_policy="backtrack", seed=0, artifacts=artifacts)
    speed, steer = commands(steps, 1)
    sp, st = speed.tolist(), steer.tolist()
    t0 = clock()
    for v, s in zip(sp, st, strict=True):
        sim.step(v, s)
        sim.scan()
    return (clock() - t0) / steps


def time_batch_of_one(world: World, steps: int) -> float:
    sim = BatchSimulator(world, 1, collision_policy="backtrack")
    speed, steer = commands(steps, 1)
    t0 = time.perf_counter()
    for v, s in zip(speed, steer, strict=True):
        sim.step(v, s)
        sim.scan()
    return (time.perf_counter() - t0) / steps


def time_batch(world: World, starts: np.ndarray, steps: int) -> float:
    sim = BatchSimulator(world, len(starts), starts=starts, collision_policy="backtrack")
    rng = np.random.default_rng(2)
    speeds = rng.uniform(0.1, 0.5, (steps, len(starts)))
    steers = rng.uniform(-0.4, 0.4, (steps, len(starts)))
    sim.step(speeds[0], steers[0])
    sim.scan()
    t0 = time.perf_counter()
    for v, s in zip(speeds, steers, strict=True):
        sim.step(v, s)
        sim.scan()
    return (time.perf_counter() - t0) / (steps * len(starts))


def time_single_loop(world: World, starts: np.ndarray, steps: int) -> float:
    sims = [Simulator(world, start=p, collision_policy="backtrack") for p in starts]
    rng = np.random.default_rng(2)
    t0 = time.perf_counter()
    for _ in range(steps):
        v = rng.uniform(0.1, 0.5, len(sims)).tolist()
        s = rng.uniform(-0.4, 0.4, len(sims)).tolist()
        for sim, vi, si in zip(sims, v, s, strict=True):
            sim.step(vi, si)
            sim.scan()
    return (time.perf_counter() - t0) / (steps * len(sims))


def main() -> int:
    world = bench_world()
    load = os.getloadavg()
    print(f"bench_sim: world {world.name} ({world.obstacle_count} obstacles, "
          f"{len(world.segments)} segments, {len(world.circles)} circles); "
          f"load average {load[0]:.2f} on {os.cpu_count()} CPUs")
    time_single(world, 500)  # warm-up

    single, single_med = best_and_median(lambda: time_single(world, 3000), 7)
    cpu, _ = best_and_median(lambda: time_single(world, 3000, time.process_time), 3)
    base, base_med = best_and_median(lambda: time_batch_of_one(world, 1000), 5)
    print(f"single robot step + 24-sonar scan: {single * 1e6:.1f} us best, "
          f"{single_med * 1e6:.1f} us median, {cpu * 1e6:.1f} us of CPU time "
          f"(target <= {SINGLE_TARGET_US:.0f} us: "
          f"{'met' if single * 1e6 <= SINGLE_TARGET_US else 'NOT met'})")
    print(f"  baseline, the batch path with n = 1: {base * 1e6:.1f} us best, "
          f"{base_med * 1e6:.1f} us median -> single path is {base / single:.2f}x faster")
    arts, _ = best_and_median(lambda: time_single(world, 3000, artifacts=MEASURED_ARTIFACTS), 3)
    print(f"  with sonar artifacts ({MEASURED_ARTIFACTS.describe()}): {arts * 1e6:.1f} us "
          f"best ({arts / single:.2f}x; no target)")

    starts = world.sample_free_poses(N_BATCH, np.random.default_rng(0), clearance=0.3)
    rate_t, rate_med_t = best_and_median(lambda: time_batch(world, starts, 20), 5)
    loop_t, _ = best_and_median(lambda: time_single_loop(world, starts, 2), 2)
    rate, rate_med, loop_rate = 1 / rate_t, 1 / rate_med_t, 1 / loop_t
    print(f"batch of {N_BATCH} robots: {rate:,.0f} robot-steps/s best, {rate_med:,.0f} median "
          f"(target >= {BATCH_TARGET:,.0f}: {'met' if rate >= BATCH_TARGET else 'NOT met'})")
    print(f"  baseline, {N_BATCH} Simulator objects in a Python loop: {loop_rate:,.0f} "
          f"robot-steps/s -> batch is {rate / loop_rate:.1f}x faster")
    ok = single * 1e6 <= SINGLE_TARGET_US and rate >= BATCH_TARGET
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
