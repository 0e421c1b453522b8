"""Atomic file writes: a reader sees the old file or the new one, never half of either.

Used for everything a crash must not corrupt: rule bases, checkpoints, experiment results.
The temporary file of a write is ``.NAME.PID.XXXXXXXX.tmp`` beside ``NAME``; a process
killed between creating it and renaming it (``kill -9``, a power cut) leaves it behind,
and the next write of ``NAME`` removes it once its writer no longer runs
(:func:`remove_stale_temporaries`).  New files get the permissions the umask allows
(``0o666 & ~umask``), like any file a program creates.
"""

from __future__ import annotations

import contextlib
import errno
import os
import re
import stat
import tempfile
import time
from pathlib import Path


def _current_umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


#: Read once at import (os.umask can only be read by setting it, which is process-wide).
_UMASK = _current_umask()
#: A temporary file without its writer's pid (written before they carried one) counts as
#: stale once it is this old, seconds.
STALE_AFTER_S = 3600.0
_TEMP_TAIL = r"\.(?:(?P<pid>[0-9]+)\.)?[a-z0-9_]{8}\.tmp"


def _running(pid: int) -> bool:
    """Whether a process ``pid`` exists (one of another user's counts)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:
        return True
    return True


def remove_stale_temporaries(directory: str | os.PathLike[str], name_pattern: str
                             ) -> list[Path]:
    """Remove the temporary files our atomic writes of names matching ``name_pattern`` (a
    regular expression for the whole target name) left in ``directory``, and return them.

    A temporary file is stale when the process that made it no longer runs (its pid is in
    its name), or, for one without a pid, when it is older than :data:`STALE_AFTER_S`.
    Another process's write in progress is never touched.  Errors are ignored: this is
    tidying, not part of the write.
    """
    pattern = re.compile(rf"\.(?:{name_pattern}){_TEMP_TAIL}")
    removed: list[Path] = []
    with contextlib.suppress(OSError), os.scandir(directory) as entries:
        for entry in entries:
            match = pattern.fullmatch(entry.name)
            if match is None or not entry.is_file(follow_symlinks=False):
                continue
            pid = match.group("pid")
            if pid is not None:
                if int(pid) == os.getpid() or _running(int(pid)):
                    continue
            elif time.time() - entry.stat(follow_symlinks=False).st_mtime < STALE_AFTER_S:
                continue
            with contextlib.suppress(OSError):
                os.unlink(entry.path)
                removed.append(Path(entry.path))
    return removed


def not_regular(path: str | os.PathLike[str]) -> str | None:
    """Why ``path`` is not a regular file one can read without blocking, or None.

    A FIFO, a socket or a device can block a read for ever (a node's control loop, a
    command waiting on nothing); such a path is refused before it is opened.  A missing
    path gives None: the caller's own "no such file" says it better.
    """
    try:
        mode = os.stat(path).st_mode
    except OSError:
        return None
    if stat.S_ISREG(mode):
        return None
    kind = ("a directory" if stat.S_ISDIR(mode) else "a FIFO (named pipe)" if stat.S_ISFIFO(mode)
            else "a socket" if stat.S_ISSOCK(mode) else "a device" if stat.S_ISCHR(mode)
            or stat.S_ISBLK(mode) else "not a regular file")
    return f"is {kind}, not a regular file"


def _kind(mode: int) -> str:
    """What a non-directory file of ``mode`` is, for an error message."""
    return ("a regular file" if stat.S_ISREG(mode) else "a FIFO (named pipe)"
            if stat.S_ISFIFO(mode) else "a socket" if stat.S_ISSOCK(mode) else "a device"
            if stat.S_ISCHR(mode) or stat.S_ISBLK(mode) else "not a directory")


def _blocking_ancestor(target: Path) -> NotADirectoryError | None:
    """The error of an existing ancestor of ``target`` that is not a directory, or None.

    ``mkdir(parents=True, exist_ok=True)`` reports such an ancestor as "File exists" and
    ``open`` as a bare "Not a directory"; neither says which path is in the way.  The
    nearest existing ancestor decides: a directory means the way is clear.
    """
    for parent in target.parents:
        try:
            mode = os.stat(parent).st_mode
        except OSError:
            continue  # missing (mkdir creates it) or itself under a non-directory
        if stat.S_ISDIR(mode):
            return None
        return NotADirectoryError(
            errno.ENOTDIR, f"Not a directory ({parent} is {_kind(mode)})", str(target))
    return None


def why_unwritable(path: str | os.PathLike[str]) -> str | None:
    """Why :func:`atomic_write_bytes` could not write ``path``, or None if it looks possible.

    For refusing a long run before it starts (and before anything is written) rather
    than at its first save: ``path`` is a directory, an ancestor is not a directory, or
    the nearest existing ancestor directory is not writable by this process.  A None
    does not promise the write succeeds (a full disk, a change in between).
    """
    target = Path(path)
    if target.is_dir():
        return f"{target}: is a directory, not a file to write"
    blocked = _blocking_ancestor(target)
    if blocked is not None:
        return f"{target}: {blocked.strerror}"
    for parent in target.parents:
        if parent.is_dir():
            if not os.access(parent, os.W_OK | os.X_OK):
                return f"{target}: Permission denied (directory {parent} is not writable)"
            return None
    return None


def _naming_target(exc: OSError, target: Path, detail: str = "") -> OSError:
    """One OSError of ``exc``'s kind that names ``target`` (not a temporary file) once.

    A new exception rather than ``exc`` with its filenames changed: setting
    ``filename2`` to None still prints "-> None", and the temporary file's name means
    nothing to the user.
    """
    reason = exc.strerror or str(exc) or type(exc).__name__
    if detail:
        reason = f"{reason} ({detail})"
    if exc.errno is None:
        return OSError(f"{target}: {reason}")
    return OSError(exc.errno, reason, str(target))  # OSError picks the errno's subclass


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> Path:
    """Write ``data`` to a temporary file beside ``path``, fsync it, then rename over ``path``.

    Every failure is one ``OSError`` whose ``filename`` is ``path`` (a full disk says which
    file it could not write, not the temporary one) and whose reason says what is wrong,
    e.g. which ancestor is a regular file rather than a directory.  A directory at
    ``path`` or a non-directory above it is refused before anything is written.  Stale
    temporary files of earlier writes of ``path`` are removed first.
    """
    target = Path(path)
    if target.is_dir():
        raise IsADirectoryError(errno.EISDIR, "is a directory, not a file to write",
                                str(target))
    blocked = _blocking_ancestor(target)
    if blocked is not None:
        raise blocked
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        failed = exc.filename if exc.filename is not None else target.parent
        raise _naming_target(exc, target, f"cannot create the directory {failed}") from None
    remove_stale_temporaries(target.parent, re.escape(target.name))
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.{os.getpid()}.", suffix=".tmp",
                                   dir=target.parent)
    except OSError as exc:
        raise _naming_target(exc, target, f"cannot create a file in {target.parent}") from None
    try:
        with os.fdopen(fd, "wb") as fh:  # owns fd from here: closed whatever happens
            os.fchmod(fh.fileno(), 0o666 & ~_UMASK)  # mkstemp makes 0600; a normal file
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, target)
    except BaseException as exc:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        if isinstance(exc, OSError):
            raise _naming_target(exc, target) from None
        raise
    with contextlib.suppress(OSError):  # make the rename itself durable
        dir_fd = os.open(target.parent, os.O_RDONLY)
        try:
            os.fsync(dir_fd)
        finally:
            os.close(dir_fd)
    return target


def atomic_write_text(path: str | os.PathLike[str], text: str) -> Path:
    """:func:`atomic_write_bytes` for UTF-8 text."""
    return atomic_write_bytes(path, text.encode("utf-8"))
