"""`fuzzy-avoid train-rl`: outputs, provenance, resume == uninterrupted, SIGINT, errors."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from conftest import exe
from fuzzy_avoid.cli.app import main
from fuzzy_avoid.files.rulebase_json import load_rulebase

#: The paper's single-robot recipe (the one these tests are about; the shared recipe, the
#: default, has its own tests in test_train_rl_shared.py).
PAPER = ("train-rl", "--recipe", "paper")

BOX = """
name: cli_box
bounds: [0, 0, 2.6, 2.6]
circles: [[1.3, 1.3, 0.3]]
starts:
  s1: {x: 0.6, y: 0.6, theta_deg: 10}
"""


@pytest.fixture
def world_file(tmp_path: Path) -> Path:
    path = tmp_path / "cli_box.yaml"
    path.write_text(BOX)
    return path


def _train(world_file: Path, out: Path, *extra: str) -> dict[str, object]:
    import contextlib
    import io

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        code = main([*PAPER, "--init", "paper-initial", "--world", str(world_file),
                     "-o", str(out), "--quiet", "--json", *extra])
    assert code == 0
    return json.loads(buf.getvalue().strip().splitlines()[-1])  # type: ignore[no-any-return]


def test_train_rl_writes_rulebase_png_checkpoint_and_summary(world_file: Path,
                                                            tmp_path: Path) -> None:
    out = tmp_path / "rl.json"
    summary = _train(world_file, out, "--steps", "600", "--tau", "0.4", "--seed", "3",
                     "--why", "a test: tau 0.4 explores more")
    assert summary["steps"] == 600
    assert isinstance(summary["collisions"], int) and summary["collisions"] > 0
    assert len(summary["final_dw_norm"]) == 2  # type: ignore[arg-type]
    assert (tmp_path / "rl.png").stat().st_size > 10_000
    assert (tmp_path / "rl.ckpt.json").is_file()
    rb = load_rulebase(out)
    prov = rb.provenance
    assert prov["made_by"] == "fuzzy-avoid train-rl"
    assert prov["init"] == "paper-initial" and prov["world"] == "cli_box"
    assert prov["rl_steps"] == 600 and prov["rl_tau"] == 0.4 and prov["seed"] == 3
    assert prov["rl_collisions"] == summary["collisions"]
    assert prov["rl_parameters"]["tau"] == 0.4
    assert prov["why"] == "a test: tau 0.4 explores more"
    # the steering centres moved away from the initial ones, within eq. 17's range
    init = load_rulebase("paper-initial")
    moved = np.abs(rb.steer - init.steer)
    assert moved.max() > 0 and moved.max() <= np.pi / 5 / 1.2 + 1e-12
    assert rb.speed.min() >= 0.15 - 0.125 - 1e-12 and rb.speed.max() <= 0.275 + 1e-12


def test_resume_gives_the_same_rulebase_as_one_run(world_file: Path, tmp_path: Path) -> None:
    _train(world_file, tmp_path / "full.json", "--steps", "500", "--png", "none")
    _train(world_file, tmp_path / "part.json", "--steps", "200", "--png", "none")
    resumed = _train(world_file, tmp_path / "part.json", "--steps", "500", "--png", "none",
                     "--resume", str(tmp_path / "part.ckpt.json"))
    assert resumed["steps"] == 500
    a = load_rulebase(tmp_path / "full.json")
    b = load_rulebase(tmp_path / "part.json")
    np.testing.assert_array_equal(a.speed, b.speed)
    np.testing.assert_array_equal(a.steer, b.steer)
    assert len(b.provenance["commands"]) == 2


def test_errors_are_one_line(world_file: Path, tmp_path: Path,
                             capsys: pytest.CaptureFixture[str]) -> None:
    code = main([*PAPER, "--init", str(tmp_path / "missing.json"), "--world",
                 str(world_file), "--steps", "10", "-o", str(tmp_path / "o.json")])
    err = capsys.readouterr().err
    assert code != 0 and "missing.json" in err and len(err.strip().splitlines()) == 1
    code = main([*PAPER, "--init", "paper-initial", "--world", str(world_file),
                 "--steps", "10", "--tau", "2", "-o", str(tmp_path / "o.json")])
    err = capsys.readouterr().err
    assert code == 2 and "tau" in err and len(err.strip().splitlines()) == 1
    code = main([*PAPER, "--init", "paper-initial", "--world", "no_such_world",
                 "--steps", "10", "-o", str(tmp_path / "o.json")])
    err = capsys.readouterr().err
    assert code != 0 and "no_such_world" in err and "Traceback" not in err


def test_resume_beyond_steps_is_refused(world_file: Path, tmp_path: Path,
                                        capsys: pytest.CaptureFixture[str]) -> None:
    _train(world_file, tmp_path / "a.json", "--steps", "50", "--png", "none")
    code = main([*PAPER, "--init", "paper-initial", "--world", str(world_file),
                 "--steps", "20", "-o", str(tmp_path / "a.json"), "--resume",
                 str(tmp_path / "a.ckpt.json")])
    assert code == 2 and "already at step 50" in capsys.readouterr().err


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_signal_saves_and_the_run_resumes(world_file: Path, tmp_path: Path,
                                            signum: int) -> None:
    out = tmp_path / "int.json"
    ckpt = tmp_path / "int.ckpt.json"
    proc = subprocess.Popen(
        [*exe("fuzzy-avoid"), *PAPER, "--init", "paper-initial", "--world",
         str(world_file), "--steps", "10000000", "-o", str(out), "--checkpoint-every", "100",
         "--png", "none", "--json", "--quiet"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 60
        while not ckpt.exists():
            assert proc.poll() is None, proc.communicate()
            assert time.monotonic() < deadline, "no checkpoint within 60 s"
            time.sleep(0.1)
        proc.send_signal(signum)
        stdout, stderr = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 128 + signum, stderr
    assert "interrupted at step" in stderr and "--resume" in stderr
    summary = json.loads(stdout.strip().splitlines()[-1])
    assert summary["interrupted"] is True
    steps = summary["steps"]
    prov = load_rulebase(out).provenance
    assert prov["rl_steps"] == steps
    assert prov["command"] == (f"fuzzy-avoid train-rl --recipe paper --init paper-initial "
                               f"--world {world_file} "
                               f"--steps 10000000 -o {out} --checkpoint-every 100 --png none "
                               f"--json --quiet")
    resumed = _train(world_file, out, "--steps", str(steps + 50), "--png", "none",
                     "--resume", str(ckpt))
    assert resumed["steps"] == steps + 50


def test_resume_needs_only_the_checkpoint_from_any_directory(
        world_file: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    run = tmp_path / "run"
    run.mkdir()
    monkeypatch.chdir(run)
    _train(world_file, Path("part.json"), "--steps", "120", "--png", "none")
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    import contextlib
    import io

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        code = main(["train-rl", "--resume", str(run / "part.ckpt.json"), "--steps", "200",
                     "--png", "none", "--json", "--quiet"])
    assert code == 0
    summary = json.loads(buf.getvalue().strip().splitlines()[-1])
    assert summary["steps"] == 200
    assert Path(str(summary["output"])) == run / "part.json"
    assert load_rulebase(run / "part.json").provenance["rl_steps"] == 200
    assert not list(elsewhere.iterdir())


def test_help_lists_the_options() -> None:
    out = subprocess.run([sys.executable, "-m", "fuzzy_avoid", "train-rl", "--help"],
                         capture_output=True, text=True, check=True).stdout
    for option in ("--init", "--world", "--steps", "--tau", "--seed", "--checkpoint-every",
                   "--resume", "--json"):
        assert option in out


def test_train_rl_from_default_keeps_its_speeds(tmp_path: Path) -> None:
    """Eq. (17)'s speed base is the initial rule base's speeds (they were all reset to
    0.15 m/s at step 0): after 300 steps from the shipped default every rule whose weight
    is still 0 has exactly its initial speed, and the others are within f_1/(k+1)."""
    from fuzzy_avoid.files.checkpoint import load_checkpoint

    out = tmp_path / "d.json"
    code = main([*PAPER, "--init", "default", "--steps", "300", "-o", str(out),
                 "--png", "none", "--quiet"])
    assert code == 0
    init = load_rulebase("default")
    assert (init.speed != 0.15).sum() > 100  # the shipped speeds differ from rule to rule
    learner, _, _ = load_checkpoint(tmp_path / "d.ckpt.json")
    untouched = learner.state.w[0, 0] == 0.0
    # both kinds exist (how many rules 300 steps fire depends on the shipped default)
    assert 0 < untouched.sum() < len(untouched)
    speed = load_rulebase(out).speed
    np.testing.assert_array_equal(speed[untouched], init.speed[untouched])
    bound = learner.params.f1 / (learner.params.k + 1.0)
    assert np.abs(speed - init.speed).max() <= bound + 1e-12


def test_a_failed_save_keeps_the_run_and_says_how_to_recover(
        world_file: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    blocker = tmp_path / "not_a_dir"
    blocker.write_text("a file where the output directory should be")
    ckpt = tmp_path / "run.ckpt.json"
    code = main([*PAPER, "--init", "paper-initial", "--world", str(world_file),
                 "--steps", "120", "-o", str(blocker / "rl.json"), "--checkpoint", str(ckpt),
                 "--png", "none", "--quiet"])
    err = capsys.readouterr().err
    assert code == 1
    assert f"could not write {blocker / 'rl.json'}" in err and str(ckpt) in err
    hint = err.split("with: ")[-1].strip().split()
    assert hint[:2] == ["fuzzy-avoid", "train-rl"] and "--resume" in hint
    out = tmp_path / "recovered.json"
    hint[hint.index("NEW.json")] = str(out)
    assert main([*hint[1:], "--png", "none", "--quiet"]) == 0
    assert load_rulebase(out).provenance["rl_steps"] == 120


def _files(directory: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(directory.iterdir())}


def test_resuming_a_copied_checkpoint_writes_beside_the_copy_and_names_ignored_options(
        world_file: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Issue 21: the copy used to overwrite the original run's rule base and draw the
    picture that run had declined; --world/--seed beside --resume were silently ignored."""
    import shutil

    run, copy = tmp_path / "run", tmp_path / "COPY"
    run.mkdir()
    _train(world_file, run / "rl.json", "--steps", "60", "--png", "none")
    shutil.copytree(run, copy)
    original = _files(run)
    capsys.readouterr()
    code = main(["train-rl", "--resume", str(copy / "rl.ckpt.json"), "--steps", "90",
                 "--world", "rl_arena", "--seed", "3", "--quiet"])
    err = capsys.readouterr().err
    assert code == 0, err
    assert _files(run) == original  # the original run is untouched
    assert "ignoring --world rl_arena, --seed 3" in err
    assert f"writing beside it, {copy / 'rl.json'}" in err
    assert load_rulebase(copy / "rl.json").provenance["rl_steps"] == 90
    assert not list(copy.glob("*.png"))  # the run declined a picture; so does its copy
    # the copy is a run of its own now: resuming it again writes beside it, silently
    code = main(["train-rl", "--resume", str(copy / "rl.ckpt.json"), "--steps", "100",
                 "--quiet"])
    assert code == 0 and "writing beside" not in capsys.readouterr().err
    assert _files(run) == original
    assert load_rulebase(copy / "rl.json").provenance["rl_steps"] == 100


def test_a_malformed_training_checkpoint_is_one_line(world_file: Path, tmp_path: Path,
                                                     capsys: pytest.CaptureFixture[str]) -> None:
    _train(world_file, tmp_path / "a.json", "--steps", "20", "--png", "none")
    ckpt = tmp_path / "a.ckpt.json"
    doc = json.loads(ckpt.read_text())
    doc["extra"]["relocation"] = {"bogus": 1}
    ckpt.write_text(json.dumps(doc))
    capsys.readouterr()
    assert main(["train-rl", "--resume", str(ckpt), "--steps", "30", "--quiet"]) == 1
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and str(ckpt) in err and "bogus" in err


def test_a_resumed_runs_progress_counts_only_its_own_steps(
        world_file: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The ETA's rate must not count the steps done before the resume ("eta 0s")."""
    import fuzzy_avoid.cli.train_rl as cli
    from fuzzy_avoid.progress import Progress

    bars: list[Progress] = []

    class Recorded(Progress):
        def __init__(self, *a: Any, **k: Any) -> None:
            super().__init__(*a, **k)
            bars.append(self)

    _train(world_file, tmp_path / "part.json", "--steps", "200", "--png", "none")
    monkeypatch.setattr(cli, "Progress", Recorded)
    _train(world_file, tmp_path / "part.json", "--steps", "400", "--png", "none",
           "--resume", str(tmp_path / "part.ckpt.json"))
    assert [(b.total, b.start_done) for b in bars] == [(400, 200)]
