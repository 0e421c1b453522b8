"""Scans for the guard's tests: every sonar free but the ones named."""

from __future__ import annotations

import numpy as np

#: A scan in which no sonar sees anything (+inf: no echo within range).
FREE = np.full(24, np.inf)


def scan(**sonars: float) -> np.ndarray:
    """A scan with every sonar free (+inf) but the ones named s01..s24."""
    out = FREE.copy()
    for name, value in sonars.items():
        out[int(name[1:]) - 1] = value
    return out
