"""The end-to-end demo (`make demo`): what exists of the pipeline, on shipped defaults."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from fuzzy_avoid.rulebase import paper_initial


def run_demo(output: Path) -> int:
    """Run the demo into ``output``; returns an exit code."""
    output.mkdir(parents=True, exist_ok=True)
    rb = paper_initial()
    d1 = np.array([43.7, 43.7, 156.2, 156.2, 76.2]) / 100.0
    speed, steer = rb.infer(d1)
    print("fuzzy_avoid demo (pipeline so far: the paper's initial rule base)")
    print(f"  d1 = {d1.tolist()} m -> speed {speed:.3f} m/s, steer {np.degrees(steer):.2f}°")
    return 0
