"""Checkpoints: a resumed learner is bit-identical to an uninterrupted one; bad files fail
clearly; the write is atomic (JSON is the commit point)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from fuzzy_avoid.core.reinforcement import ReinforcementLearner, RLParams
from fuzzy_avoid.core.rulebase import paper_initial
from fuzzy_avoid.errors import CheckpointError
from fuzzy_avoid.files.checkpoint import checkpoint_paths, load_checkpoint, save_checkpoint


def _inputs(steps: int, n: int, seed: int = 7) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    return rng.uniform(0.3, 2.3, size=(steps, n, 5)), rng.random((steps, n)) < 0.05


def _run(lrn: ReinforcementLearner, ds: np.ndarray, hits: np.ndarray) -> list[np.ndarray]:
    return [lrn.step(d, h).copy() for d, h in zip(ds, hits, strict=True)]


@pytest.mark.parametrize("eligibility", ["printed", "perturbation"])
def test_resume_is_bit_identical(tmp_path: Path, eligibility: str) -> None:
    params = RLParams(eligibility=eligibility, tau=0.1)  # type: ignore[arg-type]
    ds, hits = _inputs(120, 3)
    ref = ReinforcementLearner(paper_initial(), 3, params, seed=42, taus=[0.0, 0.4, 1.0])
    ref_out = _run(ref, ds, hits)

    lrn = ReinforcementLearner(paper_initial(), 3, params, seed=42, taus=[0.0, 0.4, 1.0])
    out = _run(lrn, ds[:50], hits[:50])
    path = save_checkpoint(tmp_path / "ck", lrn, extra={"note": "half way"},
                           extra_arrays={"trail": np.arange(4.0)})
    del lrn
    resumed, extra, arrays = load_checkpoint(path)
    assert extra == {"note": "half way"}
    np.testing.assert_array_equal(arrays["trail"], np.arange(4.0))
    assert resumed.t == 50
    out += _run(resumed, ds[50:], hits[50:])
    for a, b in zip(out, ref_out, strict=True):
        np.testing.assert_array_equal(a, b)
    for name in ("w", "v", "e", "mubar", "p_prev", "rhat", "collisions", "trial_steps", "se",
                 "r_sum"):
        np.testing.assert_array_equal(getattr(resumed.state, name), getattr(ref.state, name))
    assert resumed.rng.bit_generator.state == ref.rng.bit_generator.state
    assert resumed.params == ref.params
    np.testing.assert_array_equal(resumed.tau, ref.tau)


def test_copy_continues_identically() -> None:
    ds, hits = _inputs(30, 2)
    lrn = ReinforcementLearner(paper_initial(), 2, seed=3)
    _run(lrn, ds[:10], hits[:10])
    twin = lrn.copy()
    a = _run(lrn, ds[10:], hits[10:])
    b = _run(twin, ds[10:], hits[10:])
    for x, y in zip(a, b, strict=True):
        np.testing.assert_array_equal(x, y)


def test_overwrite_keeps_one_arrays_file_and_the_json_names_it(tmp_path: Path) -> None:
    lrn = ReinforcementLearner(paper_initial(), seed=1)
    d = np.full(5, 2.0)
    save_checkpoint(tmp_path / "run.json", lrn)
    lrn.step(d)
    save_checkpoint(tmp_path / "run.json", lrn)
    files = sorted(p.name for p in tmp_path.iterdir())
    assert files == ["run.1.npz", "run.json"]
    doc = json.loads((tmp_path / "run.json").read_text())
    assert doc["arrays"] == "run.1.npz"
    assert checkpoint_paths(tmp_path / "run.1.npz") == tmp_path / "run.json"
    assert checkpoint_paths(tmp_path / "run") == tmp_path / "run.json"


def test_arrays_are_plain_npz_without_pickles(tmp_path: Path) -> None:
    lrn = ReinforcementLearner(paper_initial(), seed=1)
    save_checkpoint(tmp_path / "c", lrn)
    with np.load(tmp_path / "c.0.npz", allow_pickle=False) as npz:
        assert {"w", "v", "e", "mubar", "p_prev", "rhat", "init_steer"} <= set(npz.files)
        assert all(npz[k].dtype != object for k in npz.files)


def test_missing_checkpoint_names_the_file(tmp_path: Path) -> None:
    with pytest.raises(CheckpointError, match=r"nope\.json: no such checkpoint"):
        load_checkpoint(tmp_path / "nope")


def test_corrupt_json_and_mismatched_arrays_are_refused(tmp_path: Path) -> None:
    lrn = ReinforcementLearner(paper_initial(), seed=1)
    path = save_checkpoint(tmp_path / "c", lrn)
    npz = tmp_path / "c.0.npz"
    good = npz.read_bytes()
    npz.write_bytes(good[:-10])
    with pytest.raises(CheckpointError, match=r"c\.0\.npz: does not match c\.json"):
        load_checkpoint(path)
    npz.write_bytes(good)
    npz.unlink()
    with pytest.raises(CheckpointError, match=r"c\.0\.npz: arrays of checkpoint c\.json"):
        load_checkpoint(path)
    path.write_text("{ not json")
    with pytest.raises(CheckpointError, match=r"c\.json: not a readable checkpoint"):
        load_checkpoint(path)
    path.write_text(json.dumps({"format": "something else"}))
    with pytest.raises(CheckpointError, match=r"not a fuzzy_avoid\.rl_checkpoint"):
        load_checkpoint(path)


def test_checkpoint_with_bad_field_names_it(tmp_path: Path) -> None:
    lrn = ReinforcementLearner(paper_initial(), seed=1)
    path = save_checkpoint(tmp_path / "c", lrn)
    doc = json.loads(path.read_text())
    doc["learner"]["params"]["bogus"] = 1
    path.write_text(json.dumps(doc))
    with pytest.raises(CheckpointError, match=r"unknown RL parameter.*bogus"):
        load_checkpoint(path)
    del doc["learner"]["params"]["bogus"]
    del doc["learner"]["t"]
    path.write_text(json.dumps(doc))
    with pytest.raises(CheckpointError, match="missing field 't'"):
        load_checkpoint(path)


def test_a_failed_write_leaves_the_previous_checkpoint(tmp_path: Path,
                                                       monkeypatch: pytest.MonkeyPatch) -> None:
    lrn = ReinforcementLearner(paper_initial(), seed=1)
    path = save_checkpoint(tmp_path / "c", lrn)
    lrn.step(np.full(5, 2.0))

    import fuzzy_avoid.files.checkpoint as rl

    def boom(*_a: object, **_k: object) -> None:
        raise OSError("disk full")

    monkeypatch.setattr(rl, "atomic_write_text", boom)
    with pytest.raises(OSError, match="disk full"):
        save_checkpoint(path, lrn)
    monkeypatch.undo()
    old, _, _ = load_checkpoint(path)  # still the step-0 checkpoint, intact
    assert old.t == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c.0.npz", "c.json"]
