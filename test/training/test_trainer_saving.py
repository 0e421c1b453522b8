"""Saving in the trainer's ROS-free core (issue 13.7, 13.13): an output that cannot be written
is refused before anything is written, and a save that fails during a run reports why and
leaves the learner running, with the checkpoint kept or the files rescued elsewhere."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from fuzzy_avoid.errors import RuleBaseFileError, StartupError
from fuzzy_avoid.files.checkpoint import load_checkpoint
from fuzzy_avoid.files.rulebase_json import load_rulebase
from fuzzy_avoid.training import online
from fuzzy_avoid.training.online import RESCUE_PREFIX, OnlineTrainer
from fuzzy_avoid.training.setup import TrainerSetup, start_or_resume

#: A scan that is open all round: every sonar reads its maximum.
OPEN = [2.0] * 24


def _files(root: Path) -> list[str]:
    return sorted(str(p.relative_to(root)) for p in root.rglob("*"))


def _quiet(_line: str) -> None:
    pass


def test_an_output_that_is_a_directory_is_refused_before_anything_is_written(
        tmp_path: Path) -> None:
    """``output:=DIR`` wrote ``DIR.ckpt.json`` (and its arrays) before refusing DIR."""
    out = tmp_path / "results"
    out.mkdir()
    with pytest.raises(StartupError) as exc:
        start_or_resume(TrainerSetup(output=out), say=_quiet)
    text = str(exc.value)
    assert text.startswith("parameter 'output': ") and str(out) in text
    assert "is a directory" in text and ".tmp" not in text
    assert _files(tmp_path) == ["results"]  # no results.ckpt.json, no results.ckpt.0.npz


def test_an_output_under_a_regular_file_is_refused_before_anything_is_written(
        tmp_path: Path) -> None:
    blocker = tmp_path / "runs"
    blocker.write_text("")
    with pytest.raises(StartupError) as exc:
        start_or_resume(TrainerSetup(output=blocker / "rb.json"), say=_quiet)
    text = str(exc.value)
    assert text.startswith("parameter 'output': ") and str(blocker / "rb.json") in text
    assert f"{blocker} is a regular file" in text and "-> None" not in text
    assert _files(tmp_path) == ["runs"]


def test_a_checkpoint_that_cannot_be_written_is_refused_before_the_output_is(
        tmp_path: Path) -> None:
    (tmp_path / "ck").write_text("")
    out = tmp_path / "rb.json"
    with pytest.raises(StartupError, match=r"^parameter 'checkpoint': .*is a regular file"):
        start_or_resume(TrainerSetup(output=out, checkpoint=tmp_path / "ck" / "rb.ckpt.json"),
                        say=_quiet)
    assert not out.exists() and _files(tmp_path) == ["ck"]


def test_a_checkpoint_that_is_the_output_is_refused(tmp_path: Path) -> None:
    out = tmp_path / "rb.json"
    with pytest.raises(StartupError, match=r"parameter 'checkpoint'.*also the 'output'"):
        start_or_resume(TrainerSetup(output=out, checkpoint=out), say=_quiet)
    assert _files(tmp_path) == []


def _trainer(tmp_path: Path, out_dir: str = "out", ck_dir: str = "ck") -> OnlineTrainer:
    return start_or_resume(TrainerSetup(output=tmp_path / out_dir / "rb.json",
                                        checkpoint=tmp_path / ck_dir / "rb.ckpt.json"),
                           say=_quiet)


def _block(directory: Path) -> None:
    """Replace ``directory`` by a regular file (what root cannot write into either)."""
    for p in directory.iterdir():
        p.unlink()
    directory.rmdir()
    directory.write_text("")


def test_a_failed_rule_base_save_keeps_the_checkpoint_and_the_learner(tmp_path: Path) -> None:
    trainer = _trainer(tmp_path)
    for _ in range(5):
        trainer.decide(OPEN, False)
    _block(tmp_path / "out")
    saved = trainer.try_save("reinforcement (in progress)")  # raised NotADirectoryError
    assert not saved.ok and saved.step == 5 and saved.checkpoint_error is None
    assert saved.output == tmp_path / "out" / "rb.json"
    assert saved.output_error == f"Not a directory ({tmp_path / 'out'} is a regular file)"
    learner, _, _ = load_checkpoint(saved.checkpoint)  # the checkpoint of step 5 was written
    assert learner.t == 5
    trainer.decide(OPEN, False)  # and the learner goes on
    (tmp_path / "out").unlink()
    again = trainer.try_save("reinforcement (in progress)")
    assert again.ok and load_rulebase(again.output).provenance["rl_steps"] == 6


def test_a_failed_checkpoint_save_still_writes_the_rule_base(tmp_path: Path) -> None:
    trainer = _trainer(tmp_path)
    trainer.decide(OPEN, False)
    _block(tmp_path / "ck")
    saved = trainer.try_save("x")
    assert saved.output_error is None and saved.checkpoint_error is not None
    assert "is a regular file" in saved.checkpoint_error
    assert load_rulebase(saved.output).provenance["rl_steps"] == 1


def test_a_rule_base_the_format_refuses_is_a_failed_save_not_a_crash(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    trainer = _trainer(tmp_path)

    def refuse(rb: object, path: object) -> None:
        raise RuleBaseFileError(str(path), "rules[148].steer", "is 1.27, outside [-1.05, 1.05]")

    monkeypatch.setattr(online, "save_rulebase", refuse)
    saved = trainer.try_save("x")
    assert saved.checkpoint_error is None
    assert saved.output_error == "rules[148].steer: is 1.27, outside [-1.05, 1.05]"


def test_rescue_writes_what_failed_into_a_new_temporary_directory(tmp_path: Path) -> None:
    trainer = _trainer(tmp_path, "run", "run")
    for _ in range(3):
        trainer.decide(OPEN, False)
    _block(tmp_path / "run")
    saved = trainer.try_save("reinforcement (stopped at step 3)")
    assert saved.checkpoint_error and saved.output_error
    spare = tmp_path / "spare"
    spare.mkdir()
    rescued = trainer.rescue("reinforcement (stopped at step 3)", saved, spare)
    assert rescued.ok, rescued
    assert rescued.checkpoint.parent == rescued.output.parent
    assert rescued.output.parent.parent == spare
    assert rescued.output.parent.name.startswith(RESCUE_PREFIX)
    assert rescued.output.name == "rb.json" and rescued.checkpoint.name == "rb.ckpt.json"
    rb = load_rulebase(rescued.output)
    assert rb.provenance["rl_steps"] == 3 and rb.provenance["checkpoint"] == str(
        rescued.checkpoint)  # the provenance names the checkpoint that exists
    resumed = OnlineTrainer.resume(rescued.checkpoint, output=tmp_path / "again.json")
    assert resumed.steps == 3
    assert json.loads(rescued.checkpoint.read_text())["extra"]["kind"] == online.TRAINER_KIND


def test_rescue_of_a_rule_base_alone_keeps_the_written_checkpoint(tmp_path: Path) -> None:
    trainer = _trainer(tmp_path)
    _block(tmp_path / "out")
    saved = trainer.try_save("x")
    spare = tmp_path / "spare"
    spare.mkdir()
    rescued = trainer.rescue("x", saved, spare)
    assert rescued.ok and rescued.checkpoint == saved.checkpoint
    assert rescued.output.parent.parent == spare
    assert load_rulebase(rescued.output).provenance["checkpoint"] == str(saved.checkpoint)
    assert len(list(spare.rglob("*.json"))) == 1  # the checkpoint was not written twice


def test_a_rescue_that_fails_too_says_why(tmp_path: Path) -> None:
    trainer = _trainer(tmp_path)
    _block(tmp_path / "out")
    saved = trainer.try_save("x")
    (tmp_path / "nowhere").write_text("")
    rescued = trainer.rescue("x", saved, tmp_path / "nowhere")
    assert rescued.checkpoint_error is None and rescued.output == saved.output
    assert rescued.output_error is not None
    assert rescued.output_error.startswith("no temporary directory: ")


def test_a_failed_step_0_save_names_the_file_and_keeps_the_written_checkpoint(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The files passed the start-up check, then the disk filled up: one error, no crash."""
    import errno

    def full(rb: object, path: object) -> None:
        raise OSError(errno.ENOSPC, "No space left on device", str(path))

    monkeypatch.setattr(online, "save_rulebase", full)
    out = tmp_path / "rb.json"
    with pytest.raises(StartupError) as exc:
        start_or_resume(TrainerSetup(output=out), say=_quiet)
    ck = tmp_path / "rb.ckpt.json"
    assert str(exc.value) == (f"cannot save at step 0: {out} (No space left on device); the "
                              f"checkpoint was written: a restart with the parameter "
                              f"checkpoint:={ck} resumes from it")
    assert load_checkpoint(ck)[0].t == 0


def test_a_failed_step_0_save_after_a_supervised_phase_rescues_it(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import errno
    import tempfile

    from support.bags import messages_of, recording, write_rosbag

    from fuzzy_avoid.files import checkpoint as checkpoint_file

    bag = write_rosbag(tmp_path / "demo", messages_of(recording(50, seed=1)))
    out = tmp_path / "out" / "rb.json"
    real = checkpoint_file.save_checkpoint

    def full_there(path: Path, *args: object, **kwargs: object) -> Path:
        if Path(path).parent == out.parent:
            raise OSError(errno.ENOSPC, "No space left on device", str(path))
        return real(path, *args, **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr(online, "save_checkpoint", full_there)
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    with pytest.raises(StartupError, match="supervised phase's result is kept in") as exc:
        start_or_resume(TrainerSetup(output=out, bags=(str(bag),)), say=_quiet)
    kept = Path(str(exc.value).rsplit("checkpoint:=", 1)[1])
    assert kept.parent.parent == tmp_path and kept.parent.name.startswith(RESCUE_PREFIX)
    resumed = start_or_resume(TrainerSetup(output=tmp_path / "again.json", checkpoint=kept),
                              say=_quiet)
    assert resumed.steps == 0 and resumed.meta["supervised"]["pairs"] == 50
