"""Benchmark of rule-base inference and the single-sample gradient, on one core.

Prints, each beside an in-run baseline measured the same way on the same machine:

* single-input ``RuleBase.infer(d)`` call time         (target <= 15 us)
* batch ``RuleBase.infer(D)`` throughput               (target >= 3 million inferences/s)
  -- both against a naive implementation that loops over the 243 rules in Python;
* single-sample gradient ``gradients_one`` call time   (target <= 40 us: the supervised
  learner's ~160 000 calls per 8000-pair on-line run) -- against the vectorised batch
  path for N = 1 and the naive loop's central differences.

Every figure is the best of several repeats (the machine is shared; the best is the least
disturbed).  PASS/FAIL is printed per target; the exit code is 0 unless something crashed.
Run: ``.venv/bin/python bench/bench_inference.py`` (``make bench`` runs all benchmarks).
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"  # one core: set before numpy is imported

import math  # noqa: E402
import platform  # noqa: E402
import sys  # noqa: E402
import timeit  # noqa: E402
from collections.abc import Callable  # noqa: E402

import numpy as np  # noqa: E402

from fuzzy_avoid.core import gradients as gradmod  # noqa: E402
from fuzzy_avoid.core import rulebase as rbmod  # noqa: E402
from fuzzy_avoid.core.rulebase import RuleBase, gradients_one, paper_initial  # noqa: E402

SINGLE_TARGET_US = 15.0
BATCH_TARGET_PER_S = 3e6
GRADIENT_TARGET_US = 40.0


# ----------------------------------------------------------------------------- baseline


class NaiveRuleBase:
    """Eqs. (2)-(4) written the obvious way: Python floats, one loop over the 243 rules."""

    def __init__(self, rb: RuleBase) -> None:
        self.x = rb.breakpoints.T.tolist()  # per input: x1..x7
        self.speed = rb.speed.tolist()
        self.steer = rb.steer.tolist()
        self.labels = [tuple(int(c) for c in rbmod.RULE_LABELS[j]) for j in range(243)]

    @staticmethod
    def _mu(xs: list[float], d: float) -> tuple[float, float, float]:
        x1, x2, x3, x4, x5, x6, x7 = xs
        vn = 1.0 if d < x1 else ((x3 - d) / (x3 - x1) if d <= x3 else 0.0)
        if x2 <= d <= x4:
            nr = (d - x2) / (x4 - x2)
        elif x4 < d <= x6:
            nr = (x6 - d) / (x6 - x4)
        else:
            nr = 0.0
        fr = 1.0 if d > x7 else ((d - x5) / (x7 - x5) if d >= x5 else 0.0)
        return vn, nr, fr

    def infer(self, d: list[float]) -> tuple[float, float]:
        mus = [self._mu(xs, v) for xs, v in zip(self.x, d, strict=True)]
        num1 = num2 = den = 0.0
        for j, labels in enumerate(self.labels):
            w = 1.0
            for i, label in enumerate(labels):
                w *= mus[i][label]
            num1 += w * self.speed[j]
            num2 += w * self.steer[j]
            den += w
        if den <= 0.0:
            return 0.0, 0.0
        return num1 / den, num2 / den


# ----------------------------------------------------------------------------- timing


def best_time(fn: Callable[[], object], number: int, repeat: int = 7) -> float:
    """Seconds per call: the best of ``repeat`` runs of ``number`` calls."""
    return min(timeit.repeat(fn, number=number, repeat=repeat)) / number


def verdict(ok: bool) -> str:
    return "PASS" if ok else "FAIL"


def main() -> int:
    rng = np.random.default_rng(2003)
    # a rule base with distinct centres and per-input breakpoints, like a trained one
    x = np.sort(rng.uniform(0.3, 2.2, (5, 7)), axis=1).T.copy()
    rb = paper_initial().replace(breakpoints=x, speed=rng.uniform(0.0, 0.5, 243),
                                 steer=rng.uniform(-0.5, 0.5, 243))
    naive = NaiveRuleBase(rb)
    d1 = rng.uniform(0.3, 2.3, 5)
    d1_list = d1.tolist()
    batch = rng.uniform(0.2, 2.4, (1_000_000, 5))
    naive_rows = batch[:300].tolist()

    # the fast paths compute what the naive one does
    ref = np.array([naive.infer(r) for r in naive_rows])
    worst = float(np.abs(rb.infer(batch[:300]) - ref).max())
    worst = max(worst, float(np.abs(rb.infer(d1) - np.array(naive.infer(d1_list))).max()))

    load = os.getloadavg()
    print(f"fuzzy_avoid inference benchmark -- python {platform.python_version()}, numpy "
          f"{np.__version__}, {platform.processor() or platform.machine()}, "
          f"{os.cpu_count()} CPUs, load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}")
    print(f"  max |fast - naive| over 301 inputs: {worst:.2e}")

    t_single = best_time(lambda: rb.infer(d1), 20_000)
    t_single_list = best_time(lambda: rb.infer(d1_list), 20_000)
    t_naive = best_time(lambda: naive.infer(d1_list), 200)
    print("\nsingle-input RuleBase.infer(d):")
    print(f"  numpy (5,) array   {t_single * 1e6:8.2f} us/call   "
          f"{t_naive / t_single:6.1f}x faster than the naive loop")
    print(f"  list of 5 floats   {t_single_list * 1e6:8.2f} us/call")
    print(f"  naive 243-rule loop{t_naive * 1e6:9.1f} us/call")
    ok = t_single * 1e6 <= SINGLE_TARGET_US
    print(f"  target <= {SINGLE_TARGET_US:g} us: {verdict(ok)}")

    t_batch = best_time(lambda: rb.infer(batch), 1, repeat=5)
    rate = len(batch) / t_batch
    t_naive_rows = best_time(lambda: [naive.infer(r) for r in naive_rows], 1, repeat=3)
    naive_rate = len(naive_rows) / t_naive_rows
    print(f"\nbatch RuleBase.infer(D), D = {len(batch):,} x 5, one thread:")
    print(f"  vectorised  {rate / 1e6:8.2f} M inferences/s   "
          f"{rate / naive_rate:8.0f}x the naive loop")
    print(f"  naive loop  {naive_rate / 1e6:8.4f} M inferences/s")
    ok &= rate >= BATCH_TARGET_PER_S
    print(f"  target >= {BATCH_TARGET_PER_S / 1e6:g} M/s: {verdict(rate >= BATCH_TARGET_PER_S)}")

    xb, b = rb.breakpoints, rb.centres
    t_grad = best_time(lambda: gradients_one(xb, b, d1), 5_000)
    t_grad_rb = best_time(lambda: rb.gradients(d1), 5_000)
    t_grad_batch = best_time(lambda: gradmod._gradients_batch(xb, b, d1[None]), 1_000)

    def naive_fd() -> None:  # central differences of the naive loop: 2 x (35 + 486) calls
        for _ in range(2 * (35 + 486)):
            naive.infer(d1_list)

    t_grad_naive = best_time(naive_fd, 1, repeat=3)
    print("\nsingle-sample gradient (outputs, d/d breakpoints, d/d centres):")
    print(f"  gradients_one(x, b, d)        {t_grad * 1e6:8.2f} us/call")
    print(f"  RuleBase.gradients(d)         {t_grad_rb * 1e6:8.2f} us/call (adds input checks)")
    print(f"  batch path with N = 1         {t_grad_batch * 1e6:8.2f} us/call   "
          f"({t_grad_batch / t_grad:.1f}x slower)")
    print(f"  naive central differences     {t_grad_naive * 1e3:8.2f} ms/call   "
          f"({t_grad_naive / t_grad:.0f}x slower)")
    print(f"  160 000 calls (one 8000-pair on-line run): {160_000 * t_grad:.1f} s")
    ok &= t_grad * 1e6 <= GRADIENT_TARGET_US
    print(f"  target <= {GRADIENT_TARGET_US:g} us: {verdict(t_grad * 1e6 <= GRADIENT_TARGET_US)}")
    if not math.isfinite(worst) or worst > 1e-12:
        print("FAIL: the fast paths disagree with the naive implementation", file=sys.stderr)
        return 1
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
