"""The per-sonar filter (fuzzy_avoid.core.sonar_filter): REP 117 votes, delay, motion."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from fuzzy_avoid.core.sonar_filter import (
    FilterParams,
    PersistentBlocks,
    SonarFilter,
    majority_median,
    motion_from_command,
    rep117_ordered,
)

FREE = np.full(24, np.inf)


def test_majority_median_treats_rep117_values_explicitly() -> None:
    h = np.array([[1.0, -np.inf, np.inf, np.nan, np.nan],
                  [1.2, -np.inf, np.inf, np.nan, 0.5],
                  [0.8, 0.7, 0.9, np.nan, np.nan]])
    out = majority_median(h, axis=0)
    assert out[0] == pytest.approx(1.0)
    assert out[1] == -np.inf  # two of three say "closer than l_min"
    assert out[2] == np.inf  # two of three say "no echo"
    assert np.isnan(out[3])  # nothing usable
    assert out[4] == pytest.approx(0.5)  # NaN votes are left out


def test_invalid_finite_readings_below_min_range_count_as_blocked() -> None:
    out = rep117_ordered([0.0, -0.3, 0.05, 0.1, 2.5, np.inf, np.nan])
    assert out[:3].tolist() == [-np.inf] * 3
    assert out[3] == 0.1 and out[4] == 2.5 and out[5] == np.inf and np.isnan(out[6])


def test_isolated_wrong_readings_never_pass() -> None:
    f = SonarFilter(1, FilterParams(window=5))
    base = np.full(24, 1.2)
    for k in range(12):
        s = base.copy()
        s[k % 24] = -np.inf  # a spurious "blocked" on a different sonar every scan
        s[(k + 5) % 24] = 0.15  # and a spurious near echo
        out = f.update(s)
        if k >= 2:
            assert np.allclose(out, 1.2)


def test_a_real_obstacle_passes_after_the_documented_delay() -> None:
    p = FilterParams(window=9)
    f = SonarFilter(1, p)
    for _ in range(9):
        f.update(np.full(24, 1.5))
    appeared = np.full(24, 1.5)
    appeared[7] = 0.3
    outs = [f.update(appeared)[7] for _ in range(p.delay_scans + 1)]
    assert all(o == pytest.approx(1.5) for o in outs[:-1])
    assert outs[-1] == pytest.approx(0.3)
    assert p.delay == pytest.approx(p.delay_scans * p.time_step) and p.delay_scans == 4


def test_danger_shows_in_the_near_view_at_once_and_stays_until_read_clear() -> None:
    """Danger needs no confirmation, only free space does: a near echo is in the near view
    from the scan it is read in, and a place that read near stays near until it has read
    clear clear_scans times in a row."""
    p = FilterParams()
    f = SonarFilter(1, p)
    for _ in range(9):
        f.update(np.full(24, 1.5))
    near = np.full(24, 1.5)
    near[7] = 0.3
    f.update(near)
    assert f.near[7] == pytest.approx(0.3) and f.near[6] == pytest.approx(1.5)
    held = []
    for _ in range(p.clear_scans + 1):
        f.update(np.full(24, 1.5))
        held.append(float(f.near[7]))
    assert held[:p.clear_scans - 1] == pytest.approx([0.3] * (p.clear_scans - 1))
    assert held[-1] == pytest.approx(1.5)
    # the majority median never saw it (one scan of nine)
    assert f.update(np.full(24, 1.5))[7] == pytest.approx(1.5)


@pytest.mark.parametrize("period", [2, 3])
def test_a_reading_that_flaps_never_opens_the_near_view(period: int) -> None:
    f = SonarFilter(1, FilterParams())
    for k in range(30):
        s = np.full(24, np.inf)
        if k % period == 0:
            s[4:11] = -np.inf
        f.update(s)
        assert np.all(f.near[4:11] == -np.inf), k


def test_clear_scans_is_validated_and_capped_by_the_window() -> None:
    with pytest.raises(ValueError, match="clear_scans"):
        FilterParams(clear_scans=0)
    assert FilterParams(window=1, clear_scans=5).near_votes == 1
    f = SonarFilter(1, FilterParams(window=1))
    near = np.full(24, 0.4)
    f.update(near)
    assert np.array_equal(f.near, near)


def test_rule_5_counts_blocked_readings_in_a_window_not_only_in_a_row() -> None:
    """Blocked or unusable in blocked_scans of the last window raw scans: a sonar that
    flaps between -inf and a reading is its own, not a point of the world."""
    pb = PersistentBlocks(1, 3, 9)
    flap = np.full(24, 1.0)
    flap[7] = -np.inf
    marked = []
    for k in range(8):
        pb.update(flap if k % 2 == 0 else np.full(24, 1.0))
        marked.append(bool(pb.marked()[0, 7]))
    assert marked == [False, False, False, False, True, True, True, True]
    assert pb.seen[0] == 8
    pb.reset()
    assert pb.seen[0] == 0 and not pb.marked().any()
    in_a_row = PersistentBlocks(1, 3)  # window = scans: three in a row, as before
    for k in range(5):
        in_a_row.update(flap if k % 2 == 0 else np.full(24, 1.0))
    assert not in_a_row.marked().any()


def test_window_one_passes_scans_through() -> None:
    f = SonarFilter(2, FilterParams(window=1))
    s = np.stack([np.full(24, 0.7), FREE])
    s[0, 3] = np.nan
    assert np.array_equal(f.update(s), s, equal_nan=True)


def test_reset_and_keep() -> None:
    f = SonarFilter(3, FilterParams(window=3))
    near = np.full((3, 24), 0.4)
    f.update(near)
    f.update(near)
    f.reset([0])
    out = f.update(np.full((3, 24), 1.8))
    assert np.allclose(out[0], 1.8) and np.allclose(out[1:], 0.4)
    f.keep([2])
    assert f.n == 1 and f.update(np.full(24, 1.8)).shape == (24,)
    with pytest.raises(ValueError):
        f.update(np.full((3, 24), 1.0))


def test_motion_from_command_is_eq19() -> None:
    m = motion_from_command([0.2], [math.radians(30)], 0.3)
    assert m[0, 2] == pytest.approx(math.radians(30))
    assert m[0, 0] == pytest.approx(0.06 * math.cos(math.radians(30)))
    assert m[0, 1] == pytest.approx(0.06 * math.sin(math.radians(30)))


WALLS = """
name: box
bounds: [0, 0, 4, 3]
circles: [[2.9, 1.5, 0.25]]
starts: {s: {x: 1.5, y: 1.5, theta_deg: 0}}
"""


def _world(tmp_path: Path) -> object:
    from sim_node.world import load_world

    path = tmp_path / "box.yaml"
    path.write_text(WALLS)
    return load_world(path)


@pytest.mark.parametrize("compensate", [True, False])
def test_motion_compensation_follows_a_turning_robot(tmp_path: Path, compensate: bool
                                                     ) -> None:
    """A robot turning on the spot 30 deg per scan: with motion compensation the filtered
    scan stays close to what the sonars see now; without it, the history lags behind."""
    from sim_node.sim import Simulator

    sim = Simulator(_world(tmp_path), start="s")
    f = SonarFilter(1, FilterParams(window=5, compensate_motion=compensate))
    turn = math.radians(30)
    errors = []
    motion = None
    for _ in range(12):
        raw = sim.scan()
        out = f.update(raw, motion)
        finite = np.isfinite(raw) & np.isfinite(out)
        errors.append(np.abs(out[finite] - raw[finite]).mean() if finite.any() else 0.0)
        errors.append(float(np.mean(np.isinf(raw) != np.isinf(out))))
        sim.step(0.0, turn)
        motion = motion_from_command(0.0, turn, 0.3)
    worst = max(errors[4:])
    if compensate:
        assert worst < 0.02
    else:
        assert worst > 0.05


def test_filter_reduces_sonar_noise(tmp_path: Path) -> None:
    from sim_node.sim import BatchSimulator

    world = _world(tmp_path)
    n = 64
    starts = world.sample_free_poses(n, np.random.default_rng(1), clearance=0.5)
    starts[:, 2] = 0.0
    sim = BatchSimulator(world, n, noise=0.4, seed=2, starts=starts)
    f = SonarFilter(n)
    true = sim.true_ranges()
    for _ in range(9):
        out = f.update(sim.scan())  # the robots stand still
    raw = sim.scan()
    ok = np.isfinite(true) & np.isfinite(raw) & np.isfinite(out)
    raw_err = np.abs(raw[ok] - true[ok]).mean()
    filt_err = np.abs(out[ok] - true[ok]).mean()
    assert filt_err < 0.6 * raw_err
    assert np.mean(out == -np.inf) < 0.2 * max(np.mean(raw == -np.inf), 1e-9)


def test_central_mean_averages_the_middle_half_or_falls_back_to_the_majority() -> None:
    from fuzzy_avoid.core.sonar_filter import central_mean

    votes = np.array([[1.0, 1.1, 0.9, 1.2, 0.8, 0.1, 2.0, 1.05, 0.95]]).T  # (9, 1)
    # drop the 2 lowest (0.1, 0.8) and the 2 highest (2.0, 1.2): mean of the middle five
    assert central_mean(votes)[0] == pytest.approx(np.mean([0.9, 0.95, 1.0, 1.05, 1.1]))
    with_inf = np.array([[1.0, np.inf, np.inf, np.inf, 1.1, np.inf, 0.9, 1.2, np.inf]]).T
    assert central_mean(with_inf)[0] == np.inf  # +inf holds the majority
    few = np.array([[1.0, 0.2, 1.1, np.nan]]).T
    assert central_mean(few)[0] == pytest.approx(1.0)  # fewer than 5 votes: the median


def test_smoothed_view_is_less_noisy_than_the_median(tmp_path: Path) -> None:
    from sim_node.sim import BatchSimulator

    world = _world(tmp_path)
    n = 64
    starts = world.sample_free_poses(n, np.random.default_rng(3), clearance=0.5)
    sim = BatchSimulator(world, n, noise=0.3, seed=4, starts=starts)
    f = SonarFilter(n)
    true = sim.true_ranges()
    med_err, smooth_err = [], []
    for _ in range(30):
        med = f.update(sim.scan())
        ok = np.isfinite(true) & np.isfinite(med) & np.isfinite(f.smoothed)
        med_err.append(np.abs(med[ok] - true[ok]).mean())
        smooth_err.append(np.abs(f.smoothed[ok] - true[ok]).mean())
    assert np.mean(smooth_err[10:]) < 0.95 * np.mean(med_err[10:])
