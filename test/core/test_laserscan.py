"""LaserScan -> 24 sonar readings: geometry, REP 117, the scan's own limits, coverage.

The reference :func:`brute_force` below decides cone membership a different way (the angle
between a hit's direction from the sensor and the sonar axis, against every sonar, with
no sector preselection) and is compared with :func:`scan_to_sonar` on random scans.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from fuzzy_avoid.core.constants import L_MAX, L_MIN, ROBOT_RADIUS
from fuzzy_avoid.core.laserscan import scan_to_sonar, sector_of
from fuzzy_avoid.core.sensing import SONAR_ANGLES, group_distances
from fuzzy_avoid.errors import InputError

RV = ROBOT_RADIUS
HALF = math.radians(7.5)
S8 = 7  # 0-based index of the sonar straight ahead


def full_turn(n: int, start: float = -math.pi) -> tuple[float, float]:
    return start, 2.0 * math.pi / n


def wrap(a: np.ndarray) -> np.ndarray:
    return (a + np.pi) % (2.0 * np.pi) - np.pi


def brute_force(ranges: np.ndarray, angle_min: float, inc: float, rmin: float, rmax: float,
                origin: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> np.ndarray:
    """Reference: every beam against every cone, by angles (not the module's cross products)."""
    ox, oy, yaw = origin
    out = np.full(24, np.nan)
    for i, r in enumerate(ranges):
        b = yaw + angle_min + i * inc
        if math.isnan(r):
            continue
        if r < rmin or r > rmax:
            # out of range: the sonar whose axis is within 7.5 deg of the beam's direction
            k = int(np.argmin(np.abs(wrap(SONAR_ANGLES - b))))
            value = -math.inf if r < rmin else math.inf
        else:
            q = np.array([ox + r * math.cos(b), oy + r * math.sin(b)])
            value, k = math.nan, -1
            for j, a in enumerate(SONAR_ANGLES):
                axis = np.array([math.cos(a), math.sin(a)])
                v = q - RV * axis
                dist = float(np.hypot(*v))
                if dist > 0 and math.acos(min(1.0, float(v @ axis) / dist)) <= HALF:
                    value, k = dist, j
            if k < 0:
                continue
        out[k] = value if math.isnan(out[k]) else min(out[k], value)
    out = np.where(out < L_MIN, -np.inf, out)
    return np.where(out > L_MAX, np.inf, out)


def same(a: np.ndarray, b: np.ndarray) -> None:
    assert np.array_equal(np.isnan(a), np.isnan(b)), (a, b)
    assert np.array_equal(np.isposinf(a), np.isposinf(b)), (a, b)
    assert np.array_equal(np.isneginf(a), np.isneginf(b)), (a, b)
    fin = np.isfinite(a)
    np.testing.assert_allclose(a[fin], b[fin], rtol=0, atol=1e-9)


def random_scan(rng: np.random.Generator, n: int, rmin: float = 0.05,
                rmax: float = 8.0) -> np.ndarray:
    r = rng.uniform(0.0, 3.0, n)
    special = rng.random(n)
    r[special < 0.05] = np.inf
    r[(special >= 0.05) & (special < 0.08)] = np.nan
    r[(special >= 0.08) & (special < 0.10)] = -np.inf
    r[(special >= 0.10) & (special < 0.12)] = rmax + 1.0  # finite but beyond range_max
    return r


def test_a_beam_along_each_sonar_axis_reads_from_the_rim() -> None:
    for k, a in enumerate(SONAR_ANGLES):
        out = scan_to_sonar([1.3], float(a), 0.01, 0.05, 8.0)
        assert out[k] == pytest.approx(1.3 - RV, abs=1e-12)
        assert np.isnan(np.delete(out, k)).all()  # no beam anywhere else: unusable


def test_a_concentric_circle_reads_the_same_on_every_sonar() -> None:
    # 360 beams at 1 deg include every sonar axis (multiples of 15 deg): the nearest point
    # of a concentric circle to a sensor on the rim is straight out along its axis
    a0, inc = full_turn(360)
    for radius, expected in [(0.5, 0.3), (1.5, 1.3), (2.3 - 1e-9, 2.1 - 1e-9)]:
        out = scan_to_sonar(np.full(360, radius), a0, inc, 0.05, 8.0)
        np.testing.assert_allclose(out, expected, atol=1e-12)
    # beyond l_max from the rim: no echo; closer than l_min: too close (REP 117)
    assert np.isposinf(scan_to_sonar(np.full(360, 2.35), a0, inc, 0.05, 8.0)).all()
    assert np.isneginf(scan_to_sonar(np.full(360, 0.25), a0, inc, 0.05, 8.0)).all()


def test_off_axis_hits_measure_from_the_sensor_not_the_centre() -> None:
    # a point 1 m from s8's sensor, 7 deg off its axis (inside the cone)
    q = complex(RV, 0.0) + 1.0 * complex(math.cos(math.radians(7)), math.sin(math.radians(7)))
    r, b = abs(q), math.atan2(q.imag, q.real)
    out = scan_to_sonar([r], b, 0.0, 0.05, 8.0)
    assert out[S8] == pytest.approx(1.0, abs=1e-12)
    assert abs((r - RV) - 1.0) > 1e-3  # the conversion is not just r - R_v


def test_random_scans_agree_with_the_brute_force_reference() -> None:
    rng = np.random.default_rng(7)
    for _ in range(30):
        n = int(rng.integers(1, 720))
        a0 = float(rng.uniform(-4 * math.pi, 4 * math.pi))
        inc = float(rng.uniform(-0.05, 0.05))
        rmin, rmax = float(rng.uniform(0.0, 0.3)), float(rng.uniform(1.0, 8.0))
        ranges = random_scan(rng, n, rmin, rmax)
        origin = (float(rng.uniform(-0.1, 0.1)), float(rng.uniform(-0.1, 0.1)),
                  float(rng.uniform(-math.pi, math.pi))) if rng.random() < 0.3 else (0, 0, 0)
        same(scan_to_sonar(ranges, a0, inc, rmin, rmax, origin=origin),
             brute_force(ranges, a0, inc, rmin, rmax, origin))


def test_the_same_beams_wrap_around_pi_in_any_start_turn_and_direction() -> None:
    rng = np.random.default_rng(3)
    n = 400
    ranges = random_scan(rng, n)
    a0, inc = full_turn(n)
    ref = scan_to_sonar(ranges, a0, inc, 0.05, 8.0)
    assert np.isfinite(ref).sum() >= 5  # the scan says something
    # the same physical beams listed from 0 (the bearings cross +pi), from +3 pi, or
    # counter-clockwise turned clockwise (negative increment, ranges reversed)
    shift = n // 2
    same(scan_to_sonar(np.roll(ranges, -shift), a0 + shift * inc, inc, 0.05, 8.0), ref)
    same(scan_to_sonar(ranges, a0 + 4 * math.pi, inc, 0.05, 8.0), ref)
    same(scan_to_sonar(ranges[::-1], a0 + (n - 1) * inc, -inc, 0.05, 8.0), ref)


def test_a_partial_scan_leaves_the_cones_it_does_not_cover_unusable() -> None:
    # a 90 deg front scan (-45..+45 deg, 0.5 deg steps) of a wall ring at 1 m
    n = 181
    out = scan_to_sonar(np.full(n, 1.0), -math.pi / 4, math.radians(0.5), 0.05, 8.0)
    axes = np.degrees(SONAR_ANGLES)
    covered = np.abs(axes) <= 45.0 + 1e-9  # s5 .. s11 (their sectors meet the scan)
    assert covered.sum() == 7
    assert np.isfinite(out[covered]).all()
    assert np.isnan(out[~covered]).all()
    # group distances then count only what the scan saw (the rear is not in any group)
    d, ok = group_distances(out, unusable="nan")
    assert ok.tolist() == [False, True, True, True, False]
    assert not np.isnan(d[1:4]).any()


def test_rep117_beams_and_the_scans_own_limits() -> None:
    a = float(SONAR_ANGLES[S8])  # 0 rad
    da = math.radians(2.0)

    def s8(ranges: list[float], rmin: float = 0.1, rmax: float = 5.0) -> float:
        return float(scan_to_sonar(ranges, a - da, da, rmin, rmax)[S8])

    assert s8([1.3, 1.2, 1.4]) == pytest.approx(1.2 - RV, abs=1e-9)  # the nearest in the cone
    assert s8([1.0, -math.inf, 1.4]) == -math.inf  # too close wins
    assert s8([1.0, 0.05, 1.4]) == -math.inf  # below the scan's range_min: too close
    assert s8([math.inf, math.inf, math.inf]) == math.inf  # nothing in range
    assert s8([6.0, 7.0, 9.0]) == math.inf  # finite but beyond the scan's range_max
    assert s8([6.0, 1.5, 9.0]) == pytest.approx(1.5 - RV, abs=1e-9)  # an echo beats +inf
    assert math.isnan(s8([math.nan] * 3))  # only unusable beams: unusable
    assert s8([math.nan, 1.5, math.nan]) == pytest.approx(1.5 - RV, abs=1e-9)
    # the limits themselves are valid ranges; the same reading moves out with the limits
    # 0.1 from the centre is a valid range inside the robot: in no cone, unusable ...
    assert math.isnan(s8([0.1, math.nan, math.nan]))
    # ... while 0.28 is 0.08 from the rim, below l_min: too close for the sonar
    assert s8([math.nan, 0.28, math.nan]) == -math.inf
    assert s8([math.nan, 5.0, math.nan]) == math.inf  # = range_max: valid, beyond l_max
    assert s8([math.nan, 1.5, math.nan], rmax=1.4) == math.inf
    assert s8([math.nan, 1.5, math.nan], rmin=1.6) == -math.inf


def test_hits_in_no_cone_are_ignored() -> None:
    # on a sector boundary (7.5 deg) a hit lies in the strip between s7's and s8's cones
    out = scan_to_sonar([1.0], math.radians(7.5), 0.0, 0.05, 8.0)
    assert np.isnan(out).all()
    # inside the robot's disc (its own body): no cone
    out = scan_to_sonar([0.15], 0.0, 0.0, 0.05, 8.0)
    assert np.isnan(out).all()
    # the same boundary beam out of range still reaches a sector: the far field
    out = scan_to_sonar([math.inf], math.radians(7.5), 0.0, 0.05, 8.0)
    assert np.isposinf(out).sum() == 1


def test_an_offset_lidar() -> None:
    # 0.1 m ahead of the centre: a beam straight ahead measuring 0.8 hits 0.9 from the
    # centre, 0.7 from s8's sensor
    out = scan_to_sonar([0.8], 0.0, 0.0, 0.05, 8.0, origin=(0.1, 0.0, 0.0))
    assert out[S8] == pytest.approx(0.7, abs=1e-12)
    # turned by +90 deg: its beam 0 looks left, along s2's axis
    out = scan_to_sonar([1.0], 0.0, 0.0, 0.05, 8.0, origin=(0.0, 0.0, math.pi / 2))
    assert out[1] == pytest.approx(0.8, abs=1e-12)


def test_sectors_tile_the_circle() -> None:
    b = np.linspace(-3 * math.pi, 3 * math.pi, 10001)
    k = sector_of(b)
    nearest = np.argmin(np.abs(wrap(SONAR_ANGLES[None, :] - b[:, None])), axis=1)
    off_boundary = np.abs(np.abs(wrap(SONAR_ANGLES[k] - b)) - HALF) > 1e-9
    assert np.array_equal(k[off_boundary], nearest[off_boundary])
    assert sector_of(0.0) == S8 and sector_of(math.pi) == sector_of(-math.pi) == 19


def test_empty_and_malformed_scans() -> None:
    assert np.isnan(scan_to_sonar([], -math.pi, 0.01, 0.1, 8.0)).all()
    for bad in [dict(angle_min=math.nan), dict(angle_increment=math.inf),
                dict(range_min=-0.1), dict(range_min=3.0, range_max=2.0),
                dict(range_max=math.nan), dict(range_min=math.nan)]:
        args = dict(ranges=[1.0], angle_min=0.0, angle_increment=0.01, range_min=0.1,
                    range_max=8.0)
        args.update(bad)
        with pytest.raises(InputError):
            scan_to_sonar(**args)  # type: ignore[arg-type]
    with pytest.raises(InputError, match="one-dimensional"):
        scan_to_sonar(np.ones((2, 3)), 0.0, 0.01, 0.1, 8.0)
    # an unbounded range_max is allowed (some drivers send inf)
    assert scan_to_sonar([1.2], 0.0, 0.01, 0.1, math.inf)[S8] == pytest.approx(1.0)
