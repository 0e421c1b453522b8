"""The one guarded decision step (fuzzy_avoid.core.decision): stages, own commands, reasons."""

from __future__ import annotations

import math

import numpy as np
import pytest
from support.scans import FREE, scan

from fuzzy_avoid.core.constants import Y2_MAX
from fuzzy_avoid.core.decision import MAX_SPEED, DecisionStep, FuzzyController
from fuzzy_avoid.core.navigator import NavigatorParams, navigate
from fuzzy_avoid.core.safety import GUARD_OFF, GUARD_ON, Rule
from fuzzy_avoid.errors import InputError
from fuzzy_avoid.files.rulebase_json import load_rulebase

BLOCKED = scan(s07=-np.inf, s08=-np.inf, s09=-np.inf)


@pytest.fixture(scope="module")
def fuzzy() -> FuzzyController:
    return FuzzyController(load_rulebase("default"), "default")


def _random_scans(rng: np.random.Generator, n: int) -> np.ndarray:
    kind = rng.random((n, 24))
    return np.where(kind < 0.7, rng.uniform(0.05, 2.3, (n, 24)),
                    np.where(kind < 0.9, np.inf, -np.inf))


def test_decide_is_its_stages_in_order(fuzzy: FuzzyController) -> None:
    """decide() = sense -> controller -> navigator -> limit, the same numbers exactly."""
    rng = np.random.default_rng(1)
    whole = DecisionStep(fuzzy, 20, guard=GUARD_ON)
    parts = DecisionStep(fuzzy, 20, guard=GUARD_ON)
    poses = np.c_[rng.uniform(0, 3, (20, 2)), rng.uniform(-3, 3, 20)]
    goals = rng.uniform(0, 3, (20, 2))
    for _ in range(8):
        raw = _random_scans(rng, 20)
        got = whole.decide(raw, poses, goals)
        view = parts.sense(raw)
        v, s = fuzzy.act(view)
        nav = navigate(poses, goals, view, v, s, NavigatorParams())
        want = parts.limit(nav.speed, nav.steer, nav.arrived if nav.arrived.any() else None)
        assert np.array_equal(got.view, view, equal_nan=True)
        for name in ("speed", "steer", "rule", "limit", "sonars", "turning"):
            assert np.array_equal(getattr(got.decision, name), getattr(want, name)), name
        poses[:, 2] += got.decision.steer


def test_a_callers_own_command_goes_through_the_same_guard() -> None:
    """A learner's exploratory command: sense the scan, judge the command; an intervention
    is what it learns from."""
    step = DecisionStep(None, 2, guard=GUARD_ON)
    step.sense(np.stack([BLOCKED, FREE]))
    d = step.limit([0.3, 0.3], [0.0, 0.1])
    assert d[0].intervened and d[0].rule is Rule.TURN_IN_PLACE and d[0].speed == 0.0
    assert {7, 8, 9} <= set(d[0].sonars)
    # free space is not confirmed by one scan: no motion yet, the steering as asked
    assert d[1].rule is Rule.CONFIRMING and (d[1].speed, d[1].steer) == (0.0, 0.1)
    for _ in range(2):
        step.sense(np.stack([BLOCKED, FREE]))
        d = step.limit([0.3, 0.3], [0.0, 0.1])
    assert not d[1].intervened and (d[1].speed, d[1].steer) == (0.3, 0.1)
    with pytest.raises(InputError, match="controller"):
        step.decide(np.stack([FREE, FREE]))


@pytest.mark.parametrize("guard", [GUARD_OFF, GUARD_ON], ids=["unguarded", "guarded"])
def test_the_robot_limits_hold_and_are_named(guard: object) -> None:
    step = DecisionStep(None, 4, guard=guard)  # type: ignore[arg-type]
    for _ in range(3):  # (guarded: free space confirmed)
        step.sense(np.stack([FREE] * 4))
    d = step.limit([0.9, 0.1, np.nan, -0.9], [0.0, 1.0, 0.0, -np.inf])
    assert d.rules == (Rule.SPEED_CLIP, Rule.TURN_CLIP, Rule.INVALID_COMMAND,
                       Rule.INVALID_COMMAND)
    assert d.speed.tolist() == [MAX_SPEED, 0.1, 0.0, -MAX_SPEED]
    assert d.steer.tolist() == [0.0, Y2_MAX, 0.0, -Y2_MAX]
    assert d.requested_speed[0] == 0.9 and math.isinf(d.requested_steer[3])
    assert d.intervened.all()


def test_arrival_and_a_hold_are_navigation_stops(fuzzy: FuzzyController) -> None:
    """At the goal, and where the caller holds the robot (a goal without a pose), the
    command is (0, 0) even in front of a blocked front -- never a turn in place."""
    step = DecisionStep(fuzzy, 3, guard=GUARD_ON)
    poses = np.zeros((3, 3))
    goals = np.array([[0.05, 0.0], [3.0, 0.0], [3.0, 0.0]])
    for _ in range(3):  # (free space confirmed for the third robot)
        res = step.decide(np.stack([BLOCKED, BLOCKED, FREE]), poses, goals,
                          hold=[False, True, False])
    assert res.arrived.tolist() == [True, False, False]
    assert res.decision.rules[:2] == (Rule.NAVIGATION_STOP, Rule.NAVIGATION_STOP)
    assert res.decision.speed[:2].tolist() == [0.0, 0.0]
    assert res.decision.steer[:2].tolist() == [0.0, 0.0]
    assert not res.decision.turning.any() and not res.decision.intervened[:2].any()
    assert res.decision.speed[2] > 0.05  # the free robot drives toward its goal
    assert res.navigation is not None and res.navigation.weight[2] == 1.0


def test_one_robot_with_the_scalar_kernel_decides_as_the_batch(fuzzy: FuzzyController) -> None:
    """The node's path (N = 1, scalar kernel) and the batch's agree to rounding."""
    single = FuzzyController(fuzzy.rule_base, single=True)
    rng = np.random.default_rng(4)
    raws = _random_scans(rng, 50)
    batch = DecisionStep(fuzzy, 50, guard=GUARD_ON)
    ones = [DecisionStep(single, 1, guard=GUARD_ON) for _ in range(50)]
    for _ in range(5):
        b = batch.decide(raws).decision
        o = [s.decide(raws[i:i + 1]).decision for i, s in enumerate(ones)]
        assert np.allclose(b.speed, [d.speed[0] for d in o], rtol=0, atol=1e-12)
        assert np.allclose(b.steer, [d.steer[0] for d in o], rtol=0, atol=1e-12)
        assert b.rules == tuple(d.rules[0] for d in o)
        raws = np.clip(raws + rng.normal(0, 0.02, raws.shape), -np.inf, np.inf)


def test_keep_and_reset_follow_the_robots(fuzzy: FuzzyController) -> None:
    step = DecisionStep(fuzzy, 3, guard=GUARD_ON)
    step.decide(np.stack([FREE, BLOCKED, FREE]))
    step.keep([1, 2])
    assert step.n == 2 and step.guard.safety is not None
    assert step.guard.safety.turning.tolist() == [True, False]
    step.reset([0])
    assert step.guard.safety.turning.tolist() == [False, False]
    with pytest.raises(InputError):
        step.sense(np.stack([FREE] * 3))


def test_the_batch_evaluation_runs_the_step_as_one_node_would() -> None:
    """experiments.evaluation.run_navigation with one robot and the node's step on the
    library simulator give the same path (the kernels agree to rounding; the path is
    compared to 1e-9 m over 150 steps)."""
    from fuzzy_avoid.experiments.evaluation import run_navigation
    from sim_node.sim import Simulator
    from sim_node.world import load_world

    world = load_world("course_5")
    rb = load_rulebase("default")
    batch = run_navigation(world, FuzzyController(rb, "default"), runs=1, max_steps=150,
                           guard=GUARD_ON, record=True)
    step = DecisionStep(FuzzyController(rb, single=True), 1, guard=GUARD_ON)
    sim = Simulator(world, start=world.start("start"), collision_policy="stop")
    goal = np.asarray(world.goal("goal"))
    for k, (v_b, s_b) in enumerate(batch.commands[0]):
        pose = np.asarray(sim.pose, dtype=float)
        assert pose == pytest.approx(batch.trajectories[0][k], abs=1e-9), k
        d = step.decide(sim.scan()[None], pose[None], goal[None]).decision[0]
        assert (d.speed, d.steer) == pytest.approx((v_b, s_b), abs=1e-9), k
        sim.step(d.speed, d.steer)
