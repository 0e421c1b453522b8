"""The navigator's fusion rule (fuzzy_avoid.core.navigator), checked value by value."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fuzzy_avoid.core.constants import D_MIN, L_MAX, ROBOT_RADIUS, Y2_MAX
from fuzzy_avoid.core.navigator import (
    Navigator,
    NavigatorParams,
    fusion_weight,
    goal_bearing,
    goal_free_distance,
    goal_group,
    navigate,
    wrap_angle,
)
from fuzzy_avoid.core.sensing import SONAR_ANGLES

FREE = np.full(24, np.inf)


def test_wrap_angle_range() -> None:
    a = wrap_angle([0.0, math.pi, -math.pi, 3 * math.pi, 2 * math.pi + 0.1, -0.1])
    assert np.allclose(a, [0.0, math.pi, math.pi, math.pi, 0.1, -0.1])


def test_goal_bearing_in_robot_frame() -> None:
    poses = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, math.pi / 2], [1.0, 1.0, math.pi]])
    goals = np.array([[1.0, 0.0], [1.0, 0.0], [1.0, 3.0]])
    phi, dist = goal_bearing(poses, goals)
    assert np.allclose(phi, [0.0, -math.pi / 2, -math.pi / 2])
    assert np.allclose(dist, [1.0, 1.0, 2.0])


@pytest.mark.parametrize("k", range(1, 25))
def test_goal_group_is_the_covering_sonar_and_its_neighbours(k: int) -> None:
    axis = SONAR_ANGLES[k - 1]
    for offset in (-0.12, 0.0, 0.12):  # inside the 15° cone (half width 0.1309 rad)
        group = goal_group([axis + offset])[0]
        assert group[1] == k - 1
        assert sorted(int(s) for s in group) == sorted({(k - 2) % 24, k - 1, k % 24})


def test_goal_free_distance_uses_the_sonars_whose_cones_reach_the_path() -> None:
    """d_g = R_v + how far the robot's disc can move along the goal bearing: an echo of a
    neighbouring sonar counts only where its cone reaches the robot's path, and then at
    the cone edge nearest the path (this was the plain minimum of the three sonars of the
    goal group, which let echoes beside the path shorten it)."""
    ranges = np.full((3, 24), 1.5)
    ranges[0, 6] = 0.7  # s7 (+15 deg), neighbour of s8 (straight ahead): reaches the path
    ranges[1, 6] = 0.7
    ranges[2, 6] = 1.9  # that far out, s7's cone passes beside the path
    free = goal_free_distance(ranges, [0.0, math.pi, 0.0])  # ahead / behind / ahead
    # the echo arc's point nearest the path: the cone edge at 7.5 deg from s7's sensor
    edge = math.radians(7.5)
    px = ROBOT_RADIUS * math.cos(math.radians(15)) + 0.7 * math.cos(edge)
    py = ROBOT_RADIUS * math.sin(math.radians(15)) + 0.7 * math.sin(edge)
    expected = ROBOT_RADIUS + px - math.sqrt(ROBOT_RADIUS**2 - py**2)
    assert free[0] == pytest.approx(expected, abs=1e-9)
    assert ROBOT_RADIUS + 0.7 < free[0] < ROBOT_RADIUS + 1.5
    assert free[1] == pytest.approx(ROBOT_RADIUS + 1.5)  # behind: s20 at 1.5 m head-on
    assert free[2] == pytest.approx(ROBOT_RADIUS + 1.5)  # s8 at 1.5 m decides


def test_goal_free_distance_rep117() -> None:
    ranges = np.full((3, 24), np.inf)
    ranges[1, 6:9] = -np.inf
    ranges[2, 6:9] = np.nan
    free = goal_free_distance(ranges, [0.0, 0.0, 0.0])
    assert free[0] == pytest.approx(ROBOT_RADIUS + L_MAX)
    assert free[1] == pytest.approx(D_MIN)
    assert free[2] == pytest.approx(D_MIN)  # nothing usable: very near


def test_fusion_weight_ramp() -> None:
    p = NavigatorParams(rho_near=0.5, rho_far=1.0, horizon=2.0)
    # goal 1 m away: ratio = d_g / 1
    w = fusion_weight([0.3, 0.5, 0.75, 1.0, 2.3], [1.0] * 5, p)
    assert np.allclose(w, [0.0, 0.0, 0.5, 1.0, 1.0])
    # a far goal is capped at the look-ahead: free to the look-ahead is free
    assert fusion_weight([2.0], [10.0], p)[0] == pytest.approx(1.0)
    assert fusion_weight([1.5], [10.0], p)[0] == pytest.approx(0.5)
    # the defaults: H = 1.5 m, ramp from 0.3 to 0.7 of min(D, H)
    d = NavigatorParams()
    assert (d.horizon, d.rho_near, d.rho_far) == (1.5, 0.3, 0.7)
    assert np.allclose(fusion_weight([0.45, 0.75, 1.05], [5.0] * 3), [0.0, 0.5, 1.0])


def test_navigate_pure_goal_seeking_when_free() -> None:
    poses = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    goals = np.array([[1.0, 0.1], [-1.0, 2.0]])
    cmd = navigate(poses, goals, np.tile(FREE, (2, 1)), [0.3, 0.3], [0.4, -0.4])
    assert np.allclose(cmd.weight, 1.0)
    assert cmd.steer[0] == pytest.approx(math.atan2(0.1, 1.0))
    assert cmd.steer[1] == pytest.approx(Y2_MAX)  # goal far to the left: clipped at 30°
    assert np.allclose(cmd.speed, 0.3)
    assert not cmd.arrived.any()


def test_navigate_pure_avoidance_when_goal_direction_blocked() -> None:
    ranges = FREE.copy()
    ranges[6:9] = 0.2  # s7..s9 straight ahead: 0.4 m free, goal 3 m ahead
    cmd = navigate([[0.0, 0.0, 0.0]], [[3.0, 0.0]], [ranges], [0.2], [-0.3])
    assert cmd.weight[0] == 0.0
    assert cmd.steer[0] == pytest.approx(-0.3)
    assert cmd.goal_free[0] == pytest.approx(0.4)


def test_navigate_blends_in_between() -> None:
    ranges = FREE.copy()
    ranges[7] = 0.5 - ROBOT_RADIUS  # d_g = 0.5 m with the goal 1 m ahead: rho = 0.5
    cmd = navigate([[0.0, 0.0, 0.0]], [[1.0, 0.0]], [ranges], [0.2], [0.2])
    assert cmd.weight[0] == pytest.approx(0.5)
    assert cmd.steer[0] == pytest.approx(0.5 * 0.0 + 0.5 * 0.2)


def test_arrival_stops_and_speed_does_not_overshoot() -> None:
    nav = Navigator(NavigatorParams(goal_tolerance=0.2, time_step=0.3))
    cmd = nav.step([[0.0, 0.0, 0.0], [0.0, 0.0, 0.0]], [[0.15, 0.0], [0.3, 0.0]],
                   np.tile(FREE, (2, 1)), [0.5, 0.5], [0.1, 0.1])
    assert cmd.arrived.tolist() == [True, False]
    assert cmd.speed[0] == 0.0 and cmd.steer[0] == 0.0
    assert cmd.speed[1] == pytest.approx(0.5)  # min(0.5, D / dT = 1.0)
    cmd = nav.step([[0.0, 0.0, 0.0]], [[0.21, 0.0]], [FREE], [0.9], [0.0])
    assert cmd.speed[0] == pytest.approx(0.21 / 0.3)


def test_params_are_validated() -> None:
    with pytest.raises(ValueError, match="goal_tolerance"):
        NavigatorParams(goal_tolerance=0.0)
    with pytest.raises(ValueError, match="rho_near"):
        NavigatorParams(rho_near=1.0, rho_far=0.5)
    with pytest.raises(ValueError, match="horizon"):
        NavigatorParams(horizon=3.0)
    with pytest.raises(ValueError, match="time_step"):
        NavigatorParams(time_step=-1.0)


def test_corridor_free_distance_geometry() -> None:
    from fuzzy_avoid.core.navigator import corridor_free_distance

    free = np.full(24, np.inf)
    side = free.copy()
    side[11] = 0.1  # s12 at -60°, 0.3 m from the centre: reaches into a 0.3 m corridor
    far_side = free.copy()
    far_side[14] = 1.0  # s15 at -105°: pointing away from the corridor ahead
    ahead = free.copy()
    ahead[7] = 1.0  # s8, straight ahead
    nan = free.copy()
    nan[7] = np.nan
    d = corridor_free_distance(np.stack([free, side, far_side, ahead, nan]), np.zeros(5), 0.3)
    assert d[0] == np.inf and d[2] == np.inf
    assert d[1] == pytest.approx(0.3 * math.cos(math.radians(67.5)))
    assert d[3] == pytest.approx(1.2 * math.cos(math.radians(7.5)))
    assert d[4] == pytest.approx(0.3 * math.cos(math.radians(7.5)))  # NaN: echo at l_min
    # the same side echo does not block a corridor pointing the other way
    assert corridor_free_distance(side[None], [math.pi / 2], 0.3)[0] == np.inf


def test_near_field_cap_overrides_a_free_goal_wedge() -> None:
    ranges = np.full(24, np.inf)
    ranges[11] = 0.1  # an obstacle beside the path the 3-sonar wedge does not see
    cmd = navigate([[0.0, 0.0, 0.0]], [[3.0, 0.0]], [ranges], [0.2], [0.25])
    assert cmd.goal_free[0] == pytest.approx(ROBOT_RADIUS + L_MAX)  # the wedge is free
    assert cmd.weight[0] == 0.0 and cmd.steer[0] == pytest.approx(0.25)  # avoidance decides
    ranges[11] = 0.4  # 0.6 m away: lateral offset 0.48 m, outside the corridor
    cmd = navigate([[0.0, 0.0, 0.0]], [[3.0, 0.0]], [ranges], [0.2], [0.25])
    assert cmd.weight[0] == 1.0
