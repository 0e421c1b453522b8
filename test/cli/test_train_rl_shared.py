"""`fuzzy-avoid train-rl` with the shared recipe (the default): outputs, the kept rule
base, resume == uninterrupted, flags that belong to the paper's recipe."""

from __future__ import annotations

import contextlib
import io
import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from fuzzy_avoid.cli.app import main
from fuzzy_avoid.files.rulebase_json import load_rulebase

SMALL = ("--train-worlds", "2", "--robots", "3", "--validation", "2,2", "--quiet", "--json")


def _train(out: Path, *extra: str) -> tuple[int, dict[str, object]]:
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        code = main(["train-rl", *extra, "-o", str(out), *SMALL])
    text = buf.getvalue().strip()
    return code, (json.loads(text.splitlines()[-1]) if text else {})


def test_the_default_recipe_trains_one_rule_base_from_many_robots_and_keeps_the_best(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "rl.json"
    code, summary = _train(out, "--init", "paper-initial", "--steps", "300",
                           "--validate-every", "60", "--seed", "2")
    assert code == 0, capsys.readouterr().err
    assert summary["robots"] == 6 and summary["worlds"] == 2
    assert summary["steps"] == 300 and summary["kept"] == "best"
    assert Path(str(summary["png"])).is_file() and (tmp_path / "rl.ckpt.json").is_file()
    rb = load_rulebase(out)
    prov = rb.provenance
    assert prov["rl_recipe"] == "shared" and prov["kept"] == "best"
    assert prov["rl_parameters"]["shared"] and prov["rl_parameters"]["centres"] == "additive"
    assert prov["validation"]["split"] == "tune"
    assert 0 <= prov["rl_best_step"] <= 300
    assert "kept the best rule base" in capsys.readouterr().err


def test_a_resumed_shared_run_ends_where_an_uninterrupted_one_does(tmp_path: Path) -> None:
    args = ("--init", "paper-initial", "--seed", "1", "--validate-every", "0", "--png", "none")
    assert _train(tmp_path / "full.json", *args, "--steps", "240")[0] == 0
    assert _train(tmp_path / "part.json", *args, "--steps", "120")[0] == 0
    code, summary = _train(tmp_path / "part.json", "--resume",
                           str(tmp_path / "part.ckpt.json"), "--steps", "240")
    assert code == 0 and summary["kept"] == "last"
    full, part = load_rulebase(tmp_path / "full.json"), load_rulebase(tmp_path / "part.json")
    np.testing.assert_array_equal(full.steer, part.steer)
    np.testing.assert_array_equal(full.speed, part.speed)


def test_a_resumed_shared_runs_progress_counts_only_its_own_steps(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The ETA's rate must not count the steps done before the resume ("eta 0s")."""
    import fuzzy_avoid.cli.train_rl_shared as cli
    from fuzzy_avoid.progress import Progress

    bars: list[Progress] = []

    class Recorded(Progress):
        def __init__(self, *a: Any, **k: Any) -> None:
            super().__init__(*a, **k)
            bars.append(self)

    args = ("--init", "paper-initial", "--validate-every", "0", "--png", "none")
    assert _train(tmp_path / "part.json", *args, "--steps", "60")[0] == 0
    monkeypatch.setattr(cli, "Progress", Recorded)
    assert _train(tmp_path / "part.json", "--resume", str(tmp_path / "part.ckpt.json"),
                  "--steps", "120")[0] == 0
    assert [(b.total, b.start_done) for b in bars] == [(120, 60)]


def test_flags_of_the_paper_recipe_are_refused_with_the_shared_one(tmp_path: Path,
                                                                    capsys: pytest.
                                                                    CaptureFixture[str]
                                                                    ) -> None:
    code, _ = _train(tmp_path / "x.json", "--init", "paper-initial", "--steps", "30",
                     "--relocate-trapped")
    assert code == 2
    assert "--relocate-trapped: only for --recipe paper" in capsys.readouterr().err
    code, _ = _train(tmp_path / "x.json", "--init", "paper-initial", "--steps", "30",
                     "--noise", "0.1")
    assert code == 2 and "--train-noise" in capsys.readouterr().err


def test_resuming_a_copied_shared_checkpoint_writes_beside_the_copy(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Issue 21's resume rules hold for the shared recipe too: a copy never writes into the
    run it was copied from, and the options it ignores are named."""
    import shutil

    run, copy = tmp_path / "run", tmp_path / "COPY"
    run.mkdir()
    assert _train(run / "rl.json", "--init", "paper-initial", "--steps", "60",
                  "--validate-every", "0", "--png", "none")[0] == 0
    shutil.copytree(run, copy)
    original = {p.name: p.read_bytes() for p in sorted(run.iterdir())}
    capsys.readouterr()
    code = main(["train-rl", "--resume", str(copy / "rl.ckpt.json"), "--steps", "90",
                 "--seed", "3", "--robots", "5", "--quiet"])
    err = capsys.readouterr().err
    assert code == 0, err
    assert {p.name: p.read_bytes() for p in sorted(run.iterdir())} == original
    assert "ignoring --seed 3, --robots 5" in err
    assert f"writing beside it, {copy / 'rl.json'}" in err
    assert load_rulebase(copy / "rl.json").provenance["rl_steps"] == 90
    assert not list(copy.glob("*.png"))
