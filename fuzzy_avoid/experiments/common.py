"""What every experiment writes: JSON + Markdown + PNG in one directory, with provenance.

"Every number states how it was produced": :func:`provenance` records the command line,
package version, git commit (when run from a checkout), time, host CPU count, the
parameters and what the run cost (:func:`cost`); :func:`write_results` puts it into the JSON
and, as a short paragraph, under the Markdown table.
"""

from __future__ import annotations

import dataclasses
import datetime as _dt
import importlib.metadata
import json
import os
import platform
import resource
import shlex
import subprocess
import sys
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from fuzzy_avoid import __version__
from fuzzy_avoid.files.atomic import atomic_write_text

#: The shipped data a pipeline run re-makes: changes there do not make the code "dirty".
DATA_PATHS = ("bags", "fuzzy_avoid/data")


def git_commit() -> str | None:
    """The commit of the source tree this package runs from, if it is a git checkout;
    ``-dirty`` when the code differs from it (the shipped data, :data:`DATA_PATHS`, does
    not count: re-making it from a clean commit changes it on the way)."""
    here = Path(__file__).resolve().parent
    try:
        out = subprocess.run(
            ["git", "-C", str(here), "rev-parse", "--short", "HEAD"],
            capture_output=True, text=True, timeout=5,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    if out.returncode != 0:
        return None
    dirty = subprocess.run(
        ["git", "-C", str(here), "status", "--porcelain", "--untracked-files=no", "--", ":/",
         *(f":(top,exclude){p}" for p in DATA_PATHS)],
        capture_output=True, text=True, timeout=5,
    ).stdout.strip()
    return out.stdout.strip() + ("-dirty" if dirty else "")


def _cpu_seconds() -> float:
    """User + system CPU seconds of this process and of its reaped children."""
    own, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(
        resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


_started = (time.monotonic(), _cpu_seconds())
#: The arguments of the command running now (set by :func:`mark_start`), else sys.argv's.
_command: list[str] | None = None


def mark_start(argv: Sequence[str] | None = None) -> tuple[Any, ...]:
    """A command begins: start the clock of :func:`cost` and note its arguments (``report``
    runs each experiment as a command in its own process, whose arguments are not
    ``sys.argv``).  Returns what was marked before, for :func:`restore_start`."""
    global _started, _command
    before = (_started, _command)
    _started = (time.monotonic(), _cpu_seconds())
    _command = None if argv is None else [str(a) for a in argv]
    return before


def restore_start(before: tuple[Any, ...]) -> None:
    """A nested command ended: the outer command's clock and arguments hold again."""
    global _started, _command
    _started, _command = before


def cost() -> dict[str, float]:
    """What the command cost so far: wall and CPU seconds (user + sys, children included:
    on an idle machine single-threaded work takes about its CPU time), and the 1-minute
    load average now (how shared the machine was)."""
    wall0, cpu0 = _started
    return {"wall_s": round(time.monotonic() - wall0, 2),
            "cpu_s": round(_cpu_seconds() - cpu0, 2),
            "load": round(os.getloadavg()[0], 2)}


def provenance(parameters: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """How a result was produced: command, version, commit, time, machine, parameters.

    The command is quoted for a POSIX shell (``shlex.join``), so it can be pasted back.

    The date is now, or ``SOURCE_DATE_EPOCH`` when set (the reproducible-builds convention:
    the tool that re-makes the shipped files sets it to the commit's time, so two runs
    write the same bytes).
    """
    return {
        "command": shlex.join(["fuzzy-avoid", *(_command if _command is not None else
                                                sys.argv[1:])]),
        "fuzzy_avoid_version": __version__,
        "git_commit": git_commit(),
        "date": build_date(),
        "python": platform.python_version(),
        "machine": f"{platform.machine()}, {os.cpu_count()} CPUs",
        # numpy's SIMD loops round a complex product's last bit by heap layout; the plain
        # ones (this variable) make a command and its seed give the same JSON.
        "numpy": importlib.metadata.version("numpy"),
        "numpy_disabled_cpu_features": os.environ.get("NPY_DISABLE_CPU_FEATURES") or None,
        "parameters": dict(parameters or {}),
        "cost": cost(),
    }


def build_date() -> str:
    """ISO date of now, or of ``SOURCE_DATE_EPOCH`` (seconds since 1970, UTC) when set."""
    epoch = os.environ.get("SOURCE_DATE_EPOCH", "").strip()
    when = (_dt.datetime.fromtimestamp(int(epoch), _dt.UTC) if epoch.isdigit() else
            _dt.datetime.now(_dt.UTC))
    return when.isoformat(timespec="seconds")


def markdown_table(headers: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    """A GitHub-flavoured Markdown table; floats keep the precision they were given as text."""
    def cell(v: Any) -> str:
        return f"{v:.4g}" if isinstance(v, float) else str(v)

    lines = ["| " + " | ".join(headers) + " |", "|" + "---|" * len(headers)]
    lines += ["| " + " | ".join(cell(v) for v in row) + " |" for row in rows]
    return "\n".join(lines) + "\n"


def write_results(out_dir: Path, name: str, data: Mapping[str, Any], markdown: str,
                  parameters: Mapping[str, Any] | None = None) -> tuple[Path, Path]:
    """Write ``DIR/NAME.json`` (data + provenance) and ``DIR/NAME.md`` (text + provenance)."""
    out_dir.mkdir(parents=True, exist_ok=True)
    prov = provenance(parameters)
    payload = {"experiment": name, **data, "provenance": prov}
    json_path = atomic_write_text(out_dir / f"{name}.json", json.dumps(payload, indent=2) + "\n")
    how = (
        f"\n_Produced by `{prov['command']}` (fuzzy_avoid {prov['fuzzy_avoid_version']}, "
        f"commit {prov['git_commit'] or 'unknown'}) on {prov['date']}, {prov['machine']} "
        f"({prov['cost']['cpu_s']:.0f} s CPU, {prov['cost']['wall_s']:.0f} s wall at load "
        f"{prov['cost']['load']:.1f}); parameters: {json.dumps(prov['parameters'])}._\n"
    )
    md_path = atomic_write_text(out_dir / f"{name}.md", markdown.rstrip() + "\n" + how)
    return json_path, md_path


def guard_parameters(guard: Any) -> dict[str, Any]:
    """The parameters of a :class:`fuzzy_avoid.core.safety.GuardConfig`, JSON-able."""

    return {part: (None if getattr(guard, part) is None
                   else dataclasses.asdict(getattr(guard, part)))
            for part in ("filter", "safety")}
