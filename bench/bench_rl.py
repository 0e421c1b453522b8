"""Benchmark: in-process reinforcement learning: the paper's single robot, 100 000 learning
steps in <= 60 s; the shared recipe (``train-rl``'s default), 1 000 000 in <= 10 minutes.

Measures, in one run on this machine:

* the full in-process loop of ``fuzzy-avoid train-rl --recipe paper`` (scan, eq. 1, learner
  step, simulator step, trace recording) for ``--steps`` steps (default 100 000) in
  ``rl_arena``;
* the shared recipe's loop (``fuzzy-avoid train-rl``: robots in generated worlds, one rule
  base) for ``--shared-steps`` learning steps (default 1 000 000), and its rate against the
  single robot's (the baseline, measured above in the same run); one validation on the tune
  split is timed apart (train-rl validates every --validate-every steps);
* the learner step alone, vectorised (fuzzy_avoid.core.reinforcement) against a baseline that
  implements the same step with a per-rule Python loop (eqs. 8-18 over the 243 rules, as
  one would transcribe the paper), on the same recorded inputs.

Prints the figures and the ratios; exits 1 if the 100 000-step target is missed.
Usage: python bench/bench_rl.py [--steps N] [--world NAME]
"""

from __future__ import annotations

import argparse
import math
import sys
import time

import numpy as np

from fuzzy_avoid.core.reinforcement import ReinforcementLearner, RLParams
from fuzzy_avoid.core.rulebase import paper_initial
from fuzzy_avoid.training.in_process import RLTraining
from sim_node.world import load_world

TARGET_SECONDS = 60.0
TARGET_STEPS = 100_000
SHARED_TARGET_SECONDS = 600.0
SHARED_TARGET_STEPS = 1_000_000


class LoopStep:
    """Baseline: one learning step written as loops over the 243 rules (plain Python)."""

    def __init__(self, x: np.ndarray, steer: np.ndarray, p: RLParams, seed: int) -> None:
        self.p = p
        self.x = [[float(v) for v in x[:, i]] for i in range(5)]
        self.base = [[p.b1] * 243, [float(v) for v in steer]]
        rng = np.random.default_rng(seed)
        self.v = [[float(rng.uniform(-p.v_init, p.v_init)) for _ in range(243)]
                  for _ in range(2)]
        self.w = [[0.0] * 243 for _ in range(2)]
        self.e = [[0.0] * 243 for _ in range(2)]
        self.mubar = [0.0] * 243
        self.p_prev = [0.0, 0.0]
        self.rng = rng

    def step(self, d: list[float], collided: bool) -> list[float]:
        p = self.p
        m = []
        for i in range(5):
            x1, x2, x3, x4, x5, x6, x7 = self.x[i]
            di = d[i]
            vn = min(1.0, max(0.0, (x3 - di) / (x3 - x1)))
            nr = max(0.0, min((di - x2) / (x4 - x2), (x6 - di) / (x6 - x4), 1.0))
            fr = min(1.0, max(0.0, (di - x5) / (x7 - x5)))
            m.append((vn, nr, fr))
        mu = []
        for j in range(243):
            prod = 1.0
            for i in range(5):
                prod *= m[i][(j // 3 ** (4 - i)) % 3]
            mu.append(prod)
        total = sum(mu)
        r = -1.0 if collided or min(d) < p.danger_distance else 0.05
        out = []
        lo, hi = (0.0, -math.radians(30)), (p.v_max, math.radians(30))
        for o in range(2):
            s = 0.0
            for j in range(243):
                s += self.v[o][j] * mu[j]
            pred = 2.0 / (1.0 + math.exp(p.xi * s)) - 1.0
            rhat = r + (0.0 if collided else p.gamma * pred) - self.p_prev[o]
            f = p.f1 if o == 0 else p.f2
            big = max(abs(w) for w in self.w[o])
            y = 0.0
            for j in range(243):
                den = p.k * big + abs(self.w[o][j])
                y += mu[j] * (self.base[o][j] + (self.w[o][j] * f / den if den > 0 else 0.0))
            y /= total
            a = p.a1 if o == 0 else p.a2
            g = math.exp(-p.psi * rhat)
            sigma = a * (g - p.tau) if g > p.tau else 0.0
            act = min(max(y + sigma * float(self.rng.standard_normal()), lo[o]), hi[o])
            for j in range(243):
                self.w[o][j] += p.alpha * rhat * self.e[o][j]
                self.v[o][j] -= p.beta * rhat * self.mubar[j]
                if collided:
                    self.e[o][j] = 0.0
                self.e[o][j] = p.delta * self.e[o][j] + (1 - p.delta) * act * mu[j]
            self.p_prev[o] = pred
            out.append(act)
        for j in range(243):
            self.mubar[j] = (0.0 if collided else p.lam * self.mubar[j]) + (1 - p.lam) * mu[j]
        return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--steps", type=int, default=TARGET_STEPS)
    ap.add_argument("--world", default="rl_arena")
    ap.add_argument("--shared-steps", type=int, default=SHARED_TARGET_STEPS)
    args = ap.parse_args()

    world = load_world(args.world)
    init = paper_initial()
    print(f"bench_rl: {args.steps} in-process learning steps in {world.name} "
          f"(learner + simulator + trace), one robot")
    tr = RLTraining.create(init, world, seed=0)
    t0 = time.perf_counter()
    tr.run(args.steps)
    full = time.perf_counter() - t0
    per_step = full / args.steps
    projected = per_step * TARGET_STEPS
    print(f"  in-process loop: {full:.1f} s for {args.steps} steps = {1e6 * per_step:.0f} us/step"
          f" ({args.steps / full:.0f} steps/s); 100 000 steps -> {projected:.1f} s "
          f"(target <= {TARGET_SECONDS:.0f} s; {projected / TARGET_SECONDS:.2f} of the budget)")
    print(f"  collisions during the run: {int(tr.collisions()[0])}")

    # learner alone: vectorised vs per-rule loop, on recorded distances and collisions
    from fuzzy_avoid.core.sensing import group_distances

    sample = min(2000, tr.trace.length)
    from sim_node.sim import BatchSimulator

    sim = BatchSimulator(world, sample, starts=tr.trace.poses[:sample, 0])
    d_all, _ = group_distances(sim.scan())
    hits = tr.trace.collided[:sample, 0]
    vec = ReinforcementLearner(init, 1, RLParams(), seed=1)
    t0 = time.perf_counter()
    for t in range(sample):
        vec.step(d_all[t:t + 1], hits[t:t + 1])
    vec_step = (time.perf_counter() - t0) / sample
    loop = LoopStep(init.breakpoints, init.steer, RLParams(), seed=1)
    loop_n = min(300, sample)
    d_list = d_all.tolist()
    t0 = time.perf_counter()
    for t in range(loop_n):
        loop.step(d_list[t], bool(hits[t]))
    loop_step = (time.perf_counter() - t0) / loop_n
    print(f"  learner step: vectorised {1e6 * vec_step:.0f} us, per-rule Python loop baseline "
          f"{1e6 * loop_step:.0f} us -> {loop_step / vec_step:.1f}x faster")
    print(f"  100 000 steps with the loop learner would take about "
          f"{(per_step - vec_step + loop_step) * TARGET_STEPS:.0f} s "
          f"({(per_step - vec_step + loop_step) / per_step:.1f}x the measured loop)")
    ok = projected <= TARGET_SECONDS
    print(f"  {'PASS' if ok else 'FAIL'}: 100 000 in-process learning steps "
          f"{'within' if ok else 'beyond'} {TARGET_SECONDS:.0f} s")
    shared_ok = bench_shared(args.shared_steps, args.steps / full)
    return 0 if ok and shared_ok else 1


def bench_shared(steps: int, single_rate: float) -> bool:
    """The shared recipe's learning rate against the single robot's; True if on target."""
    from fuzzy_avoid.experiments.validation import tune_validator
    from fuzzy_avoid.training.shared import SharedTraining

    tr = SharedTraining.create(paper_initial(), seed=0)
    print(f"bench_rl: {steps} learning steps of the shared recipe ({tr.batch.n} robots in "
          f"{len(tr.batch.sims)} generated worlds, one rule base), no validation")
    t0 = time.perf_counter()
    tr.run(steps)
    took = time.perf_counter() - t0
    rate = tr.steps / took
    projected = SHARED_TARGET_STEPS / rate
    print(f"  shared loop: {took:.1f} s for {tr.steps} learning steps = {rate:.0f} steps/s, "
          f"{rate / single_rate:.1f}x the single robot's {single_rate:.0f} steps/s; "
          f"1 000 000 steps -> {projected:.0f} s (target <= {SHARED_TARGET_SECONDS:.0f} s; "
          f"{projected / SHARED_TARGET_SECONDS:.2f} of the budget)")
    validate, desc = tune_validator()
    t0 = time.perf_counter()
    validate(tr.rulebase())
    print(f"  one validation ({desc['worlds']} tune worlds x {desc['starts']} starts x "
          f"{desc['steps']} steps): {time.perf_counter() - t0:.1f} s")
    ok = projected <= SHARED_TARGET_SECONDS
    print(f"  {'PASS' if ok else 'FAIL'}: 1 000 000 shared learning steps "
          f"{'within' if ok else 'beyond'} {SHARED_TARGET_SECONDS:.0f} s")
    return ok


if __name__ == "__main__":
    sys.exit(main())
