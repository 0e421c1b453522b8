"""A 2-D laser scan as the 24 sonar readings of the paper's ring (ROS-free).

A robot with a lidar instead of the ring can still be driven by a rule base: its
``sensor_msgs/LaserScan`` is binned into the 24 sonar cones by the ring's own geometry
(:data:`fuzzy_avoid.core.sensing.SONAR_ANGLES`, 15 deg cones, apexes on the rim at R_v), and
the result is in the sonar convention, so :func:`fuzzy_avoid.core.sensing.group_distances`
and everything after it take it unchanged.  :func:`scan_to_sonar` takes the message's
fields as plain numbers and an array, so it is tested without ROS.

Geometry.  The scan's origin is the robot centre (``base_link``; ``origin`` moves it), beam
i points at bearing ``angle_min + i * angle_increment`` (either sign of increment, any
number of turns: bearings are used modulo 2 pi).  A beam that measured r hit the point
q = o + r (cos b, sin b).  Sonar k sits on the rim at p_k = R_v (cos a_k, sin a_k) looking
along a_k; q is inside its cone when it lies within 7.5 deg of that axis seen from p_k --
the simulator's test (:mod:`sim_node.sonar`): right of the cone's left boundary ray and
left of its right one.  The reading a hit gives sonar k is |q - p_k|, the distance a sonar
at p_k would measure to that point, i.e. from the rim, not from the scan's origin (for a
beam along the sonar's axis it is r - R_v).  Each cone reads the nearest hit inside it.
A point inside cone k always lies within bearings a_k +- 7.5 deg seen from the centre, so
each hit is tested against that one cone only.  Hits inside no cone are ignored: adjacent
cones leave a strip 2 R_v sin 7.5 deg wide between them (the real ring sees nothing there
either), and points inside the robot's disc -- its own body, where a lidar sees it -- are
in no cone.

Out-of-range beams (REP 117, the scan's own limits): r < range_min (or -inf) is "too
close": -inf for the cone whose bearing sector holds the beam; r > range_max (or +inf) is
"nothing within range": +inf for that cone; NaN beams are unusable and say nothing.  A cone
reads the smallest of what its beams say (-inf < any distance < +inf), NaN when no beam says
anything (the scan does not cover it, or all its beams are NaN or miss the cone).  Last, the
sonar limits: a reading below l_min = 0.10 m becomes -inf, above l_max = 2.10 m +inf.

Limits of the translation: a lidar whose range_max is below R_v + l_max does not see the
far end of the cones, and its +inf then means "nothing within range_max"; one whose
range_min reaches beyond R_v + l_min reports "too close" for obstacles a sonar would still
measure.  Both err towards caution for the near side only.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fuzzy_avoid.core.constants import L_MAX, L_MIN, ROBOT_RADIUS, SONAR_COUNT, SONAR_FOV
from fuzzy_avoid.core.sensing import SONAR_ANGLES
from fuzzy_avoid.errors import InputError

Floats = NDArray[np.float64]

_SECTOR = 2.0 * math.pi / SONAR_COUNT  # 15 deg: the bearing sector of one sonar
_HALF_FOV = SONAR_FOV / 2.0
#: The ring in base_link as complex numbers x + iy; index 0 is sonar 1.
_AXIS = np.exp(1j * SONAR_ANGLES)
_APEX = ROBOT_RADIUS * _AXIS  # sensor positions on the rim
_LEFT = _AXIS * np.exp(1j * _HALF_FOV)  # left boundary ray of each cone
_RIGHT = _AXIS * np.exp(-1j * _HALF_FOV)  # right boundary ray


def sector_of(bearing: ArrayLike) -> NDArray[np.intp]:
    """0-based index of the sonar whose sector holds each bearing (rad, any turn).

    Sonar j covers bearings (7 - j) * 15 deg +- 7.5 deg (sonar 8, index 7, looks ahead);
    a bearing exactly on a sector boundary goes to the sonar counter-clockwise of it.
    """
    b = np.asarray(bearing, dtype=np.float64)
    return np.floor(7.5 - b / _SECTOR).astype(np.intp) % SONAR_COUNT


@lru_cache(maxsize=16)
def _directions(count: int, angle_min: float, angle_increment: float,
                yaw: float) -> tuple[NDArray[np.complex128], NDArray[np.intp]]:
    """Unit vectors of the beams in base_link and the sector of each direction (cached:
    a driver sends the same geometry every scan)."""
    bearings = yaw + angle_min + angle_increment * np.arange(count, dtype=np.float64)
    return np.exp(1j * bearings), sector_of(bearings)


def _finite(name: str, value: float) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(v):
        raise InputError(f"{name} must be finite, got {value!r}")
    return v


def scan_to_sonar(ranges: ArrayLike, angle_min: float, angle_increment: float,
                  range_min: float, range_max: float, *,
                  origin: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> Floats:
    """The 24 REP 117 sonar readings (m, from the rim) a laser scan amounts to.

    ``ranges`` (N,), ``angle_min``, ``angle_increment`` (rad), ``range_min``, ``range_max``
    (m) are the ``sensor_msgs/LaserScan`` fields of the same names (``angle_max`` follows
    from N and is not needed).  ``origin`` is the scan frame's pose (x, y, yaw) in
    base_link; the default puts it at the robot centre.  See the module docstring for the
    geometry.  Raises :class:`~fuzzy_avoid.errors.InputError` on a malformed scan
    (non-finite angles, range limits that are NaN, negative or in the wrong order,
    ``ranges`` not one-dimensional).
    """
    r = np.asarray(ranges, dtype=np.float64)
    if r.ndim != 1:
        raise InputError(f"ranges must be one-dimensional, got shape {r.shape}")
    a0 = _finite("angle_min", angle_min)
    inc = _finite("angle_increment", angle_increment)
    lo = _finite("range_min", range_min)
    hi = float(range_max)
    if lo < 0.0 or math.isnan(hi) or hi < lo:
        raise InputError(f"range limits must satisfy 0 <= range_min <= range_max, got "
                         f"range_min={range_min!r}, range_max={range_max!r}")
    ox, oy, yaw = (_finite(f"origin[{i}]", v) for i, v in enumerate(origin))
    out = np.full(SONAR_COUNT, np.nan)
    if r.size == 0:
        return out
    direction, dir_sector = _directions(int(r.size), a0, inc, yaw)
    nan = np.isnan(r)
    low = r < lo
    high = r > hi
    valid = ~(nan | low | high)
    hit = complex(ox, oy) + np.where(valid, r, 0.0) * direction
    # A hit belongs to the sector of its bearing from the centre; an out-of-range beam to
    # that of its direction (where it would meet the cones far away).
    sector = np.where(valid, sector_of(np.angle(hit)), dir_sector)
    w = hit - _APEX[sector]
    inside = (valid & ((_LEFT[sector].conj() * w).imag <= 0.0)
              & ((_RIGHT[sector].conj() * w).imag >= 0.0))
    value = np.where(low, -np.inf, np.where(high, np.inf, np.abs(w)))
    says = inside | low | high
    k = sector[says]
    best = np.full(SONAR_COUNT, np.inf)
    np.minimum.at(best, k, value[says])
    covered = np.bincount(k, minlength=SONAR_COUNT) > 0
    out = np.where(covered, best, np.nan)
    with np.errstate(invalid="ignore"):
        out = np.where(out < L_MIN, -np.inf, out)
        return np.where(out > L_MAX, np.inf, out)


__all__ = ["scan_to_sonar", "sector_of"]
