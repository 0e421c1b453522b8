"""Atomic writes that fail say which file they could not write, never a temporary one."""

from __future__ import annotations

import errno
import os
import subprocess
from pathlib import Path

import pytest

from conftest import exe
from fuzzy_avoid.files.atomic import atomic_write_bytes, atomic_write_text, why_unwritable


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
    assert "-> None" not in res.stderr
    assert ".tmp" not in res.stderr
    assert not out.exists() and not list(tmp_path.glob(".*tmp"))  # the old file or none


@pytest.mark.parametrize("below", ["rb.json", "sub/deeper/rb.json"])
def test_a_regular_file_as_parent_is_named_as_not_a_directory(tmp_path: Path,
                                                               below: str) -> None:
    blocker = tmp_path / "out"
    blocker.write_text("a file where a directory should be")
    target = blocker / below
    for write in (lambda: atomic_write_bytes(target, b"x"), lambda: atomic_write_text(target, "x")):
        with pytest.raises(NotADirectoryError) as exc:
            write()
        err = exc.value
        assert err.errno == errno.ENOTDIR and err.filename == str(target)
        assert err.filename2 is None
        text = str(err)
        assert "-> None" not in text and "File exists" not in text, text
        assert f"{blocker} is a regular file" in text and "Not a directory" in text, text
    assert blocker.read_text() == "a file where a directory should be"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]  # nothing written
    assert why_unwritable(target) == f"{target}: Not a directory ({blocker} is a regular file)"


def test_a_failed_rename_names_the_target_once_and_leaves_no_temporary_file(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    target = tmp_path / "rb.json"

    def cross_device(src: str, dst: object) -> None:
        raise OSError(errno.EXDEV, os.strerror(errno.EXDEV), src, str(dst))

    monkeypatch.setattr(os, "replace", cross_device)
    with pytest.raises(OSError) as exc:
        atomic_write_text(target, "x")
    text = str(exc.value)
    assert exc.value.errno == errno.EXDEV and exc.value.filename == str(target)
    assert exc.value.filename2 is None
    assert text == f"[Errno {errno.EXDEV}] {os.strerror(errno.EXDEV)}: '{target}'"
    assert not any(tmp_path.iterdir())


def test_a_directory_that_cannot_take_a_file_is_named(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """What a read-only directory gives (faked: the tests may run as root, which may write)."""
    import tempfile

    def denied(**kwargs: object) -> tuple[int, str]:
        raise PermissionError(errno.EACCES, os.strerror(errno.EACCES),
                              str(Path(str(kwargs["dir"])) / ".rb.json.abc.tmp"))

    monkeypatch.setattr(tempfile, "mkstemp", denied)
    target = tmp_path / "rb.json"
    with pytest.raises(PermissionError) as exc:
        atomic_write_bytes(target, b"x")
    text = str(exc.value)
    assert exc.value.filename == str(target) and ".tmp" not in text and "-> None" not in text
    assert f"cannot create a file in {tmp_path}" in text, text


@pytest.mark.skipif(os.geteuid() == 0, reason="root may write into a read-only directory")
def test_a_read_only_directory_is_refused_before_writing(tmp_path: Path) -> None:
    locked = tmp_path / "locked"
    locked.mkdir(mode=0o555)
    why = why_unwritable(locked / "rb.json")
    assert why is not None and str(locked) in why and "not writable" in why


def test_why_unwritable_is_none_for_a_writable_place(tmp_path: Path) -> None:
    assert why_unwritable(tmp_path / "new" / "dir" / "rb.json") is None
    assert why_unwritable(tmp_path) == f"{tmp_path}: is a directory, not a file to write"
