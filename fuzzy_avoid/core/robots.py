"""Which robots of a batch an operation names.

Everything that runs N robots at once (the batch simulator, the sonar filter, the safety
layer) lets a caller reset or keep some of them, named by indices or by a bool mask; this is
the one place that reads and checks that choice.  Numpy only.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fuzzy_avoid.errors import InputError


def robot_indices(robots: ArrayLike, n: int) -> NDArray[np.intp]:
    """``robots`` (ints, or a bool mask of length n) as indices into a batch of ``n``.

    Raises InputError when an index is outside 0..n-1.
    """
    raw = np.asarray(robots)
    idx = np.flatnonzero(raw) if raw.dtype == bool else raw.astype(np.intp).ravel()
    if len(idx) and (idx.min() < 0 or idx.max() >= n):
        raise InputError(f"robot indices must be in 0..{n - 1}")
    return idx


__all__ = ["robot_indices"]
