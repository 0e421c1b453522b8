"""The simulated lidar: exact rays against hand cases and sphere tracing, REP 117, noise;
and the LaserScan binning of fuzzy_avoid.core.laserscan against the simulator's cones."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fuzzy_avoid.core.constants import ROBOT_RADIUS
from fuzzy_avoid.core.laserscan import scan_to_sonar
from fuzzy_avoid.errors import InputError
from sim_node.lidar import beam_angles, laser_ranges, ray_distances
from sim_node.sonar import nearest_in_cones, sonar_ranges
from sim_node.world import World, load_world, parse_world


def world(body: str, bounds: str = "[0, 0, 10, 10]") -> World:
    return parse_world(f"bounds: {bounds}\nstarts: {{s: {{x: 0.5, y: 0.5, theta: 0}}}}\n{body}",
                       "test.yaml")


def deg(*values: float) -> np.ndarray:
    return np.radians(np.array(values, dtype=np.float64))


def test_rays_against_hand_computed_walls_and_discs() -> None:
    w = world("walls:\n  - [6.0, 3.0, 6.0, 7.0]\ncircles:\n  - [5.0, 7.0, 0.5]")
    r = ray_distances(w, (5.0, 5.0, 0.0), deg(0, 45, 90, 180, -90), 8.0)
    assert r[0] == pytest.approx(1.0, abs=1e-12)  # the wall straight ahead
    assert r[1] == pytest.approx(math.sqrt(2.0), abs=1e-12)  # 45 deg: (6, 6) on the wall
    assert r[2] == pytest.approx(1.5, abs=1e-12)  # the disc's near side, 2 - 0.5
    assert r[3] == pytest.approx(5.0, abs=1e-12)  # the room's west wall
    assert r[4] == pytest.approx(5.0, abs=1e-12)  # the south wall
    # the pose's heading turns the beams: heading 90 deg, beam -90 deg looks at the wall
    r = ray_distances(w, (5.0, 5.0, math.pi / 2), deg(-90, 0), 8.0)
    assert r.tolist() == pytest.approx([1.0, 1.5], abs=1e-12)
    # beyond range_max: nothing
    assert ray_distances(w, (5.0, 5.0, 0.0), deg(180), 4.0)[0] == math.inf
    # a beam passing just beside the wall's end, and one along its own line
    r = ray_distances(w, (5.0, 5.0, 0.0), [math.atan2(2.0 + 1e-6, 1.0)], 8.0)
    assert r[0] > 5.0
    w2 = world("walls:\n  - [6.0, 5.0, 7.0, 5.0]")
    assert ray_distances(w2, (5.0, 5.0, 0.0), deg(0), 8.0)[0] == pytest.approx(1.0)
    # a ray tangent to a disc touches it
    w3 = world("circles:\n  - [7.0, 6.0, 1.0]")
    assert ray_distances(w3, (5.0, 5.0, 0.0), deg(0), 8.0)[0] == pytest.approx(2.0, abs=1e-6)


def sphere_trace(w: World, pose: np.ndarray, bearings: np.ndarray, range_max: float
                 ) -> np.ndarray:
    """Reference: march along each ray by the distance to the nearest obstacle."""
    x, y, theta = pose
    u = np.column_stack([np.cos(theta + bearings), np.sin(theta + bearings)])
    s = np.zeros(len(bearings))
    done = np.zeros(len(bearings), dtype=bool)
    for _ in range(20000):
        active = ~done
        if not active.any():
            break
        pts = np.array([x, y]) + s[active, None] * u[active]
        d = w.distance_to_obstacles(pts)
        s[active] += d
        idx = np.flatnonzero(active)
        done[idx[(d < 1e-11) | (s[active] > range_max)]] = True
    return np.where(s > range_max, np.inf, s)


@pytest.mark.parametrize("name", ["rooms", "course_9"])
def test_rays_agree_with_sphere_tracing(name: str) -> None:
    w = load_world(name)
    rng = np.random.default_rng(11)
    bearings = rng.uniform(-math.pi, math.pi, 60)
    for pose in w.sample_free_poses(6, rng):
        got = ray_distances(w, pose, bearings, 6.0)
        ref = sphere_trace(w, pose, bearings, 6.0)
        assert np.array_equal(np.isinf(got), np.isinf(ref))
        np.testing.assert_allclose(got[np.isfinite(got)], ref[np.isfinite(ref)], atol=1e-6)


def test_laser_ranges_rep117_and_the_beam_layout() -> None:
    w = world("walls:\n  - [6.0, 0.0, 6.0, 10.0]")
    a0, inc = beam_angles(360)
    assert (a0, inc) == (-math.pi, pytest.approx(math.radians(1.0)))
    r = laser_ranges(w, (5.0, 5.0, 0.0), 360, 0.05, 3.0)
    assert r.shape == (360,)
    assert r[180] == pytest.approx(1.0)  # beam 180 is bearing 0
    assert r[0] == math.inf  # behind: the west wall is 5 m away, beyond range_max
    # closer than range_min: -inf (REP 117)
    r = laser_ranges(w, (5.0, 5.0, 0.0), 360, 1.5, 3.0)
    assert r[180] == -math.inf
    for bad in [(-0.1, 3.0), (2.0, 1.0), (0.1, math.inf)]:
        with pytest.raises(InputError):
            laser_ranges(w, (5.0, 5.0, 0.0), 360, *bad)
    with pytest.raises(InputError):
        laser_ranges(w, (5.0, 5.0, 0.0), 0, 0.1, 3.0)


def test_noise_is_sigma_n_times_d() -> None:
    w = load_world("rooms")
    pose = w.default_start
    clean = laser_ranges(w, pose, 2000, 0.0, 8.0)
    rng = np.random.default_rng(5)
    n = 0.1
    ratios = []
    for _ in range(20):
        noisy = laser_ranges(w, pose, 2000, 0.0, 8.0, noise=n, rng=rng)
        ok = np.isfinite(noisy) & np.isfinite(clean)
        ratios.append(noisy[ok] / clean[ok] - 1.0)
    z = np.concatenate(ratios)
    assert len(z) > 10000
    assert abs(z.mean()) < 0.005
    assert z.std() == pytest.approx(n, rel=0.05)
    # the same seed gives the same scan
    a = laser_ranges(w, pose, 100, 0.0, 8.0, noise=n, rng=np.random.default_rng(1))
    b = laser_ranges(w, pose, 100, 0.0, 8.0, noise=n, rng=np.random.default_rng(1))
    assert np.array_equal(a, b)


@pytest.mark.parametrize("name", ["rooms", "lab_l4", "course_9", "rl_arena"])
def test_a_binned_lidar_never_sees_nearer_than_the_sonar_cones(name: str) -> None:
    # Every hit inside a cone is an obstacle point in that cone, so the binned reading is
    # never below the exact cone reading (occlusion seen from the centre may make it larger)
    w = load_world(name)
    rng = np.random.default_rng(2)
    a0, inc = beam_angles(1440)
    checked = 0
    for pose in w.sample_free_poses(25, rng):
        b = scan_to_sonar(laser_ranges(w, pose, 1440, 0.0, 8.0), a0, inc, 0.0, 8.0)
        s = sonar_ranges(w, pose)
        fin = np.isfinite(b) & np.isfinite(s)
        assert (b[fin] >= s[fin] - 1e-9).all()
        assert not (np.isfinite(b) & np.isposinf(s)).any()  # no echo within l_max: none
        assert np.isneginf(s[np.isneginf(b)]).all()
        checked += int(fin.sum())
    assert checked > 100


def test_in_a_convex_room_a_dense_lidar_reads_what_the_sonars_read() -> None:
    # no occlusion from the centre: the binned reading is the cone's reading up to the
    # beam spacing (3600 beams: 0.1 deg)
    w = world("", bounds="[0, 0, 3, 2.5]")
    rng = np.random.default_rng(1)
    a0, inc = beam_angles(3600)
    both = 0
    for pose in w.sample_free_poses(60, rng):
        b = scan_to_sonar(laser_ranges(w, pose, 3600, 0.0, 8.0), a0, inc, 0.0, 8.0)
        s = sonar_ranges(w, pose)
        fin = np.isfinite(b) & np.isfinite(s)
        np.testing.assert_allclose(b[fin], s[fin], atol=0.05)
        assert not np.isnan(b).any()
        both += int(fin.sum())
    assert both > 300


def test_the_cone_test_is_the_simulators() -> None:
    # a hit at q is in sonar k's cone (scan_to_sonar) iff a tiny disc at q is seen by
    # sonar k of the simulator (sim_node.sonar, closed-form cones), at the same distance
    rng = np.random.default_rng(9)
    in_a_cone = 0
    for _ in range(300):
        r = rng.uniform(ROBOT_RADIUS + 0.12, 2.0)
        bearing = rng.uniform(-math.pi, math.pi)
        q = (5.0 + r * math.cos(bearing), 5.0 + r * math.sin(bearing))
        binned = scan_to_sonar([r], bearing, 0.0, 0.0, 8.0)
        rho = 1e-7
        tiny = world(f"circles:\n  - [{q[0]}, {q[1]}, {rho:.7f}]")
        cones = nearest_in_cones(tiny, (5.0, 5.0, 0.0))
        seen = np.isfinite(cones)
        assert np.array_equal(seen, np.isfinite(binned)), (r, bearing)
        np.testing.assert_allclose(binned[seen], cones[seen] + rho, atol=1e-9)
        in_a_cone += int(seen.any())
    assert 150 < in_a_cone < 300  # hits in cones and hits in the strips between them
