"""Benchmark of the on-line supervised scheme (§V-A) over 8000 pairs, on one core.

Target: on-line GDRFPA training over 8000 pairs (each up to 20 iterations or J <= 1.389e-6)
in at most 30 s, with the exact ESE reported every 100 pairs and at the end.

Baseline, measured in the same run on the same pairs: the same training with the ESE over
the whole history computed after EVERY pair (what "ESE as training proceeds" costs done
naively: O(N^2) inference).  Both runs take exactly the same descent (the ESE does not feed
back into training), so the ratio is the cost of the reporting alone.  A second line gives
the cost per descent iteration beside the vectorised batch gradient path called for N = 1.

Pairs: the shipped demonstration bags (``bags/``) when there are at least 8000 pairs in
them, else a synthetic demonstration drive (test/test_supervised_support.py).
Run: ``.venv/bin/python bench/bench_supervised.py``.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"  # one core: set before numpy is imported

import platform  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
import timeit  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from fuzzy_avoid.core import gradients as gradmod  # noqa: E402
from fuzzy_avoid.core import rulebase as rbmod  # noqa: E402
from fuzzy_avoid.core.rulebase import paper_initial  # noqa: E402
from fuzzy_avoid.core.supervised import Settings, train_online  # noqa: E402

PAIRS = 8000
TARGET_S = 30.0
REPO = Path(__file__).resolve().parent.parent


def pairs() -> tuple[np.ndarray, np.ndarray, str]:
    from fuzzy_avoid.bag.pairs import read_pairs
    from fuzzy_avoid.experiments.table3 import shipped_bags

    bags = shipped_bags()
    if bags:
        ps = read_pairs(bags)
        if len(ps) >= PAIRS:
            return ps.d[:PAIRS], ps.y2d[:PAIRS], f"shipped bags ({', '.join(b.name for b in bags)})"
    sys.path.insert(0, str(REPO / "test"))
    from test_supervised_support import drive

    _, d, y = drive(PAIRS, seed=0)
    return d, y, "synthetic demonstration drive (no shipped bags with 8000 pairs yet)"


def main() -> int:
    d, y, source = pairs()
    rb = paper_initial()
    print(f"bench_supervised: {platform.machine()}, {os.cpu_count()} CPUs, python "
          f"{platform.python_version()}, numpy {np.__version__}")
    print(f"pairs: {len(y)} from {source}")

    start = time.perf_counter()
    ours = train_online(rb, d, y, settings=Settings(algorithm="gdrfpa"), report_every=100)
    t_ours = time.perf_counter() - start
    iterations = int(ours.iterations.sum())

    start = time.perf_counter()
    naive = train_online(rb, d, y, settings=Settings(algorithm="gdrfpa"), report_every=1)
    t_naive = time.perf_counter() - start
    same = bool(np.array_equal(ours.rulebase.breakpoints, naive.rulebase.breakpoints))

    verdict = "PASS" if t_ours <= TARGET_S else "FAIL"
    print(f"on-line GDRFPA, {len(y)} pairs, {iterations} iterations, ESE every 100 pairs: "
          f"{t_ours:.2f} s (target <= {TARGET_S:.0f} s) {verdict}; final ESE "
          f"{ours.final_ese:.5f} ({ours.final_error_deg:.2f} deg)")
    print(f"baseline, ESE over the whole history after every pair: {t_naive:.2f} s "
          f"-> ratio {t_naive / t_ours:.1f}x (same descent: {same})")

    # Per-iteration cost: the single-sample gradient vs the batch path for one row.
    x = np.array(rb.breakpoints)
    b = np.array(rb.centres)
    one = np.array([[0.437, 0.437, 1.562, 1.562, 0.762]])
    n = 3000
    t_one = min(timeit.repeat(lambda: rbmod.gradients_one(x, b, one[0]), number=n, repeat=3)) / n
    batch = getattr(gradmod, "_gradients_batch", None)
    per_it = t_ours / max(iterations, 1)
    line = (f"per descent iteration (run time / iterations): {1e6 * per_it:.1f} us; the gradient "
            f"(gradients_one) {1e6 * t_one:.1f} us")
    if batch is not None:
        t_batch = min(timeit.repeat(lambda: batch(x, b, one), number=n, repeat=3)) / n
        line += f"; batch gradient path for N = 1: {1e6 * t_batch:.1f} us ({t_batch / t_one:.1f}x)"
    print(line)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
