"""The trainer's ROS-free core, driven by the library simulator (what the node does per scan)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from fuzzy_avoid.core.reinforcement import RLParams
from fuzzy_avoid.core.rulebase import paper_initial
from fuzzy_avoid.errors import BagError
from fuzzy_avoid.files.rulebase_json import load_rulebase
from fuzzy_avoid.training.in_process import RLTraining, derive_seeds
from fuzzy_avoid.training.online import OnlineTrainer, supervised_from_bags

BOX = """
name: core_box
bounds: [0, 0, 2.6, 2.6]
circles: [[1.3, 1.3, 0.3]]
starts:
  s1: {x: 0.6, y: 0.6, theta_deg: 10}
"""


@pytest.fixture
def world(tmp_path: Path):  # type: ignore[no-untyped-def]
    from sim_node.world import load_world

    path = tmp_path / "core_box.yaml"
    path.write_text(BOX)
    return load_world(path)


def _drive(trainer: OnlineTrainer, sim, steps: int, collided: bool = False  # type: ignore[no-untyped-def]
           ) -> tuple[list[tuple[float, float]], bool]:
    """What the node does: scan + bumper in, one decision, the command out to the robot."""
    cmds = []
    for _ in range(steps):
        cmd = trainer.decide(sim.scan().tolist(), collided)
        cmds.append(cmd)
        collided = sim.step(*cmd).collided
    return cmds, collided


def test_decisions_equal_in_process_training(world, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    from sim_node.sim import Simulator

    seed = 4
    ref = RLTraining.create(paper_initial(), world, seed=seed)
    ref.run(400)
    assert ref.trace.collided.any()
    learner_seed, _ = derive_seeds(seed)
    trainer = OnlineTrainer.start(paper_initial(), output=tmp_path / "o.json",
                                  checkpoint=tmp_path / "o.ckpt.json", seed=learner_seed)
    # started as RLTraining starts it (a pose tuple, which the simulator wraps)
    sim = Simulator(world, start=tuple(world.default_start), collision_policy="backtrack")
    cmds, _ = _drive(trainer, sim, 400)
    np.testing.assert_allclose(np.array(cmds), ref.trace.actions[:, 0], rtol=1e-6, atol=1e-7)
    np.testing.assert_array_equal(trainer.learner.state.w, ref.learner.state.w)  # exact
    assert trainer.collisions == int(ref.learner.state.collisions[0])


def test_save_and_resume_continue_exactly(world, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    from sim_node.sim import Simulator

    out, ck = tmp_path / "rb.json", tmp_path / "rb.ckpt.json"
    ref = OnlineTrainer.start(paper_initial(), output=tmp_path / "ref.json",
                              checkpoint=tmp_path / "ref.ckpt.json", seed=1,
                              params=RLParams(tau=0.1))
    sim_ref = Simulator(world, start="s1", collision_policy="backtrack")
    ref_cmds, _ = _drive(ref, sim_ref, 300)

    first = OnlineTrainer.start(paper_initial(), output=out, checkpoint=ck, seed=1,
                                params=RLParams(tau=0.1), meta={"bags": ["x"]})
    sim = Simulator(world, start="s1", collision_policy="backtrack")
    cmds, collided = _drive(first, sim, 120)
    first.save("reinforcement (in progress)")
    del first
    again = OnlineTrainer.resume(ck, output=out)
    assert again.steps == 120 and again.meta["bags"] == ["x"]
    more, _ = _drive(again, sim, 180, collided)
    assert cmds + more == ref_cmds
    rb = load_rulebase(out)
    assert rb.provenance["stage"] == "reinforcement (in progress)"
    assert rb.provenance["rl_steps"] == 120 and rb.provenance["made_by"] == "fuzzy_avoid trainer"


def test_resume_refuses_other_checkpoints(world, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    from fuzzy_avoid.errors import CheckpointError

    tr = RLTraining.create(paper_initial(), world, seed=0)
    tr.run(5)
    tr.save(tmp_path / "train.ckpt")
    with pytest.raises(CheckpointError, match="not a trainer checkpoint"):
        OnlineTrainer.resume(tmp_path / "train.ckpt.json", output=tmp_path / "x.json")


def test_supervised_phase_learns_from_bags(tmp_path: Path) -> None:
    from support.bags import messages_of, recording, write_rosbag

    rec = recording(300, seed=2)
    bag = write_rosbag(tmp_path / "demo", messages_of(rec))
    init = paper_initial()
    rb, summary = supervised_from_bags([str(bag)], init)
    assert summary["pairs"] == 300 and summary["bags"] == [str(bag)]
    ok = np.isfinite(rec.expected_d).all(axis=1)
    d, y2d = rec.expected_d[ok], rec.expected_y2d[ok]
    before = np.abs(init.infer(d)[:, 1] - y2d).mean()
    after = np.abs(rb.infer(d)[:, 1] - y2d).mean()
    assert after < 0.75 * before, (before, after)  # 0.28 -> 0.18 rad here
    assert rb.provenance["supervised_pairs"] == 300
    np.testing.assert_array_equal(rb.speed, init.speed)  # the speed is not learned here


def test_a_bad_bag_fails_before_any_training(tmp_path: Path,
                                             monkeypatch: pytest.MonkeyPatch) -> None:
    from support.bags import messages_of, recording, write_rosbag

    import fuzzy_avoid.core.supervised as supervised

    good = write_rosbag(tmp_path / "good", messages_of(recording(50)))
    bad = tmp_path / "bad"
    bad.mkdir()
    (bad / "metadata.yaml").write_text("rosbag2_bagfile_information: [not, valid")

    def never(*_a: object, **_k: object) -> None:
        raise AssertionError("training started before all bags were read")

    monkeypatch.setattr(supervised, "train_online", never)
    with pytest.raises(BagError, match="bad"):
        supervised_from_bags([str(good), str(bad)], paper_initial())
    with pytest.raises(BagError):
        supervised_from_bags([str(tmp_path / "missing")], paper_initial())


def test_a_trainer_from_the_shipped_default_can_always_save(tmp_path: Path) -> None:
    """Issue 13.7: the trainer with init:=default died at its first save (a steering centre
    beyond ±60°).  The learner's centres stay inside what a rule-base file accepts."""
    init = load_rulebase("default")
    trainer = OnlineTrainer.start(init, output=tmp_path / "o.json",
                                  checkpoint=tmp_path / "o.ckpt", seed=1)
    # the largest weight on every rule, in the direction of its steering: eq. (17) alone
    # would put the centres f_2/(k+1) = 30° beyond the default's (up to 90°)
    trainer.learner.state.w[0, 1] = np.sign(init.steer) + (init.steer == 0)
    trainer.learner.state.w[0, 0] = 1.0
    ck, out = trainer.save("test")
    rb = load_rulebase(out)
    assert np.abs(rb.steer).max() == pytest.approx(math.pi / 3)
    assert ck.is_file()


def test_the_trainer_refuses_zone_failures(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="contact"):
        OnlineTrainer.start(paper_initial(), output=tmp_path / "o.json",
                            checkpoint=tmp_path / "o.ckpt",
                            params=RLParams(failure="zone"))


def test_start_or_resume_starts_saves_and_then_resumes(tmp_path: Path) -> None:
    from fuzzy_avoid.errors import StartupError
    from fuzzy_avoid.training.setup import TrainerSetup, start_or_resume

    said: list[str] = []
    setup = TrainerSetup(output=tmp_path / "rb.json", init="paper-initial", command="cmd 1")
    first = start_or_resume(setup, say=said.append)
    assert first.steps == 0 and (tmp_path / "rb.json").is_file()
    assert (tmp_path / "rb.ckpt.json").is_file() and "saved" in said[-1]
    first.decide([1.0] * 24, False)
    first.save("in progress")
    again = start_or_resume(TrainerSetup(output=tmp_path / "rb.json", command="cmd 2"),
                            say=said.append)
    assert again.steps == 1 and "resuming" in said[-1]
    assert again.meta["commands"] == ["cmd 1", "cmd 2"]
    fresh = start_or_resume(TrainerSetup(output=tmp_path / "rb.json", resume=False),
                            say=said.append)
    assert fresh.steps == 0
    with pytest.raises(StartupError, match=r"parameter 'init': cannot load 'nope.json'"):
        start_or_resume(TrainerSetup(output=tmp_path / "x.json", init="nope.json"))
