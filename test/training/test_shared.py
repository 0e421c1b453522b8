"""Shared training: robots in several worlds as one batch, one rule base, exact resume,
the best validated rule base kept, robots relocated after long trials."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from fuzzy_avoid.core.rl_params import recipe_params
from fuzzy_avoid.core.rulebase import RuleBase, paper_initial
from fuzzy_avoid.errors import CheckpointError, InputError
from fuzzy_avoid.training.shared import SharedSetup, SharedTraining
from fuzzy_avoid.training.world_batch import WorldBatch
from sim_node.worldgen import SPLITS, generate_world, split_seeds

SMALL = SharedSetup(train_worlds=3, robots=4)


def test_the_three_world_splits_are_disjoint() -> None:
    seeds = {name: set(split_seeds(name, 1000)) for name in SPLITS}
    assert not seeds["train"] & seeds["tune"] and not seeds["train"] & seeds["report"]
    assert not seeds["tune"] & seeds["report"]
    assert SMALL.worlds() == split_seeds("train", 3)


def test_a_world_batch_is_one_simulator_of_all_robots_each_in_its_own_world() -> None:
    rng = np.random.default_rng(0)
    batch = WorldBatch(split_seeds("train", 3), 4, rng=rng, noise=(0.0, 0.2))
    assert batch.n == 12 and batch.noise == [0.0, 0.2, 0.0]
    assert batch.scan().shape == (12, 24) and batch.poses.shape == (12, 3)
    moved = batch.relocate([1, 5, 11], rng, clearance=0.3)
    for robot, pose in zip((1, 5, 11), moved, strict=True):
        world = batch.worlds[batch.world_of(robot)]
        assert world.distance_to_obstacles(pose[None, :2])[0] > 0.3
        np.testing.assert_array_equal(batch.poses[robot], pose)
    hit = batch.step(np.full(12, 0.1), np.zeros(12))
    assert hit.shape == (12,)


def test_a_world_batch_restores_exactly() -> None:
    batch = WorldBatch([*split_seeds("train", 2), "rooms"], 3,
                       rng=np.random.default_rng(1), noise=0.1)
    for _ in range(5):
        batch.step(np.full(9, 0.15), np.full(9, 0.1))
    metas, arrays = batch.state()
    twin = WorldBatch.restore(batch.describe(), metas, arrays)
    for _ in range(5):
        # equal but for the simulator's last bit, which depends on where numpy's arrays sit
        # in memory (docs/design.md, "The simulator"); the poses are exact
        np.testing.assert_allclose(batch.scan(), twin.scan(), rtol=1e-12, atol=0)
        np.testing.assert_array_equal(batch.poses, twin.poses)
        np.testing.assert_array_equal(batch.step(np.full(9, 0.2), np.full(9, -0.2)),
                                      twin.step(np.full(9, 0.2), np.full(9, -0.2)))
    with pytest.raises(CheckpointError, match="simulator states"):
        WorldBatch.restore(batch.describe(), metas[:2], arrays)


def _scores(values: list[float]) -> Callable[[RuleBase], dict[str, float]]:
    calls = iter(values)

    def validate(rb: RuleBase) -> dict[str, float]:
        return {"collision_free": next(calls), "mean_speed": 0.1}

    return validate


def test_shared_training_counts_learning_steps_of_all_robots_and_keeps_the_best() -> None:
    tr = SharedTraining.create(paper_initial(), SMALL, seed=0)
    assert tr.batch.n == 12 and tr.learner.params.shared
    tr.validate_with(_scores([0.5, 0.9, 0.7]), every=120)
    tr.run(360)
    assert tr.steps == 360 and tr.learner.t == 30
    assert [h["collision_free"] for h in tr.validation.history] == [0.5, 0.9, 0.7]
    assert tr.validation.best_step == 240
    best, last = tr.rulebase("best"), tr.rulebase("last")
    assert best.provenance["rl_best_step"] == 240
    assert not np.array_equal(best.steer, last.steer)  # it learned between 240 and 360
    with pytest.raises(InputError, match="best"):
        tr.rulebase("middle")


def test_shared_training_resumes_bit_for_bit(tmp_path: Path) -> None:
    setup = SharedSetup(train_worlds=2, robots=3, trial_cap=40, noise=(0.0, 0.1))
    full = SharedTraining.create(paper_initial(), setup, seed=5)
    full.validate_with(_scores([0.1, 0.3, 0.2, 0.4]), every=90)
    full.run(360)
    part = SharedTraining.create(paper_initial(), setup, seed=5)
    part.validate_with(_scores([0.1, 0.3, 0.2, 0.4]), every=90)
    part.run(180)
    ckpt = part.save(tmp_path / "shared.ckpt")
    resumed, _ = SharedTraining.resume(ckpt)
    resumed.validate_with(_scores([0.2, 0.4]), every=90)
    resumed.run(360)
    np.testing.assert_array_equal(resumed.learner.state.w, full.learner.state.w)
    np.testing.assert_array_equal(resumed.batch.poses, full.batch.poses)
    assert resumed.relocations == full.relocations > 0  # trial_cap 40 moved some robots
    assert resumed.validation.history == full.validation.history
    assert resumed.validation.best_step == full.validation.best_step
    np.testing.assert_array_equal(resumed.rulebase("best").steer, full.rulebase("best").steer)


def test_a_trial_that_reaches_the_cap_moves_the_robot_without_a_failure() -> None:
    setup = SharedSetup(train_worlds=1, robots=2, trial_cap=5)
    tr = SharedTraining.create(paper_initial().replace(speed=np.zeros(243)), setup,
                               recipe_params("shared", a1=0.0, a2=0.0), seed=1)
    before = tr.batch.poses
    tr.run(2 * 5)  # five batch steps: standing still, no failure, then the cap
    assert tr.relocations == 2 and tr.summary()["eq9_failures"] == 0
    assert not np.allclose(tr.batch.poses[:, :2], before[:, :2])
    np.testing.assert_array_equal(tr.learner.state.trial_steps, 0)


def test_the_paper_recipe_is_refused_and_a_setup_needs_a_world() -> None:
    batch = WorldBatch(split_seeds("train", 1), 2, rng=np.random.default_rng(0))
    from fuzzy_avoid.core.reinforcement import ReinforcementLearner

    with pytest.raises(InputError, match="shared=True"):
        SharedTraining(ReinforcementLearner(paper_initial(), 2), batch, SMALL, {},
                       rng=np.random.default_rng(0))
    with pytest.raises(InputError, match="at least one world"):
        SharedSetup(train_worlds=0)
    assert generate_world(split_seeds("train", 1)[0]).obstacle_count > 0
