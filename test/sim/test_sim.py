"""Robot simulation: eq. (19), clamps, collisions (swept), the three policies, batch = single."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fuzzy_avoid.core.constants import ROBOT_RADIUS
from sim_node.sim import (
    MAX_SPEED,
    MAX_STEER,
    BatchSimulator,
    Simulator,
    kinematics,
    wrap_angle,
)
from sim_node.world import Pose, World, load_world, parse_world


def box_world(extra: str = "") -> World:
    """A 10 m x 4 m room, start at (1, 2) heading +x towards a wall at x = 3."""
    return parse_world(
        "bounds: [0, 0, 10, 4]\nwalls:\n  - [3.0, 0.0, 3.0, 4.0]\n"
        "starts:\n  s: {x: 1.0, y: 2.0, theta_deg: 0}\n  t: {x: 5.0, y: 2.0, theta_deg: 90}\n"
        + extra, "box.yaml")


def test_kinematics_eq19_turns_then_moves() -> None:
    sim = Simulator(box_world())
    res = sim.step(0.2, 0.1)
    # theta(t+1) = theta + y2; the move uses the new heading
    assert res.pose.theta == pytest.approx(0.1)
    assert res.pose.x == pytest.approx(1.0 + 0.2 * 0.3 * math.cos(0.1))
    assert res.pose.y == pytest.approx(2.0 + 0.2 * 0.3 * math.sin(0.1))
    assert not res.collided and res.time == pytest.approx(0.3) and sim.steps == 1
    out = kinematics([[1.0, 2.0, 0.0]], [0.2], [0.1])
    assert out[0] == pytest.approx([res.pose.x, res.pose.y, res.pose.theta])


def test_commands_are_clamped() -> None:
    sim = Simulator(box_world(), start="t")
    res = sim.step(3.0, -2.0)
    assert res.speed == MAX_SPEED and res.steer == -MAX_STEER
    assert res.pose.theta == pytest.approx(math.pi / 2 - math.radians(30))
    res = sim.step(-3.0, 0.0)
    assert res.speed == -MAX_SPEED
    with pytest.raises(ValueError, match="finite"):
        sim.step(math.nan, 0.0)
    with pytest.raises(ValueError, match="finite"):
        sim.step(0.1, math.inf)


def test_heading_stays_wrapped() -> None:
    sim = Simulator(box_world(), start=(5.0, 2.0, math.pi - 0.1))
    res = sim.step(0.0, 0.3)
    assert res.pose.theta == pytest.approx(-math.pi + 0.2)
    assert wrap_angle(np.array([math.pi, -math.pi, 3 * math.pi]))[0] == pytest.approx(math.pi)


def test_collision_stop_keeps_position_turns_heading() -> None:
    # 0.05 m between rim and wall: a 0.15 m move hits it
    sim = Simulator(box_world(), start=(2.75, 2.0, 0.0), collision_policy="stop")
    assert sim.clearance == pytest.approx(0.05)
    res = sim.step(0.5, 0.2)
    assert res.collided and sim.collisions == 1
    assert res.pose == Pose(2.75, 2.0, pytest.approx(0.2))
    assert res.attempted.x > 2.75
    # turning on the spot never collides
    res = sim.step(0.0, 0.5)
    assert not res.collided


def test_touching_counts_as_collision() -> None:
    sim = Simulator(box_world(), start=(2.7, 2.0, 0.0))
    assert sim.step(0.1 / 0.3, 0.0).collided  # ends exactly touching the wall
    assert not Simulator(box_world(), start=(2.7, 2.0, 0.0)).step(0.09 / 0.3, 0.0).collided


def test_swept_collision_catches_a_graze() -> None:
    # the end of a wall at (1.0, 0.19): start and end poses are 0.204 m from it, but the
    # middle of the move passes 0.19 m from it -- the disc touches it on the way
    w = parse_world(
        "bounds: [0, -2, 4, 4]\nwalls:\n  - [1.0, 0.19, 1.0, 3.0]\n"
        "starts:\n  s: {x: 0.925, y: 0.0, theta: 0}\n", "graze.yaml")
    assert w.distance_to_obstacles([[0.925, 0.0], [1.075, 0.0]]) == pytest.approx(
        [math.hypot(0.075, 0.19)] * 2)
    sim = Simulator(w)
    res = sim.step(0.5, 0.0)
    assert res.collided
    batch = BatchSimulator(w, 2, starts=[[0.925, 0.0, 0.0], [0.925, -1.0, 0.0]])
    assert batch.step([0.5, 0.5], [0.0, 0.0]).tolist() == [True, False]
    # a circle grazed the same way
    wc = parse_world("bounds: [0, -2, 4, 4]\ncircles:\n  - [1.0, 0.295, 0.1]\n"
                     "starts:\n  s: {x: 0.925, y: 0.0, theta: 0}\n", "grazec.yaml")
    assert Simulator(wc).step(0.5, 0.0).collided


def _drive_into_wall(policy: str) -> tuple[Simulator, list[Pose]]:
    sim = Simulator(box_world(), collision_policy=policy)
    poses = [sim.pose]
    while True:
        res = sim.step(0.5, 0.0)  # 0.15 m per step towards x = 3
        if res.collided:
            return sim, poses
        poses.append(res.pose)


def test_backtrack_goes_back_four_steps_and_reverses() -> None:
    sim, poses = _drive_into_wall("backtrack")
    # free poses x = 1.0, 1.15, ... ; the last free one is the pose before the collision
    assert len(poses) >= 6
    back = poses[-1 - 4]
    assert sim.pose.x == pytest.approx(back.x) and sim.pose.y == pytest.approx(back.y)
    assert sim.pose.theta == pytest.approx(math.pi)
    assert sim.collisions == 1
    # a new trial: the history was cleared; driving back into the wall right after a
    # reset with no free step backtracks on the spot (reversing only)
    sim.reset((2.75, 2.0, 0.0))
    res = sim.step(0.5, 0.0)
    assert res.collided and sim.pose.x == pytest.approx(2.75)
    assert sim.pose.theta == pytest.approx(math.pi)


def test_reset_policy_returns_to_start() -> None:
    sim, _ = _drive_into_wall("reset")
    assert sim.pose == sim.start == box_world().starts["s"]


def test_time_is_monotonic_and_reset_moves_only_the_robot() -> None:
    sim = Simulator(box_world())
    for _ in range(5):
        sim.step(0.1, 0.0)
    t = sim.time
    sim.reset()
    assert sim.time == t and sim.steps == 5 and sim.pose == sim.start
    sim.reset("t")
    assert sim.pose == box_world().starts["t"]
    with pytest.raises(ValueError, match="touches an obstacle"):
        sim.reset((3.0, 2.0, 0.0))


def test_bad_construction() -> None:
    w = box_world()
    with pytest.raises(ValueError, match="collision_policy"):
        Simulator(w, collision_policy="bounce")
    with pytest.raises(ValueError, match="time_step"):
        Simulator(w, time_step=0.0)
    with pytest.raises(ValueError, match="noise"):
        Simulator(w, noise=-1.0)
    with pytest.raises(ValueError, match="start: the robot at"):
        Simulator(w, start=(0.1, 0.1, 0.0))
    with pytest.raises(ValueError, match="no start named 'x'"):
        Simulator(w, start="x")
    with pytest.raises(ValueError, match="n must be"):
        BatchSimulator(w, 0)
    with pytest.raises(ValueError, match=r"starts\[1\]: the robot at"):
        BatchSimulator(w, 2, starts=[[1.0, 2.0, 0.0], [3.0, 2.0, 0.0]])


def test_noise_is_reproducible_with_a_seed() -> None:
    w = load_world("rl_arena")
    a = Simulator(w, noise=0.2, seed=4)
    b = Simulator(w, noise=0.2, seed=4)
    assert np.array_equal(a.scan(), b.scan())
    assert not np.array_equal(a.scan(), Simulator(w, noise=0.2, seed=5).scan())
    clean = Simulator(w).scan()
    assert np.array_equal(np.isinf(clean), np.isinf(Simulator(w).true_ranges()))


@pytest.mark.parametrize("policy", ["stop", "backtrack", "reset"])
def test_batch_equals_single(policy: str) -> None:
    w = load_world("rl_arena")
    rng = np.random.default_rng(8)
    n = 12
    starts = w.sample_free_poses(n, rng, clearance=0.3)
    batch = BatchSimulator(w, n, starts=starts, collision_policy=policy)
    singles = [Simulator(w, start=p, collision_policy=policy) for p in starts]
    collisions = 0
    for _ in range(150):
        v = rng.uniform(0.0, 0.5, n)
        s = rng.uniform(-0.6, 0.6, n)
        hit = batch.step(v, s)
        res = [sim.step(vi, si) for sim, vi, si in zip(singles, v, s, strict=True)]
        assert hit.tolist() == [r.collided for r in res]
        collisions += int(hit.sum())
        np.testing.assert_allclose(batch.poses, [sim.pose for sim in singles],
                                   rtol=0, atol=1e-9)
        scans, ref = batch.scan(), np.array([sim.scan() for sim in singles])
        assert np.array_equal(np.isinf(scans), np.isinf(ref))
        np.testing.assert_allclose(scans[np.isfinite(ref)], ref[np.isfinite(ref)],
                                   rtol=0, atol=1e-9)
    assert collisions > 5  # the policies were exercised
    assert batch.collisions.tolist() == [sim.collisions for sim in singles]
    assert batch.time == pytest.approx(singles[0].time)


def test_batch_reset_and_shapes() -> None:
    w = load_world("corridor")
    batch = BatchSimulator(w, 3, starts="ccw")
    assert batch.poses.shape == (3, 3) and batch.scan().shape == (3, 24)
    assert (batch.poses == np.asarray(w.starts["ccw"])).all()
    batch.step(0.3, [0.0, 0.1, -0.1])
    moved = batch.poses
    batch.reset([1], [[0.5, 1.5, 0.0]])
    assert batch.poses[1].tolist() == [0.5, 1.5, 0.0]
    assert (batch.poses[[0, 2]] == moved[[0, 2]]).all()
    batch.reset(np.array([True, False, True]))
    assert (batch.poses[[0, 2]] == np.asarray(w.starts["ccw"])).all()
    with pytest.raises(ValueError, match="touches an obstacle"):
        batch.reset([0], [[2.0, 2.0, 0.0]])
    with pytest.raises(ValueError, match="indices"):
        batch.reset([5])
    with pytest.raises(ValueError, match="finite"):
        batch.step([0.1, math.nan, 0.1], 0.0)
    assert batch.clearance().shape == (3,)
    assert (batch.clearance() > 0).all()


def test_corridor_robot_keeps_clear_of_walls_when_centred() -> None:
    sim = Simulator(load_world("corridor"), start="cw")
    assert sim.clearance == pytest.approx(0.5 - ROBOT_RADIUS)
    ranges = sim.scan()
    # in the middle of a 1 m corridor, the left (s2, +90 deg) and right (s14, -90 deg)
    # sonars read 0.5 - R_v
    assert ranges[1] == pytest.approx(0.3) and ranges[13] == pytest.approx(0.3)
