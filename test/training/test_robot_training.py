"""Reinforcement learning inside the guard, without ROS (what target:=robot does per scan):
the guard's command is what drives, an override ends the trial at the next step, the
robot goes on from where it stands, and the figures the user sees count it all."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from fuzzy_avoid.core.guard_decision import INTERVENTIONS
from fuzzy_avoid.core.rl_params import recipe_params
from fuzzy_avoid.core.safety import GUARD_ON
from fuzzy_avoid.files.rulebase_json import load_rulebase
from fuzzy_avoid.training.online import OnlineTrainer
from fuzzy_avoid.training.robot import GuardedExploration
from fuzzy_avoid.training.stats import WINDOW, LearningStats

BOX = """
name: robot_box
bounds: [0, 0, 2.4, 2.4]
circles: [[1.2, 1.2, 0.3]]
starts:
  s1: {x: 0.5, y: 0.5, theta_deg: 45}
"""


@pytest.fixture
def world(tmp_path: Path):  # type: ignore[no-untyped-def]
    from sim_node.world import load_world

    path = tmp_path / "robot_box.yaml"
    path.write_text(BOX)
    return load_world(path)


def _trainer(tmp_path: Path, init: str = "paper-initial", seed: int = 0) -> OnlineTrainer:
    return OnlineTrainer.start(load_rulebase(init), output=tmp_path / "o.json",
                               checkpoint=tmp_path / "o.ckpt.json", seed=seed,
                               params=recipe_params("shared"))


def test_the_guard_drives_and_an_override_ends_the_trial(world, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    """paper-initial drives into the obstacle unguarded; inside the guard nothing touches,
    every override of an exploratory command ends the trial at the next scan (r = -1),
    then the rule base drives inside the guard, learning nothing, until the guard lets it
    pass, and the next trial begins where the robot stands."""
    from sim_node.sim import Simulator

    trainer = _trainer(tmp_path)
    explorer = GuardedExploration(GUARD_ON)
    sim = Simulator(world, start="s1", collision_policy="stop")
    s = trainer.stats
    pending = False  # the last exploratory command was overridden
    terminal = recoveries = 0
    for _ in range(600):
        t, recovering = trainer.steps, explorer.recovering is not None
        decision = explorer.decide(trainer, sim.scan().tolist(), False)
        if pending:  # the terminal step, then the rule base drives
            assert trainer.steps == t + 1 and trainer.learner.last is not None
            assert trainer.learner.last.r[0] == -1.0
            terminal += 1
            recoveries += 1
        elif recovering:  # no learning while the guard drives the rule base
            assert trainer.steps == t
        else:
            assert trainer.steps == t + 1
        if explorer.recovering is None and (pending or recovering):  # recovered: a new trial
            assert trainer.learner.state.trial_steps[0] == 0
        pending = explorer.overridden
        assert abs(decision.speed) <= abs(decision.requested_speed) + 1e-12
        assert not sim.step(decision.speed, decision.steer).collided
    assert sim.collisions == 0
    assert terminal > 0 and s.causes["guard"] == terminal
    assert s.steps + s.recovery == 600 + terminal  # one guard decision per scan
    assert sum(s.rules.values()) == 600
    assert sum(n for r, n in s.rules.items() if r in {x.value for x in INTERVENTIONS}) \
        == s.interventions >= terminal
    assert s.failures >= s.causes["guard"] and s.covered > 0

    # unguarded, the same learner from the same start collides: the guard is what kept it out
    bare = _trainer(tmp_path / "bare")
    sim2 = Simulator(world, start="s1", collision_policy="stop")
    collided = False
    for _ in range(600):
        cmd = bare.decide(sim2.scan().tolist(), collided)
        collided = sim2.step(*cmd).collided
    assert sim2.collisions > 0


def test_an_interruption_begins_a_new_trial_without_a_failure(world, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    from sim_node.sim import Simulator

    trainer = _trainer(tmp_path, "default")
    explorer = GuardedExploration(GUARD_ON)
    sim = Simulator(world, start="s1", collision_policy="stop")
    for _ in range(20):
        d = explorer.decide(trainer, sim.scan().tolist())
        sim.step(d.speed, d.steer)
    explorer.overridden = True  # as if the last command had been overridden
    explorer.interrupt(trainer)
    assert not explorer.overridden and trainer.learner.state.trial_steps[0] == 0
    failures = trainer.stats.failures
    explorer.decide(trainer, sim.scan().tolist())
    assert trainer.stats.failures == failures  # no failure carried over the interruption


def test_stats_rates_history_and_their_round_trip() -> None:
    stats = LearningStats(block=100)
    for i in range(2500):
        stats.learning_step(("zone",) if i % 50 == 0 else ())
        stats.guard_decided("turn_in_place" if i % 25 == 0 else "pass", i % 25 == 0)
    failures, interventions = stats.per_1000()
    assert failures == pytest.approx(20.0) and interventions == pytest.approx(40.0)
    stats.guard_decided("turn_in_place", True, exploring=False)  # a recovery decision
    assert stats.recovery == 1 and stats.interventions == 101
    assert len(stats.history) == 24 and all(h["steps"] == 100 for h in stats.history)
    stats.close_block()
    assert len(stats.history) == 25
    assert [h["interventions"] for h in stats.history] == [4] * 24 + [5]
    assert [h["recovery"] for h in stats.history] == [0] * 24 + [1]
    assert [h["failures"] for h in stats.history] == [2] * 25
    stats.cover(load_rulebase("default").breakpoints, np.full((3, 5), 2.2))  # all far
    again = LearningStats.from_json(stats.to_json(), stats.hits)
    assert again.to_json() == stats.to_json() and again.covered == stats.covered == 1
    assert again.per_1000() == stats.per_1000()
    assert len(again._recent) == WINDOW
