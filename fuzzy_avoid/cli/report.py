"""`fuzzy-avoid report -o DIR`: every experiment with a small budget, in one report.md.

Runs each experiment module found in :mod:`fuzzy_avoid.experiments` (whatever exists:
fig8, table3, table5, compare, rl_variants, table6, table7, ...) through the CLI into
``DIR/NAME/`` and writes ``DIR/report.md``: a summary table (experiment, budget, status,
time), then each experiment's own Markdown with its pictures embedded (paths relative to
DIR).

Budgets: ``--budget small`` (default, a few minutes) or ``tiny`` (the demo's, about a
minute), or ``full`` (the experiments' own defaults, i.e. the paper's sizes where they are
affordable).  The arguments per experiment come from the experiment module's
``REPORT_ARGS = {"small": [...], "tiny": [...]}`` when it defines one, else from
:data:`BUDGETS` below, else none; options an experiment does not accept are dropped.  An
experiment that fails is reported as failed (with its one-line error) and the others still
run; the exit code is then 1.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import io
import sys
import textwrap
import time
from pathlib import Path

from fuzzy_avoid import __version__
from fuzzy_avoid.cli.app import build_parser, main
from fuzzy_avoid.errors import CliError
from fuzzy_avoid.experiments import EXPERIMENTS
from fuzzy_avoid.experiments.common import git_commit, markdown_table
from fuzzy_avoid.files.atomic import atomic_write_text

#: Small budgets for the experiments known when this was written (option -> value).
BUDGETS: dict[str, dict[str, dict[str, str]]] = {
    "small": {
        "table5": {"--runs": "10", "--steps": "6000"},
        "compare": {"--runs": "2", "--steps": "5000"},
        "table6": {},
        "table7": {"--runs": "100"},
    },
    "tiny": {
        "table3": {},
        "table5": {"--runs": "2", "--steps": "1500"},
        "compare": {"--runs": "1", "--steps": "1500", "--worlds": "corridor"},
        "table6": {"--controllers": "default,potential-field"},
        "table7": {"--runs": "20", "--noise": "0,0.3,0.6",
                   "--controllers": "default,potential-field"},
    },
}
#: Report order: the paper's order; experiments not listed come after, by name.


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "report",
        help="run every experiment with a small budget into DIR/report.md",
        description=textwrap.fill(
            "Run every experiment (" + ", ".join(cli_name(n) for n in experiment_names())
            + ") with small budgets into DIR/NAME/ and write DIR/report.md with their "
            "tables and pictures.", 78, break_on_hyphens=False),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("-o", "--output", type=Path, required=True, metavar="DIR")
    p.add_argument("--budget", choices=("tiny", "small", "full"), default="small",
                   help="experiment sizes (default small: a few minutes)")
    p.add_argument("--only", default=None, metavar="A,B",
                   help="run only these experiments (comma-separated names)")
    p.set_defaults(func=_run)


def experiment_names() -> list[str]:
    """The experiment modules, in report order."""
    return list(EXPERIMENTS)


def cli_name(name: str) -> str:
    """The ``fuzzy-avoid experiment`` name of experiment module ``name`` (dashes)."""
    return name.replace("_", "-")


def budget_args(name: str, budget: str, accepted: set[str]) -> list[str]:
    """The command-line arguments giving experiment ``name`` its ``budget``."""

    if budget == "full":
        return []
    module = importlib.import_module(f"fuzzy_avoid.experiments.{name}")
    own = getattr(module, "REPORT_ARGS", None)
    if isinstance(own, dict) and budget in own:
        return [str(a) for a in own[budget]]
    out: list[str] = []
    for option, value in BUDGETS.get(budget, {}).get(name, {}).items():
        if option in accepted:
            out += [option, value]
    return out


def _subcommand(parser: argparse.ArgumentParser, name: str) -> argparse.ArgumentParser | None:
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            found = action.choices.get(name)
            if found is not None:
                return found
    return None


def _accepted_options(name: str) -> set[str]:
    """Option strings that ``fuzzy-avoid experiment NAME`` accepts."""

    experiment = _subcommand(build_parser(), "experiment")
    target = _subcommand(experiment, cli_name(name)) if experiment is not None else None
    if target is None:
        return set()
    return {o for a in target._actions for o in a.option_strings}


def _demote(markdown: str) -> str:
    """Headings one level down, so each experiment sits under its own section."""
    lines = []
    for line in markdown.splitlines():
        lines.append("#" + line if line.startswith("#") else line)
    return "\n".join(lines)


def _run(args: argparse.Namespace) -> int:

    out: Path = args.output
    out.mkdir(parents=True, exist_ok=True)
    names = experiment_names()
    if args.only:
        wanted = [s.strip().replace("-", "_") for s in args.only.split(",") if s.strip()]
        unknown = [w for w in wanted if w not in names]
        if unknown:
            raise CliError(f"--only: no experiment named {', '.join(unknown)} "
                           f"(have: {', '.join(cli_name(n) for n in names)})", 2)
        names = [n for n in names if n in wanted]
    rows = []
    sections = []
    failed = 0
    start_all = time.monotonic()
    for k, name in enumerate(names, 1):
        sub = out / name
        extra = budget_args(name, args.budget, _accepted_options(name))
        argv = ["experiment", cli_name(name), "-o", str(sub), *extra]
        print(f"report: [{k}/{len(names)}] {name} {' '.join(extra)}".rstrip(), file=sys.stderr,
              flush=True)
        t0 = time.monotonic()
        err = io.StringIO()
        with contextlib.redirect_stdout(io.StringIO()), _tee_stderr(err):
            try:
                code = main(argv)
            except SystemExit as exc:  # argparse errors
                code = int(exc.code or 0)
        elapsed = time.monotonic() - t0
        md_path = sub / f"{name}.md"
        status = "ok" if code == 0 and md_path.is_file() else f"failed (exit {code})"
        if status != "ok":
            failed += 1
            last = [ln for ln in err.getvalue().splitlines() if "error" in ln.lower()]
            reason = last[-1] if last else "see the log above"
            sections.append(f"## {name}\n\n**Failed** (exit {code}): {reason}\n")
        else:
            body = _demote(md_path.read_text())
            pics = sorted(sub.glob("*.png"))
            gallery = "\n".join(f"![{p.stem}]({name}/{p.name})" for p in pics)
            sections.append(f"{body}\n\n{gallery}\n" if pics else body + "\n")
        rows.append([name, " ".join(extra) or "(defaults)", status, f"{elapsed:.0f} s"])
        print(f"report: {name}: {status} in {elapsed:.0f} s", file=sys.stderr, flush=True)
    header = [
        "# fuzzy_avoid report", "",
        f"All experiments with the `{args.budget}` budget: fuzzy_avoid {__version__}, "
        f"commit {git_commit() or 'unknown'}, {time.strftime('%Y-%m-%d %H:%M:%S %Z')}, "
        f"{time.monotonic() - start_all:.0f} s in total. Each section is the experiment's "
        "own Markdown (also in `NAME/NAME.md`, with its JSON).", "",
        markdown_table(["experiment", "budget", "status", "time"], rows),
    ]
    report = "\n".join(header) + "\n" + "\n\n".join(sections) + "\n"
    path = atomic_write_text(out / "report.md", report)
    print(path)
    return 1 if failed else 0


class _tee_stderr:  # noqa: N801 -- used as a context manager like contextlib's helpers
    """Copy what is written to sys.stderr into ``buffer`` while still showing it."""

    def __init__(self, buffer: object) -> None:
        self.buffer = buffer

    def __enter__(self) -> None:
        self.old = sys.stderr
        old, buf = self.old, self.buffer

        class Tee:
            def write(self, text: str) -> int:
                buf.write(text)  # type: ignore[attr-defined]
                return old.write(text)

            def flush(self) -> None:
                old.flush()

            def isatty(self) -> bool:
                return bool(old.isatty())

        sys.stderr = Tee()

    def __exit__(self, *exc: object) -> None:
        sys.stderr = self.old
