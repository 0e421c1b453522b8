"""Atomic writes that fail say which file they could not write, never a temporary one."""

from __future__ import annotations

import errno
import subprocess
from pathlib import Path

import pytest

from conftest import exe
from fuzzy_avoid.files.atomic import atomic_write_text


def test_a_directory_in_the_way_is_named(tmp_path: Path) -> None:
    with pytest.raises(IsADirectoryError) as exc:
        atomic_write_text(tmp_path, "x")
    assert exc.value.filename == str(tmp_path) and exc.value.errno == errno.EISDIR
    assert not any(tmp_path.iterdir())  # nothing was written


def _limit_file_size() -> None:  # in the child: no file may grow beyond 2 kB
    import resource

    resource.setrlimit(resource.RLIMIT_FSIZE, (2000, 2000))


def test_a_full_disk_names_the_target_file_in_one_line(tmp_path: Path) -> None:
    out = tmp_path / "rb.fll"
    res = subprocess.run([*exe("fuzzy-avoid"), "rulebase", "export", "default", "-o", str(out)],
                         capture_output=True, text=True, timeout=120, preexec_fn=_limit_file_size)
    assert res.returncode == 1
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and str(out) in lines[0] and "File too large" in lines[0], res.stderr
    assert ".tmp" not in res.stderr
    assert not out.exists() and not list(tmp_path.glob(".*tmp"))  # the old file or none
