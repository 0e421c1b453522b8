"""A small sample of ``bench/bench_fuzz.py``'s fuzz run, so CI catches a traceback or a hang
it brings back: 24 damaged copies of a 13-chunk demonstration bag (the 1000-case run on
the shipped bags is the benchmark's)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from conftest import REPO
from fuzz.corpus import demo_bag


def test_a_fuzz_sample_gives_no_traceback_and_no_hang(tmp_path: Path) -> None:
    bag = demo_bag(tmp_path / "small")
    res = subprocess.run([sys.executable, str(REPO / "bench" / "bench_fuzz.py"), "--cases",
                          "24", "--seed", "21", "--bag", str(bag), "--timeout", "60",
                          "--json"], capture_output=True, text=True, timeout=600)
    summary = json.loads(res.stdout.strip().splitlines()[-1])
    assert summary["traceback"] == 0 and summary["hang"] == 0, res.stdout
    assert summary["ok"] == 24
    assert bag.is_dir() and sorted(p.name for p in bag.iterdir()) == ["metadata.yaml",
                                                                       "small_0.mcap"]
