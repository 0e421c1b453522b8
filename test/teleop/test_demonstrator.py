"""teleop.demonstrator: the scripted operator's policy (numpy only) and its planner."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from fuzzy_avoid.core.constants import D_MAX, D_MIN, SUPERVISED_SPEED, Y2_MAX
from teleop.demonstrator import (
    DEFAULT_NEAR_FIELD,
    DEFAULT_PARAMS,
    Demonstrator,
    GridPlanner,
    avoid_steer,
    careful_speed,
    demonstrator_steer,
    seek_gate,
    seek_turn,
)

PAPER_D1 = [0.437, 0.437, 1.562, 1.562, 0.762]  # §V-A test pair d¹, in metres


def test_paper_reference_pair() -> None:
    """The same operator as the paper's: d¹ -> y2d = -0.2094 rad (turn right)."""
    assert float(avoid_steer(PAPER_D1)) == pytest.approx(-0.2094, abs=0.002)


def test_open_space_goes_straight_and_output_is_bounded() -> None:
    assert float(avoid_steer([D_MAX] * 5)) == 0.0
    rng = np.random.default_rng(1)
    d = rng.uniform(D_MIN, D_MAX, (5000, 5))
    y = avoid_steer(d)
    assert y.shape == (5000,) and np.all(np.abs(y) <= Y2_MAX)
    assert np.all(np.isfinite(y))


def test_mirror_symmetry_when_the_front_is_clear() -> None:
    rng = np.random.default_rng(2)
    d = rng.uniform(D_MIN, D_MAX, (2000, 5))
    d[:, 2] = D_MAX  # front clear: the tie-break bias plays no role
    np.testing.assert_allclose(avoid_steer(d[:, ::-1]), -avoid_steer(d), atol=1e-12)


def test_turns_away_from_the_nearer_side_more_as_it_gets_nearer() -> None:
    left = [avoid_steer([D_MAX, x, D_MAX, D_MAX, D_MAX]) for x in (0.65, 0.55, 0.45, 0.35)]
    assert all(float(v) < 0 for v in left)  # obstacle on the left: turn right (negative)
    assert all(float(a) > float(b) for a, b in itertools.pairwise(left))
    assert float(avoid_steer([D_MAX, 0.9, D_MAX, D_MAX, D_MAX])) == 0.0  # beyond reach
    right = float(avoid_steer([D_MAX, D_MAX, D_MAX, 0.45, D_MAX]))
    assert right == pytest.approx(-float(left[2]))


def test_blocked_front_turns_hard_toward_the_freer_side() -> None:
    to_left = float(avoid_steer([1.5, 1.6, 0.45, 0.45, 0.4]))
    to_right = float(avoid_steer([0.4, 0.45, 0.45, 1.6, 1.5]))
    assert to_left > math.radians(20) and to_right < -math.radians(20)
    square_on = [float(avoid_steer([0.9, 0.6, x, 0.6, 0.9])) for x in (0.8, 0.6, 0.4)]
    # a wall dead ahead: the tie is broken (to the left), harder as it comes nearer
    assert square_on[0] > 0 and square_on[0] < square_on[1] < square_on[2]
    assert square_on[2] > math.radians(15)


def test_function_of_d_is_smooth() -> None:
    """Learnable: small changes of d give small changes of y2 (Lipschitz, no jumps)."""
    rng = np.random.default_rng(3)
    d = rng.uniform(D_MIN, D_MAX, (3000, 5))
    step = rng.normal(0.0, 1.0, (3000, 5))
    step *= 1e-3 / np.linalg.norm(step, axis=1, keepdims=True)
    dy = np.abs(avoid_steer(d + step) - avoid_steer(d))
    assert dy.max() < 0.02  # < 20 rad/m: no discontinuity anywhere sampled


def test_travel_term_only_in_open_space_and_bounded() -> None:
    near = [0.5, D_MAX, D_MAX, D_MAX, D_MAX]  # p1 > 0.25: the travel term is off
    assert float(seek_gate(near)) == 0.0
    assert 0.0 < float(seek_gate([0.56, D_MAX, D_MAX, D_MAX, D_MAX])) < 1.0
    assert float(demonstrator_steer(near, 2.0)) == float(avoid_steer(near))
    assert float(seek_gate([D_MAX] * 5)) == 1.0
    assert float(seek_turn(3.0)) == pytest.approx(DEFAULT_PARAMS.seek_max)
    assert float(seek_turn(-3.0 + 2 * math.pi)) == pytest.approx(-DEFAULT_PARAMS.seek_max)
    assert float(demonstrator_steer([D_MAX] * 5, 0.1)) == pytest.approx(0.1)


class TwoRooms:
    """A 6 x 3 m box split by a wall at x = 3 with a 1.2 m door at y in [0.9, 2.1]."""

    bounds = (0.0, 0.0, 6.0, 3.0)
    segments = np.array([
        [0, 0, 6, 0], [6, 0, 6, 3], [6, 3, 0, 3], [0, 3, 0, 0],
        [3, 0, 3, 0.9], [3, 2.1, 3, 3],
    ], dtype=np.float64)

    def distance_to_obstacles(self, points: np.ndarray) -> np.ndarray:
        p = np.atleast_2d(points)
        a, b = self.segments[:, :2], self.segments[:, 2:]
        ab = b - a
        t = np.clip(((p[:, None, :] - a) * ab).sum(-1) / (ab * ab).sum(-1), 0, 1)
        closest = a + t[..., None] * ab
        return np.linalg.norm(p[:, None, :] - closest, axis=-1).min(axis=1)


def test_planner_finds_the_door() -> None:
    planner = GridPlanner(TwoRooms())
    assert planner.set_goal((5.0, 1.5))
    start = (1.0, 0.6)
    assert math.isfinite(planner.steps_to_goal(start))
    # follow the lookahead points: they must lead through the door, never through the wall
    pos = np.array(start)
    crossed_at = None
    for _ in range(200):
        nxt = planner.lookahead_point(pos, 0.3)
        assert nxt is not None
        if pos[0] < 3.0 <= nxt[0]:
            crossed_at = float((pos[1] + nxt[1]) / 2)
        pos = nxt
        if math.dist(pos, (5.0, 1.5)) < 0.2:
            break
    assert math.dist(pos, (5.0, 1.5)) < 0.2
    assert crossed_at is not None and 0.9 + 0.4 < crossed_at < 2.1 - 0.4
    assert not planner.set_goal((3.0, 0.3))  # in the wall


def test_demonstrator_is_deterministic_and_sets_reachable_goals() -> None:
    world = TwoRooms()
    ranges = np.full(24, np.inf)
    a = Demonstrator(world, seed=7, wander="travel")
    b = Demonstrator(world, seed=7, wander="travel")
    pose = (1.0, 1.5, 0.0)
    da = [a.decide(ranges, pose) for _ in range(5)]
    db = [b.decide(ranges, pose) for _ in range(5)]
    assert da == db
    assert a.goal is not None and world.distance_to_obstacles(np.array(a.goal))[0] > 0.7
    assert all(dec.speed == SUPERVISED_SPEED for dec in da)
    assert all(abs(dec.seek) <= DEFAULT_PARAMS.seek_max + 1e-12 for dec in da)
    # without a map or pose it is the pure function of d
    plain = Demonstrator(None)
    near = np.full(24, np.inf)
    near[3:6] = 0.3
    dec = plain.decide(near, None)
    assert dec.seek == 0.0 and dec.y2 == pytest.approx(float(avoid_steer(dec.d)))


def test_episodes_steer_by_f_of_d_and_restart_at_free_poses() -> None:
    world = TwoRooms()
    # the far-field episodes alone (near-field starts and speeds: the tests below)
    demo = Demonstrator(world, seed=3, episode_steps=5, near_field=None)
    ranges = np.full(24, np.inf)
    ranges[2:7] = 0.5
    x = 1.0
    answers = []
    for _ in range(17):
        dec = demo.decide(ranges, (x, 1.5, 0.0))
        answers.append(dec)
        x += 0.045  # moving: no loop
    teleports = [i for i, a in enumerate(answers) if a.teleport is not None]
    assert teleports == [5, 11]  # after every 5 commands, one new start
    for a in answers:
        if a.teleport is None:
            assert a.y2 == a.avoid == float(avoid_steer(a.d)) and a.seek == 0.0
            assert a.speed == SUPERVISED_SPEED
        else:
            assert a.speed == 0.0
            tx, ty, th = a.teleport
            assert world.distance_to_obstacles(np.array([tx, ty]))[0] > 0.6
            assert -math.pi <= th <= math.pi
    assert demo.episodes == 3
    again = Demonstrator(world, seed=3, episode_steps=5, near_field=None)
    x = 1.0
    replay = []
    for _ in range(17):
        replay.append(again.decide(ranges, (x, 1.5, 0.0)))
        x += 0.045
    assert replay == answers  # deterministic for a seed


def test_episodes_end_early_when_driving_in_a_loop() -> None:
    demo = Demonstrator(TwoRooms(), seed=1, episode_steps=1000, loop_steps=20, loop_size=0.6)
    ranges = np.full(24, np.inf)
    answers = [demo.decide(ranges, (1.5 + 0.1 * math.cos(k), 1.5 + 0.1 * math.sin(k), 0.0))
               for k in range(25)]
    first = next(i for i, a in enumerate(answers) if a.teleport is not None)
    assert first == 19  # the 20th position closes a 0.2 m loop
    demo.stop_teleporting()  # no simulator to act on it: f(d) alone from now on
    assert all(demo.decide(ranges, (1.5, 1.5, 0.0)).teleport is None for _ in range(50))


def _region(x: float, y: float) -> str:
    return "C" if y < 3 else "L1" if x < 4.6 else "L2" if x < 9.4 else "L3"


def test_closed_loop_episodes_in_rooms() -> None:
    """Episodes in the library simulator: no collision, the whole floor, every y2 = f(d)."""
    sim_mod = pytest.importorskip("sim_node.sim")
    from sim_node.world import Pose, load_world

    world = load_world("rooms")
    sim = sim_mod.Simulator(world, collision_policy="stop", start="corridor")
    demo = Demonstrator(world, seed=0)
    regions: set[str] = set()
    collisions = commands = 0
    while commands < 3000:
        pose = sim.pose
        dec = demo.decide(sim.scan(), (pose.x, pose.y, pose.theta))
        if dec.teleport is not None:
            sim.reset(Pose(*dec.teleport))  # what sim_node does with an initialpose
            continue
        assert dec.y2 == float(avoid_steer(dec.d))
        collisions += bool(sim.step(dec.speed, dec.y2).collided)
        commands += 1
        regions.add(_region(pose.x, pose.y))
    assert collisions == 0
    assert regions == {"C", "L1", "L2", "L3"}
    assert demo.episodes >= 10


def test_closed_loop_travel_in_rooms() -> None:
    """Travel mode driving the library simulator in `rooms`: no collision, the corridor and
    at least two rooms visited, and y2 = f(d) exactly wherever the travel gate is shut."""
    sim_mod = pytest.importorskip("sim_node.sim")
    from sim_node.world import load_world

    world = load_world("rooms")
    sim = sim_mod.Simulator(world, collision_policy="stop", start="corridor")
    demo = Demonstrator(world, seed=0, wander="travel")
    regions: set[str] = set()
    collisions = 0
    gated = exact = 0
    for _ in range(4000):
        pose = sim.pose
        dec = demo.decide(sim.scan(), (pose.x, pose.y, pose.theta))
        if float(seek_gate(dec.d)) == 0.0:
            gated += 1
            exact += dec.y2 == float(avoid_steer(dec.d))
        collisions += bool(sim.step(dec.speed, dec.y2).collided)
        regions.add(_region(pose.x, pose.y))
    assert collisions == 0
    assert "C" in regions and len(regions) >= 3
    assert demo.goals_reached >= 3
    assert gated > 100 and exact == gated


def test_careful_speed_slows_near_the_front_and_backs_out_of_dead_ends() -> None:
    nf = DEFAULT_NEAR_FIELD
    rear_free = np.full(24, np.inf)
    assert careful_speed([2.3] * 5, rear_free) == SUPERVISED_SPEED
    assert careful_speed([0.4, 2.3, 0.35, 2.3, 0.4], rear_free) == pytest.approx(nf.creep)
    mid = careful_speed([2.3, 2.3, 0.6, 2.3, 2.3], rear_free)
    assert nf.creep < mid < SUPERVISED_SPEED
    dead_end = [0.4, 0.45, 0.4, 0.5, 0.4]
    assert careful_speed(dead_end, rear_free) == -nf.back_speed
    rear_blocked = rear_free.copy()
    rear_blocked[19] = 0.2  # something right behind: no backing out, turn on the spot
    assert careful_speed(dead_end, rear_blocked) == pytest.approx(nf.creep)


def test_near_field_episodes_start_close_to_obstacles_facing_them() -> None:
    world = TwoRooms()
    demo = Demonstrator(world, seed=5, episode_steps=3)
    ranges = np.full(24, np.inf)
    starts = []
    x = 1.0
    for _ in range(200):
        dec = demo.decide(ranges, (x, 1.5, 0.0))
        x += 0.045
        if dec.teleport is not None:
            starts.append(dec.teleport)
    assert demo.near_episodes >= 10 and demo.episodes > demo.near_episodes + 5
    near = [s for s in starts
            if world.distance_to_obstacles(np.array(s[:2]))[0] < 0.2 + 0.36]
    assert len(near) >= demo.near_episodes
    for sx, sy, th in near:
        clear = world.distance_to_obstacles(np.array([sx, sy]))[0] - 0.2
        assert 0.05 <= clear <= 0.36
        # a step ahead along the heading is nearer the obstacle than a step behind
        ahead = world.distance_to_obstacles(np.array([sx + 0.1 * math.cos(th),
                                                      sy + 0.1 * math.sin(th)]))[0]
        behind = world.distance_to_obstacles(np.array([sx - 0.1 * math.cos(th),
                                                       sy - 0.1 * math.sin(th)]))[0]
        assert ahead < behind


def test_near_field_demonstrations_in_rooms() -> None:
    """With the near field the demonstrations hold many pairs with an obstacle close
    ahead, every steering is still f(d), nothing is touched, no command is a zero Twist."""
    sim_mod = pytest.importorskip("sim_node.sim")
    from sim_node.world import Pose, load_world

    world = load_world("rooms")
    d3 = []
    for near_field in (DEFAULT_NEAR_FIELD, None):
        sim = sim_mod.Simulator(world, collision_policy="stop", start="corridor")
        demo = Demonstrator(world, seed=1, near_field=near_field)
        collisions = commands = 0
        fronts = []
        while commands < 2000:
            pose = sim.pose
            dec = demo.decide(sim.scan(), (pose.x, pose.y, pose.theta))
            if dec.teleport is not None:
                sim.reset(Pose(*dec.teleport))
                continue
            assert dec.y2 == float(avoid_steer(dec.d))
            assert dec.speed != 0.0
            collisions += bool(sim.step(dec.speed, dec.y2).collided)
            commands += 1
            fronts.append(dec.d[2])
        assert collisions == 0
        d3.append(np.mean(np.asarray(fronts) < 0.6))
    assert d3[0] > 0.03 and d3[0] > 5 * d3[1]
