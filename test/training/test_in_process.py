"""In-process RL training on the library simulator: step protocol, batch runs, exact resume."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from fuzzy_avoid.core.reinforcement import RLParams
from fuzzy_avoid.core.rulebase import paper_initial
from fuzzy_avoid.training.in_process import RLTraining

BOX = """
name: tight_box
bounds: [0, 0, 2.6, 2.6]
circles: [[1.3, 1.3, 0.3]]
starts:
  s1: {x: 0.6, y: 0.6, theta_deg: 10}
  s2: {x: 2.0, y: 2.0, theta_deg: 200}
"""


@pytest.fixture
def world(tmp_path: Path):  # type: ignore[no-untyped-def]
    from sim_node.world import load_world

    path = tmp_path / "tight_box.yaml"
    path.write_text(BOX)
    return load_world(path)


def _same_state(a: RLTraining, b: RLTraining) -> None:
    for name in ("w", "v", "e", "mubar", "p_prev", "rhat", "collisions", "failures", "in_zone",
                 "trial_steps", "se", "r_sum"):
        np.testing.assert_array_equal(getattr(a.learner.state, name),
                                      getattr(b.learner.state, name), err_msg=name)
    np.testing.assert_array_equal(a.trace.poses, b.trace.poses)
    np.testing.assert_array_equal(a.trace.collided, b.trace.collided)
    np.testing.assert_array_equal(a.trace.failed, b.trace.failed)
    np.testing.assert_array_equal(a.trace.r, b.trace.r)
    np.testing.assert_array_equal(a.trace.actions, b.trace.actions)
    np.testing.assert_array_equal(a.trace.sigma, b.trace.sigma)
    np.testing.assert_array_equal(a.sim.poses, b.sim.poses)
    np.testing.assert_array_equal(a.pending, b.pending)


@pytest.mark.parametrize(("n", "noise", "failure"),
                         [(1, 0.0, "contact"), (1, 0.1, "contact"), (1, 0.0, "zone")])
def test_resumed_run_is_bit_identical(world, tmp_path: Path, n: int,  # type: ignore[no-untyped-def]
                                      noise: float, failure: str) -> None:
    total, cut = 400, 170
    params = RLParams(failure=failure)  # type: ignore[arg-type]
    ref = RLTraining.create(paper_initial(), world, n=n, seed=5, noise=noise,
                            taus=np.linspace(0.0, 1.0, n), params=params)
    ref.run(total)
    ended = ref.trace.ended
    assert ended[:cut].any() and ended[cut:].any(), (
        "the test world must make the run fail before and after the checkpoint")

    part = RLTraining.create(paper_initial(), world, n=n, seed=5, noise=noise,
                             taus=np.linspace(0.0, 1.0, n), params=params)
    part.run(cut)
    part.save(tmp_path / "ck")
    del part
    resumed, _ = RLTraining.resume(tmp_path / "ck.json", world)
    assert resumed.steps == cut
    resumed.run(total - cut)
    _same_state(resumed, ref)


def test_batch_checkpoint_restores_every_state_array_exactly(world, tmp_path: Path  # type: ignore[no-untyped-def]
                                                             ) -> None:
    """N > 1 runs use sim_node's BatchSimulator, whose ragged scan is not bit-reproducible
    across memory layouts (last-bit differences, reported to its owner), so two identical
    batch runs can drift apart by 1e-16 even without a checkpoint.  What the checkpoint
    itself must guarantee is checked here: everything is restored bit for bit.
    """
    from fuzzy_avoid.training.in_process import _SIM_ARRAYS

    tr = RLTraining.create(paper_initial(), world, n=3, seed=5, noise=0.05,
                           taus=np.linspace(0.0, 1.0, 3))
    tr.run(170)
    assert tr.trace.collided.any()
    tr.save(tmp_path / "ck")
    back, _ = RLTraining.resume(tmp_path / "ck.json", world)
    _same_state(back, tr)
    for name in _SIM_ARRAYS:
        np.testing.assert_array_equal(getattr(back.sim, name), getattr(tr.sim, name))
    assert (back.sim.steps, back.sim.time) == (tr.sim.steps, tr.sim.time)
    assert back.sim._rng.bit_generator.state == tr.sim._rng.bit_generator.state
    assert back.learner.rng.bit_generator.state == tr.learner.rng.bit_generator.state


def test_resume_reloads_the_world_from_its_file(world, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    tr = RLTraining.create(paper_initial(), world, seed=1)
    tr.run(20)
    tr.save(tmp_path / "ck")
    resumed, _ = RLTraining.resume(tmp_path / "ck")
    assert resumed.world.name == "tight_box"
    np.testing.assert_array_equal(resumed.sim.poses, tr.sim.poses)


def test_collision_reaches_the_learner_at_the_next_step(world) -> None:  # type: ignore[no-untyped-def]
    tr = RLTraining.create(paper_initial(), world, seed=2)
    for _ in range(2000):
        hit = tr.step()
        if hit[0]:
            break
    else:
        pytest.fail("no collision in 2000 steps")
    before = int(tr.learner.state.collisions[0])
    assert tr.collisions()[0] == before + 1  # counted, pending for the learner
    e_nonzero = np.count_nonzero(tr.learner.state.e)
    assert e_nonzero > 0
    tr.step()
    assert int(tr.learner.state.collisions[0]) == before + 1
    assert tr.learner.last is not None and tr.learner.last.r[0] == -1.0
    assert tr.learner.state.trial_steps[0] == 0  # a new trial began
    # the traces now hold only the new trial's first state (at most 32 rules fire)
    assert np.count_nonzero(tr.learner.state.mubar[0]) <= 32


def test_batch_runs_equal_the_single_run_without_noise(world) -> None:  # type: ignore[no-untyped-def]
    params = RLParams(spg=False, v_init=0.0)  # deterministic: no SPG, v starts at 0
    single = RLTraining.create(paper_initial(), world, params=params, seed=0)
    batch = RLTraining.create(paper_initial(), world, n=2, params=params, seed=0)
    single.run(600)
    batch.run(600)
    assert single.trace.collided.any()
    for i in range(2):
        np.testing.assert_allclose(batch.trace.poses[:, i], single.trace.poses[:, 0],
                                   rtol=0, atol=1e-6)  # op order differs: ~1e-9
        np.testing.assert_array_equal(batch.trace.collided[:, i], single.trace.collided[:, 0])


def test_summary_and_trace_agree(world) -> None:  # type: ignore[no-untyped-def]
    tr = RLTraining.create(paper_initial(), world, seed=3)
    tr.run(500)
    s = tr.summary()
    assert s["steps"] == 500 == tr.trace.length
    assert s["collisions"] == int(tr.trace.collided.sum())
    assert s["mean_reinforcement"] == pytest.approx(float(tr.trace.r[:, 0].mean()), abs=1e-6)
    assert s["se"] == pytest.approx(tr.trace.dw[:, 0].sum(axis=0).tolist(), rel=1e-5)


def test_starts_per_run(world) -> None:  # type: ignore[no-untyped-def]
    starts = [tuple(world.start("s1")), tuple(world.start("s2"))]
    tr = RLTraining.create(paper_initial(), world, n=2, seed=0, starts=starts)
    np.testing.assert_allclose(tr.sim.poses, np.array(starts))
    with pytest.raises(ValueError, match="starts"):
        RLTraining.create(paper_initial(), world, n=3, starts=starts)


SPINNER_WORLD = """
name: open_field
bounds: [0, 0, 12, 12]
circles: [[9.0, 9.0, 0.5]]
starts:
  s1: {x: 3.0, y: 3.0, theta_deg: 0}
"""


def _spinner():  # type: ignore[no-untyped-def]
    """A rule base that turns +25 deg every step whatever it sees: circles in place."""
    rb = paper_initial()
    return rb.replace(steer=np.full(243, np.radians(25.0)))


def test_trapped_robot_is_relocated_and_starts_a_new_trial(tmp_path: Path) -> None:
    from fuzzy_avoid.training.in_process import Relocation
    from sim_node.world import load_world

    path = tmp_path / "open_field.yaml"
    path.write_text(SPINNER_WORLD)
    world = load_world(path)
    params = RLParams(spg=False, v_init=0.0)  # nothing perturbs the circle
    free = RLTraining.create(_spinner(), world, params=params, seed=1)
    free.run(1000)
    assert free.relocations.tolist() == [0]
    moved = RLTraining.create(_spinner(), world, params=params, seed=1,
                              relocation=Relocation(every=500, window=500))
    moved.run(500)
    assert moved.relocations.tolist() == [1]
    assert moved.trace.moved[499, 0] and not moved.trace.moved[:499].any()
    np.testing.assert_array_equal(moved.trace.poses[499, 0], moved.sim.poses[0])
    assert not np.allclose(moved.sim.poses[0, :2], free.trace.poses[499, 0, :2])
    assert world.is_free(moved.sim.poses[:, :2]).all()
    s = moved.learner.state
    assert not s.e.any() and not s.mubar.any() and not s.p_prev.any()  # a fresh trial
    assert s.trial_steps.tolist() == [0]


def test_resume_with_relocation_is_bit_identical(tmp_path: Path) -> None:
    from fuzzy_avoid.training.in_process import Relocation
    from sim_node.world import load_world

    path = tmp_path / "open_field.yaml"
    path.write_text(SPINNER_WORLD)
    world = load_world(path)
    # far from walls and without learning to speak of, it keeps spinning and is moved again
    rel = Relocation(every=200, window=200, clearance=1.5)
    params = RLParams(alpha=1e-6, tau=0.9)
    ref = RLTraining.create(_spinner(), world, seed=2, relocation=rel, params=params)
    ref.run(1000)
    assert ref.relocations[0] >= 2
    part = RLTraining.create(_spinner(), world, seed=2, relocation=rel, params=params)
    part.run(300)
    part.save(tmp_path / "ck")
    back, _ = RLTraining.resume(tmp_path / "ck")
    back.run(700)
    _same_state(back, ref)
    np.testing.assert_array_equal(back.trace.moved, ref.trace.moved)
    assert back.relocations.tolist() == ref.relocations.tolist()


# -- eq. (9) failure: entering the r = -1 zone ends the trial (failure="zone") --------------


@pytest.mark.parametrize("n", [1, 3])
def test_collision_policy_on_demand_backtracks_like_a_contact(world, n: int  # type: ignore[no-untyped-def]
                                                               ) -> None:
    """apply_collision_policy moves a robot to its pose of four free steps before, heading
    reversed -- what the simulator does after a contact -- without counting a contact."""
    from fuzzy_avoid.training.in_process import apply_collision_policy

    tr = RLTraining.create(paper_initial(), world, n=n, seed=3)
    sim = tr.sim
    poses = [np.asarray(sim.poses)]
    for _ in range(5):
        assert not np.asarray(sim.step(np.full(n, 0.1), np.zeros(n))).any()
        poses.append(np.asarray(sim.poses))
    apply_collision_policy(sim, np.array([0]))
    back = np.asarray(sim.poses)
    np.testing.assert_allclose(back[0, :2], poses[1][0, :2])  # four steps before the last
    assert math.cos(back[0, 2] - (poses[1][0, 2] + math.pi)) == pytest.approx(1.0)
    np.testing.assert_array_equal(back[1:], poses[-1][1:])  # the others stay
    counted = sim.sim.collisions if n == 1 else int(sim.collisions.sum())
    assert counted == 0


def test_zone_failure_ends_the_trial_at_the_entry(world) -> None:  # type: ignore[no-untyped-def]
    tr = RLTraining.create(paper_initial(), world, params=RLParams(failure="zone"), seed=2)
    tr.run(1500)
    failed = tr.trace.failed[:, 0]
    assert failed.sum() > 5, "the test world must make the robot enter the zone"
    # each entry was reported to the learner as the end of a trial, with r = -1; the
    # failures also count contacts made from outside the zone
    s = tr.learner.state
    assert failed.sum() <= s.failures[0] <= failed.sum() + s.collisions[0]
    steps = np.flatnonzero(failed)
    steps = steps[steps + 1 < tr.trace.length]
    assert (tr.trace.r[steps + 1, 0] == -1.0).all()
    assert not tr.trace.collided[steps, 0].any()  # a zone failure is not a contact


def test_contact_mode_counts_zone_entries_but_goes_on(world) -> None:  # type: ignore[no-untyped-def]
    tr = RLTraining.create(paper_initial(), world, seed=2)  # failure="contact" (default)
    tr.run(1500)
    assert not tr.trace.failed.any()
    assert tr.learner.state.failures[0] > tr.collisions()[0] > 0
    assert tr.summary()["eq9_failures"] == int(tr.failures()[0])
