"""Issue 21's kill -9 row: a save killed halfway leaves a temporary file; the next save of
the same file removes it -- and never one of a write still in progress."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
import time
from pathlib import Path

from fuzzy_avoid.core.reinforcement import ReinforcementLearner
from fuzzy_avoid.core.rulebase import paper_initial
from fuzzy_avoid.files.atomic import STALE_AFTER_S, atomic_write_text
from fuzzy_avoid.files.checkpoint import load_checkpoint, save_checkpoint

#: A process that saves a checkpoint twice and is killed (SIGKILL) inside the second save,
#: at the rename of the file named in argv[2] (".npz" or ".json").
_KILLED_SAVE = textwrap.dedent("""
    import os, signal, sys
    from fuzzy_avoid.core.reinforcement import ReinforcementLearner
    from fuzzy_avoid.core.rulebase import paper_initial
    from fuzzy_avoid.files.checkpoint import save_checkpoint

    lrn = ReinforcementLearner(paper_initial(), 1, seed=2)
    save_checkpoint(sys.argv[1], lrn)
    lrn.t = 7
    real = os.replace
    def replace(src, dst):
        if str(dst).endswith(sys.argv[2]):
            os.kill(os.getpid(), signal.SIGKILL)
        real(src, dst)
    os.replace = replace
    save_checkpoint(sys.argv[1], lrn)
""")


def _killed_save(stem: Path, at: str) -> None:
    res = subprocess.run([sys.executable, "-c", _KILLED_SAVE, str(stem), at], timeout=120)
    assert res.returncode == -9


def _temporaries(directory: Path) -> list[str]:
    return sorted(p.name for p in directory.iterdir() if p.name.endswith(".tmp"))


def test_the_next_save_removes_what_a_killed_save_left(tmp_path: Path) -> None:
    stem = tmp_path / "run.ckpt"
    _killed_save(stem, ".npz")  # killed while writing the arrays
    left = _temporaries(tmp_path)
    assert len(left) == 1 and left[0].startswith(".run.ckpt.7.npz.")
    _, _, _ = load_checkpoint(stem)  # the previous checkpoint is intact
    lrn = ReinforcementLearner(paper_initial(), 1, seed=2)
    lrn.t = 9
    save_checkpoint(stem, lrn)
    assert _temporaries(tmp_path) == []
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.ckpt.9.npz", "run.ckpt.json"]


def test_arrays_of_a_save_killed_before_its_json_are_removed_too(tmp_path: Path) -> None:
    stem = tmp_path / "run.ckpt"
    _killed_save(stem, ".json")  # the arrays were renamed into place, the JSON was not
    names = sorted(p.name for p in tmp_path.iterdir() if not p.name.endswith(".tmp"))
    assert names == ["run.ckpt.0.npz", "run.ckpt.7.npz", "run.ckpt.json"]
    assert load_checkpoint(stem)[0].t == 0  # the JSON still names the old arrays
    lrn = ReinforcementLearner(paper_initial(), 1, seed=2)
    lrn.t = 9
    save_checkpoint(stem, lrn)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.ckpt.9.npz", "run.ckpt.json"]


def test_a_write_in_progress_and_a_recent_pidless_temporary_are_left_alone(
        tmp_path: Path) -> None:
    target = tmp_path / "rb.json"
    sleeper = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        live = tmp_path / f".rb.json.{sleeper.pid}.abcdefgh.tmp"  # another writer, running
        live.write_text("in progress")
        recent = tmp_path / ".rb.json.k2j4h5g6.tmp"  # no pid: written by an older version
        recent.write_text("?")
        old = tmp_path / ".rb.json.q1w2e3r4.tmp"
        old.write_text("?")
        long_ago = time.time() - STALE_AFTER_S - 60
        os.utime(old, (long_ago, long_ago))
        dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                              capture_output=True, text=True, check=True).stdout.strip()
        gone = tmp_path / f".rb.json.{dead}.zxcvbnm1.tmp"  # its writer has exited
        gone.write_text("?")
        other = tmp_path / f".other.json.{dead}.zxcvbnm1.tmp"  # another file's: not ours
        other.write_text("?")
        atomic_write_text(target, "{}")
        assert _temporaries(tmp_path) == sorted([live.name, recent.name, other.name])
    finally:
        sleeper.kill()
        sleeper.wait()
