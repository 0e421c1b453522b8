"""Navigation runs on the batch simulator (fuzzy_avoid.experiments.evaluation) and the baselines."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from fuzzy_avoid.core.constants import D_MAX, D_MIN
from fuzzy_avoid.core.navigator import NavigatorParams
from fuzzy_avoid.core.rulebase import paper_initial
from fuzzy_avoid.core.sensing import group_distances
from fuzzy_avoid.experiments.baselines import BASELINES, PotentialField, available, controller
from fuzzy_avoid.experiments.evaluation import (
    FuzzyController,
    InputNoise,
    NavigationRuns,
    motion_profile,
    path_metrics,
    run_navigation,
)
from fuzzy_avoid.experiments.visibility import Obstacles, shortest_path
from fuzzy_avoid.files.rulebase_json import load_rulebase

EMPTY = """
name: empty
bounds: [0, 0, 6, 4]
starts: {start: {x: 1.0, y: 2.0, theta_deg: 0}}
goals: {goal: [5.0, 2.0]}
"""
WALLED = """
name: walled
bounds: [0, 0, 6, 4]
walls: [[3.0, 0.0, 3.0, 4.0]]
starts: {start: {x: 1.0, y: 2.0, theta_deg: 0}}
goals: {goal: [5.0, 2.0]}
"""
COURSE = """
name: course
bounds: [0, 0, 8, 5]
circles: [[3.0, 2.5, 0.4], [5.0, 1.7, 0.4], [5.2, 3.4, 0.35]]
starts: {start: {x: 0.8, y: 2.5, theta_deg: 0}}
goals: {goal: [7.2, 2.5]}
"""


def world(tmp_path: Path, text: str) -> object:
    from sim_node.world import load_world

    path = tmp_path / "w.yaml"
    path.write_text(text)
    return load_world(path)


class Constant:
    """A controller that always answers (speed, steer)."""

    def __init__(self, speed: float, steer: float) -> None:
        self.name = "constant"
        self.speed, self.steer = speed, steer

    def act(self, ranges: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        n = len(ranges)
        return np.full(n, self.speed), np.full(n, self.steer)


def test_straight_run_in_an_empty_world(tmp_path: Path) -> None:
    w = world(tmp_path, EMPTY)
    runs = run_navigation(w, Constant(0.2, 0.0), runs=2, record=True)
    assert runs.arrived.all() and not runs.collided.any()
    # 4 m to go, stop within 0.2 m: 3.8 m at 0.06 m per step -> 64 steps (the last short)
    assert runs.steps.tolist() == [64, 64]
    assert runs.path_length[0] == pytest.approx(3.8, abs=0.06)
    assert runs.safety_index() == 1.0
    assert runs.steering_smoothness() == pytest.approx(0.0, abs=1e-12)
    traj = runs.trajectories[0]
    assert traj.shape == (65, 3) and np.allclose(traj[:, 1], 2.0)
    sp = shortest_path(Obstacles.from_world(w), (1.0, 2.0), (5.0, 2.0))
    m = path_metrics(runs, 0, sp)
    assert m.p_e == pytest.approx(3.8, abs=1e-9)
    assert 0.0 <= m.e_r < 0.02 and m.max_d_ae == pytest.approx(0.0, abs=1e-9)
    assert m.time == pytest.approx(64 * 0.3)


def test_velocity_smoothness_counts_changes_between_steps(tmp_path: Path) -> None:
    w = world(tmp_path, EMPTY)
    runs = run_navigation(w, Constant(0.2, 0.0), runs=1)
    # the last step is slowed to D / dT: one change in 63, by 0.2 - D / dT
    last = (3.8 + 0.2 - 63 * 0.06) / 0.3
    assert runs.mean_abs_dv[0] == pytest.approx(abs(0.2 - min(0.2, last)) / 63, abs=1e-12)


def test_collision_ends_a_run_and_counts_against_si(tmp_path: Path) -> None:
    w = world(tmp_path, WALLED)
    runs = run_navigation(w, Constant(0.3, 0.0), runs=3, max_steps=200)
    assert runs.collided.all() and not runs.arrived.any()
    assert runs.safety_index() == 0.0
    assert (runs.path_length < 2.0).all()  # stopped at the wall at x = 3 - R_v
    assert (runs.min_clearance >= 0).all()


def test_backtracking_runs_go_on_after_a_collision_and_count_them(tmp_path: Path) -> None:
    w = world(tmp_path, WALLED)
    runs = run_navigation(w, Constant(0.3, 0.0), runs=2, goal=None, max_steps=200,
                          collisions="backtrack")
    # straight into the wall at x = 3, again and again: every run drives all its steps
    assert (runs.steps == 200).all() and runs.collided.all()
    assert runs.contacts is not None and (runs.contacts > 1).all()
    ended = run_navigation(w, Constant(0.3, 0.0), runs=2, goal=None, max_steps=200)
    assert ended.contacts is not None and (ended.contacts == 1).all()
    assert (ended.steps < 200).all()
    # the robot's limits clip the 0.9 rad asked for; both are kept
    spin = run_navigation(w, Constant(0.1, 0.9), goal=None, max_steps=5, record=True)
    assert np.allclose(spin.requested[0][:, 1], 0.9)
    assert np.allclose(spin.commands[0][:, 1], math.radians(30.0))
    with pytest.raises(ValueError, match="collisions"):
        run_navigation(w, Constant(0.3, 0.0), collisions="bounce")


def test_timeout(tmp_path: Path) -> None:
    w = world(tmp_path, EMPTY)
    runs = run_navigation(w, Constant(0.05, 0.0), runs=1, max_steps=10)
    assert runs.timed_out.all() and runs.steps[0] == 10 and runs.safety_index() == 0.0


def test_batch_is_reproducible_and_runs_are_independent(tmp_path: Path) -> None:
    w = world(tmp_path, COURSE)
    c = PotentialField()
    a = run_navigation(w, c, runs=80, noise=0.3, seed=7, max_steps=600)
    b = run_navigation(w, c, runs=80, noise=0.3, seed=7, max_steps=600)
    # Same seed, same runs (path sums agree to rounding: numpy's SIMD sums may differ in the
    # last bit with memory alignment).
    assert np.array_equal(a.steps, b.steps) and np.array_equal(a.arrived, b.arrived)
    assert np.allclose(a.path_length, b.path_length, rtol=1e-9, atol=0)
    assert len(set(a.path_length.round(6))) > 40  # noise makes runs differ
    assert int(a.arrived.sum() + a.collided.sum() + a.timed_out.sum()) == 80
    assert not (a.arrived & a.collided).any()
    quiet = run_navigation(w, c, runs=3, noise=0.0, max_steps=600)
    assert len(set(quiet.path_length.round(9))) == 1  # no noise: identical runs


def _scans_with_rep117(n: int, seed: int) -> np.ndarray:
    """n random scans; the first three have a NaN, a +inf and a -inf group."""
    ranges = np.random.default_rng(seed).uniform(0.05, 2.5, (n, 24))
    ranges[0, :3] = np.nan
    ranges[1, 3:6] = np.inf
    ranges[2, 6:9] = -np.inf
    return ranges


def test_fuzzy_controller_matches_the_rule_base() -> None:
    rb = paper_initial()
    c = FuzzyController(rb, "p")
    ranges = _scans_with_rep117(6, seed=0)
    speed, steer = c.act(ranges)
    d, _ = group_distances(ranges, unusable="very_near")
    expected = rb.infer(d)
    assert np.allclose(speed, expected[:, 0]) and np.allclose(steer, expected[:, 1])


def test_input_noise_model_perturbs_the_five_inputs_by_n_d() -> None:
    rb = paper_initial()
    plain = FuzzyController(rb, "p")
    ranges = _scans_with_rep117(50, seed=1)
    # n = 0: exactly the rule base on eq. (1) of the exact readings.
    s0, v0 = InputNoise(plain, 0.0).act(ranges)
    s1, v1 = plain.act(ranges)
    assert np.array_equal(s0, s1) and np.array_equal(v0, v1)
    # n = 0.1 at d = 1.2 m (no clipping within 10 sigma): d' / d - 1 has mean 0, std n.
    mid = np.full((20000, 24), 1.0)  # l = 1 m -> d = R_v + 1 = 1.2 m
    d = InputNoise(plain, 0.1, seed=3).inputs(mid)
    rel = d / 1.2 - 1.0
    assert abs(rel.mean()) < 0.003 and rel.std() == pytest.approx(0.1, rel=0.02)
    assert abs(np.corrcoef(rel[:, 0], rel[:, 1])[0, 1]) < 0.03  # independent per input
    # Large noise stays within [d_min, d_max]; the same seed gives the same draws.
    big = InputNoise(plain, 5.0, seed=4).inputs(ranges)
    assert big.min() >= D_MIN and big.max() <= D_MAX
    assert np.array_equal(big, InputNoise(plain, 5.0, seed=4).inputs(ranges))
    with pytest.raises(ValueError, match="noise"):
        InputNoise(plain, -0.1)


def test_potential_field_turns_away_and_slows_down() -> None:
    pf = PotentialField()
    free = np.full(24, np.inf)
    left = free.copy()
    left[3:6] = 0.3  # s4..s6: obstacle front-left
    ahead = free.copy()
    ahead[6:9] = 0.2
    nan = np.full(24, np.nan)
    speed, steer = pf.act(np.stack([free, left, ahead, nan]))
    assert steer[0] == 0.0 and speed[0] == pytest.approx(pf.params.v_max)
    assert steer[1] < 0  # turns right
    assert speed[2] < speed[0] and abs(steer[2]) > 0.3
    assert speed[3] == pytest.approx(0.0, abs=1e-12) and np.isfinite(steer[3])  # very near


def test_motion_profile() -> None:
    cmds = np.array([[0.1, 0.03], [0.2, 0.0], [0.2, -0.03]])
    p = motion_profile(cmds, 0.3)
    assert np.allclose(p["t"], [0.3, 0.6, 0.9])
    assert np.allclose(p["a"], [0.1 / 0.3, 0.1 / 0.3, 0.0])
    assert np.allclose(p["omega"], [0.1, 0.0, -0.1])
    assert np.allclose(p["alpha"], [0.1 / 0.3, -0.1 / 0.3, -0.1 / 0.3])


def test_indices_follow_the_definitions() -> None:
    r = NavigationRuns(
        controller="x", world="w", start=(0, 0, 0), goal=(1, 1), noise=0.0, seed=0,
        time_step=0.3, max_steps=10, steps=np.array([5, 5, 3, 10]),
        arrived=np.array([True, True, False, False]),
        collided=np.array([False, False, True, False]), path_length=np.ones(4),
        min_clearance=np.ones(4), mean_abs_steer=np.array([0.1, 0.2, 0.3, 0.4]),
        mean_abs_dv=np.array([0.01, 0.03, 0.0, 0.0]),
    )
    assert r.safety_index() == 0.5
    assert r.steering_smoothness() == pytest.approx(0.25)
    assert r.velocity_smoothness() == pytest.approx(0.01)
    s = r.summary()
    assert (s["arrived"], s["collisions"], s["timeouts"]) == (2, 1, 1)
    assert s["mean_time_s_arrived"] == pytest.approx(1.5)


def test_baseline_registry() -> None:
    assert list(BASELINES)[:2] == ["default", "paper-initial"]
    ctrls, missing = available(["default", "paper-initial", "potential-field"])
    assert [c.name for c in ctrls] == ["default", "paper-initial", "potential-field"]
    assert not missing
    with pytest.raises(ValueError, match="unknown controller"):
        controller("nonsense")
    ctrls, missing = available(["supervised", "reinforcement"])
    for name in missing:  # a learned baseline not produced yet says how to get it
        assert "README.md" in missing[name]
    assert len(ctrls) + len(missing) == 2


def test_navigator_params_reach_the_runs(tmp_path: Path) -> None:
    w = world(tmp_path, EMPTY)
    near = run_navigation(w, Constant(0.2, 0.0), runs=1,
                          params=NavigatorParams(goal_tolerance=0.5))
    assert near.path_length[0] == pytest.approx(3.5, abs=0.06)
    assert math.isfinite(near.min_clearance[0])


def test_runs_without_a_goal_drive_until_a_collision_or_the_limit(tmp_path: Path) -> None:
    w = world(tmp_path, WALLED)
    starts = np.array([[1.0, 2.0, 0.0], [1.0, 1.0, math.pi], [5.0, 2.0, 0.0]])
    runs = run_navigation(w, Constant(0.2, 0.0), starts=starts, goal=None, max_steps=50)
    assert runs.goal is None and runs.runs == 3 and not runs.arrived.any()
    # 1.8 m to the wall at x = 3: it hits it; the others hit the outer walls or run out
    assert runs.collided[0] and runs.steps[0] < 50
    assert runs.starts is not None and np.array_equal(runs.starts, starts)
    assert runs.collision_free_rate() == pytest.approx(np.mean(~runs.collided))
    assert np.allclose(runs.mean_speed(), runs.path_length / (runs.steps * 0.3))


def test_guarded_runs_survive_dropping_finished_robots(tmp_path: Path) -> None:
    """Many runs, some finishing early: the guard's per-robot state follows the robots
    when the batch drops finished ones (same results as runs one at a time)."""
    from fuzzy_avoid.core.safety import GUARD_ON

    w = world(tmp_path, COURSE)
    rng = np.random.default_rng(4)
    starts = w.sample_free_poses(80, rng, clearance=0.4)
    c = FuzzyController(load_rulebase("default"), "default")
    batch = run_navigation(w, c, starts=starts, goal="goal", max_steps=400, guard=GUARD_ON)
    assert batch.turning_steps is not None
    # the runs end at very different times, so the batch was rebuilt on the way
    assert np.sum(batch.steps < np.median(batch.steps)) >= 30
    for k in np.argsort(batch.steps)[[-1, -5, -20]]:
        one = run_navigation(w, c, starts=starts[k:k + 1], goal="goal", max_steps=400,
                             guard=GUARD_ON)
        assert one.steps[0] == batch.steps[k]
        assert one.path_length[0] == pytest.approx(batch.path_length[k], abs=1e-6)
    assert batch.summary()["guard"].startswith("sonar filter")


def test_inputs_noise_reaches_the_navigators_free_path_distances() -> None:
    c = InputNoise(FuzzyController(paper_initial()), 0.5, seed=1)
    x = np.array([0.5, 1.0, np.inf, 2.0] * 500)
    y = c.perturb(x)
    assert np.isinf(y[2::4]).all() and (y >= 0).all()
    rel = y[np.isfinite(x)] / x[np.isfinite(x)] - 1.0
    assert abs(rel.mean()) < 0.05 and rel.std() == pytest.approx(0.5, rel=0.1)
    assert np.array_equal(InputNoise(FuzzyController(paper_initial()), 0.0).perturb(x), x)
