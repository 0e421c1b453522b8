"""From 24 sonar readings to the five group distances d of eq. (1).

This is the one place that knows the sonar ring's geometry and REP 117's special values,
so the simulator, the bag reader, the learners and the avoidance node agree on them:

* sonar k (1..24) points at (8 - k)·15° in ``base_link`` (x forward, y left, CCW positive):
  s8 straight ahead, s1 at +105° (left), s15 at -105° (right);
* group i (1..5) is sonars 3i-2, 3i-1, 3i; d_i = R_v + min(l_j in the group);
* REP 117: ``+inf`` = no echo within range (read as l_max), ``-inf`` = closer than the
  minimum range (read as l_min), ``NaN`` = invalid reading (unusable); finite readings are
  clipped to [l_min, l_max], the range the fuzzy system is defined on.

What to do with a group that has no usable reading depends on the caller: the avoidance
node must stay safe (the group counts as very near, d = d_min), the bag reader must not
learn from a guess (the pair is skipped).  Both use :func:`group_distances`.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fuzzy_avoid.core.constants import D_MIN, GROUP_COUNT, L_MAX, L_MIN, ROBOT_RADIUS, SONAR_COUNT
from fuzzy_avoid.errors import InputError

#: Bearing of each sonar's axis in base_link, radians in (-pi, pi]; index 0 is sonar 1.
SONAR_ANGLES: NDArray[np.float64] = np.deg2rad(
    180.0 - (180.0 - (8 - np.arange(1, SONAR_COUNT + 1)) * 15.0) % 360.0
)
#: 0-based sonar indices of each group, shape (5, 3): row i-1 holds s(3i-2), s(3i-1), s(3i).
GROUP_SONARS: NDArray[np.intp] = np.arange(GROUP_COUNT * 3).reshape(GROUP_COUNT, 3)
#: 0-based indices of the nine sonars outside the five front groups (s16..s24).
REAR_SONARS: NDArray[np.intp] = np.arange(GROUP_COUNT * 3, SONAR_COUNT)

Unusable = Literal["very_near", "nan"]


def clean_ranges(ranges: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """Apply REP 117 to raw readings of shape (..., 24).

    Returns ``(l, usable)``: ``l`` with +inf -> l_max, -inf -> l_min and finite values
    clipped to [l_min, l_max]; NaN entries stay NaN and are False in ``usable``.
    """
    raw = np.asarray(ranges, dtype=np.float64)
    if raw.shape[-1:] != (SONAR_COUNT,):
        raise InputError(f"expected {SONAR_COUNT} sonar readings per scan, got shape {raw.shape}")
    usable = ~np.isnan(raw)
    cleaned = np.where(raw == np.inf, L_MAX, raw)
    cleaned = np.where(cleaned == -np.inf, L_MIN, cleaned)
    cleaned = np.clip(cleaned, L_MIN, L_MAX)
    return cleaned, usable


def group_distances(
    ranges: ArrayLike, unusable: Unusable = "very_near"
) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """Eq. (1): the five group distances d (..., 5) from readings (..., 24).

    A group's distance is R_v plus the smallest usable reading of its three sonars.  A group
    with no usable reading gets d_min when ``unusable="very_near"`` (safe for control) or NaN
    when ``unusable="nan"`` (lets a data reader skip the pair).  The second value says which
    groups had at least one usable reading.
    """
    cleaned, usable = clean_ranges(ranges)
    grouped = cleaned[..., GROUP_SONARS]  # (..., 5, 3)
    ok = usable[..., GROUP_SONARS].any(axis=-1)
    with np.errstate(invalid="ignore"):
        nearest = np.where(usable[..., GROUP_SONARS], grouped, np.inf).min(axis=-1)
    fill = D_MIN if unusable == "very_near" else np.nan
    d = np.where(ok, ROBOT_RADIUS + nearest, fill)
    return d, np.asarray(ok)
